"""The executor driving an arm over the bus only: RobotState in, ArmCommand out (``--arm bus``).

``BusDeskWorld`` is the executor's ``World`` from robot_sim's scene state (places and
person contacts as :class:`pam.executor.robot_sim.RobotSimWorld` reads them, plus each
object's pose as a pose estimator reports it) and the robot's own knowledge of its desk:
the object models of the routine (the grasp site and the box the fingers close on,
:func:`pam.sim.arm_scene.grasp_site`) and the places of the desk layout (the free spot of
a destination, :func:`pam.sim.arm_world.free_region`), as a real deployment configures them.

``BusArmRuntime`` is its ``ArmRuntime``: one control period per RobotState (20 Hz of the
simulator's time): it builds the policy's observation from that state and the latest
scene state, and for a policy that looks (``views``: a LeRobot policy, the demonstration
recorder) the latest frame of each view (:class:`pam.executor.bus_frames.BusFrames`), runs
the policy once and publishes the ArmCommand (increasing ``seq``). The episode ends with
the policy's outcome (a success once the world also sees the object at its destination),
or with the arm's fault as the reason (the e-stop, the watchdog, a refused command, a
reflex), when no RobotState comes for ``state_timeout_s``, or when a view the policy reads
has had no frame for ``frame_timeout_s`` of wall time (robot_sim not rendering).

In lockstep (``lockstep()`` true: robot_sim's ticks say so) it answers every RobotState
exactly once, stamped with that state's time, since robot_sim waits for that answer: the
running task's policy answers while a task is engaged (from its first ``start`` until
``release``, so also between its episodes), an idle thread with an ArmCommand without a
target otherwise; a hold answers the next state, not one already answered; after a
reflex the ErrorRecovery goes out alone, and the state robot_sim publishes again once it
applied it is the one answered (messages on two keys need not arrive in the order sent).
The state an episode ends at (its outcome, a hold, a fault) is answered only at ``release``
or the next ``start``, after the executor has recorded the task's end: robot_sim cannot
step past it before the end is on record, so a decision at a tick sees the same ends on
every run. When an episode starts, holds, recovers or stops is then a simulated time,
whatever the machine's load.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import numpy as np
import zenoh
from scipy.spatial.transform import Rotation

from pam.bus import keys
from pam.bus.session import subscribe
from pam.executor.bus_frames import BusFrames, FrameError
from pam.executor.robot_sim import RobotSimWorld, with_person
from pam.executor.runtime import wanted_views
from pam.executor.world import DESTINATION_PLACE
from pam.memory.action import parse_action
from pam.robot.policy import Observation, Outcome, Policy, observation
from pam.robot.pose import Pose
from pam.robot.skill import PERSON_CLEARANCE, PickPlaceSkill, PickPlaceTask, PlaceRegion
from pam.robot.wire import pose_from_proto, pose_to_proto
from pam.sim.arm_scene import grasp_site, workspace
from pam.sim.arm_world import free_region
from pam.sim.layout import DeskLayout
from pam.sim.routine import Routine
from pam.sim.trials import skill_config_at
from pam.v1 import perception_pb2, robot_pb2

log = logging.getLogger(__name__)

CONTROL_DT = 0.05  # s, the 20 Hz control period of the arm
CONFIRM_S = 3.0  # s of simulated time a finished policy waits for the world to agree
# wall s a fault note left from before this episode (the watchdog's hold after a stalled or
# killed executor) is not this episode's: until the arm applies its first command, which
# takes milliseconds; robot_sim runs free meanwhile, so simulated time says nothing.
INHERITED_S = 1.0
REFLEX = "reflex: "  # how robot_sim's fault names a latched reflex (pam.robot.safety)
RECOVERY_WAIT_S = 2.0  # wall s for an ErrorRecovery to show in RobotState
# wall s a view the policy reads may go without a frame: robot_sim renders 10 frames per
# simulated second by default, so from --rate 0.1 up a frame comes every wall second or
# sooner; a source that stopped (robot_sim without --render) is named within 2 s.
FRAME_TIMEOUT_S = 2.0


def _centre(o: perception_pb2.ObjectState) -> np.ndarray:
    """A reported object's centre pose (x, y, z, qw, qx, qy, qz; world); identity rotation
    when the report has none."""
    pose = pose_from_proto(o.pose)
    quat = pose.quat if np.linalg.norm(pose.quat) > 0.5 else np.array([1.0, 0, 0, 0])
    return np.concatenate([pose.position, quat])


def missing_views_reason(missing: list[str], views: tuple[str, ...], timeout_s: float) -> str:
    """Why an episode ended for want of frames, and what robot_sim needs for them."""
    hint = "start robot_sim with --render WxH"
    if "wrist" in missing:
        hint += " (and without --no-wrist)"
    return (
        f"no camera frame of view {', '.join(repr(v) for v in missing)} for {timeout_s:g} s "
        f"(the policy reads {', '.join(views)}): {hint}"
    )


class BusDeskWorld(RobotSimWorld):
    """The desk as robot_sim's scene state reports it, with the routine's object models."""

    def __init__(self, session: zenoh.Session, robot: str, routine: Routine) -> None:
        super().__init__(session, robot)
        self.release_settles_at_once = True  # robot_sim judges a release from the physics
        self.layout = DeskLayout(routine.objects)
        self.specs = {o.name: o for o in routine.objects}

    def centre_pose(self, name: str) -> np.ndarray:
        """The object's reported centre pose (x, y, z, qw, qx, qy, qz; world)."""
        with self._lock:
            o = self._objects[name]
        return _centre(o)

    def pose_of(self, name: str) -> np.ndarray:
        """The grasp frame: the model's site placed by the reported centre pose."""
        return self._grasp_frame(name, self.centre_pose(name))

    def _grasp_frame(self, name: str, centre: np.ndarray) -> np.ndarray:
        pos, yaw, _ = grasp_site(self.specs[name], "wipe" in name)
        rot = Rotation.from_quat(np.roll(centre[3:], -1))
        site = rot * Rotation.from_euler("z", yaw)
        quat = np.roll(site.as_quat(), 1)
        return np.concatenate([centre[:3] + rot.apply(pos), quat * np.sign(quat[0] or 1.0)])

    def poses(self) -> dict[str, np.ndarray]:
        # One snapshot: a scene state that arrives meanwhile (an object gone from it) must
        # not leave a name without its pose.
        with self._lock:
            objects = {n: o for n, o in self._objects.items() if o.HasField("pose")}
        return {n: self._grasp_frame(n, _centre(o)) for n, o in objects.items() if n in self.specs}

    def person_hands(self) -> list[np.ndarray]:
        """Where the person's hands are, as this scene state shows them: at the objects the
        person holds or touches (the tracker reports no hand keypoints; a held object's
        pose is its hand's). Positions, world, m."""
        with self._lock:
            objects = list(self._objects.values())
        return [_centre(o)[:3] for o in objects if o.HasField("pose") and with_person(o)]

    def half_extents(self, name: str) -> tuple[float, float, float]:
        return grasp_site(self.specs[name], "wipe" in name)[2].half_extents

    def destination(self, location: str, name: str) -> PlaceRegion | None:
        if name not in self.specs:
            return None
        centres = {n: self.centre_pose(n)[:3] for n in self.poses()}
        if name not in centres:
            return None
        offset = self.pose_of(name)[:2] - centres[name][:2]
        lift = grasp_site(self.specs[name], "wipe" in name)[2].lift
        hands = [h[:2] for h in self.person_hands()]

        def clear(spot: tuple[float, float], _z: float) -> bool:  # away from the hands
            return all(np.linalg.norm(np.subtract(spot, h)) >= PERSON_CLEARANCE for h in hands)

        return free_region(
            self.layout, location, name, centres, (float(offset[0]), float(offset[1])), lift,
            clear,
        )  # fmt: skip

    def skill_factory(self, task: PickPlaceTask) -> PickPlaceSkill:
        """The embedded skill with the desk's parameters (those of ``pam sim trials``)."""
        grasp_z = float(self.pose_of(task.object_name)[2])
        return PickPlaceSkill(task, skill_config_at(workspace(), grasp_z, task))


class BusArmRuntime:
    """Implements ``pam.executor.runtime.ArmRuntime`` over ``arm/state`` and ``arm/command``."""

    def __init__(
        self,
        session: zenoh.Session,
        robot: str,
        world: BusDeskWorld,
        *,
        views: tuple[str, ...] = (),
        state_timeout_s: float = 5.0,
        frame_timeout_s: float = FRAME_TIMEOUT_S,
        lockstep: Callable[[], bool] = lambda: False,
    ) -> None:
        """``views``: camera views to subscribe to at once (the policy's, known at start);
        a policy's other views are subscribed to when its episode starts."""
        self.session, self.world = session, world
        self.state_timeout_s, self.frame_timeout_s = state_timeout_s, frame_timeout_s
        self.frames = BusFrames(session, robot, views)
        self._views: tuple[str, ...] = ()  # what the running policy reads
        self._cond = threading.Condition()
        self._state: robot_pb2.RobotState | None = None
        self._count = 0
        self._used = 0
        self._seq = 0  # robot_sim takes any seq once a stream has lapsed (a restart)
        self._pub = session.declare_publisher(
            keys.ARM_COMMAND.key(robot), encoding=keys.encoding_of(robot_pb2.ArmCommand)
        )
        self._recover_pub = session.declare_publisher(
            keys.ARM_RECOVER.key(robot), encoding=keys.encoding_of(robot_pb2.ErrorRecovery)
        )
        self._sub = subscribe(
            session, keys.ARM_STATE.key(robot), robot_pb2.RobotState, self._on_state
        )
        self._first_command: float | None = None
        self._first_wall = 0.0  # time.monotonic() of the first command
        self._inherited: str | None = None  # the fault note the episode started with
        self._done_at: float | None = None
        self._last_width: float | None = None
        self.lockstep = lockstep
        self.engaged = False  # a task runs (lockstep: its policy answers the states)
        self._recovering = False  # an ErrorRecovery is out, its RobotState not back yet
        self._unanswered = False  # lockstep: a tick took the latest state and sent nothing
        self._hold_at: robot_pb2.RobotState | None = None  # ...and the answer is a hold there
        self._closed = False
        self._idle = threading.Thread(target=self._answer_idle, daemon=True, name="arm-idle")
        self._idle.start()

    def _on_state(self, msg: robot_pb2.RobotState) -> None:
        with self._cond:
            self._state = msg
            self._count += 1
            self._unanswered = False  # a new state (after a recovery) is the one to answer
            self._cond.notify_all()

    def _answer_idle(self) -> None:
        """Lockstep, no task engaged: answer each state with an ArmCommand without a target."""
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._closed or self._idle_due(), 0.5)
                if self._closed:
                    return
                if not self._idle_due():
                    continue
                self._used = self._count
                t = self._state.time.t_s
                self._end_stream(t)  # under the lock: an engage cannot answer this state too

    @property
    def ready(self) -> bool:
        """Lockstep: a task has engaged the arm and no recovery is out (the tick may go)."""
        with self._cond:
            return self.engaged and not self._recovering

    def _idle_due(self) -> bool:  # under the lock
        return not self.engaged and self._count > self._used and self.lockstep()

    def release(self) -> None:
        """The task is over (its episodes and the withdraw): states are answered idle."""
        self._answer_taken()
        with self._cond:
            self.engaged = False
            self._cond.notify_all()

    def _answer_taken(self) -> None:
        """Lockstep: answer the state a tick took and left unanswered (the episode ended
        there): a hold at that state when the episode ended with one, then the stream's end."""
        with self._cond:
            if self._unanswered:
                if (at := self._hold_at) is not None:
                    self._command(pose_from_proto(at.ee_pose), self._width(at), at.time.t_s)
                self._end_stream(self._state.time.t_s)
            self._hold_at = None

    def wait(self, timeout: float) -> bool:
        """Block until a RobotState arrived; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: self._state is not None, timeout)

    @property
    def time(self) -> float:
        with self._cond:
            return self._state.time.t_s if self._state is not None else 0.0

    @property
    def fault(self) -> str:
        """The fault the latest RobotState reports (empty when none, or none came yet)."""
        with self._cond:
            return self._state.fault if self._state is not None else ""

    # --- ArmRuntime ---------------------------------------------------------------------
    def start(self, policy: Policy) -> None:
        policy.reset()
        self._first_command, self._done_at = None, None
        self._recover()
        self._answer_taken()  # a fault not cleared by a recovery (the e-stop, the watchdog)
        self._views = wanted_views(policy)
        self.frames.watch(self._views)
        with self._cond:
            if not self.lockstep():  # free running: only states from now on
                self._used = self._count
            self._inherited = self._state.fault if self._state is not None else None

    def tick(self, policy: Policy, task: str) -> Outcome | None:
        state = self._next_state()
        if state is None:
            return Outcome(False, f"no RobotState for {self.state_timeout_s:g} s", 0.0)
        t = state.time.t_s
        if (why := self._fault(state)) is not None:
            if self.lockstep():  # answered by the next start (after its recovery) or release
                with self._cond:
                    self._unanswered, self._hold_at = True, None
            return Outcome(False, why, 0.0)
        obs = self._observe(state, task)
        if self._views:
            if missing := self.frames.stale(self._views, self.frame_timeout_s):
                self._finish(state, hold=True)
                why = missing_views_reason(missing, self._views, self.frame_timeout_s)
                return Outcome(False, why, 0.0)
            if self.frames.waiting(self._views):  # just subscribed: the first frames are due
                self._command(pose_from_proto(state.ee_pose), self._width(state), t)
                return None
            try:
                obs["images"] = self.frames.images(self._views)
            except FrameError as exc:
                self._finish(state, hold=True)
                return Outcome(False, str(exc), 0.0)
        action = policy.act(obs)
        if policy.outcome is None:
            self._command(action.ee_pose, action.gripper_width, t)
            return None
        outcome = self._confirmed(policy, policy.outcome, t)
        if outcome is not None:
            self._finish(state, hold=False)
        return outcome

    def hold(self) -> None:
        """Hold the arm where it is (the gripper as last commanded) and end the stream; in
        lockstep as the answer to the next state not answered yet."""
        if self.lockstep():
            with self._cond:
                taken = self._state if self._unanswered else None
            state = taken or self._next_state()
        else:
            with self._cond:
                state = self._state
        if state is not None:
            self._finish(state, hold=True)

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._idle.join(2.0)
        self.frames.close()
        self._sub.undeclare()
        self._pub.undeclare()
        self._recover_pub.undeclare()

    # --- internals ----------------------------------------------------------------------
    def _recover(self) -> None:
        """A reflex latched by an earlier task (a collision, a velocity limit) is cleared
        before this one, as Franka's ``automaticErrorRecovery()`` is called before a motion:
        an ErrorRecovery, then up to :data:`RECOVERY_WAIT_S` of wall time for a RobotState
        without it. An engaged e-stop is never touched; a fault that stays ends the episode
        at its first tick, with its reason. Engages the arm (the task answers the states)."""
        with self._cond:  # from now on the task's ticks answer the states (lockstep), and
            state = self._state  # the tick may go once a recovery, if any, shows
            latched = state is not None and not state.estop and state.fault.startswith(REFLEX)
            self.engaged, self._recovering = True, latched
        if not latched:
            return
        log.warning("executor: clearing the latched %s", state.fault)
        try:
            self._recover_pub.put(
                robot_pb2.ErrorRecovery(reason="executor, before its next task").SerializeToString()
            )
            # In lockstep robot_sim applies it while it waits (for this state's answer, or
            # for the executor's tick) and publishes the state again, cleared, at the same
            # time: the episode's first tick answers that one.
            with self._cond:
                self._cond.wait_for(
                    lambda: not self._state.fault.startswith(REFLEX), RECOVERY_WAIT_S
                )
        finally:
            with self._cond:
                self._recovering = False

    def _next_state(self) -> robot_pb2.RobotState | None:
        with self._cond:
            fresh = self._cond.wait_for(lambda: self._count > self._used, self.state_timeout_s)
            if not fresh:
                return None
            self._used = self._count
            return self._state

    def _fault(self, state: robot_pb2.RobotState) -> str | None:
        """The arm's fault that ends the episode: always the e-stop; any other once this
        episode's commands have been answered. A note the episode started with (the
        watchdog's hold after the last stream stalled, or a killed executor's) clears with
        this episode's first applied command; until then, for :data:`INHERITED_S` of wall
        time, it is not this episode's."""
        if state.estop:
            return state.fault or "e-stop engaged"
        if not state.fault:
            self._inherited = None  # cleared: every later note is this episode's
            return None
        if state.fault == self._inherited and (
            self._first_command is None or time.monotonic() - self._first_wall < INHERITED_S
        ):
            return None
        answered = (
            self._first_command is not None
            and state.time.t_s >= self._first_command + 2 * CONTROL_DT - 1e-9
        )
        return state.fault if state.fault and answered else None

    def _observe(self, state: robot_pb2.RobotState, task: str) -> Observation:
        obs = observation(
            state.time.t_s,
            np.array(state.q),
            np.array(state.dq),
            pose_from_proto(state.ee_pose),
            state.gripper_width,
            self.world.poses(),
            task,
        )
        obs["person_hands"] = self.world.person_hands()
        return obs

    def _confirmed(self, policy: Policy, outcome: Outcome, t: float) -> Outcome | None:
        """A success stands once the world reports the object at its destination (the
        tracker settles places over a second); the arm holds meanwhile."""
        spec = getattr(policy, "task", None)
        if not outcome.success or spec is None:
            return outcome
        goal = DESTINATION_PLACE.get(parse_action(spec.text).location, "")
        if self.world.place_of(spec.object_name) == goal:
            return outcome
        self._done_at = t if self._done_at is None else self._done_at
        if t - self._done_at >= CONFIRM_S:
            return outcome  # the executor's judge names where the object is
        with self._cond:
            state = self._state
        self._command(pose_from_proto(state.ee_pose), self._width(state), t)
        return None

    def _finish(self, state: robot_pb2.RobotState, *, hold: bool) -> None:
        """The episode ends at ``state``: hold there (``hold``) and end the stream. In
        lockstep the answer waits for ``release`` or the next ``start`` (see the module)."""
        if self.lockstep():
            with self._cond:
                self._unanswered, self._hold_at = True, state if hold else None
        elif hold:
            self._stop(state)
        else:
            self._end_stream(state.time.t_s)

    def _stop(self, state: robot_pb2.RobotState) -> None:
        """Hold at the measured pose (the gripper as last commanded), then end the stream."""
        t = state.time.t_s
        self._command(pose_from_proto(state.ee_pose), self._width(state), t)
        self._end_stream(t)

    def _width(self, state: robot_pb2.RobotState) -> float:
        """The gripper opening last commanded (the measured one if none yet): holding the
        measured opening of a grasped object would let go of it."""
        return state.gripper_width if self._last_width is None else self._last_width

    def _command(self, pose: Pose, width: float, t: float) -> None:
        self._last_width = float(width)
        self._send(robot_pb2.ArmCommand(ee_target=pose_to_proto(pose), gripper_width=width), t)
        if self._first_command is None:
            self._first_command, self._first_wall = t, time.monotonic()

    def _end_stream(self, t: float) -> None:
        """An ArmCommand without a target: the episode's stream ends, the arm holds."""
        self._send(robot_pb2.ArmCommand(), t)

    def _send(self, msg: robot_pb2.ArmCommand, t: float) -> None:
        self._unanswered = False  # every message answers the latest state taken
        self._seq += 1
        msg.seq, msg.time.t_s = self._seq, t
        self._pub.put(msg.SerializeToString())

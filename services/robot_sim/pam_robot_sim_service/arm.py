"""``BusArm``: robot_sim's physical FR3 on the bus (``--arm physical``).

The arm is a :class:`pam.sim.live_arm.LiveArm` beside the running day. Its driver side is
what a real arm's bridge does:

* ``pam/<robot>/arm/command`` (ArmCommand) and ``pam/<robot>/arm/estop`` (EStop) are queued
  by the Zenoh callbacks and applied by the simulation thread between physics steps: at
  every control period, and at once while the loop waits for the wall clock (the waits
  wake on a new message), so a command is applied within a millisecond of its arrival;
* ``pam/<robot>/arm/state`` (RobotState: q, dq, tau, TCP pose, gripper width, e-stop,
  fault, time) is published at every control period (20 Hz of simulated time), when the
  wall clock reaches that period's end, just after the scene state of the same instant;
* while commands stream, each period waits (up to :data:`REPLY_WAIT_S` of wall time) for
  the command answering its RobotState, as a simulator's synchronous mode does: the arm
  tracks the executor's targets one period after each state at any ``--rate``, also when
  the simulation runs faster than real time;
* in lockstep every period waits (up to :data:`LOCKSTEP_REPLY_WAIT_S`) for an ArmCommand
  stamped with its RobotState's time, once an executor has answered one: the executor
  answers every state then, an idle one with an ArmCommand without a target, so when a
  stream starts, stops or holds never depends on how fast the executor is.
A reply that does not come in time is counted (the day's line says how many: in lockstep,
any makes the day depend on the machine's load), and the periods after it go on without
waiting until the next command arrives, so a dead executor costs one wait, not one a
period.

Safety, as Franka's arm keeps it. A **watchdog**: once commands stream, no accepted
ArmCommand for :data:`WATCHDOG_S` of simulated time holds the arm where it is and says so
in ``fault`` until the next accepted command (the communication reflex); a command stamped
with the time of a state from before the hold (a stalled sender's backlog) is dropped, the
hold stays. The **e-stop**
from any publisher brakes the arm at the next physics step; releasing it also recovers a
latched reflex (the arm then holds its pose). An ArmCommand with no target (and the next ``seq``) ends a stream: the arm holds its last target
and the watchdog disarms (the executor sends one when an episode ends). **Bad input** (a
NaN, a target outside the workspace box, a wrong joint count, a stale or repeated ``seq``)
is refused: the
reason is in ``fault``, the arm holds where it is, nothing moves. Reflexes (joint position,
velocity, torque, the workspace box) latch in the controller and show in ``fault`` too.
"""

from __future__ import annotations

import collections
import math
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import zenoh
from google.protobuf.message import Message

from pam.bus import keys
from pam.bus.session import publish, subscribe
from pam.perception import wire as perception_wire
from pam.robot.controller import CommandResult
from pam.robot.wire import apply_command, state_to_proto
from pam.sim.desk import DeskSim
from pam.sim.live_arm import LiveArm
from pam.v1 import common_pb2, perception_pb2, robot_pb2

WATCHDOG_S = 0.2  # s of simulated time without an accepted ArmCommand while streaming
# s of wall time a period waits for the command answering its RobotState while commands
# stream (the executor's reply; a slower one counts towards the watchdog in simulated time).
REPLY_WAIT_S = 0.5
# The same wait in lockstep, where the day must not depend on how fast the executor is.
LOCKSTEP_REPLY_WAIT_S = 5.0
APPLIED_LOG = 10_000  # (seq, wall time applied) kept for the benchmark

# (sim time s) -> the wall time (time.monotonic) the loop may reach it, or None: no pacing.
Pace = Callable[[float], float] | None


class BusArm:
    """The physical arm of one robot_sim process, commanded over ``session``."""

    def __init__(self, session: zenoh.Session, robot: str, *, lockstep: bool = False) -> None:
        self.session, self.robot, self.lockstep = session, robot, lockstep
        self.reply_wait_s = LOCKSTEP_REPLY_WAIT_S if lockstep else REPLY_WAIT_S
        self._inbox: queue.SimpleQueue[Message] = queue.SimpleQueue()
        self._wake = threading.Event()
        self._subs = [
            subscribe(session, keys.ARM_COMMAND.key(robot), robot_pb2.ArmCommand, self._put),
            subscribe(session, keys.ARM_ESTOP.key(robot), robot_pb2.EStop, self._put),
            subscribe(session, keys.ARM_RECOVER.key(robot), robot_pb2.ErrorRecovery, self._put),
        ]
        self._state_key = keys.ARM_STATE.key(robot)
        self.live: LiveArm | None = None
        self.day = 0
        self.applied: collections.deque[tuple[int, float]] = collections.deque(maxlen=APPLIED_LOG)
        self._estop_reason: str | None = None  # None: released; else engaged, with the reason
        self._new_day()

    def _put(self, msg: Message) -> None:  # a Zenoh thread: queue only
        self._inbox.put(msg)
        self._wake.set()

    def _new_day(self) -> None:
        self.recoveries = 0  # latched reflexes cleared by an ErrorRecovery today
        self.reflexes: list[tuple[float, str]] = []  # (sim time, reason) of each latch
        self._latched = ""  # the controller's fault at the last period
        self.late_replies = 0  # periods that went on without the command answering them
        self._answered_t = -math.inf  # the newest state time an ArmCommand was stamped with
        self._executor_seen = False  # an ArmCommand came today (lockstep: wait for each)
        self._republish = False  # lockstep: an ErrorRecovery was applied, say so at once
        self._reset_stream()

    def _reset_stream(self) -> None:
        self._last_seq = 0
        self._last_cmd_t: float | None = None  # sim time of the last accepted command
        self._held_at: float | None = None  # sim time the watchdog's hold began
        self._flag = ""  # the watchdog's or the last refusal's note, shown in `fault`
        self._reply_missed = False  # the last wait timed out: no wait until a command comes

    # --- the day ------------------------------------------------------------------------
    def start_day(self, sim: DeskSim, pace: Pace, scene: Callable[[], None]) -> None:
        """Build the arm's desk for the day ``sim`` plays (before its first tick), in the
        place of DeskSim's scripted arm: every ``sim.step()`` then runs the arm's tick, one
        control period at a time; ``scene`` publishes the scene state of each period's end,
        just before its RobotState (an executor sees the object and the hand of the same
        instant). Commands sent between days are dropped; an e-stop engaged then (or
        before) holds the new day's arm."""
        while not self._inbox.empty():
            msg = self._inbox.get_nowait()
            if isinstance(msg, robot_pb2.EStop):
                self._estop_reason = msg.reason if msg.engaged else None
        self.live = LiveArm(sim, lambda: self._period(pace, scene))
        self.day = sim.day
        self._new_day()
        if self._estop_reason is not None:
            self.live.controller.estop(True)

    def end_day(self) -> str:
        """End the day's arm; returns its line for the log: the reflexes that latched, the
        recoveries and every (arm geom, person geom) pair that touched."""
        live, self.live = self.live, None
        if live is None:
            return f"robot_sim day {self.day} arm: not built"
        touched = sorted(live.stats.person_contacts.items(), key=lambda kv: kv[1])
        pairs = ", ".join(f"{a}/{b} (t={t:.1f}s)" for (a, b), t in touched) or "none"
        return (
            f"robot_sim day {self.day} arm: {len(self.reflexes)} reflexes latched, "
            f"{self.recoveries} recovered, {self.late_replies} late replies; "
            f"contacts with the person: {pairs}"
        )

    def dress(self, msg: perception_pb2.SceneState) -> perception_pb2.SceneState:
        """Put the physical poses (centre, orientation) of the objects in the scene into
        the tracker's report: where a pose estimator would see them."""
        if self.live is None:
            return msg
        poses = self.live.object_poses()
        for o in msg.objects:
            pose = poses.get(o.name)
            if pose is not None:
                x, y, z, qw, qx, qy, qz = (float(v) for v in pose)
                o.pose.CopyFrom(
                    common_pb2.Pose(
                        position=common_pb2.Vec3(x=x, y=y, z=z),
                        orientation=common_pb2.Quat(w=qw, x=qx, y=qy, z=qz),
                    )
                )
        return msg

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()

    # --- one control period ------------------------------------------------------------
    def _period(self, pace: Pace, scene: Callable[[], None]) -> None:
        """End of a control period: apply what arrived (waiting for the wall clock, if
        paced, applying what arrives meanwhile), run the watchdog, publish the scene and
        the arm state; while commands stream, wait up to ``reply_wait_s`` (wall) for the
        command that answers this state, so the next period runs with it."""
        assert self.live is not None
        fault = self.live.controller.fault
        if fault and fault != self._latched:  # a reflex latched this period
            self.reflexes.append((self.live.time, fault))
            print(f"robot_sim day {self.day} t={self.live.time:.2f}s: {fault}", flush=True)
        self._latched = fault
        self._drain()
        if pace is not None:
            deadline = pace(self.live.time)
            while (left := deadline - time.monotonic()) > 0:
                self._wake.wait(left)
                self._wake.clear()
                self._drain()
        self._watchdog()
        scene()
        seq = self._last_seq
        t = self._publish_state()
        if self.lockstep:
            return self._await_reply(t)
        if self._last_cmd_t is not None:  # streaming: the command with the next seq
            self._wait_reply(lambda: self._last_seq == seq and self._last_cmd_t is not None)

    def _await_reply(self, t: float) -> None:
        """Lockstep: wait for an ArmCommand stamped with the state at ``t`` (any command,
        an idle one too), once an executor answers states."""
        if self._executor_seen:
            self._wait_reply(lambda: self._answered_t < t - 1e-9)

    def _wait_reply(self, pending: Callable[[], bool]) -> None:
        """Apply what arrives while ``pending()`` holds, for up to ``reply_wait_s`` (wall);
        a reply that does not come is counted and no period waits until a command comes.
        An ErrorRecovery applied meanwhile (lockstep) publishes the same instant again,
        cleared: that state is the one to answer."""
        if self._reply_missed:
            return
        until = time.monotonic() + self.reply_wait_s
        while pending():
            left = until - time.monotonic()
            if left <= 0 or not self._wake.wait(left):
                self.late_replies += 1
                self._reply_missed = True
                return
            self._wake.clear()
            self._drain()
            if self._republish:
                self._republish = False
                self._publish_state()

    def _publish_state(self) -> float:
        """Publish the RobotState now; its time."""
        state = self.state()
        publish(self.session, self._state_key, state)
        return state.time.t_s

    def poll(self) -> None:
        """Lockstep, between ticks (robot_sim waits for the participants' acks): apply an
        ErrorRecovery sent before a task's first tick, publish the cleared state and wait
        for its answer, so the task starts from it at the same simulated time on any run."""
        if self.live is None:
            return
        self._drain()
        if self._republish:
            self._republish = False
            self._await_reply(self._publish_state())

    def state(self) -> robot_pb2.RobotState:
        """The arm's RobotState now; ``fault`` says the most serious thing that is wrong."""
        assert self.live is not None
        c = self.live.controller
        s = c.state()
        reason = self._estop_reason
        estop = f"e-stop engaged{f': {reason}' if reason else ''}"
        fault = (c.fault or (estop if c.engaged else "")) or self._flag or s.fault
        return state_to_proto(replace(s, fault=fault), self.day)

    def _drain(self) -> None:
        while not self._inbox.empty():  # this thread is the only consumer
            msg = self._inbox.get_nowait()
            if isinstance(msg, robot_pb2.EStop):
                self._estop(msg)
            elif isinstance(msg, robot_pb2.ErrorRecovery):
                self._recover(msg)
                self._republish = self.lockstep
            else:
                if msg.HasField("time"):
                    self._answered_t = max(self._answered_t, msg.time.t_s)
                self._executor_seen, self._reply_missed = True, False
                self._command(msg)

    def _estop(self, msg: robot_pb2.EStop) -> None:
        c = self.live.controller
        c.estop(msg.engaged)
        if msg.engaged:
            self._estop_reason = msg.reason
        else:
            self._estop_reason = None
            if c.fault:
                c.reset_fault()  # release and recover, as after Franka's e-stop
            self._flag = ""
        self._last_cmd_t = None  # the stream starts again after an e-stop
        self.live.mark_active()

    def _recover(self, msg: robot_pb2.ErrorRecovery) -> None:
        """Clear a latched reflex (the arm holds where it stands); never an engaged e-stop."""
        c = self.live.controller
        if c.engaged:
            self._flag = "refused: error recovery while the e-stop is engaged"
            return
        if c.fault:
            print(f"robot_sim: reflex cleared ({msg.reason or 'no reason given'}): {c.fault}",
                  flush=True)  # fmt: skip
            c.reset_fault()
            self.recoveries += 1
        self._flag = ""
        self._last_cmd_t = None  # a new stream starts with the next command
        self.live.mark_active()

    def _command(self, msg: robot_pb2.ArmCommand) -> None:
        live = self.live
        streaming = self._last_cmd_t is not None
        if msg.WhichOneof("target") is None and msg.seq > self._last_seq:
            self._last_seq, self._last_cmd_t = msg.seq, None  # the stream ends: hold
            return
        if not streaming and self._late(msg):
            return  # it answers a state from before the watchdog's hold: the hold stays
        if streaming and msg.seq <= self._last_seq:
            why = "repeated" if msg.seq == self._last_seq else "stale"
            return self._refuse(f"{why} ArmCommand seq {msg.seq} (last {self._last_seq})")
        if (why := _malformed(msg)) is not None:
            return self._refuse(why)
        result: CommandResult = apply_command(live.controller, msg)
        if not result.accepted:
            return self._refuse(result.reason)
        self._last_seq, self._last_cmd_t, self._flag = msg.seq, live.time, ""
        self._held_at = None
        self.applied.append((msg.seq, time.monotonic()))
        live.mark_active()

    def _late(self, msg: robot_pb2.ArmCommand) -> bool:
        """A target stamped with the time of a state from before the watchdog's hold: a
        stalled sender catching up (its backlog), not a new stream; dropped."""
        held = self._held_at
        return held is not None and msg.HasField("time") and msg.time.t_s < held - 1e-9

    def _refuse(self, reason: str) -> None:
        """Refused: say why, and hold where the arm is (unless braking already)."""
        self._flag = f"refused: {reason}"
        c = self.live.controller
        if not (c.engaged or c.fault):
            c.hold()

    def _watchdog(self) -> None:
        if self._last_cmd_t is None or self.live.time - self._last_cmd_t <= WATCHDOG_S + 1e-9:
            return
        gap = self.live.time - self._last_cmd_t
        self._last_cmd_t, self._held_at = None, self.live.time
        c = self.live.controller
        if not (c.engaged or c.fault):
            c.hold()
        self._flag = f"watchdog: no ArmCommand for {gap:.2f} s; holding (communication reflex)"


def _malformed(msg: robot_pb2.ArmCommand) -> str | None:
    """What is wrong with a command before the controller sees it, or None."""
    which = msg.WhichOneof("target")
    if which is None:
        return "ArmCommand has no target"
    if not math.isfinite(msg.gripper_width):
        return "gripper width is not finite"
    if which == "joints" and len(msg.joints.q) != 7:
        return f"joint target needs 7 joints, got {len(msg.joints.q)}"
    values = (
        list(msg.joints.q)
        if which == "joints"
        else [getattr(msg.ee_target.position, a) for a in "xyz"]
        + [getattr(msg.ee_target.orientation, a) for a in "wxyz"]
    )
    if not np.all(np.isfinite(values)):
        return "target is not finite"
    return None


def state_pb(sim: DeskSim, arm: BusArm | None) -> perception_pb2.SceneState:
    """The tracker's latest report for the bus, with the physical poses when the arm is."""
    assert sim.last_seen is not None
    msg = perception_wire.state_to_pb(sim.last_seen, sim.day)
    return arm.dress(msg) if arm is not None else msg

"""The FR3 in MuJoCo beside a running :class:`pam.sim.desk.DeskSim` day: the physical arm.

:class:`LiveArm` builds the one desk (:func:`pam.sim.arm_scene.build_arm_desk`) from the
day's world when the day starts and takes the scripted arm's place in DeskSim: every tick
it advances by that tick's simulated time, at the physics rate, with the
:class:`~pam.robot.controller.ArmController` tracking the latest target (whoever sets it:
the robot_sim service from ``ArmCommand``, a test or a benchmark in-process, once per
control period through ``after_period``).

The two models are kept one world:

* what the person does moves objects in DeskSim; the arm's desk follows: an object the
  person holds rides on their hand (kinematic), one put down by the person is set where
  the layout puts it, one gone is parked out of the scene; the mannequin and the laptop's
  lid follow too;
* what the arm does moves objects in MuJoCo; DeskSim follows: an object both fingers hold
  (:meth:`pam.sim.arm_world.DeskArmWorld.place_of` says 'gripper') for
  :data:`GRASP_TICKS` ticks becomes the robot's in DeskSim (``RobotHand.grasp``: the
  robot_pick event; refused, with the reason, if the person holds or touches it), and once
  released and at rest its DeskSim place is where it physically rests ('storage', 'trash',
  'near_person', 'desk', or 'gone' when it fell), with a ``pick_place`` record in the
  action log exactly as the scripted arm writes one. The person reacts to DeskSim, so to
  where objects really are. Grasps hold by friction (no weld): the trials' grasps do.

Physics is skipped while nothing can move (the arm at rest with no new target, every body
at rest, no object just set down): simulated time still advances, so an idle arm costs
almost nothing and a moving one runs the OSC at the full 500 Hz.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from pam.day.truth import ActionRecord
from pam.robot.controller import ArmController, ControllerConfig
from pam.robot.policy import Policy, observation
from pam.robot.skill import PickPlaceSkill, PickPlaceTask
from pam.sim.arm_scene import ArmDesk, build_arm_desk, half_height
from pam.sim.arm_world import DeskArmWorld
from pam.sim.desk import DeskSim
from pam.sim.robot import RobotReply
from pam.sim.scene import LID_OPEN_RAD, Mannequin
from pam.sim.trials import desk_skill_config

SETTLE_STEPS = 250  # 0.5 s of physics when the desk is built
GRASP_TICKS = 2  # DeskSim ticks both fingers must hold an object before it is the robot's
RELEASE_WAIT_S = 2.0  # s a released object may keep moving before its place is judged anyway
# DeskSim ticks an object must be out of the fingers before its release is judged: a grasp
# held still in the air (the watchdog's hold) can lose its 'gripper' look for one tick as
# the fingers settle, and at rest it would be judged at once as fallen ('gone').
RELEASE_TICKS = 2
REST_SPEED = 0.02  # m/s: slower than this, a released object rests
QUIET_SPEED = 2e-3  # rad/s or m/s: every joint slower than this counts as at rest
ACTIVE_AFTER_S = 0.5  # s of physics after a new target or an object set down
PARK_GAP = 0.3  # m between parked objects (out of the scene, no contacts)
NEAR_TCP = 0.25  # m: only objects this close to the TCP can be in the gripper
RESTING = ("storage", "trash", "desk", "near_person")
# s the day's end waits, after the person left, for an arm still at work (holding an
# object or being commanded): a task begun just before the end can finish.
END_WAIT_S = 30.0


@dataclass
class LiveArmStats:
    """Control periods whose physics ran and were skipped, and every (arm geom, mannequin
    geom) pair that touched, with the day's time (s) they first did."""

    periods_run: int = 0
    periods_skipped: int = 0
    person_contacts: dict[tuple[str, str], float] = field(default_factory=dict)


class LiveArm:
    """The physical FR3 at the desk of ``sim``, in the place of its scripted arm.

    Build it when the day starts: it takes ``sim.arm``'s slot, so each ``sim.step()`` runs
    the person, then this arm's physics for the tick (:meth:`update`), then the tracker, as
    with the scripted arm: what the arm let go of is seen for a tick before the person, who
    may have been waiting for it, reacts. ``after_period`` is called after every control
    period of physics (set the next target, publish the state).
    """

    def __init__(self, sim: DeskSim, after_period: Callable[[], None] | None = None) -> None:
        self.sim = sim
        self.after_period = after_period
        w = sim.world
        self.desk: ArmDesk = build_arm_desk(w, crumple_wipes=True)
        d = self.desk
        self.model, self.data = d.model, d.data
        # Every object is tracked, also those outside the scene now (they may arrive).
        d.present = tuple(w.objects)
        self.view = DeskArmWorld(d, w)
        self.controller = ArmController(
            d.model, d.data, d.arm, ControllerConfig(workspace=d.workspace)
        )
        self.substeps = max(1, round(self.controller.config.control_period / d.model.opt.timestep))
        self.stats = LiveArmStats()
        self._mannequin = Mannequin(d.model)
        self._person_pose: tuple | None = None
        m = d.model
        self._free = {n: m.joint(n) for n in w.objects}
        self._geoms = {
            n: [g for g in range(m.ngeom) if _below(m, int(m.geom_bodyid[g]), m.body(n).id)]
            for n in w.objects
        }
        self._quat0 = {n: d.data.qpos[self._free[n].qposadr[0] + 3 :][:4].copy() for n in w.objects}
        self._tcp = d.arm.tcp_site
        self._person = np.zeros(m.ngeom, dtype=bool)
        self._person[list(d.person_geoms)] = True
        self._synced = {n: (r.place, r.state) for n, r in w.objects.items()}
        self._grip_ticks: dict[str, int] = {}
        self._picked: tuple[str, float] | None = None  # (object, time of the grasp)
        self._released_at: float | None = None
        self._release_ticks = 0  # DeskSim ticks the held object has been out of the fingers
        self._active_until = 0.0
        self._person_done_at: float | None = None
        for n, r in w.objects.items():
            self._set_kinematic(n, r.place in ("hand", "gone"))
            if r.place == "gone":
                self._park(n)
        mujoco.mj_forward(d.model, d.data)
        self.physics(SETTLE_STEPS)
        d.data.time = sim.time
        self.controller.reset_fault()  # the hold target restarts at the settled pose
        sim.arm = self

    # --- DeskSim's arm slot ----------------------------------------------------------------
    @property
    def busy(self) -> bool:
        """Whether DeskSim's end of day waits: the arm holds an object or was commanded in
        the last :data:`ACTIVE_AFTER_S`, for up to :data:`END_WAIT_S` after the person is done."""
        if not self.sim.person.done:
            return False
        if self._person_done_at is None:
            self._person_done_at = self.time
        at_work = self.sim.hand.holding is not None or self.time < self._active_until
        return at_work and self.time - self._person_done_at < END_WAIT_S

    def update(self) -> None:
        """One DeskSim tick of the arm (DeskSim calls it after the person's update)."""
        self.tick(1.0 / self.sim.world.tick_hz, self.after_period)

    def pick_place(self, name: str, destination: str) -> RobotReply:
        """The physical arm takes targets, not pick-and-place requests."""
        return RobotReply(False, "the physical arm is commanded with arm targets")

    # --- driving -------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def mark_active(self) -> None:
        """A new target was set: run the physics for at least :data:`ACTIVE_AFTER_S`."""
        self._active_until = self.time + ACTIVE_AFTER_S

    def tick(self, dt: float, after_period: Callable[[], None] | None = None) -> None:
        """Advance ``dt`` s after a DeskSim step: follow the person, run the physics one
        control period at a time (``after_period`` after each, to set the next target and
        publish the state), then hand DeskSim what the gripper took or let go."""
        self.sync()
        periods = max(1, round(dt / self.controller.config.control_period))
        stale = False  # kinematics not recomputed since the last skipped period
        for _ in range(periods):
            if self._quiet():
                self.stats.periods_skipped += 1
                self.data.time += self.substeps * self.model.opt.timestep
                stale = True
            else:
                self.stats.periods_run += 1
                self.physics(self.substeps)
                stale = False
            if after_period is not None:
                after_period()
        if stale:  # the person's moves and the teleports, for the poses and the contacts
            mujoco.mj_forward(self.model, self.data)
        self._update_hold()
        self.sim.world.gripper = tuple(float(v) for v in self.data.site(self._tcp).xpos)

    def physics(self, steps: int) -> None:
        """``steps`` physics steps with the torque law before each; contacts with the
        mannequin are recorded."""
        m, d = self.model, self.data
        for _ in range(steps):
            self.controller.step()
            mujoco.mj_step(m, d)
            if d.ncon and self._person[d.contact.geom[: d.ncon]].any():
                pairs = d.contact.geom[: d.ncon]
                for a, b in pairs[self._person[pairs].any(axis=1)]:
                    pair = (m.geom(a).name, m.geom(b).name)
                    self.stats.person_contacts.setdefault(pair, round(self.sim.time, 2))

    def skill(self, name: str, location: str) -> PickPlaceSkill:
        """The embedded skill for putting ``name`` at a catalogue ``location`` (in-process
        driving, for tests and the benchmark; the executor drives over the bus)."""
        region = self.view.destination(location, name)
        if region is None:
            raise ValueError(f"no place {location!r} at the desk")
        task = PickPlaceTask(name, self.desk.grasps[name].half_extents, region, location)
        return PickPlaceSkill(task, desk_skill_config(self.desk, task))

    def act(self, policy: Policy) -> None:
        """One control period of ``policy`` in-process: observe, act, set the target."""
        s = self.controller.state()
        poses = {n: self.desk.grasp_pose(n) for n in self.object_poses()}
        obs = observation(s.time, s.q, s.dq, s.ee_pose, s.gripper_width, poses, "")
        action = policy.act(obs)
        if policy.outcome is None:
            self.controller.set_target(action.ee_pose, action.gripper_width)
            self.mark_active()

    def object_poses(self) -> dict[str, np.ndarray]:
        """The centre pose (x, y, z, qw, qx, qy, qz; world) of every object in the scene, as
        a pose estimator would report it."""
        w = self.sim.world
        return {
            n: np.concatenate([self.data.body(n).xpos, self.data.body(n).xquat])
            for n in w.objects
            if w.place_of(n) != "gone"
        }

    # --- DeskSim -> MuJoCo ----------------------------------------------------------------
    def sync(self) -> None:
        """Follow DeskSim: the mannequin, the lid, and every object the person moved."""
        w = self.sim.world
        person = (w.person.posture, w.person.activity, w.person.reach)
        if person != self._person_pose:  # posed from these alone (pam.sim.scene.Mannequin)
            self._person_pose = person
            self._mannequin.pose(self.data, w)
        self.view.held = frozenset(w.person.holding)
        self.view.touching = frozenset(w.person.touching)
        for n, rec in w.objects.items():
            place, state = rec.place, rec.state
            before = self._synced[n]
            self._synced[n] = (place, state)
            if place == "hand":
                self._set_kinematic(n, True)
                self._teleport(n, w.position(n))
            elif place == "gone":
                if before[0] != "gone":
                    self._set_kinematic(n, True)
                    self._park(n)
            elif place in RESTING and before[0] != place and rec.moved_by != "robot":
                self._set_kinematic(n, False)
                pos = np.array(w.position(n))
                spec = w.specs[n]
                pos[2] += half_height(spec, "wipe" in n) - spec.half_height
                self._teleport(n, tuple(pos))
                self._active_until = self.time + ACTIVE_AFTER_S
            if state != before[1] and w.specs[n].shape == "laptop":
                hinge = self.model.joint(f"{n}_lid_hinge")
                self.model.qpos_spring[hinge.qposadr[0]] = LID_OPEN_RAD if state == "open" else 0.0
                self._active_until = self.time + 2 * ACTIVE_AFTER_S

    def _teleport(self, name: str, pos: tuple[float, ...]) -> None:
        j = self._free[name]
        self.data.qpos[j.qposadr[0] : j.qposadr[0] + 3] = pos
        self.data.qpos[j.qposadr[0] + 3 : j.qposadr[0] + 7] = self._quat0[name]
        self.data.qvel[j.dofadr[0] : j.dofadr[0] + 6] = 0.0

    def _park(self, name: str) -> None:
        k = list(self._free).index(name)
        self._teleport(name, (PARK_GAP * k, 6.0, -3.0))

    def _set_kinematic(self, name: str, on: bool) -> None:
        """Held by the person or parked: no gravity, no contacts; else a free body."""
        self.model.body_gravcomp[self.model.body(name).id] = 1.0 if on else 0.0
        for g in self._geoms[name]:
            self.model.geom_contype[g] = 0 if on else 1
            self.model.geom_conaffinity[g] = 0 if on else 1

    # --- MuJoCo -> DeskSim ----------------------------------------------------------------
    def _update_hold(self) -> None:
        sim, w = self.sim, self.sim.world
        held = sim.hand.holding
        if held is None:
            tcp = self.data.site(self._tcp).xpos
            for n, rec in w.objects.items():
                near = np.linalg.norm(self.data.body(n).xpos - tcp) < NEAR_TCP
                if not near or rec.place not in RESTING or self.view.place_of(n) != "gripper":
                    self._grip_ticks.pop(n, None)
                    continue
                self._grip_ticks[n] = self._grip_ticks.get(n, 0) + 1
                if self._grip_ticks[n] >= GRASP_TICKS:
                    self._grip_ticks.clear()
                    if sim.hand.grasp(n).accepted:
                        self._picked = (n, w.time)
                    break
            return
        if self.view.place_of(held) == "gripper":
            self._released_at = None
            return
        if self._released_at is None:
            self._released_at, self._release_ticks = self.time, 0
        self._release_ticks += 1
        if self._release_ticks < RELEASE_TICKS:
            return
        speed = float(np.linalg.norm(self.data.body(held).cvel[3:]))
        if speed > REST_SPEED and self.time - self._released_at < RELEASE_WAIT_S:
            return
        place = self.view.place_of(held)
        t_pick = self._picked[1] if self._picked else w.time
        if place == "gone":  # fell off the desk: the robot dropped it
            sim.hand.holding = None
            w.move(held, "gone", "robot")
            result, reason, place_logged = "failed", f"the {held} fell", "gone"
        else:
            sim.hand.release(place)
            result, reason, place_logged = "done", None, place
        sim.actions.append(
            ActionRecord(
                t_pick,
                w.time,
                "robot",
                "pick_place",
                (held,),
                destination=place_logged,
                result=result,
                reason=reason,
            )
        )
        self._synced[held] = (w.place_of(held), w.objects[held].state)
        self._picked, self._released_at = None, None

    def _quiet(self) -> bool:
        """Nothing can move this period: skip its physics."""
        if self.time < self._active_until or self.sim.hand.holding is not None:
            return False
        return float(np.max(np.abs(self.data.qvel))) < QUIET_SPEED


def _below(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False

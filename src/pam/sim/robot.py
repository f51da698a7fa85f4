"""The robot's side of the desk: a kinematic hand that grasps and releases objects, and a
scripted arm that runs one pick-and-place over simulated time.

``RobotHand`` is the contract a real arm model (the FR3 in MuJoCo, later) uses: it asks to
``grasp`` an object when its gripper closes and to ``release`` it at a place when it opens.
The hand refuses what the person holds or touches, with a reason. ``ScriptedArm`` is the
stand-in used until then, and by tests: reach, grasp, carry, release, return.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pam.day.truth import ActionRecord
from pam.sim.layout import GRIPPER_HOME, Vec3
from pam.sim.world import World

DESTINATIONS = ("near_person", "storage", "trash", "desk")


@dataclass(frozen=True)
class RobotReply:
    """The answer to a robot request: accepted, or refused with the reason."""

    accepted: bool
    reason: str = ""


class RobotHand:
    """Grasp/release on the world model, refusing what the person holds or touches."""

    def __init__(self, world: World, emit: Callable[[str, tuple[str, ...], str], None]) -> None:
        self.world = world
        self.holding: str | None = None
        self._emit = emit

    def can_grasp(self, name: str) -> RobotReply:
        """Whether ``name`` could be grasped now, and why not."""
        w = self.world
        if name not in w.objects:
            return RobotReply(False, f"there is no object {name!r} in the scene")
        if self.holding is not None:
            return RobotReply(False, f"the gripper already holds the {self.holding}")
        place = w.place_of(name)
        if place == "hand" or name in w.person.holding:
            return RobotReply(False, f"the person is holding the {name}")
        if name in w.person.touching:
            return RobotReply(False, f"the person is touching the {name}")
        if place in ("trash", "gone"):
            return RobotReply(False, f"the {name} is out of reach ({place})")
        return RobotReply(True)

    def grasp(self, name: str) -> RobotReply:
        """Close the gripper on ``name``: it moves to the gripper, or the call is refused."""
        reply = self.can_grasp(name)
        if reply.accepted:
            self.world.move(name, "gripper", "robot")
            self.holding = name
            self._emit("robot_pick", (name,), "")
        return reply

    def release(self, place: str) -> RobotReply:
        """Open the gripper over ``place`` (one of DESTINATIONS)."""
        if self.holding is None:
            return RobotReply(False, "the gripper holds nothing")
        if place not in DESTINATIONS:
            return RobotReply(
                False, f"unknown destination {place!r}; expected one of {DESTINATIONS}"
            )
        name, self.holding = self.holding, None
        self.world.move(name, place, "robot")
        self._emit("robot_place", (name,), place)
        return RobotReply(True)


@dataclass
class _Job:
    name: str
    destination: str
    t_start: float
    grasp_tick: int
    release_tick: int
    idle_tick: int
    start_tick: int = 0
    grasped: bool = False
    refused: bool = False
    source: str = "desk"  # where the object was when grasped
    turn: Vec3 = GRIPPER_HOME  # where the gripper was when it turned back home


class ScriptedArm:
    """Pick-and-place over time: reach (``reach_s``), grasp, carry (``carry_s``), release,
    return (``reach_s``). One job at a time; each ends in an ActionRecord in the log."""

    def __init__(
        self,
        hand: RobotHand,
        reach_s: float,
        carry_s: float,
        log: list[ActionRecord],
        emit: Callable[[str, tuple[str, ...], str], None],
    ) -> None:
        self.hand = hand
        self.world = hand.world
        hz = self.world.tick_hz
        self.reach_ticks = max(1, round(reach_s * hz))
        self.carry_ticks = max(1, round(carry_s * hz))
        self.log = log
        self._emit = emit
        self.job: _Job | None = None

    @property
    def busy(self) -> bool:
        return self.job is not None

    def pick_place(self, name: str, destination: str) -> RobotReply:
        """Start moving ``name`` to ``destination``; refused at once when it cannot start.

        The grasp itself happens ``reach_s`` later and may still be refused then (the person
        picked the object up meanwhile); the log records either outcome.
        """
        if self.job is not None:
            return RobotReply(False, f"the robot is busy with the {self.job.name}")
        if destination not in DESTINATIONS:
            return RobotReply(
                False, f"unknown destination {destination!r}; expected one of {DESTINATIONS}"
            )
        reply = self.hand.can_grasp(name)
        if not reply.accepted:
            self.log.append(
                ActionRecord(
                    self.world.time,
                    self.world.time,
                    "robot",
                    "pick_place",
                    (name,),
                    destination=destination,
                    result="refused",
                    reason=reply.reason,
                )
            )
            self._emit("robot_refused", (name,), destination)
            return reply
        if self.world.place_of(name) == destination:
            return RobotReply(False, f"the {name} is already there ({destination})")
        t = self.world.tick
        grasp = t + self.reach_ticks
        release = grasp + self.carry_ticks
        self.job = _Job(
            name,
            destination,
            self.world.time,
            grasp,
            release,
            release + self.reach_ticks,
            start_tick=t,
        )
        return RobotReply(True)

    def update(self) -> None:
        """Advance the current job to the world's tick (and move the gripper point)."""
        job = self.job
        if job is None:
            return
        tick = self.world.tick
        if not job.grasped and not job.refused and tick >= job.grasp_tick:
            job.source = self.world.place_of(job.name)
            reply = self.hand.grasp(job.name)
            if not reply.accepted:
                self.log.append(
                    ActionRecord(
                        job.t_start,
                        self.world.time,
                        "robot",
                        "pick_place",
                        (job.name,),
                        destination=job.destination,
                        result="refused",
                        reason=reply.reason,
                    )
                )
                self._emit("robot_refused", (job.name,), job.destination)
                job.refused, job.turn = True, self.world.gripper
                job.release_tick, job.idle_tick = tick, tick + self.reach_ticks
            else:
                job.grasped = True
        if job.grasped and self.hand.holding == job.name and tick >= job.release_tick:
            self.hand.release(job.destination)
            job.turn = self.world.gripper
            self.log.append(
                ActionRecord(
                    job.t_start,
                    self.world.time,
                    "robot",
                    "pick_place",
                    (job.name,),
                    destination=job.destination,
                    result="done",
                )
            )
        self.world.gripper = self._gripper_point(job, tick)
        if tick >= job.idle_tick:
            self.job = None
            self.world.gripper = GRIPPER_HOME

    def _gripper_point(self, job: _Job, tick: int) -> Vec3:
        """Straight-line motion: home -> object, object -> destination, back home."""
        lay = self.world.layout
        lift = (0.0, 0.0, 0.06)
        if tick < job.grasp_tick and not job.refused:
            target = _add(self.world.position(job.name), lift)
            return _lerp(
                GRIPPER_HOME,
                target,
                (tick - job.start_tick) / max(1, job.grasp_tick - job.start_tick),
            )
        if tick < job.release_tick:
            src = _add(lay.resting(job.name, job.source), lift)
            dst = _add(lay.resting(job.name, job.destination), lift)
            return _lerp(
                src, dst, (tick - job.grasp_tick) / max(1, job.release_tick - job.grasp_tick)
            )
        return _lerp(
            job.turn,
            GRIPPER_HOME,
            (tick - job.release_tick) / max(1, job.idle_tick - job.release_tick),
        )


def _lerp(a: Vec3, b: Vec3, f: float) -> Vec3:
    f = min(1.0, max(0.0, f))
    return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f)


def _add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])

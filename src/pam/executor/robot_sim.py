"""The executor acting on robot_sim's world over Zenoh (the full stack of ``make demo``).

``RobotSimWorld`` is the executor's ``World`` read from robot_sim's scene state, and
``RobotSimRuntime`` its ``ArmRuntime``: a task is carried out by the simulator's own arm,
asked through the ``pam/<robot>/sim/pick_place`` queryable, and judged from the scene
state like any other policy's episode (the object at its destination, nothing disturbed,
the person not touching it). The MuJoCo FR3 with the skill controller or a LeRobot policy
runs in ``pam sim trials`` and at the standalone tabletop; this path is what lets the
executor service drive the simulated desk from another process.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np
import zenoh

from pam.bus import keys
from pam.bus.clock import RemoteClock
from pam.bus.keys import SIM_PICK_PLACE
from pam.bus.session import subscribe
from pam.executor.world import DESTINATION_PLACE
from pam.robot.policy import Outcome
from pam.robot.skill import PickPlaceTask, PlaceRegion
from pam.v1 import common_pb2, perception_pb2

_PLACE = {v: k.removeprefix("OBJECT_PLACE_").lower() for k, v in perception_pb2.ObjectPlace.items()}
_SIM_DEST = {"near_person": "near_person", "storage": "storage", "trash": "trash"}
CONTROL_DT = 0.05  # the 20 Hz control period, in simulated seconds


class RobotSimWorld:
    """The executor's view of robot_sim's scene: the tracker's reports on the bus.

    Like System 2 it sees only what perception publishes, noise included; an object's
    place is believed once it has been reported for ``settle_s`` (a glitch does not make
    a finished task look like it disturbed something), or at once when it leaves the
    gripper and ``release_settles_at_once`` (the arm's own release, which it is watching).
    What the arm may really grasp is
    the simulator's own check (it refuses what the person holds).
    """

    def __init__(self, session: zenoh.Session, robot: str, settle_s: float = 1.0) -> None:
        self._lock = threading.Lock()
        self._objects: dict[str, Any] = {}
        self._places: dict[str, str] = {}  # the settled place of each object
        self._pending: dict[str, tuple[str, float]] = {}
        self.settle_s = settle_s
        self.release_settles_at_once = False
        self._seen = threading.Event()
        self._sub = subscribe(
            session, keys.SCENE_STATE.key(robot), perception_pb2.SceneState, self._on_state
        )

    def _on_state(self, msg: perception_pb2.SceneState) -> None:
        t = msg.time.t_s
        with self._lock:
            self._objects = {o.name: o for o in msg.objects}
            for name, o in self._objects.items():
                place = _PLACE.get(o.place, "desk")
                known = self._places.get(name)
                at_once = known == "gripper" and self.release_settles_at_once
                if known is None or place == known or at_once:
                    self._places[name] = place
                    self._pending.pop(name, None)
                    continue
                since = self._pending.get(name)
                if since is None or since[0] != place or t < since[1]:  # or a new day
                    self._pending[name] = (place, t)
                elif t - since[1] + 1e-9 >= self.settle_s:
                    self._places[name] = place
                    del self._pending[name]
        self._seen.set()

    def wait(self, timeout: float) -> bool:
        return self._seen.wait(timeout)

    def object_names(self) -> Sequence[str]:
        with self._lock:
            return tuple(self._objects)

    def place_of(self, name: str) -> str:
        with self._lock:
            return self._places.get(name, "gone")

    def pose_of(self, name: str) -> np.ndarray:
        with self._lock:
            o = self._objects[name]
        p = o.pose.position
        return np.array([p.x, p.y, p.z, 1.0, 0.0, 0.0, 0.0])

    def half_extents(self, name: str) -> tuple[float, float, float]:
        return (0.04, 0.04, 0.06)

    def person_contacts(self) -> frozenset[str]:
        with self._lock:
            return frozenset(n for n, o in self._objects.items() if with_person(o))

    def destination(self, location: str, name: str) -> PlaceRegion | None:
        # robot_sim's arm knows its own areas; the region only has to exist here.
        return (
            PlaceRegion(centre=(0.0, 0.0, 0.0), half_size=(0.1, 0.1))
            if location in DESTINATION_PLACE
            else None
        )

    def close(self) -> None:
        self._sub.undeclare()


def with_person(o: perception_pb2.ObjectState) -> bool:
    """The person holds or touches the reported object."""
    return o.touched_by_person or o.place == perception_pb2.OBJECT_PLACE_HAND


class SimArmPolicy:
    """A task for robot_sim's arm: the runtime asks the simulator to do it and watches."""

    stops_itself = True

    def __init__(self, task: PickPlaceTask) -> None:
        self.task = task
        self.outcome: Outcome | None = None
        self.started_at = 0.0
        self.phase = "request"

    def reset(self) -> None:
        self.outcome = None

    def act(self, observation):  # never called: the simulator's arm moves itself
        raise NotImplementedError("SimArmPolicy is driven by RobotSimRuntime")


def sim_policy_factory(task: PickPlaceTask) -> SimArmPolicy:
    return SimArmPolicy(task)


class RobotSimRuntime:
    """Runs a ``SimArmPolicy`` by asking robot_sim's arm and judging from the scene state."""

    def __init__(
        self,
        session: zenoh.Session,
        robot: str,
        world: RobotSimWorld,
        *,
        reply_timeout: float = 5.0,
        clock: RemoteClock | None = None,
    ) -> None:
        """``clock``: one fed by someone else (a lockstep participant); None: follow the
        bus's clock directly."""
        self.session, self.robot, self.world = session, robot, world
        self.clock = clock or RemoteClock()
        self._sub = None
        if clock is None:
            self._sub = subscribe(
                session, keys.CLOCK.key(robot), common_pb2.ClockTick, self.clock.on_tick
            )
        self.reply_timeout = reply_timeout

    @property
    def time(self) -> float:
        return self.clock.now()

    def start(self, policy: SimArmPolicy) -> None:
        policy.reset()
        policy.started_at = self.time
        goal = DESTINATION_PLACE.get(_location(policy.task.text), "")
        request = {"object": policy.task.object_name, "destination": _SIM_DEST.get(goal, goal)}
        replies = self.session.get(
            SIM_PICK_PLACE.key(self.robot), payload=json.dumps(request), timeout=self.reply_timeout
        )
        answer = None
        for r in replies:
            if r.ok:
                answer = json.loads(r.ok.payload.to_bytes())
                break
        if answer is None:
            policy.outcome = Outcome(
                False, "robot_sim did not answer the pick-and-place request", 0.0
            )
        elif not answer.get("accepted"):
            policy.outcome = Outcome(False, f"robot_sim refused: {answer.get('reason', '')}", 0.0)
        else:
            policy.phase = "moving"

    def tick(self, policy: SimArmPolicy, task: str) -> Outcome | None:
        if policy.outcome is not None:
            return policy.outcome
        if not self.clock.wait_until(self.time + CONTROL_DT):  # robot_sim stopped its clock
            policy.outcome = Outcome(False, "the day ended before the task was done", 0.0)
            return policy.outcome
        goal = DESTINATION_PLACE.get(_location(policy.task.text), "")
        if self.world.place_of(policy.task.object_name) == goal:
            policy.outcome = Outcome(True, "", self.time - policy.started_at)
        return policy.outcome

    def hold(self) -> None:
        """The simulator's arm finishes its own motion; nothing to stop here."""

    def close(self) -> None:
        if self._sub is not None:
            self._sub.undeclare()


def _location(action: str) -> str:
    from pam.memory.action import parse_action

    return parse_action(action).location

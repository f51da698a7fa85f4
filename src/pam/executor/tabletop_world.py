""":class:`pam.executor.world.World` for the standalone tabletop, read from MuJoCo.

Places come from the physics: an object is 'gripper' while a finger touches it off the
table, in an area ('storage', 'near_person', 'trash') when it rests over that area, 'desk'
when it rests elsewhere on the table and 'gone' when it fell off. The person is a mocap
hand: :meth:`TabletopWorld.touch` rests it on an object, and contacts between the hand
and an object are what :meth:`TabletopWorld.person_contacts` reports, together with the
objects marked :meth:`held <TabletopWorld.hold>` (place 'hand').
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from pam.executor.world import DESTINATION_PLACE
from pam.robot.fr3 import Fr3Names
from pam.robot.skill import PlaceRegion

_PARK = np.array([1.5, 0.0, 0.3])  # where the person's hand waits, off the table
_HAND_RADIUS = 0.03
_SPOT_CLEARANCE = 0.08  # m between a free spot and any other object's centre


def _geoms_under(model: mujoco.MjModel, body: int) -> set[int]:
    def below(b: int) -> bool:
        while b > 0:
            if b == body:
                return True
            b = int(model.body_parentid[b])
        return False

    return {g for g in range(model.ngeom) if below(int(model.geom_bodyid[g]))}


@dataclass(frozen=True)
class Area:
    """A rectangle of the table top: ``place`` name, centre and half size (x, y, m), and the
    spots where placed objects go."""

    place: str
    centre: tuple[float, float]
    half: tuple[float, float]
    spots: tuple[tuple[float, float], ...]

    def contains_xy(self, position: np.ndarray) -> bool:
        return (
            abs(position[0] - self.centre[0]) <= self.half[0]
            and abs(position[1] - self.centre[1]) <= self.half[1]
        )


class TabletopWorld:
    """The tabletop's objects, areas and person hand (implements ``World``)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        arm: Fr3Names,
        halves: dict[str, tuple[float, float, float]],
        areas: Sequence[Area],
        table_top: float,
    ) -> None:
        self.model, self.data = model, data
        self._halves = dict(halves)
        self._areas = {a.place: a for a in areas}
        self._table_top = table_top
        self._geom = {n: model.geom(n).id for n in halves}
        # One geom set per finger (its body and those below it, e.g. the pads), to tell a
        # grasp (both fingers) from a brush (one).
        self._fingers = [_geoms_under(model, model.body(f).id) for f in arm.finger_bodies]
        self._hand_geom = model.geom("person_hand").id
        self._hand_mocap = model.body("person_hand").mocapid[0]
        self._held: set[str] = set()

    # --- World ------------------------------------------------------------------------
    def object_names(self) -> tuple[str, ...]:
        return tuple(self._halves)

    def pose_of(self, name: str) -> np.ndarray:
        body = self.data.body(name)
        return np.concatenate([body.xpos, body.xquat])

    def poses(self) -> dict[str, np.ndarray]:
        """Every object's pose (the observation's ``objects``)."""
        return {n: self.pose_of(n) for n in self._halves}

    def half_extents(self, name: str) -> tuple[float, float, float]:
        return self._halves[name]

    def place_of(self, name: str) -> str:
        if name in self._held:
            return "hand"
        pos = self.data.body(name).xpos
        top = self._table_top
        if pos[2] < top - 0.05:
            return "gone"
        if self._grasped(name, lifted=pos[2] > top + self._halves[name][2] + 0.01):
            return "gripper"
        resting = pos[2] < top + self._halves[name][2] + 0.03
        for area in self._areas.values():
            if resting and area.contains_xy(pos):
                return area.place
        return "desk" if resting else "gone"

    def person_contacts(self) -> frozenset[str]:
        touched = self._touching({self._hand_geom})
        return frozenset(self._held | {n for n, g in self._geom.items() if g in touched})

    def destination(self, location: str, name: str) -> PlaceRegion | None:
        place = DESTINATION_PLACE.get(location)
        if place is None or place not in self._areas:
            return None
        area = self._areas[place]
        others = [self.data.body(n).xpos[:2] for n in self._halves if n != name]
        spot = next(
            (
                s
                for s in area.spots
                if all(np.linalg.norm(np.subtract(s, o)) > _SPOT_CLEARANCE for o in others)
            ),
            area.spots[0],
        )
        half = (min(0.05, area.half[0]), min(0.05, area.half[1]))
        return PlaceRegion(centre=(spot[0], spot[1], self._table_top), half_size=half)

    # --- the person's hand (for tests and demos) ------------------------------------------
    def touch(self, name: str | None) -> None:
        """Rest the person's hand on top of ``name`` (``None``: take it back)."""
        if name is None:
            self.data.mocap_pos[self._hand_mocap] = _PARK
        else:
            top = self.data.body(name).xpos + [0, 0, self._halves[name][2] + _HAND_RADIUS - 0.002]
            self.data.mocap_pos[self._hand_mocap] = top
        mujoco.mj_forward(self.model, self.data)

    def put(self, name: str, xy: tuple[float, float]) -> None:
        """Teleport ``name`` to rest upright at ``xy`` on the table (a scene reset for tests)."""
        joint = self.model.joint(f"{name}_free")
        adr, vadr = joint.qposadr[0], joint.dofadr[0]
        self.data.qpos[adr : adr + 3] = [xy[0], xy[1], self._table_top + self._halves[name][2]]
        self.data.qvel[vadr : vadr + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def hold(self, name: str, held: bool = True) -> None:
        """Mark ``name`` as held in the person's hand (its place becomes 'hand')."""
        (self._held.add if held else self._held.discard)(name)

    def _grasped(self, name: str, lifted: bool) -> bool:
        """Held between both fingers, or touched by one while off the table."""
        touching = [self._geom[name] in self._touching(f) for f in self._fingers]
        return all(touching) or (lifted and any(touching))

    def _touching(self, geoms: set[int]) -> set[int]:
        out: set[int] = set()
        for c in self.data.contact[: self.data.ncon]:
            if c.geom1 in geoms:
                out.add(int(c.geom2))
            elif c.geom2 in geoms:
                out.add(int(c.geom1))
        return out

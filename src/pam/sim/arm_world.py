"""The desk with the FR3 as the executor's :class:`pam.executor.world.World`, read from MuJoCo.

Places come from the physics of :class:`pam.sim.arm_scene.ArmDesk`: 'gripper' while both
fingers touch the object (or one does while it is off its surface), 'storage' / 'trash' /
'near_person' when it rests over that area, 'desk' elsewhere on the desk, 'gone' when it
fell. 'hand' and the person's touches come from the simulated person (the world model the
scene was built from) and from the mannequin's forearms coming within 1 cm of an object.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import mujoco
import numpy as np

from pam.executor.world import DESTINATION_PLACE
from pam.robot.skill import PlaceRegion
from pam.sim.arm_scene import AREAS, DESK, NEAR_PERSON, STORAGE, TRASH, ArmDesk, storage_slot
from pam.sim.layout import DeskLayout
from pam.sim.world import World

TOUCH_DISTANCE = 0.01  # m between a forearm and an object that counts as touching
SPOT_CLEARANCE = 0.09  # m between a free spot and any other object's centre
REGION_HALF = (0.05, 0.05)  # m, the skill's target rectangle around a spot
PERSON_CLEARANCE = 0.03  # m between a placed object and the person's forearms


def _geoms_under(model: mujoco.MjModel, body: int) -> frozenset[int]:
    """The geoms of ``body`` and of every body below it."""

    def below(b: int) -> bool:
        while b > 0:
            if b == body:
                return True
            b = int(model.body_parentid[b])
        return False

    return frozenset(g for g in range(model.ngeom) if below(int(model.geom_bodyid[g])))


def free_region(
    layout: DeskLayout,
    location: str,
    name: str,
    centres: Mapping[str, np.ndarray],
    offset: tuple[float, float],
    lift: float,
    clear: Callable[[tuple[float, float], float], bool] = lambda spot, z: True,
) -> PlaceRegion | None:
    """The skill's target for putting ``name`` at a catalogue ``location``, or ``None``.

    The first of the object's candidate spots (:func:`spots`) that is
    :data:`SPOT_CLEARANCE` from every other object's centre in ``centres`` (world, m) and
    passes ``clear(spot, surface_z)``, else its own spot; shifted by ``offset`` (the grasp
    frame's xy offset from the object's centre, m) and raised by ``lift`` (m, the grasp
    frame's notional surface above the real one).
    """
    place = DESTINATION_PLACE.get(location)
    if place not in AREAS:
        return None
    area = AREAS[place]
    candidates = spots(layout, place, name)

    def free(spot: tuple[float, float]) -> bool:
        return all(
            np.linalg.norm(np.subtract(spot, c[:2])) > SPOT_CLEARANCE
            for o, c in centres.items()
            if o != name
        )

    spot = next((s for s in candidates if free(s) and clear(s, area.z)), candidates[0])
    centre = (float(spot[0] + offset[0]), float(spot[1] + offset[1]), area.z + lift)
    return PlaceRegion(centre=centre, half_size=REGION_HALF)


def spots(layout: DeskLayout, place: str, name: str) -> list[tuple[float, float]]:
    """Candidate spots of ``place`` for ``name``, its own first: its shelf slot, its place
    next to the person (``DeskLayout``), the bin's centre."""
    if place == "storage":
        own = layout.storage_slot[name]
        return [storage_slot(k) for k in (own, *(k for k in range(8) if k != own))]
    if place == "trash":
        cx, cy = TRASH.centre
        return [(cx, cy), (cx - 0.04, cy), (cx + 0.04, cy)]
    x, y, _ = layout.resting(name, "near_person")
    return [(x, y), (x + 0.12, y), (x - 0.12, y), (x + 0.24, y), (x - 0.24, y)]


class DeskArmWorld:
    """Implements ``pam.executor.world.World`` over an :class:`ArmDesk` and the person."""

    def __init__(self, desk: ArmDesk, world: World) -> None:
        self.desk, self.model, self.data = desk, desk.model, desk.data
        self.layout = world.layout
        self.held = frozenset(world.person.holding)
        self.touching = frozenset(world.person.touching)
        m = self.model
        self._geoms = {n: _geoms_under(m, m.body(n).id) for n in desk.present}
        self._fingers = [_geoms_under(m, m.body(f).id) for f in desk.arm.finger_bodies]
        self._forearms = [m.geom(f"person_forearm_{s}").id for s in ("l", "r")]
        self._fromto = np.zeros(6)

    # --- World ------------------------------------------------------------------------
    def object_names(self) -> Sequence[str]:
        return self.desk.present

    def pose_of(self, name: str) -> np.ndarray:
        return self.desk.grasp_pose(name)

    def poses(self) -> dict[str, np.ndarray]:
        """The grasp-frame pose of every object in the scene (the observation's objects)."""
        return {n: self.desk.grasp_pose(n) for n in self.desk.present}

    def half_extents(self, name: str) -> tuple[float, float, float]:
        return self.desk.grasps[name].half_extents

    def place_of(self, name: str) -> str:
        if name in self.held:
            return "hand"
        pos = self.desk.body_position(name)
        h = self.desk.half_heights[name]
        if self._grasped(name, lifted=pos[2] > self._surface(pos) + h + 0.01):
            return "gripper"
        for area in (STORAGE, TRASH, NEAR_PERSON):
            if area.contains_xy(pos) and abs(pos[2] - (area.z + h)) < 0.03:
                return area.place
        if DESK.contains_xy(pos) and abs(pos[2] - (DESK.z + h)) < 0.03:
            return "desk"
        return "gone"

    def person_contacts(self) -> frozenset[str]:
        near = {
            n
            for n, geoms in self._geoms.items()
            if any(self._distance(f, g) < TOUCH_DISTANCE for f in self._forearms for g in geoms)
        }
        return self.held | self.touching | frozenset(near)

    def destination(self, location: str, name: str) -> PlaceRegion | None:
        if name not in self.desk.grasps:
            return None
        centres = {o: self.desk.body_position(o) for o in self.desk.present}
        # The skill places the grasp frame: shift the spot by the frame's offset from the
        # body centre (the bowl's rim), so that the body lands on the spot.
        offset = self.desk.grasp_pose(name)[:2] - centres[name][:2]
        return free_region(
            self.layout,
            location,
            name,
            centres,
            (float(offset[0]), float(offset[1])),
            self.desk.grasps[name].lift,
            lambda spot, z: self._clear_of_person(spot, z, name),
        )

    # --- helpers ----------------------------------------------------------------------
    def _clear_of_person(self, spot: tuple[float, float], surface: float, name: str) -> bool:
        """Whether the object set on ``spot`` stays :data:`PERSON_CLEARANCE` from both of the
        mannequin's forearms (a seated person's typing hands rest next to the desk's spots)."""
        h = self.desk.half_heights[name]
        half = self.desk.grasps[name].half_extents
        centre = np.array([spot[0], spot[1], surface + h])
        reach = float(np.hypot(half[0], half[1]))  # the object's footprint, round
        for g in self._forearms:
            axis = self.data.geom_xmat[g].reshape(3, 3)[:, 2]
            radius, half_length = self.model.geom_size[g][:2]
            rel = centre - self.data.geom_xpos[g]
            t = float(np.clip(rel @ axis, -half_length, half_length))
            gap = float(np.linalg.norm(rel - t * axis)) - radius - reach
            if gap < PERSON_CLEARANCE:
                return False
        return True

    def _surface(self, pos: np.ndarray) -> float:
        return STORAGE.z if STORAGE.contains_xy(pos) else DESK.z

    def _distance(self, g1: int, g2: int) -> float:
        return float(mujoco.mj_geomDistance(self.model, self.data, g1, g2, 0.05, self._fromto))

    def _grasped(self, name: str, lifted: bool) -> bool:
        mine = self._geoms[name]
        touching = []
        contacts = self.data.contact.geom[: self.data.ncon]
        for finger in self._fingers:
            hit = any(
                (a in finger and b in mine) or (b in finger and a in mine) for a, b in contacts
            )
            touching.append(hit)
        return all(touching) or (lifted and any(touching))

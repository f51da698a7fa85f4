"""Geometry of the simulated desk: where each place is and where the person's body is.

World frame: metres, z up, the desk centred on the origin. The person sits on the +y
side facing -y; the FR3 stands on the -y edge (``ROBOT_MOUNT``), facing the person. The
furniture is within the arm's reach (0.855 m from its shoulder): the storage shelf at the
arm's left (-x) and the trash bin (its floor at the desk top) at its right, both behind the
desk's robot edge and clear of every desk spot of the routines (the desk is 1.4 m wide:
no mount serves furniture at both of its ends). Generated days, the live robot_sim and
``pam sim trials`` share these numbers (one scene: :mod:`pam.sim.scene`), so a state's
object positions, the rendered scene and the arm's physics agree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from pam.sim.routine import ObjectSpec

Vec3 = tuple[float, float, float]

DESK_TOP = 0.75
DESK_HALF = (0.70, 0.40)
DESK_THICKNESS = 0.03
ROBOT_MOUNT: Vec3 = (0.0, -0.36, DESK_TOP)
ARM_YAW = math.pi / 2  # rad: the arm's front (its +x) points at the person (+y)
STORAGE_CENTRE = (-0.52, -0.58)
STORAGE_TOP = 0.84
STORAGE_HALF = (0.25, 0.17)
TRASH_CENTRE = (0.45, -0.50)
TRASH_INNER = 0.11  # m, half the bin's inside width
TRASH_WALL = (0.01, 0.10)  # m: thickness and height of the bin's walls
TRASH_RIM = DESK_TOP + TRASH_WALL[1]
CHAIR_CENTRE = (0.0, 0.78)
# The TCP of the FR3 at its home posture (pam.robot.description.Q_HOME) on the mount.
GRIPPER_HOME: Vec3 = (0.0, -0.053, 1.237)
HIDDEN: Vec3 = (0.0, 6.0, -3.0)
PERSON_REACH = 0.85  # m from the shoulder to the hand, leaning (the arm alone: 0.62)
ARM_LENGTH = 0.62  # m, shoulder to hand along the arm


@dataclass(frozen=True)
class Area:
    """A horizontal rectangle (world x, y centre and half sizes, m) at surface height ``z``."""

    place: str
    centre: tuple[float, float]
    half: tuple[float, float]
    z: float

    def contains_xy(self, position: Sequence[float], margin: float = 0.0) -> bool:
        """Whether ``position`` lies over the rectangle (shrunk by ``margin`` m)."""
        return (
            abs(position[0] - self.centre[0]) <= self.half[0] - margin
            and abs(position[1] - self.centre[1]) <= self.half[1] - margin
        )


STORAGE = Area("storage", STORAGE_CENTRE, STORAGE_HALF, STORAGE_TOP)
TRASH = Area("trash", TRASH_CENTRE, (TRASH_INNER, TRASH_INNER), DESK_TOP)  # inside the walls
NEAR_PERSON = Area("near_person", (0.0, 0.24), (0.68, 0.16), DESK_TOP)
DESK = Area("desk", (0.0, 0.0), DESK_HALF, DESK_TOP)
AREAS = {a.place: a for a in (STORAGE, TRASH, NEAR_PERSON)}


def storage_slot(slot: int) -> tuple[float, float]:
    """Where the storage shelf keeps the object of ``DeskLayout.storage_slot`` ``slot``:
    3 to a row, 16 cm apart (a bowl and a cereal box fit side by side), two rows, the
    nearest 0.39 m from the arm's base (closer, the elbow folds to its limit)."""
    return (-0.36 - 0.16 * (slot % 3), -0.50 - 0.16 * ((slot // 3) % 2))


def within_reach(shoulder: Vec3, target: Vec3, reach: float = PERSON_REACH) -> Vec3:
    """``target``, or the point ``reach`` m from ``shoulder`` towards it when farther."""
    d = [t - s for t, s in zip(target, shoulder, strict=True)]
    n = math.sqrt(sum(c * c for c in d))
    if n <= reach:
        return target
    return (
        shoulder[0] + d[0] * reach / n,
        shoulder[1] + d[1] * reach / n,
        shoulder[2] + d[2] * reach / n,
    )


def elbow(shoulder: Vec3, hand: Vec3) -> Vec3:
    """Where the mannequin's elbow is, the arm of :data:`ARM_LENGTH` bent downwards (straight
    when the hand is as far as the arm reaches, or farther: leaning)."""
    mid = [(a + b) / 2 for a, b in zip(shoulder, hand, strict=True)]
    half = math.dist(shoulder, hand) / 2
    drop = math.sqrt(max(0.0, (ARM_LENGTH / 2) ** 2 - half**2))
    return (mid[0], mid[1], mid[2] - drop)


@dataclass(frozen=True)
class PersonPose:
    """Key points of the mannequin (world frame); ``visible`` False when absent."""

    visible: bool
    pelvis: Vec3
    neck: Vec3
    head: Vec3
    shoulders: tuple[Vec3, Vec3]  # left, right
    hands: tuple[Vec3, Vec3]
    knees: tuple[Vec3, Vec3]
    feet: tuple[Vec3, Vec3]


class DeskLayout:
    """Slot positions for the routine's objects and poses of the person."""

    def __init__(self, objects: tuple[ObjectSpec, ...]) -> None:
        self.objects = {o.name: o for o in objects}
        self.index = {o.name: i for i, o in enumerate(objects)}
        # Storage slots go to the objects that can be stored (not the laptop, not clutter
        # that starts outside the scene), so the few real ones get distinct places.
        storable = [o.name for o in objects if o.shape != "laptop" and o.start != "gone"]
        rest = [o.name for o in objects if o.name not in storable]
        self.storage_slot = {n: k for k, n in enumerate(storable + rest)}

    def resting(self, name: str, place: str) -> Vec3:
        """Where an object rests in a place (hand and gripper are handled by the caller)."""
        spec = self.objects[name]
        i = self.index[name]
        h = spec.half_height
        if place in ("desk", "near_person"):
            if spec.at is not None:
                x, y = spec.at
                if place == "desk" and y > 0.05:
                    y = -0.12  # set aside: pushed towards the robot's side
            else:
                x = -0.50 + 0.16 * (i % 7)
                y = 0.20 if place == "near_person" else -0.12
            return (x, y, DESK_TOP + h)
        if place == "storage":
            x, y = storage_slot(self.storage_slot[name])
            return (x, y, STORAGE_TOP + h)
        if place == "trash":
            return (TRASH_CENTRE[0] + 0.03 * ((i % 3) - 1), TRASH_CENTRE[1], DESK_TOP + h)
        if place == "gripper":
            return GRIPPER_HOME
        return HIDDEN

    def person(self, posture: str, activity: str, reach: Vec3 | None) -> PersonPose:
        """The mannequin's pose; ``reach`` is where the right hand is (None: at rest)."""
        if posture == "absent":
            z = HIDDEN
            return PersonPose(False, z, z, z, (z, z), (z, z), (z, z), (z, z))
        cx, cy = CHAIR_CENTRE
        if posture == "seated":
            pelvis = (cx, cy, 0.52)
            neck = (cx, cy + 0.02, 1.02)
            knees = ((cx - 0.11, cy - 0.40, 0.52), (cx + 0.11, cy - 0.40, 0.52))
            feet = ((cx - 0.11, cy - 0.42, 0.05), (cx + 0.11, cy - 0.42, 0.05))
            rest = ((cx - 0.22, 0.30, DESK_TOP + 0.05), (cx + 0.22, 0.30, DESK_TOP + 0.05))
        else:
            cy = cy + 0.12
            pelvis = (cx, cy, 0.95)
            neck = (cx, cy, 1.45)
            knees = ((cx - 0.1, cy, 0.50), (cx + 0.1, cy, 0.50))
            feet = ((cx - 0.1, cy, 0.05), (cx + 0.1, cy, 0.05))
            rest = ((cx - 0.26, cy - 0.05, 0.98), (cx + 0.26, cy - 0.05, 0.98))
        head = (neck[0], neck[1], neck[2] + 0.16)
        shoulders = (
            (neck[0] - 0.2, neck[1], neck[2] - 0.04),
            (neck[0] + 0.2, neck[1], neck[2] - 0.04),
        )
        left, right = rest
        if activity == "typing":
            left, right = (-0.12, 0.12, DESK_TOP + 0.04), (0.12, 0.12, DESK_TOP + 0.04)
        if reach is not None:
            right = reach
        return PersonPose(True, pelvis, neck, head, shoulders, (left, right), knees, feet)

    def hand_point(self, posture: str, activity: str, target: Vec3 | None) -> Vec3:
        """Where the right hand holds an object during an activity."""
        if posture == "absent":
            return HIDDEN
        if target is not None:
            # The routine's places may lie beyond the person's arm (the shelf and the bin
            # stand by the robot): the hand goes as far as leaning takes it, towards them.
            neck_y, neck_z = (0.80, 1.02) if posture == "seated" else (0.90, 1.45)
            shoulder = (CHAIR_CENTRE[0] + 0.2, neck_y, neck_z - 0.04)
            return within_reach(shoulder, target)
        if posture == "standing":
            return (0.22, CHAIR_CENTRE[1] + 0.0, 1.0)
        return (0.22, 0.26, DESK_TOP + 0.16)

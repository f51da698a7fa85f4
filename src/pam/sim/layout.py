"""Geometry of the simulated desk: where each place is and where the person's body is.

World frame: metres, z up, the desk centred on the origin. The person sits on the +y
side facing -y; the robot stands on the -y edge (``robot_mount``); the storage corner is
at +x, the trash can at -x. The world model and the MuJoCo scene share these numbers, so
a state's object positions and the rendered scene agree.
"""

from __future__ import annotations

from dataclasses import dataclass

from pam.sim.routine import ObjectSpec

Vec3 = tuple[float, float, float]

DESK_TOP = 0.75
DESK_HALF = (0.70, 0.40)
DESK_THICKNESS = 0.03
ROBOT_MOUNT: Vec3 = (0.0, -0.36, DESK_TOP)
STORAGE_CENTRE = (0.95, 0.38)
STORAGE_TOP = 0.84
STORAGE_HALF = (0.20, 0.22)
TRASH_CENTRE = (-0.95, 0.32)
TRASH_RADIUS = 0.14
TRASH_HEIGHT = 0.36
CHAIR_CENTRE = (0.0, 0.78)
GRIPPER_HOME: Vec3 = (0.0, -0.18, 1.02)
HIDDEN: Vec3 = (0.0, 6.0, -3.0)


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
            # One row across x so that the back cameras (looking along +y) see every object.
            k = self.storage_slot[name]
            x = STORAGE_CENTRE[0] - 0.16 + 0.08 * (k % 5)
            y = STORAGE_CENTRE[1] - 0.08 + 0.14 * ((k // 5) % 2)
            return (x, y, STORAGE_TOP + h)
        if place == "trash":
            return (TRASH_CENTRE[0] + 0.03 * ((i % 3) - 1), TRASH_CENTRE[1], TRASH_HEIGHT - 0.1)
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
            return target
        if posture == "standing":
            return (0.22, CHAIR_CENTRE[1] + 0.0, 1.0)
        return (0.22, 0.26, DESK_TOP + 0.16)

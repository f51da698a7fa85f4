"""The FR3 description shared by MuJoCo and Pinocchio.

Kinematics, inertias and collision meshes come from the Panda URDF that the
``example-robot-data`` package installs: the FR3 has the same DH parameters and link
geometry as the Panda. The joint limits are replaced with the FR3's, as Franka publishes
them (``franka_description/robots/fr3/joint_limits.yaml``), and the rotor armature with the
values identified for the FR3 in torque control (MuJoCo Menagerie ``franka_fr3``). Both the
MuJoCo builder (:mod:`pam.robot.fr3`) and the Pinocchio model (:mod:`pam.robot.dynamics`)
read this module, so the two models cannot drift apart.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ARM_DOF = 7
"""Number of arm joints (the fingers are separate)."""

ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, ARM_DOF + 1))
FINGER_JOINTS: tuple[str, str] = ("panda_finger_joint1", "panda_finger_joint2")

# FR3 limits (rad, rad/s, N m), franka_description robots/fr3/joint_limits.yaml.
Q_LOWER = np.array([-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159])
Q_UPPER = np.array([2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159])
DQ_LIMIT = np.array([2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26])
TAU_LIMIT = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
# Reflected rotor inertia (kg m^2) and viscous damping (N m s/rad) identified for the FR3
# (Menagerie franka_fr3, 2025-04-25). Armature enters the mass matrix of both models.
ARMATURE = np.array([0.195, 0.195, 0.195, 0.195, 0.074, 0.074, 0.074])
DAMPING = np.full(ARM_DOF, 0.21)
# Dry joint friction (Menagerie's frictionloss, about 1 N m) is left out of both models: the
# OSC has no friction model, and with it the TCP would stop millimetres short of a target.

# The Franka Hand: each finger travels 0..40 mm, so the opening is 0..80 mm.
FINGER_TRAVEL = 0.04
GRIPPER_MAX_WIDTH = 2 * FINGER_TRAVEL
GRIPPER_FORCE = 70.0  # N, the hand's continuous grasping force
FINGER_ARMATURE = 0.01  # kg, keeps the light fingers stable at a 2 ms step
FINGER_DAMPING = (
    25.0  # N s/m, critical for the servo; joint damping is implicit in every integrator
)

# A posture well inside the FR3 limits with the hand pointing down: the Panda SRDF's
# "default" posture, which is also inside the FR3's narrower ranges. rad.
Q_HOME = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])

TCP_OFFSET = 0.1034
"""Distance (m) from the hand frame to the TCP between the finger pads, along hand z."""


@dataclass(frozen=True)
class Inertial:
    """A link's mass (kg), centre of mass (m, link frame) and inertia tensor (kg m^2)."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]  # ixx iyy izz ixy ixz iyz


@dataclass(frozen=True)
class Box:
    """A box collision primitive: centre and rpy in the link frame, full size (m)."""

    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    size: tuple[float, float, float]


@dataclass(frozen=True)
class Link:
    """One URDF link: its inertial, STL collision mesh (absolute path) and boxes."""

    name: str
    inertial: Inertial | None
    mesh: Path | None
    boxes: tuple[Box, ...]


@dataclass(frozen=True)
class Joint:
    """One URDF joint from ``parent`` to ``child``, with its origin in the parent frame."""

    name: str
    kind: str  # "revolute", "prismatic" or "fixed"
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]


@dataclass(frozen=True)
class Description:
    """The parsed robot: links by name, joints in URDF order (a serial chain plus fingers)."""

    urdf_path: Path
    links: dict[str, Link]
    joints: tuple[Joint, ...]

    def children(self, link: str) -> list[Joint]:
        """Joints whose parent is ``link``, in URDF order."""
        return [j for j in self.joints if j.parent == link]


def package_root() -> Path:
    """The installed ``panda_description`` folder of example-robot-data."""
    from example_robot_data.robots_loader import getModelPath

    return Path(getModelPath("panda_description/urdf/panda.urdf")).resolve() / "panda_description"


def _floats(text: str | None, n: int = 3) -> tuple[float, ...]:
    if text is None:
        return (0.0,) * n
    values = tuple(float(v) for v in text.split())
    if len(values) != n:
        raise ValueError(f"expected {n} numbers, got {text!r}")
    return values


def _mesh_path(root: Path, filename: str) -> Path:
    prefix = "package://example-robot-data/robots/panda_description/"
    if not filename.startswith(prefix):
        raise ValueError(f"unexpected mesh location {filename!r}")
    return root / filename[len(prefix) :]


@functools.cache
def load() -> Description:
    """Parse the Panda URDF of example-robot-data (cached; raises if it is not installed)."""
    root = package_root()
    urdf_path = root / "urdf" / "panda.urdf"
    tree = ET.parse(urdf_path).getroot()
    links: dict[str, Link] = {}
    for el in tree.findall("link"):
        inertial = None
        if (ie := el.find("inertial")) is not None:
            mass = float(ie.find("mass").get("value"))
            if mass > 0:
                origin = ie.find("origin")
                com = _floats(origin.get("xyz") if origin is not None else None)
                i = ie.find("inertia")
                inertia = tuple(float(i.get(k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
                inertial = Inertial(mass, com, inertia)  # type: ignore[arg-type]
        mesh, boxes = None, []
        for col in el.findall("collision"):
            geom = col.find("geometry")
            origin = col.find("origin")
            if (m := geom.find("mesh")) is not None:
                mesh = _mesh_path(root, m.get("filename"))
            elif (b := geom.find("box")) is not None:
                boxes.append(
                    Box(
                        _floats(origin.get("xyz") if origin is not None else None),
                        _floats(origin.get("rpy") if origin is not None else None),
                        _floats(b.get("size")),
                    )  # type: ignore[arg-type]
                )
        links[el.get("name")] = Link(el.get("name"), inertial, mesh, tuple(boxes))
    joints = []
    for el in tree.findall("joint"):
        origin = el.find("origin")
        axis = el.find("axis")
        joints.append(
            Joint(
                name=el.get("name"),
                kind=el.get("type"),
                parent=el.find("parent").get("link"),
                child=el.find("child").get("link"),
                xyz=_floats(origin.get("xyz") if origin is not None else None),  # type: ignore[arg-type]
                rpy=_floats(origin.get("rpy") if origin is not None else None),  # type: ignore[arg-type]
                axis=_floats(axis.get("xyz")) if axis is not None else (0.0, 0.0, 1.0),  # type: ignore[arg-type]
            )
        )
    return Description(urdf_path, links, tuple(joints))

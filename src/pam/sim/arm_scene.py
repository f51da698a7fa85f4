"""The FR3 at the simulated desk: the desk scene of :mod:`pam.sim.scene` with the arm attached.

:func:`build_arm_desk` composes :func:`pam.sim.scene.build_spec` (the routine's objects as
free bodies, the mannequin, the back cameras) with the FR3 at ``robot_mount``
(:func:`pam.robot.fr3.attach_fr3`), physics options for the operational-space controller
(implicitfast, 2 ms, elliptic cones), and the objects resting where a ``pam.sim.world.World``
says. The mannequin is posed from the same world (mocap, kinematic) and collides with the arm
only, so any contact between them is a disturbance the trials can count.

Reach. The shared layout puts the storage shelf at x = +0.95 m and the trash can at
x = -0.95 m with its rim 0.39 m below the desk top: 1.9 m apart, no mount of an arm with
0.855 m of reach serves both (from ``robot_mount`` they are 1.2 m away). This scene keeps the
places' meaning and moves their furniture within reach, behind the desk's robot edge and
clear of every desk spot of the layout: the storage shelf (same height) at the arm's left,
where the objects it keeps live (cereal, milk, bowl; medicine, water), and the trash bin
(its floor at the desk top) at its right, by the wipe and the can (:data:`STORAGE`,
:data:`TRASH`). The skill carries in straight lines, so this keeps every carry away from
the base, where the elbow would fold to its limit. The arm faces the person (+y).

Grasp geometry. Two routine primitives do not fit a parallel gripper that opens to 8 cm:
the bowl (15 cm across) is built hollow and grasped at its rim, and the used wet wipe is
crumpled (a 4 x 3 x 3 cm wad instead of a flat sheet). Every object is grasped at a site
:data:`GRIP_DEPTH` below its top (:class:`GraspFrame`: the palm stays above a 20 cm box)
and rests turned so that the skill's top-down grasp has the hand at :data:`HAND_YAW`,
where joint 7 stays mid-range (the world model says where objects are, not how turned).
:func:`reach` lists how far each place is from the arm's shoulder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pam.robot.fr3 import Fr3Names, attach_fr3, set_home
from pam.robot.safety import Workspace
from pam.sim.layout import DESK_TOP, HIDDEN, STORAGE_TOP
from pam.sim.routine import ObjectSpec
from pam.sim.scene import LID_OPEN_RAD, build_spec
from pam.sim.world import World

TIMESTEP = 0.002  # s: 500 Hz physics, 25 steps per 20 Hz control tick
ARM_YAW = math.pi / 2  # the arm's +x (its front) points at the person (+y)
OBJECT_DENSITY = 400.0  # kg/m^3: a cereal box of 0.5 kg, a milk carton of 0.35 kg
PERSON_CONTYPE, PERSON_CONAFFINITY = 4, 2  # collides with the arm's geoms, nothing else


@dataclass(frozen=True)
class Area:
    """A horizontal rectangle (world x, y centre and half sizes, m) at surface height ``z``."""

    place: str
    centre: tuple[float, float]
    half: tuple[float, float]
    z: float

    def contains_xy(self, position: np.ndarray, margin: float = 0.0) -> bool:
        """Whether ``position`` lies over the rectangle (shrunk by ``margin`` m)."""
        return (
            abs(position[0] - self.centre[0]) <= self.half[0] - margin
            and abs(position[1] - self.centre[1]) <= self.half[1] - margin
        )


# The furniture, within reach of the arm (see the module docstring).
STORAGE = Area("storage", (-0.52, -0.58), (0.25, 0.17), STORAGE_TOP)
TRASH = Area("trash", (0.45, -0.50), (0.11, 0.11), DESK_TOP)  # inside the bin's walls
NEAR_PERSON = Area("near_person", (0.0, 0.24), (0.68, 0.16), DESK_TOP)
DESK = Area("desk", (0.0, 0.0), (0.70, 0.40), DESK_TOP)
AREAS = {a.place: a for a in (STORAGE, TRASH, NEAR_PERSON)}
TRASH_WALL = (0.01, 0.10)  # m: thickness and height of the bin's walls
BOWL_WALL = 0.01  # m thick: the fingers close across it
CRUMPLED_WIPE = (0.02, 0.015, 0.015)  # half sizes of a used wet wipe


def storage_slot(slot: int) -> tuple[float, float]:
    """Where the storage shelf keeps the object of ``DeskLayout.storage_slot`` ``slot``:
    3 to a row, 16 cm apart (a bowl and a cereal box fit side by side), two rows, the
    nearest 0.39 m from the arm's base (closer, the elbow folds to its limit)."""
    return (-0.36 - 0.16 * (slot % 3), -0.50 - 0.16 * ((slot // 3) % 2))


@dataclass(frozen=True)
class GraspFrame:
    """What the skill grasps of an object: a site of the object, the half extents (m) of the
    box around the site the fingers close on (x, y) and ``height``, the site's height above
    the object's underside (m).

    The site sits :data:`GRIP_DEPTH` below the object's top (or at its centre, if lower), so
    the hand stays clear of tall objects. The half height the skill is told is at most
    :data:`GRIP_HALF_HEIGHT`: the skill then believes in a surface ``height - half_z`` above
    the real one, and :meth:`DeskArmWorld.destination` raises the region by as much.
    """

    site: str
    half_extents: tuple[float, float, float]
    height: float

    @property
    def lift(self) -> float:
        """How far above the real surface the skill's notional surface is (m)."""
        return self.height - self.half_extents[2]


GRIP_DEPTH = 0.035  # m below an object's top: the fingertips reach past the pads, not the palm
GRIP_HALF_HEIGHT = 0.05  # m: the skill checks a placed object within 0.1 m of the surface


@dataclass
class ArmDesk:
    """A compiled desk with the FR3: model, data, names and how to grasp each object."""

    model: mujoco.MjModel
    data: mujoco.MjData
    arm: Fr3Names
    objects: tuple[ObjectSpec, ...]
    present: tuple[str, ...]  # the objects in the scene (not 'gone')
    grasps: dict[str, GraspFrame]
    half_heights: dict[str, float]  # m, centre above the surface the object rests on
    workspace: Workspace
    person_geoms: frozenset[int]

    def body_position(self, name: str) -> np.ndarray:
        """The object's body origin (world, m): its centre."""
        return self.data.body(name).xpos.copy()

    def grasp_pose(self, name: str) -> np.ndarray:
        """The 7-vector pose of the object's grasp frame (what the skill sees)."""
        site = self.data.site(self.grasps[name].site)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, site.xmat)
        return np.concatenate([site.xpos, quat])


def workspace() -> Workspace:
    """The TCP box: over the desk and the furniture, and short of the person (y <= 0.30 m,
    where the seated person's hands rest)."""
    return Workspace(lower=(-0.75, -0.70, DESK_TOP + 0.005), upper=(0.82, 0.30, DESK_TOP + 0.75))


SHOULDER_HEIGHT = 0.333  # m above the base: joint 2, where the FR3's reach is measured
FR3_REACH = 0.855  # m, Franka's published maximum reach


def reach(world: World) -> dict[str, dict[str, float]]:
    """For each destination place: the farthest spot (m from the arm's shoulder) of this
    scene and of the shared layout (``DeskLayout``), for the objects of ``world``.

    Spots are where objects rest (their centre, at the surface plus 5 cm for the hand):
    the shelf slots, the bin, the layout's places next to the person. The layout's
    storage and trash come out beyond :data:`FR3_REACH`; this scene's within it.
    """
    from pam.sim.layout import ROBOT_MOUNT, TRASH_CENTRE, TRASH_HEIGHT

    shoulder = np.array([ROBOT_MOUNT[0], ROBOT_MOUNT[1], DESK_TOP + SHOULDER_HEIGHT])
    lay = world.layout
    names = [n for n in world.specs if world.specs[n].shape != "laptop"]

    def farthest(points: list[tuple[float, float, float]]) -> float:
        return round(max(float(np.linalg.norm(np.subtract(p, shoulder))) for p in points), 3)

    storable = [n for n in names if world.specs[n].start != "gone"]
    ours = {
        "storage": [(*storage_slot(lay.storage_slot[n]), STORAGE_TOP + 0.05) for n in storable],
        "trash": [(*TRASH.centre, DESK_TOP + 0.05)],
        "near_person": [lay.resting(n, "near_person")[:2] + (DESK_TOP + 0.05,) for n in names],
    }
    layout = {
        "storage": [lay.resting(n, "storage")[:2] + (STORAGE_TOP + 0.05,) for n in storable],
        "trash": [(*TRASH_CENTRE, TRASH_HEIGHT + 0.05)],
        "near_person": ours["near_person"],
    }
    return {
        place: {"scene": farthest(ours[place]), "layout": farthest(layout[place])} for place in ours
    }


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def _half_height(spec: ObjectSpec, crumpled: bool) -> float:
    return CRUMPLED_WIPE[2] if crumpled else spec.half_height


def _resting(world: World, spec: ObjectSpec, crumpled: bool) -> np.ndarray:
    """Where the world puts an object, with the furniture of this scene."""
    place = world.place_of(spec.name)
    h = _half_height(spec, crumpled)
    if place == "storage":
        x, y = storage_slot(world.layout.storage_slot[spec.name])
        return np.array([x, y, STORAGE_TOP + h])
    if place == "trash":
        return np.array([TRASH.centre[0], TRASH.centre[1], DESK_TOP + h])
    if place in ("desk", "near_person"):
        x, y, _ = world.layout.resting(spec.name, place)
        return np.array([x, y, DESK_TOP + h])
    return np.array(world.position(spec.name), dtype=float)  # hand, gone


def _furnish(spec: mujoco.MjSpec) -> None:
    """Move the storage shelf and the trash can within reach (see the module docstring)."""
    G = mujoco.mjtGeom
    storage = spec.body("storage")
    storage.pos = [STORAGE.centre[0], STORAGE.centre[1], 0.0]
    spec.geom("storage_shelf").size = [STORAGE.half[0], STORAGE.half[1], STORAGE_TOP / 2]
    trash = spec.body("trash_can")
    trash.pos = [TRASH.centre[0], TRASH.centre[1], 0.0]
    t, h = TRASH_WALL
    outer = TRASH.half[0] + t
    stand = spec.geom("trash_can")  # the can becomes the bin's stand, floor at the desk top
    stand.type = G.mjGEOM_BOX
    stand.size = [outer, outer, DESK_TOP / 2]
    stand.pos = [0.0, 0.0, DESK_TOP / 2]
    stand.rgba = [0.25, 0.25, 0.25, 1.0]
    for i, (sx, sy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        trash.add_geom(
            name=f"trash_wall{i}",
            type=G.mjGEOM_BOX,
            size=[t / 2 if sx else outer, t / 2 if sy else outer, h / 2],
            pos=[sx * (outer - t / 2), sy * (outer - t / 2), DESK_TOP + h / 2],
            rgba=[0.25, 0.25, 0.25, 0.5],
        )


def _hollow_bowl(spec: mujoco.MjSpec, obj: ObjectSpec, rim_yaw: float) -> GraspFrame:
    """Rebuild the bowl as a floor and a ring of wall segments, with a grasp site on the rim
    at ``rim_yaw`` (rad, bowl frame); the site's x axis points out of the bowl."""
    G = mujoco.mjtGeom
    r, hz = obj.size[0], obj.size[1]
    body = spec.body(obj.name)
    floor = spec.geom(obj.name)
    floor.size = [r, 0.004, 0.0]
    floor.pos = [0.0, 0.0, -hz + 0.004]
    n = 16
    for i in range(n):
        a = 2 * math.pi * i / n
        body.add_geom(
            name=f"{obj.name}_wall{i}",
            type=G.mjGEOM_BOX,
            # The walls stop 2 mm above the floor's underside: only the floor touches the desk.
            size=[BOWL_WALL / 2, r * math.sin(math.pi / n) + 0.002, hz - 0.001],
            pos=[(r - BOWL_WALL / 2) * math.cos(a), (r - BOWL_WALL / 2) * math.sin(a), 0.001],
            quat=_yaw_quat(a),
            rgba=[*obj.color, 1.0],
        )
    # A wall segment centred on the grasp direction, so the fingers close on a flat face.
    a, z = rim_yaw, max(0.0, hz - GRIP_DEPTH)
    site = body.add_site(
        name=f"{obj.name}_grasp",
        pos=[(r - BOWL_WALL / 2) * math.cos(a), (r - BOWL_WALL / 2) * math.sin(a), z],
        quat=_yaw_quat(a),
        group=5,
    )
    body.add_geom(
        name=f"{obj.name}_grip",
        type=G.mjGEOM_BOX,
        size=[BOWL_WALL / 2, 0.02, hz - 0.001],
        pos=[site.pos[0], site.pos[1], 0.001],
        quat=site.quat,
        rgba=[*obj.color, 1.0],
    )
    height = hz + z
    return GraspFrame(site.name, (BOWL_WALL / 2, 0.02, min(height, GRIP_HALF_HEIGHT)), height)


def _box_grasp(body: mujoco.MjsBody, name: str, half: tuple[float, ...]) -> GraspFrame:
    """A grasp site on the object's axis, :data:`GRIP_DEPTH` below its top at most."""
    hz = half[2]
    z = max(0.0, hz - GRIP_DEPTH)
    site = body.add_site(name=f"{name}_grasp", pos=[0.0, 0.0, z], group=5)
    height = hz + z
    return GraspFrame(site.name, (half[0], half[1], min(height, GRIP_HALF_HEIGHT)), height)


HAND_YAW = 3 * math.pi / 4  # rad: the hand's x axis, world frame, for every grasp
# rad, world: where a bowl is grasped; the hand's yaw is then 160 degrees (see _grasp_yaw)
RIM_ANGLE = math.radians(70.0)


def _footprint(obj: ObjectSpec, crumpled: bool) -> tuple[float, float, float]:
    """Half extents (m) of the box the fingers close on, in the object's frame."""
    if crumpled:
        return CRUMPLED_WIPE
    if obj.shape == "cylinder":
        return (obj.size[0], obj.size[0], obj.size[1])
    if obj.shape == "sphere":
        return (obj.size[0],) * 3
    return (obj.size[0], obj.size[1], obj.size[2])


def _grasp_yaw(obj: ObjectSpec, half: tuple[float, float, float]) -> float:
    """The object's resting yaw (rad) that makes the skill's top-down grasp :data:`HAND_YAW`.

    The skill closes across the narrower side and takes, of the two grasps a half turn
    apart, the one nearest the hand's yaw at home (+y). Hand yaws near 0 (x along world +x)
    drive joint 7 into its limit at the storage shelf and by the person; 135 degrees keeps
    it mid-range everywhere on this desk and puts the hand's long side diagonal, clear of
    the neighbours on the shelf. The world does not say how objects are turned.
    """
    if obj.shape == "laptop":
        return 0.0
    return HAND_YAW if half[0] > half[1] else HAND_YAW + math.pi / 2


def _set_object_physics(spec: mujoco.MjSpec, obj: ObjectSpec) -> None:
    body = spec.body(obj.name)
    for geom in body.geoms:
        geom.density = OBJECT_DENSITY
        geom.condim = 4
        geom.friction = [1.0, 0.01, 0.0001]


def build_arm_desk(
    world: World,
    rng: np.random.Generator | None = None,
    jitter: float = 0.015,
    yaw_jitter: float = 0.3,
) -> ArmDesk:
    """Compose, compile and settle the desk with the FR3, the objects where ``world`` says.

    With ``rng``, every object resting on a surface is jittered by up to ``jitter`` m in x
    and y and ``yaw_jitter`` rad in yaw. Objects the person holds float at their hand
    (gravity compensated: they stay put unless the arm hits them); objects 'gone' are
    parked out of the scene. The mannequin is posed from ``world.person``.
    """
    objects = tuple(world.specs.values())
    spec = build_spec(objects)
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    _furnish(spec)
    mount = spec.body("robot_mount")
    mount.quat = _yaw_quat(ARM_YAW)
    spec.geom("gripper_placeholder").rgba = [0, 0, 0, 0]  # the arm replaces the stand-in
    for geom in spec.geoms:
        if geom.name.startswith("person_"):
            geom.contype, geom.conaffinity = PERSON_CONTYPE, PERSON_CONAFFINITY

    grasps: dict[str, GraspFrame] = {}
    heights: dict[str, float] = {}
    present: list[str] = []
    for obj in objects:
        place = world.place_of(obj.name)
        crumpled = "wipe" in obj.name and world.objects[obj.name].state == "used"
        body = spec.body(obj.name)
        _set_object_physics(spec, obj)
        if crumpled:
            spec.geom(obj.name).type = mujoco.mjtGeom.mjGEOM_BOX
            spec.geom(obj.name).size = list(CRUMPLED_WIPE)
        half = _footprint(obj, crumpled)
        yaw = _grasp_yaw(obj, half)
        pos = _resting(world, obj, crumpled)
        if rng is not None and place in ("storage", "trash", "desk", "near_person"):
            pos[:2] += rng.uniform(-jitter, jitter, 2)
            if obj.shape != "laptop":
                yaw += float(rng.uniform(-yaw_jitter, yaw_jitter))
        body.pos, body.quat = pos.tolist(), _yaw_quat(yaw)
        if place in ("hand", "gone", "gripper"):
            body.gravcomp = 1.0  # held by the person (or parked): no fall
        if place == "gone":
            for geom in body.geoms:  # parked together out of the scene: no contacts
                geom.contype = geom.conaffinity = 0
        else:
            present.append(obj.name)
        heights[obj.name] = _half_height(obj, crumpled)
        if obj.shape == "laptop":
            hinge = spec.joint(f"{obj.name}_lid_hinge")
            # A stiff spring holds the lid where the world says (open or closed).
            hinge.stiffness = [50.0, 0.0, 0.0]
            hinge.springref = LID_OPEN_RAD if world.objects[obj.name].state == "open" else 0.0
            hinge.damping = [2.0, 0.0, 0.0]
        if obj.shape == "cylinder" and obj.size[0] * 2 > 0.07:
            # Too wide to close across: grasp the rim at world angle RIM_ANGLE. The hand's
            # long side lies along the radius there, clear of the neighbours on the shelf
            # (they stand along x), and the grasp point is off the arm's base.
            grasps[obj.name] = _hollow_bowl(spec, obj, RIM_ANGLE - yaw)
        else:
            grasps[obj.name] = _box_grasp(body, obj.name, half)

    arm = attach_fr3(spec, mount="robot_mount", prefix="fr3/")
    model = spec.compile()
    data = mujoco.MjData(model)
    for obj in objects:
        if obj.shape == "laptop":
            hinge = model.joint(f"{obj.name}_lid_hinge")
            data.qpos[hinge.qposadr[0]] = model.qpos_spring[hinge.qposadr[0]]
    set_home(model, data, arm)
    person = frozenset(
        g for g in range(model.ngeom) if (model.geom(g).name or "").startswith("person_")
    )
    desk = ArmDesk(model, data, arm, objects, tuple(present), grasps, heights, workspace(), person)
    _pose_person(desk, world)
    return desk


def _pose_person(desk: ArmDesk, world: World) -> None:
    """Pose the mannequin's mocap capsules from ``world.person`` (the desk scene's code)."""
    from pam.sim.scene import _SEGMENTS, DeskScene

    poser = DeskScene.__new__(DeskScene)  # reuse DeskScene.update over this model
    m = desk.model
    poser.model, poser.data = m, desk.data
    poser._qadr, poser._lid = {}, {}  # the objects are physics here, not posed
    poser._mocap = {
        name: int(m.body_mocapid[m.body(f"person_{name}").id]) for name in (*_SEGMENTS, "head")
    }
    poser._geom = {name: m.geom(f"person_{name}").id for name in _SEGMENTS}
    poser._wrist = int(m.body_mocapid[m.body("wrist_mount").id])
    gripper, world.gripper = world.gripper, HIDDEN
    try:
        poser.update(world)
    finally:
        world.gripper = gripper
    mujoco.mj_forward(m, desk.data)

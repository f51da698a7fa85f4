"""The FR3 at the simulated desk, physics on: the one desk scene made graspable.

:func:`build_arm_desk` takes the desk of :func:`pam.sim.scene.build_desk` (the furniture
within the arm's reach, the routine's objects as free bodies, the mannequin, the back
cameras, the FR3 on ``robot_mount`` facing the person), adds physics options for the
operational-space controller (implicitfast, 2 ms, elliptic cones) and puts the objects
where a ``pam.sim.world.World`` says (:class:`pam.sim.layout.DeskLayout`, the same spots
as generated days). The mannequin is posed from the same world (mocap, kinematic) and
collides with the arm only, so any contact between them is a disturbance the trials can
count. :func:`reach` lists how far each place is from the arm's shoulder.

Grasp geometry. Two routine primitives do not fit a parallel gripper that opens to 8 cm:
the bowl (15 cm across) is built hollow and grasped at its rim, and the used wet wipe is
crumpled (a 4 x 3 x 3 cm wad instead of a flat sheet). Every object is grasped at a site
:data:`GRIP_DEPTH` below its top (:class:`GraspFrame`: the palm stays above a 20 cm box)
and rests turned so that the skill's top-down grasp has the hand at :data:`HAND_YAW`,
where joint 7 stays mid-range from home (the world model says where objects are, not how
turned; the skill itself keeps joint 7 inside its range from any start, ``pam.robot.wrist``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pam.robot.fr3 import Fr3Names, set_home
from pam.robot.safety import Workspace
from pam.sim.layout import (
    AREAS,
    DESK,
    DESK_TOP,
    NEAR_PERSON,
    ROBOT_MOUNT,
    STORAGE,
    STORAGE_TOP,
    TRASH,
    Area,
    storage_slot,
)
from pam.sim.routine import ObjectSpec
from pam.sim.scene import LID_OPEN_RAD, Mannequin, build_desk
from pam.sim.world import World

__all__ = [  # the places, re-exported for the trials and their tests
    "AREAS",
    "DESK",
    "NEAR_PERSON",
    "STORAGE",
    "TRASH",
    "Area",
    "ArmDesk",
    "build_arm_desk",
    "reach",
    "storage_slot",
]

TIMESTEP = 0.002  # s: 500 Hz physics, 25 steps per 20 Hz control tick
OBJECT_DENSITY = 400.0  # kg/m^3: a cereal box of 0.5 kg, a milk carton of 0.35 kg
PERSON_CONTYPE, PERSON_CONAFFINITY = 4, 2  # collides with the arm's geoms, nothing else
# Friction constraints 10x harder than the normal ones (MuJoCo's remedy for slip under
# elliptic cones). At 1, a friction grasp crept: held still in the air, the cereal slid
# 3.7 cm in 2 s. MuJoCo's no-slip pass stopped that creep, but it also spun the 14 g wipe
# out of the fingers during a lift. At 10 both hold (0.5 cm in 30 s) with no extra pass.
IMPRATIO = 10.0


BOWL_WALL = 0.01  # m thick: the fingers close across it
CRUMPLED_WIPE = (0.02, 0.015, 0.015)  # half sizes of a used wet wipe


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


def reach(world: World) -> dict[str, float]:
    """For each destination place, the farthest spot (m from the arm's shoulder) where the
    layout puts the objects of ``world`` (their centre, at the surface plus 5 cm for the
    hand): the shelf slots, the bin, the places next to the person."""
    shoulder = np.array([ROBOT_MOUNT[0], ROBOT_MOUNT[1], DESK_TOP + SHOULDER_HEIGHT])
    lay = world.layout
    names = [n for n in world.specs if world.specs[n].shape != "laptop"]
    storable = [n for n in names if world.specs[n].start != "gone"]
    spots = {
        "storage": [(n, "storage", STORAGE_TOP) for n in storable],
        "trash": [(n, "trash", DESK_TOP) for n in names],
        "near_person": [(n, "near_person", DESK_TOP) for n in names],
    }
    return {
        place: round(
            max(
                float(np.linalg.norm(np.subtract((*lay.resting(n, p)[:2], z + 0.05), shoulder)))
                for n, p, z in points
            ),
            3,
        )
        for place, points in spots.items()
    }


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def _half_height(spec: ObjectSpec, crumpled: bool) -> float:
    return CRUMPLED_WIPE[2] if crumpled else spec.half_height


def _resting(world: World, spec: ObjectSpec, crumpled: bool) -> np.ndarray:
    """Where the world puts an object (a crumpled wipe rests lower than the flat one)."""
    pos = np.array(world.position(spec.name), dtype=float)
    if world.place_of(spec.name) in ("storage", "trash", "desk", "near_person"):
        pos[2] += _half_height(spec, crumpled) - spec.half_height
    return pos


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
    pos, _, frame = _site_geometry(obj, _footprint(obj, False), rim_yaw)
    site = body.add_site(name=f"{obj.name}_grasp", pos=pos, quat=_yaw_quat(rim_yaw), group=5)
    body.add_geom(
        name=f"{obj.name}_grip",
        type=G.mjGEOM_BOX,
        size=[BOWL_WALL / 2, 0.02, hz - 0.001],
        pos=[site.pos[0], site.pos[1], 0.001],
        quat=site.quat,
        rgba=[*obj.color, 1.0],
    )
    return GraspFrame(site.name, frame.half_extents, frame.height)


def _box_grasp(body: mujoco.MjsBody, obj: ObjectSpec, half: tuple[float, ...]) -> GraspFrame:
    """A grasp site on the object's axis, :data:`GRIP_DEPTH` below its top at most."""
    pos, _, frame = _site_geometry(obj, half, None)
    site = body.add_site(name=f"{obj.name}_grasp", pos=pos, group=5)
    return GraspFrame(site.name, frame.half_extents, frame.height)


def _is_rim_grasped(obj: ObjectSpec) -> bool:
    """Too wide to close across (the bowl): grasped at its rim."""
    return obj.shape == "cylinder" and obj.size[0] * 2 > 0.07


def _site_geometry(
    obj: ObjectSpec, half: tuple[float, ...], rim_yaw: float | None
) -> tuple[list[float], float, GraspFrame]:
    """The grasp site in the object's frame: position (m), yaw (rad) and the frame the
    skill is told (``site`` empty). ``rim_yaw`` (rad, object frame): a rim grasp there."""
    hz = half[2]
    z = max(0.0, hz - GRIP_DEPTH)
    height = hz + z
    if rim_yaw is None:
        return (
            [0.0, 0.0, z],
            0.0,
            GraspFrame("", (half[0], half[1], min(height, GRIP_HALF_HEIGHT)), height),
        )
    rho = obj.size[0] - BOWL_WALL / 2
    frame = GraspFrame("", (BOWL_WALL / 2, 0.02, min(height, GRIP_HALF_HEIGHT)), height)
    return [rho * math.cos(rim_yaw), rho * math.sin(rim_yaw), z], rim_yaw, frame


def grasp_site(obj: ObjectSpec, crumpled: bool = False) -> tuple[np.ndarray, float, GraspFrame]:
    """Where :func:`build_arm_desk` without jitter puts ``obj``'s grasp site, in the object's
    frame: position (m), yaw (rad) and the :class:`GraspFrame` the skill is told. An arm
    that sees only an object's pose (the executor on the bus) grasps from this model."""
    half = _footprint(obj, crumpled)
    rim = RIM_ANGLE - _grasp_yaw(obj, half) if _is_rim_grasped(obj) else None
    pos, yaw, frame = _site_geometry(obj, half, rim)
    return np.array(pos), yaw, GraspFrame(f"{obj.name}_grasp", frame.half_extents, frame.height)


def half_height(obj: ObjectSpec, crumpled: bool = False) -> float:
    """The object's centre above the surface it rests on (m)."""
    return _half_height(obj, crumpled)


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
    crumple_wipes: bool = False,
) -> ArmDesk:
    """Compose, compile and settle the desk with the FR3, the objects where ``world`` says.

    With ``rng``, every object resting on a surface is jittered by up to ``jitter`` m in x
    and y and ``yaw_jitter`` rad in yaw. Objects the person holds float at their hand
    (gravity compensated: they stay put unless the arm hits them); objects 'gone' are
    parked out of the scene. The mannequin is posed from ``world.person``. With
    ``crumple_wipes`` a wet wipe is the crumpled wad whatever its state (a live day's wipe
    is used later in the day; MuJoCo cannot reshape it then).
    """
    objects = tuple(world.specs.values())
    spec, arm = build_desk(objects)
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = IMPRATIO
    for geom in spec.geoms:
        if geom.name.startswith("person_"):
            geom.contype, geom.conaffinity = PERSON_CONTYPE, PERSON_CONAFFINITY

    grasps: dict[str, GraspFrame] = {}
    heights: dict[str, float] = {}
    present: list[str] = []
    for obj in objects:
        place = world.place_of(obj.name)
        crumpled = "wipe" in obj.name and (crumple_wipes or world.objects[obj.name].state == "used")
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
        if _is_rim_grasped(obj):
            # Too wide to close across: grasp the rim at world angle RIM_ANGLE. The hand's
            # long side lies along the radius there, clear of the neighbours on the shelf
            # (they stand along x), and the grasp point is off the arm's base.
            grasps[obj.name] = _hollow_bowl(spec, obj, RIM_ANGLE - yaw)
        else:
            grasps[obj.name] = _box_grasp(body, obj, half)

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
    """Pose the mannequin's mocap capsules from ``world.person``."""
    Mannequin(desk.model).pose(desk.data, world)
    mujoco.mj_forward(desk.model, desk.data)

"""A standalone test scene: floor, table, the FR3 on a mount and one graspable box.

It exists for the arm's own tests and benchmarks; the desk of the simulated day lives in
``pam.sim`` and mounts the arm with :func:`pam.robot.fr3.attach_fr3` the same way.
World frame: z up, the table top at ``TABLE_TOP`` m, the arm base at the origin of the
table top facing +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pam.robot.fr3 import Fr3Names, attach_fr3, set_home
from pam.robot.safety import Workspace
from pam.robot.skill import PlaceRegion

TABLE_TOP = 0.75  # m
BOX_HALF = (0.02, 0.03, 0.025)  # m, half extents: 4 x 6 x 5 cm
BOX_MASS = 0.1  # kg
TIMESTEP = 0.002  # s, 500 Hz physics


@dataclass
class ArmScene:
    """A compiled scene: model, data, the arm's names, the box and the place region."""

    model: mujoco.MjModel
    data: mujoco.MjData
    arm: Fr3Names
    box: str  # the box's body name (free joint)
    region: PlaceRegion
    workspace: Workspace

    def object_poses(self) -> dict[str, np.ndarray]:
        """World poses of the scene's objects as 7-vectors (x, y, z, qw, qx, qy, qz)."""
        body = self.data.body(self.box)
        return {self.box: np.concatenate([body.xpos, body.xquat])}


def table_spec(name: str) -> mujoco.MjSpec:
    """A floor, a light, a table and a ``robot_mount`` site at the table's edge, with the
    physics options the OSC is tuned for (500 Hz, implicitfast, elliptic cones)."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    world = spec.worldbody
    world.add_light(pos=[0.4, 0.0, 2.5], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8])
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1])
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0.35, 0.0, TABLE_TOP / 2],
        size=[0.55, 0.6, TABLE_TOP / 2],
        rgba=[0.6, 0.45, 0.3, 1],
    )
    world.add_site(name="robot_mount", pos=[0.0, 0.0, TABLE_TOP])
    return spec


def build_test_scene(
    box_xy: tuple[float, float] = (0.5, -0.15),
    box_yaw: float = 0.0,
    region_centre: tuple[float, float] = (0.45, 0.22),
) -> ArmScene:
    """Build and compile the scene, the arm at home and the box at rest on the table.

    ``box_xy`` (m) and ``box_yaw`` (rad) place the box in the world; the place region is a
    12 x 12 cm square centred at ``region_centre`` on the table top.
    """
    spec = table_spec("fr3_test_scene")
    world = spec.worldbody
    world.add_camera(name="overview", pos=[1.6, 0.0, 1.5], xyaxes=[0, 1, 0, -0.6, 0, 0.8])
    region = PlaceRegion(
        centre=(region_centre[0], region_centre[1], TABLE_TOP), half_size=(0.06, 0.06)
    )
    world.add_geom(
        name="place_region",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[region_centre[0], region_centre[1], TABLE_TOP + 0.0005],
        size=[*region.half_size, 0.0005],
        rgba=[0.2, 0.8, 0.2, 0.5],
        contype=0,
        conaffinity=0,
    )
    box = world.add_body(
        name="box",
        pos=[box_xy[0], box_xy[1], TABLE_TOP + BOX_HALF[2]],
        quat=[np.cos(box_yaw / 2), 0, 0, np.sin(box_yaw / 2)],
    )
    box.add_freejoint(name="box_free")
    box.add_geom(
        name="box_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(BOX_HALF),
        mass=BOX_MASS,
        rgba=[0.85, 0.2, 0.2, 1],
        condim=4,
        friction=[1.0, 0.01, 0.0001],
    )
    arm = attach_fr3(spec, mount="robot_mount", prefix="fr3/")
    model = spec.compile()
    data = mujoco.MjData(model)
    set_home(model, data, arm)
    base = data.body(arm.base_body).xpos
    workspace = Workspace.around(base, reach=0.75, height=0.8, floor=0.005)
    return ArmScene(model, data, arm, "box", region, workspace)


def build_seeded_scene(seed: int, jitter: float = 0.04) -> ArmScene:
    """The test scene with the box's start jittered by ``seed``: up to ``jitter`` m in x and
    y around (0.5, -0.15) and any yaw."""
    rng = np.random.default_rng(seed)
    return build_test_scene(
        box_xy=(0.5 + rng.uniform(-jitter, jitter), -0.15 + rng.uniform(-jitter, jitter)),
        box_yaw=float(rng.uniform(-np.pi, np.pi)),
    )

"""A standalone tabletop for the executor: the FR3, a scenario's objects, three areas, cameras.

It stands in for the simulated desk (``pam.sim``) until that scene implements
:class:`pam.executor.world.World`: the objects carry the routine's names ('cereal',
'milk', 'bowl', 'wet_wipe'; 'medicine', 'water', 'coke'), there is a storage corner, a
spot next to the person (the far edge, where a person would sit) and a trash tray, and the
cameras ``left_back``/``right_back`` stand behind the arm as in the paper's Fig. 9 (the
wrist camera is ``fr3/wrist_cam``). Objects are boxes: the bowl and the bottles are box
proxies the parallel gripper can close on, and the used wet wipe is crumpled (3 cm tall).
World frame: z up, table top at ``TABLE_TOP``, the arm base at the origin of the table top
facing +x (towards the person).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pam.executor.camera import CameraRig
from pam.executor.runtime import SceneLoop
from pam.executor.tabletop_world import Area, TabletopWorld
from pam.robot.controller import ArmController, ControllerConfig
from pam.robot.fr3 import Fr3Names, attach_fr3, set_home
from pam.robot.safety import Workspace
from pam.robot.scene import TABLE_TOP, table_spec
from pam.robot.skill import SkillConfig


@dataclass(frozen=True)
class ObjectSpec:
    """A graspable box: half sizes (m), start (x, y) on the table, yaw (rad), colour, mass (kg)."""

    name: str
    half: tuple[float, float, float]
    xy: tuple[float, float]
    yaw: float = 0.0
    rgba: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    mass: float = 0.15


SCENARIOS: dict[str, tuple[ObjectSpec, ...]] = {
    "scenario_a": (
        ObjectSpec("cereal", (0.025, 0.015, 0.035), (0.45, -0.12), 0.3, (0.95, 0.70, 0.10, 1)),
        ObjectSpec("milk", (0.0175, 0.0175, 0.035), (0.47, 0.08), 0.0, (0.96, 0.96, 0.96, 1), 0.2),
        ObjectSpec("bowl", (0.05, 0.03, 0.025), (0.33, 0.16), 1.2, (0.20, 0.45, 0.90, 1)),
        ObjectSpec(
            "wet_wipe", (0.02, 0.015, 0.015), (0.56, 0.22), -0.5, (0.95, 0.45, 0.70, 1), 0.03
        ),
    ),
    "scenario_b": (
        ObjectSpec("medicine", (0.02, 0.02, 0.035), (0.45, -0.12), 0.0, (0.85, 0.12, 0.12, 1), 0.1),
        ObjectSpec("water", (0.025, 0.025, 0.035), (0.47, 0.08), 0.0, (0.35, 0.75, 0.95, 1), 0.25),
        ObjectSpec("coke", (0.028, 0.025, 0.035), (0.33, 0.16), 0.0, (0.75, 0.05, 0.10, 1), 0.1),
    ),
}

# The areas: (place, centre xy, half size xy, free spots for placed objects).
AREAS = (
    Area(
        "storage",
        (0.36, -0.40),
        (0.11, 0.10),
        ((0.32, -0.36), (0.42, -0.44), (0.32, -0.46), (0.42, -0.34)),
    ),
    Area(
        "near_person",
        (0.62, 0.0),
        (0.08, 0.17),
        ((0.62, -0.08), (0.62, 0.06), (0.62, -0.01), (0.62, 0.13)),
    ),
    Area("trash", (0.30, 0.42), (0.07, 0.07), ((0.30, 0.42), (0.28, 0.40), (0.32, 0.44))),
)


def _look_at(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """MuJoCo camera quaternion at ``pos`` looking at ``target``, z up (camera -z forward)."""
    fwd = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([right, up, -fwd]).reshape(-1))
    return quat.tolist()


def _build_spec(objects: tuple[ObjectSpec, ...]) -> tuple[mujoco.MjSpec, Fr3Names]:
    spec = table_spec("executor_tabletop")
    world = spec.worldbody
    colours = {
        "storage": [0.3, 0.3, 0.9, 0.4],
        "near_person": [0.2, 0.8, 0.2, 0.4],
        "trash": [0.2, 0.2, 0.2, 0.6],
    }
    for area in AREAS:  # flat markers the cameras can see; no collision
        world.add_geom(
            name=f"area_{area.place}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[*area.centre, TABLE_TOP + 0.0005],
            size=[*area.half, 0.0005],
            rgba=colours[area.place],
            contype=0,
            conaffinity=0,
        )
    for name, x, y in (("left_back", -0.45, -0.5), ("right_back", -0.45, 0.5)):
        pos = np.array([x, y, TABLE_TOP + 0.75])
        world.add_camera(
            name=name,
            pos=pos.tolist(),
            quat=_look_at(pos, np.array([0.5, 0.0, TABLE_TOP])),
            fovy=55,
        )
    hand = world.add_body(name="person_hand", mocap=True, pos=[1.5, 0.0, 0.3])
    hand.add_geom(
        name="person_hand",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.03, 0, 0],
        rgba=[0.9, 0.7, 0.6, 1],
    )
    for o in objects:
        body = world.add_body(
            name=o.name,
            pos=[o.xy[0], o.xy[1], TABLE_TOP + o.half[2]],
            quat=[np.cos(o.yaw / 2), 0, 0, np.sin(o.yaw / 2)],
        )
        body.add_freejoint(name=f"{o.name}_free")
        body.add_geom(
            name=o.name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(o.half),
            mass=o.mass,
            rgba=list(o.rgba),
            condim=4,
            friction=[1.0, 0.01, 0.0001],
        )
    arm = attach_fr3(spec, mount="robot_mount", prefix="fr3/")
    return spec, arm


@dataclass
class Tabletop:
    """A compiled tabletop with its arm controller, control loop, cameras and world."""

    model: mujoco.MjModel
    data: mujoco.MjData
    arm: Fr3Names
    controller: ArmController
    loop: SceneLoop
    cameras: CameraRig
    world: TabletopWorld
    workspace: Workspace

    def skill_config(self) -> SkillConfig:
        """The skill's settings for this scene (its workspace)."""
        return SkillConfig(workspace=self.workspace)

    def close(self) -> None:
        self.cameras.close()


def build_tabletop(
    scenario: str = "scenario_a",
    seed: int | None = None,
    jitter: float = 0.03,
    image_size: tuple[int, int] = (96, 128),
) -> Tabletop:
    """Build the tabletop of ``scenario`` with the arm at home and the objects at rest.

    With ``seed``, each object's start is jittered by up to ``jitter`` m in x and y and
    0.5 rad in yaw. ``image_size`` is (height, width) of the camera views.
    """
    if scenario not in SCENARIOS:
        raise KeyError(f"no tabletop for {scenario!r}; known: {sorted(SCENARIOS)}")
    objects = SCENARIOS[scenario]
    if seed is not None:
        rng = np.random.default_rng(seed)
        objects = tuple(
            ObjectSpec(
                o.name,
                o.half,
                (o.xy[0] + rng.uniform(-jitter, jitter), o.xy[1] + rng.uniform(-jitter, jitter)),
                o.yaw + rng.uniform(-0.5, 0.5),
                o.rgba,
                o.mass,
            )
            for o in objects
        )
    spec, arm = _build_spec(objects)
    model = spec.compile()
    data = mujoco.MjData(model)
    set_home(model, data, arm)
    workspace = Workspace.around(data.body(arm.base_body).xpos, reach=0.75, height=0.8, floor=0.005)
    controller = ArmController(model, data, arm, ControllerConfig(workspace=workspace))
    world = TabletopWorld(model, data, arm, {o.name: o.half for o in objects}, AREAS, TABLE_TOP)
    cameras = CameraRig(model, data, height=image_size[0], width=image_size[1])
    loop = SceneLoop(model, data, controller, world.poses, cameras=cameras)
    loop.physics(50)  # let the fingers and the objects settle
    return Tabletop(model, data, arm, controller, loop, cameras, world, workspace)

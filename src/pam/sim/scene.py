"""The MuJoCo scene of the desk, built with ``mujoco.MjSpec`` and rendered headless.

One scene for generated days, the live robot_sim and ``pam sim trials``: the desk, the
storage shelf and the trash bin within the arm's reach (:mod:`pam.sim.layout`), the chair,
every routine object as a body with a free joint (both named as the object), the mannequin
(mocap capsules posed from the world model, kinematic), the cameras ``left_back`` and
``right_back`` behind the robot looking at the person, and the FR3 on ``robot_mount``
(:func:`build_desk`; its wrist camera is ``fr3/wrist_cam``). :func:`build_spec` returns the
desk before the arm is attached, so a module can change it first (``pam.sim.arm_scene``
makes the objects graspable). :class:`DeskScene` mirrors a :class:`pam.sim.world.World` and
poses the arm kinematically after the scripted gripper (:mod:`pam.sim.kinematic_arm`), or
from the physical arm's state (:mod:`pam.sim.scene_mirror`); it renders the back views and
the wrist view.

Without a display MuJoCo needs ``MUJOCO_GL=egl`` (or ``osmesa``) before it is imported; the
``pam`` entry point sets it when it is unset (``pam.opengl.choose_platform``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from pam.robot.fr3 import Fr3Names, attach_fr3
from pam.sim.kinematic_arm import KinematicArm
from pam.sim.layout import (
    ARM_YAW,
    CHAIR_CENTRE,
    DESK_HALF,
    DESK_THICKNESS,
    DESK_TOP,
    HIDDEN,
    ROBOT_MOUNT,
    STORAGE,
    TRASH,
    TRASH_WALL,
    Vec3,
    elbow,
)
from pam.sim.routine import ObjectSpec
from pam.sim.world import World

BACK_VIEWS = ("left_back", "right_back")
_CAMERAS = {
    "left_back": ((-0.75, -1.25, 1.50), (-0.05, 0.40, 0.82)),
    "right_back": ((0.75, -1.25, 1.50), (0.05, 0.40, 0.82)),
}
ARM_PREFIX = "fr3/"
_SKIN = (0.85, 0.62, 0.50, 1.0)
_CLOTHES = (0.30, 0.35, 0.55, 1.0)
# Mannequin segments: name -> (radius, rgba)
_SEGMENTS = {
    "torso": (0.13, _CLOTHES),
    "upper_arm_l": (0.045, _CLOTHES),
    "upper_arm_r": (0.045, _CLOTHES),
    "forearm_l": (0.04, _SKIN),
    "forearm_r": (0.04, _SKIN),
    "thigh_l": (0.065, (0.2, 0.2, 0.25, 1.0)),
    "thigh_r": (0.065, (0.2, 0.2, 0.25, 1.0)),
    "shin_l": (0.05, (0.2, 0.2, 0.25, 1.0)),
    "shin_r": (0.05, (0.2, 0.2, 0.25, 1.0)),
}
LID_OPEN_RAD = 1.75


def _look_quat(pos: Vec3, target: Vec3) -> list[float]:
    """Quaternion of a MuJoCo camera at ``pos`` looking at ``target`` (y up in the image)."""
    fwd = np.asarray(target, float) - np.asarray(pos, float)
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    mat = np.column_stack([right, up, -fwd]).reshape(-1)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat)
    return quat.tolist()


def _segment_quat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternion rotating the z axis onto the direction a -> b."""
    d = b - a
    n = np.linalg.norm(d)
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    if n < 1e-9:
        return quat
    d = d / n
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, d)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return quat if d[2] > 0 else np.array([0.0, 1.0, 0.0, 0.0])
    angle = math.atan2(s, float(np.dot(z, d)))
    mujoco.mju_axisAngle2Quat(quat, axis / s, angle)
    return quat


def build_spec(objects: Sequence[ObjectSpec], width: int = 320, height: int = 240) -> mujoco.MjSpec:
    """The desk scene as an uncompiled MjSpec (attach the arm at ``robot_mount`` before compiling)."""
    spec = mujoco.MjSpec()
    spec.modelname = "pam_desk"
    spec.visual.global_.offwidth = max(640, width)
    spec.visual.global_.offheight = max(480, height)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.85, 0.85, 0.88],
        rgb2=[0.6, 0.62, 0.66],
        width=64,
        height=64,
    )
    G = mujoco.mjtGeom
    wb = spec.worldbody
    # No shadows: software EGL (llvmpipe) renders ~6x faster without them.
    wb.add_light(
        name="sun",
        pos=[0, 0, 3.0],
        dir=[0.2, 0.4, -1],
        diffuse=[0.6, 0.6, 0.6],
        castshadow=False,
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    )
    wb.add_geom(name="floor", type=G.mjGEOM_PLANE, size=[4, 4, 0.1], rgba=[0.55, 0.55, 0.52, 1])
    wb.add_geom(
        name="back_wall",
        type=G.mjGEOM_BOX,
        size=[3, 0.02, 1.5],
        pos=[0, 2.2, 1.5],
        rgba=[0.82, 0.80, 0.74, 1],
    )
    # The desk: top and four legs.
    desk = wb.add_body(name="desk", pos=[0, 0, 0])
    desk.add_geom(
        name="desk_top",
        type=G.mjGEOM_BOX,
        size=[DESK_HALF[0], DESK_HALF[1], DESK_THICKNESS / 2],
        pos=[0, 0, DESK_TOP - DESK_THICKNESS / 2],
        rgba=[0.62, 0.46, 0.30, 1],
    )
    for i, (sx, sy) in enumerate(((-1, -1), (-1, 1), (1, -1), (1, 1))):
        desk.add_geom(
            name=f"desk_leg{i}",
            type=G.mjGEOM_BOX,
            size=[0.025, 0.025, (DESK_TOP - DESK_THICKNESS) / 2],
            pos=[
                sx * (DESK_HALF[0] - 0.05),
                sy * (DESK_HALF[1] - 0.05),
                (DESK_TOP - DESK_THICKNESS) / 2,
            ],
            rgba=[0.45, 0.33, 0.22, 1],
        )
    mount = desk.add_body(
        name="robot_mount",
        pos=list(ROBOT_MOUNT),
        quat=[math.cos(ARM_YAW / 2), 0.0, 0.0, math.sin(ARM_YAW / 2)],
    )
    mount.add_site(name="robot_mount", size=[0.02, 0.02, 0.02], group=5)
    mount.add_geom(
        name="robot_mount_plate",
        type=G.mjGEOM_CYLINDER,
        size=[0.09, 0.005],
        pos=[0, 0, 0.005],
        rgba=[0.15, 0.15, 0.15, 1],
    )
    _furniture(wb)
    chair = wb.add_body(name="chair", pos=[CHAIR_CENTRE[0], CHAIR_CENTRE[1] + 0.05, 0])
    chair.add_geom(
        name="chair_seat",
        type=G.mjGEOM_BOX,
        size=[0.22, 0.22, 0.025],
        pos=[0, 0, 0.45],
        rgba=[0.3, 0.3, 0.3, 1],
    )
    chair.add_geom(
        name="chair_back",
        type=G.mjGEOM_BOX,
        size=[0.22, 0.02, 0.25],
        pos=[0, 0.22, 0.72],
        rgba=[0.3, 0.3, 0.3, 1],
    )
    # The routine's objects: free bodies named as the objects.
    shapes = {"box": G.mjGEOM_BOX, "cylinder": G.mjGEOM_CYLINDER, "sphere": G.mjGEOM_SPHERE}
    for obj in objects:
        body = wb.add_body(name=obj.name, pos=list(HIDDEN))
        body.add_freejoint(name=obj.name)
        rgba = [*obj.color, 1.0]
        if obj.shape == "laptop":
            hx, hy, hz = obj.size
            body.add_geom(name=f"{obj.name}_base", type=G.mjGEOM_BOX, size=[hx, hy, hz], rgba=rgba)
            lid = body.add_body(name=f"{obj.name}_lid", pos=[0, -hy, hz])
            lid.add_joint(
                name=f"{obj.name}_lid_hinge",
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[1, 0, 0],
                range=[0, 2.0],
            )
            lid.add_geom(
                name=f"{obj.name}_lid",
                type=G.mjGEOM_BOX,
                size=[hx, hy, 0.005],
                pos=[0, hy, 0.005],
                rgba=rgba,
            )
            lid.add_geom(
                name=f"{obj.name}_screen",
                type=G.mjGEOM_BOX,
                size=[hx * 0.9, hy * 0.85, 0.001],
                pos=[0, hy, -0.0005],
                rgba=[0.35, 0.55, 0.75, 1],
            )
        else:
            body.add_geom(
                name=obj.name,
                type=shapes[obj.shape],
                size=list(obj.size) + [0] * (3 - len(obj.size)),
                rgba=rgba,
            )
    # The mannequin (mocap capsules and a head).
    for name, (radius, rgba) in _SEGMENTS.items():
        part = wb.add_body(name=f"person_{name}", mocap=True, pos=list(HIDDEN))
        part.add_geom(
            name=f"person_{name}",
            type=G.mjGEOM_CAPSULE,
            size=[radius, 0.1, 0],
            rgba=list(rgba),
            contype=0,
            conaffinity=0,
        )
    head = wb.add_body(name="person_head", mocap=True, pos=list(HIDDEN))
    head.add_geom(
        name="person_head",
        type=G.mjGEOM_SPHERE,
        size=[0.1, 0, 0],
        rgba=list(_SKIN),
        contype=0,
        conaffinity=0,
    )
    for cam, (pos, target) in _CAMERAS.items():
        wb.add_camera(name=cam, pos=list(pos), quat=_look_quat(pos, target), fovy=64)
    return spec


def _furniture(wb: mujoco.MjsBody) -> None:
    """The storage shelf (a block up to its top) and the trash bin: a stand up to the desk
    top and four walls (translucent, so that what is inside shows)."""
    G = mujoco.mjtGeom
    storage = wb.add_body(name="storage", pos=[*STORAGE.centre, 0.0])
    storage.add_geom(
        name="storage_shelf",
        type=G.mjGEOM_BOX,
        size=[*STORAGE.half, STORAGE.z / 2],
        pos=[0, 0, STORAGE.z / 2],
        rgba=[0.78, 0.70, 0.55, 1],
    )
    trash = wb.add_body(name="trash_can", pos=[*TRASH.centre, 0.0])
    t, h = TRASH_WALL
    outer = TRASH.half[0] + t
    trash.add_geom(
        name="trash_can",
        type=G.mjGEOM_BOX,
        size=[outer, outer, DESK_TOP / 2],
        pos=[0, 0, DESK_TOP / 2],
        rgba=[0.25, 0.25, 0.25, 1.0],
    )
    for i, (sx, sy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        trash.add_geom(
            name=f"trash_wall{i}",
            type=G.mjGEOM_BOX,
            size=[t / 2 if sx else outer, t / 2 if sy else outer, h / 2],
            pos=[sx * (outer - t / 2), sy * (outer - t / 2), DESK_TOP + h / 2],
            rgba=[0.25, 0.25, 0.25, 0.5],
        )


def build_desk(
    objects: Sequence[ObjectSpec], width: int = 320, height: int = 240
) -> tuple[mujoco.MjSpec, Fr3Names]:
    """The desk with the FR3 attached at ``robot_mount`` (uncompiled), and the arm's names."""
    spec = build_spec(objects, width, height)
    return spec, attach_fr3(spec, mount="robot_mount", prefix=ARM_PREFIX)


class Mannequin:
    """The person's mocap capsules in a compiled desk, posed from a world's person."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self._mocap = {
            name: int(model.body_mocapid[model.body(f"person_{name}").id])
            for name in (*_SEGMENTS, "head")
        }
        self._geom = {name: model.geom(f"person_{name}").id for name in _SEGMENTS}

    def pose(self, data: mujoco.MjData, world: World) -> None:
        """Pose the capsules (sets mocap poses and segment lengths; no kinematics)."""
        d = data
        p = world.person
        hand = (
            world.layout.hand_point(p.posture, p.activity, p.reach) if p.reach is not None else None
        )
        pose = world.layout.person(p.posture, p.activity, hand)
        if not pose.visible:
            for mid in self._mocap.values():
                d.mocap_pos[mid] = HIDDEN
            return
        hips = (
            (pose.pelvis[0] - 0.1, pose.pelvis[1], pose.pelvis[2]),
            (pose.pelvis[0] + 0.1, pose.pelvis[1], pose.pelvis[2]),
        )
        segs = {"torso": (pose.pelvis, pose.neck)}
        for side, i in (("l", 0), ("r", 1)):
            bend = elbow(pose.shoulders[i], pose.hands[i])
            segs[f"upper_arm_{side}"] = (pose.shoulders[i], bend)
            segs[f"forearm_{side}"] = (bend, pose.hands[i])
            segs[f"thigh_{side}"] = (hips[i], pose.knees[i])
            segs[f"shin_{side}"] = (pose.knees[i], pose.feet[i])
        for name, (a, b) in segs.items():
            a_, b_ = np.asarray(a, float), np.asarray(b, float)
            mid = self._mocap[name]
            d.mocap_pos[mid] = (a_ + b_) / 2
            d.mocap_quat[mid] = _segment_quat(a_, b_)
            self.model.geom_size[self._geom[name]][1] = max(0.01, np.linalg.norm(b_ - a_) / 2)
        d.mocap_pos[self._mocap["head"]] = pose.head


class DeskScene:
    """A compiled desk scene that mirrors a World and renders the camera views."""

    def __init__(self, objects: Sequence[ObjectSpec], width: int = 320, height: int = 240) -> None:
        self.objects = tuple(objects)
        self.width, self.height = width, height
        self.spec, self.arm_names = build_desk(objects, width, height)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._qadr = {o.name: int(m.jnt_qposadr[m.joint(o.name).id]) for o in objects}
        self._lid = {
            o.name: int(m.jnt_qposadr[m.joint(f"{o.name}_lid_hinge").id])
            for o in objects
            if o.shape == "laptop"
        }
        self.mannequin = Mannequin(m)
        self.arm = KinematicArm(m, self.data, self.arm_names)
        self._renderer: mujoco.Renderer | None = None

    def update(self, world: World, arm: bool = True) -> None:
        """Pose every object, the mannequin and the arm as the world model says (``arm``
        False: leave the arm's joints for the caller, as :mod:`pam.sim.scene_mirror` does
        from the physical arm)."""
        d = self.data
        for name, adr in self._qadr.items():
            d.qpos[adr : adr + 3] = world.position(name)
            d.qpos[adr + 3 : adr + 7] = (1.0, 0.0, 0.0, 0.0)
        for name, adr in self._lid.items():
            d.qpos[adr] = LID_OPEN_RAD if world.objects[name].state == "open" else 0.0
        self.mannequin.pose(d, world)
        if arm:
            self.arm.follow(world)
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_camlight(self.model, d)

    def pose_key(self) -> bytes:
        """What a render reads that ``update`` writes (poses, the lid hinges, the mannequin's
        segment lengths): two moments with the same key render the same images, to the bit."""
        d = self.data
        return b"".join(
            a.tobytes() for a in (d.qpos, d.mocap_pos, d.mocap_quat, self.model.geom_size)
        )

    def render(self, camera: str) -> np.ndarray:
        """An RGB image (height x width x 3, uint8) from a named camera."""
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.height, self.width)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render().copy()

    def render_pair(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """left_back, right_back and the two side by side (the VLM stack's view)."""
        left, right = self.render("left_back"), self.render("right_back")
        return left, right, np.concatenate([left, right], axis=1)

    def render_wrist(self) -> np.ndarray:
        """The wrist camera's image (``fr3/wrist_cam``: on the hand, looking past the fingers)."""
        return self.render(self.arm_names.wrist_camera)

    def project(self, point: Vec3, camera: str) -> tuple[float, float, float]:
        """Pixel (u to the right, v down) of a world point in a camera, and its depth (m)."""
        cam = self.model.camera(camera).id
        pos = self.data.cam_xpos[cam]
        rot = self.data.cam_xmat[cam].reshape(3, 3)
        local = rot.T @ (np.asarray(point, float) - pos)
        depth = -local[2]
        f = 0.5 * self.height / math.tan(math.radians(self.model.cam_fovy[cam]) / 2)
        return (
            self.width / 2 + f * local[0] / depth,
            self.height / 2 - f * local[1] / depth,
            float(depth),
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

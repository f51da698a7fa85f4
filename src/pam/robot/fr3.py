"""The FR3 arm with the Franka Hand as a MuJoCo model, built with :class:`mujoco.MjSpec`.

The model is generated from :mod:`pam.robot.description` (Panda URDF kinematics, inertias and
STL collision meshes of example-robot-data, FR3 limits and armature), so it matches the
Pinocchio model of :mod:`pam.robot.dynamics` joint for joint. Names in the returned
:class:`Fr3Names` carry the prefix given to :func:`attach_fr3`.

Frames: the arm base is ``<prefix>link0`` at the mount; the hand frame has z along the
approach direction and the fingers moving along its y axis; the TCP site sits between the
finger pads, 0.1034 m from the hand frame along z (Franka's default end effector).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pam.robot import description as desc

ARM_CONTYPE = 2
"""Arm geoms collide with the world (conaffinity 1) but not with each other."""
ARM_CONAFFINITY = 1


@dataclass(frozen=True)
class Fr3Names:
    """Names of the FR3's elements in a compiled model (all carry the prefix)."""

    prefix: str

    @property
    def arm_joints(self) -> tuple[str, ...]:
        """The seven arm hinges, base to wrist (the Pinocchio joint order)."""
        return tuple(f"{self.prefix}joint{i}" for i in range(1, desc.ARM_DOF + 1))

    @property
    def finger_joints(self) -> tuple[str, str]:
        return (f"{self.prefix}finger_joint1", f"{self.prefix}finger_joint2")

    @property
    def arm_actuators(self) -> tuple[str, ...]:
        """Torque motors on the arm joints (N m, ctrlrange = FR3 torque limits)."""
        return tuple(f"{self.prefix}motor{i}" for i in range(1, desc.ARM_DOF + 1))

    @property
    def gripper_actuator(self) -> str:
        """Position servo on the opening (ctrl in m, 0 = closed, 0.08 = open)."""
        return f"{self.prefix}gripper"

    @property
    def base_body(self) -> str:
        return f"{self.prefix}link0"

    @property
    def hand_body(self) -> str:
        return f"{self.prefix}hand"

    @property
    def tcp_site(self) -> str:
        return f"{self.prefix}tcp"

    @property
    def flange_site(self) -> str:
        return f"{self.prefix}flange"

    @property
    def wrist_camera(self) -> str:
        return f"{self.prefix}wrist_cam"

    @property
    def finger_bodies(self) -> tuple[str, str]:
        return (f"{self.prefix}left_finger", f"{self.prefix}right_finger")


# URDF link name -> MuJoCo body (or site) name, without prefix.
_BODY_NAMES = {
    "panda_link0": "link0",
    **{f"panda_link{i}": f"link{i}" for i in range(1, 8)},
    "panda_link8": "flange",
    "panda_hand": "hand",
    "panda_hand_tcp": "tcp",
    "panda_leftfinger": "left_finger",
    "panda_rightfinger": "right_finger",
}
_JOINT_NAMES = {
    **{f"panda_joint{i}": f"joint{i}" for i in range(1, 8)},
    "panda_finger_joint1": "finger_joint1",
    "panda_finger_joint2": "finger_joint2",
}


def rpy_to_quat(rpy: tuple[float, float, float]) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes X, Y, Z) to a MuJoCo quaternion (w, x, y, z)."""
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def _look_at_quat(pos: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Quaternion of a MuJoCo camera at ``pos`` looking at ``target`` (camera -z forward)."""
    fwd = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    cam_up = np.cross(right, fwd)
    mat = np.column_stack([right, cam_up, -fwd])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.reshape(-1))
    return quat


def _add_link_geoms(spec: mujoco.MjSpec, body: mujoco.MjsBody, link: desc.Link) -> None:
    if link.mesh is not None:
        mesh_name = f"mesh_{_BODY_NAMES[link.name]}"
        spec.add_mesh(name=mesh_name, file=str(link.mesh))
        body.add_geom(
            name=f"{_BODY_NAMES[link.name]}_collision",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=mesh_name,
            rgba=[0.92, 0.92, 0.95, 1.0],
            contype=ARM_CONTYPE,
            conaffinity=ARM_CONAFFINITY,
            density=0.0,
        )
    is_finger = "finger" in link.name
    for k, box in enumerate(link.boxes):
        pad = is_finger and k == len(link.boxes) - 1  # the rubber tip is the last box
        body.add_geom(
            name=f"{_BODY_NAMES[link.name]}_{'pad' if pad else f'box{k}'}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=box.xyz,
            quat=rpy_to_quat(box.rpy),
            size=[s / 2 for s in box.size],
            rgba=[0.2, 0.2, 0.2, 1.0] if pad else [0.85, 0.85, 0.88, 1.0],
            contype=ARM_CONTYPE,
            conaffinity=ARM_CONAFFINITY,
            density=0.0,
            # Rubber pads: high sliding friction and torsional friction (condim 4), so a
            # grasped object neither slips nor spins between the fingers.
            condim=4 if pad else 3,
            friction=[1.5, 0.02, 0.0001] if pad else [1.0, 0.005, 0.0001],
            priority=1 if pad else 0,
            solref=[0.005, 1.0] if pad else [0.02, 1.0],
        )


def _set_inertial(body: mujoco.MjsBody, link: desc.Link) -> None:
    if link.inertial is None:
        return
    body.explicitinertial = True
    body.mass = link.inertial.mass
    body.ipos = link.inertial.com
    body.fullinertia = link.inertial.inertia


def build_fr3_spec() -> mujoco.MjSpec:
    """The FR3 with hand as a standalone spec, its base ``link0`` at the world origin.

    Actuators: ``motor1..7`` (torque, N m, clipped to the FR3 torque limits) and ``gripper``
    (a position servo on the opening in m, force-limited to the hand's 70 N). The fingers
    are coupled by an equality constraint, like the hand's mechanical coupling.
    """
    d = desc.load()
    spec = mujoco.MjSpec()
    spec.modelname = "fr3"
    spec.compiler.degree = False

    base = spec.worldbody.add_body(name=_BODY_NAMES["panda_link0"])
    _set_inertial(base, d.links["panda_link0"])
    _add_link_geoms(spec, base, d.links["panda_link0"])
    # Each URDF link maps to a MuJoCo body and the link's pose in that body; massless links
    # on fixed joints (panda_link8, panda_hand_tcp) become sites on their parent body.
    frames: dict[str, tuple[mujoco.MjsBody, np.ndarray, np.ndarray]] = {
        "panda_link0": (base, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
    }
    arm_index = {name: i for i, name in enumerate(desc.ARM_JOINTS)}

    for joint in d.joints:  # URDF order is parent-before-child
        parent, off_pos, off_quat = frames[joint.parent]
        pos = np.zeros(3)
        mujoco.mju_rotVecQuat(pos, np.asarray(joint.xyz, dtype=float), off_quat)
        pos += off_pos
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, off_quat, rpy_to_quat(joint.rpy))
        link = d.links[joint.child]
        name = _BODY_NAMES[joint.child]
        if joint.kind == "fixed" and link.inertial is None and link.mesh is None:
            parent.add_site(name=name, pos=pos, quat=quat, size=[0.005, 0, 0])
            frames[joint.child] = (parent, pos, quat)
            continue
        body = parent.add_body(name=name, pos=pos, quat=quat)
        _set_inertial(body, link)
        _add_link_geoms(spec, body, link)
        frames[joint.child] = (body, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
        if joint.kind == "revolute":
            i = arm_index[joint.name]
            body.add_joint(
                name=_JOINT_NAMES[joint.name],
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=joint.axis,
                range=[desc.Q_LOWER[i], desc.Q_UPPER[i]],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                armature=desc.ARMATURE[i],
                damping=desc.DAMPING[i],
            )
        elif joint.kind == "prismatic":
            body.add_joint(
                name=_JOINT_NAMES[joint.name],
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=joint.axis,
                range=[0.0, desc.FINGER_TRAVEL],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                armature=desc.FINGER_ARMATURE,
                damping=desc.FINGER_DAMPING,
            )

    # A site between the finger pads (the TCP, "panda_hand_tcp") and the wrist camera.
    hand = frames["panda_hand"][0]
    cam_pos = np.array([0.1, 0.0, -0.01])
    hand.add_camera(
        name="wrist_cam",
        pos=cam_pos,
        quat=_look_at_quat(cam_pos, np.array([0.0, 0.0, 0.22]), np.array([1.0, 0.0, 0.0])),
        fovy=58.0,
    )

    for i in range(desc.ARM_DOF):
        spec.add_actuator(
            name=f"motor{i + 1}",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            target=f"joint{i + 1}",
            gainprm=[1.0] + [0.0] * 9,
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ctrlrange=[-desc.TAU_LIMIT[i], desc.TAU_LIMIT[i]],
        )

    width = spec.add_tendon(name="gripper_width")
    width.wrap_joint("finger_joint1", 1.0)
    width.wrap_joint("finger_joint2", 1.0)
    spec.add_equality(
        name="finger_coupling",
        type=mujoco.mjtEq.mjEQ_JOINT,
        name1="finger_joint2",
        name2="finger_joint1",
        data=[0.0, 1.0] + [0.0] * 10,
        solref=[0.005, 1.0],
    )
    # Stiffness only: the damping is the joints' (implicit), so the servo is stable under
    # Euler as well as implicitfast.
    kp, kv = 2000.0, 0.0
    spec.add_actuator(
        name="gripper",
        trntype=mujoco.mjtTrn.mjTRN_TENDON,
        target="gripper_width",
        gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        gainprm=[kp] + [0.0] * 9,
        biasprm=[0.0, -kp, -kv] + [0.0] * 7,
        ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        ctrlrange=[0.0, desc.GRIPPER_MAX_WIDTH],
        forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        forcerange=[-desc.GRIPPER_FORCE, desc.GRIPPER_FORCE],
    )
    return spec


def attach_fr3(spec: mujoco.MjSpec, mount: str = "robot_mount", prefix: str = "fr3/") -> Fr3Names:
    """Attach the FR3 with hand to ``spec`` at the site or body named ``mount``.

    The arm base (``<prefix>link0``) is placed at the mount's frame: the arm's z axis is the
    mount's z axis, and the arm faces the mount's +x. A site is preferred when both a site
    and a body have that name. Raises ``KeyError`` when there is neither. Returns the names
    of the attached elements.
    """
    child = build_fr3_spec()
    site = spec.site(mount)
    if site is not None:
        spec.attach(child, prefix=prefix, site=site)
    else:
        body = spec.body(mount)
        if body is None:
            raise KeyError(f"no site or body named {mount!r} to mount the FR3 on")
        spec.attach(child, prefix=prefix, frame=body.add_frame())
    return Fr3Names(prefix)


def set_home(model: mujoco.MjModel, data: mujoco.MjData, names: Fr3Names) -> None:
    """Put the arm at :data:`pam.robot.description.Q_HOME` at rest with the hand open."""
    for i, jname in enumerate(names.arm_joints):
        j = model.joint(jname)
        data.qpos[j.qposadr[0]] = desc.Q_HOME[i]
        data.qvel[j.dofadr[0]] = 0.0
    for jname in names.finger_joints:
        j = model.joint(jname)
        data.qpos[j.qposadr[0]] = desc.FINGER_TRAVEL
        data.qvel[j.dofadr[0]] = 0.0
    data.ctrl[model.actuator(names.gripper_actuator).id] = desc.GRIPPER_MAX_WIDTH
    mujoco.mj_forward(model, data)

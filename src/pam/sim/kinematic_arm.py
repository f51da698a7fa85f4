"""The FR3 of rendered days, posed kinematically after the scripted gripper.

Generated days move the gripper as a point (:class:`pam.sim.robot.ScriptedArm`); to show
the arm in their frames, :class:`KinematicArm` solves the arm's joints for the TCP at that
point, the hand pointing down as at home (damped least squares on MuJoCo's site Jacobian,
warm-started from the previous solution, joints kept inside the FR3's limits), and closes
the fingers on the object it carries. At ``GRIPPER_HOME`` it is exactly at home. Nothing
is stepped: the pose is as deterministic as the world it follows.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pam.robot import description as desc
from pam.robot.fr3 import Fr3Names
from pam.sim.layout import GRIPPER_HOME
from pam.sim.world import World

GRIP_DEPTH = 0.035  # m below an object's top where the fingertips close
ITERATIONS = 30
DAMPING = 0.05
TOLERANCE = 0.002  # m (and rad / 10) at which the solution is good enough


class KinematicArm:
    """Poses the arm joints of ``names`` in ``data`` (a compiled desk with the FR3)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, names: Fr3Names) -> None:
        self.model, self.data = model, data
        joints = [model.joint(j) for j in names.arm_joints]
        self._qadr = np.array([int(j.qposadr[0]) for j in joints])
        self._dof = np.array([int(j.dofadr[0]) for j in joints])
        self._fingers = [int(model.joint(j).qposadr[0]) for j in names.finger_joints]
        self._site = model.site(names.tcp_site).id
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self.home()
        mujoco.mj_kinematics(model, data)
        self._rotation = data.site_xmat[self._site].reshape(3, 3).copy()  # hand down, as home

    def home(self) -> None:
        """Joints at :data:`pam.robot.description.Q_HOME`, the hand open."""
        self.data.qpos[self._qadr] = desc.Q_HOME
        self.data.qpos[self._fingers] = desc.FINGER_TRAVEL

    def tcp(self) -> np.ndarray:
        """The TCP's position (world, m) after the last kinematics."""
        return self.data.site_xpos[self._site].copy()

    def follow(self, world: World) -> None:
        """Put the TCP where the world's gripper is (on the object it carries, if any)."""
        carried = [n for n, r in world.objects.items() if r.place == "gripper"]
        finger = desc.FINGER_TRAVEL
        target = np.asarray(world.gripper, dtype=float)
        if carried:
            spec = world.specs[carried[0]]
            centre = np.asarray(world.position(spec.name), dtype=float)
            target = centre + [0.0, 0.0, max(0.0, spec.half_height - GRIP_DEPTH)]
            across = min(spec.size[:2]) if spec.shape == "box" else spec.size[0]
            finger = min(desc.FINGER_TRAVEL, float(across))
        if np.allclose(target, GRIPPER_HOME, atol=1e-3):
            self.home()
        else:
            self.reach(target)
        self.data.qpos[self._fingers] = finger

    def reach(self, target: np.ndarray) -> float:
        """Solve the joints for the TCP at ``target`` (hand down); returns the error left (m)."""
        m, d = self.model, self.data
        error = np.inf
        for _ in range(ITERATIONS):
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            rot = d.site_xmat[self._site].reshape(3, 3)
            e_pos = target - d.site_xpos[self._site]
            e_rot = 0.5 * sum(np.cross(rot[:, i], self._rotation[:, i]) for i in range(3))
            error = float(np.linalg.norm(e_pos))
            if error < TOLERANCE and np.linalg.norm(e_rot) < 10 * TOLERANCE:
                break
            mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self._site)
            jac = np.vstack([self._jacp[:, self._dof], self._jacr[:, self._dof]])
            err = np.concatenate([e_pos, e_rot])
            step = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING**2 * np.eye(6), err)
            q = d.qpos[self._qadr] + step
            d.qpos[self._qadr] = np.clip(q, desc.Q_LOWER + 0.05, desc.Q_UPPER - 0.05)
        return error

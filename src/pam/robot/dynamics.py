"""The FR3's rigid-body dynamics in Pinocchio, from the same description as the MuJoCo model.

The model is built from the Panda URDF of example-robot-data (nq = nv = 9: seven arm joints,
then the two finger joints, the same order as :class:`pam.robot.fr3.Fr3Names`), with the FR3
limits and armature of :mod:`pam.robot.description` written over the Panda's. Pinocchio's
world frame is made the MuJoCo world frame by placing the base at the mount pose, so poses,
Jacobians and gravity need no conversion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pam.robot import description as desc

TCP_FRAME = "panda_hand_tcp"
FLANGE_FRAME = "panda_link8"


def build_model(base_pose: pin.SE3 | None = None) -> pin.Model:
    """The Pinocchio model of the FR3 with hand, its base at ``base_pose`` (world frame).

    ``base_pose`` is the pose of the arm base ``link0`` in the world (identity by default).
    Limits are FR3's for the arm; fingers keep the hand's 0..0.04 m travel. ``armature``
    holds the rotor inertias, which :func:`pinocchio.crba` adds to the mass matrix like
    MuJoCo does.
    """
    model = pin.buildModelFromUrdf(str(desc.load().urdf_path))
    names = list(model.names)[1:]
    expected = [*desc.ARM_JOINTS, *desc.FINGER_JOINTS]
    if names != expected:
        raise RuntimeError(f"unexpected joint order in the URDF model: {names}")
    n = desc.ARM_DOF
    model.lowerPositionLimit[:n] = desc.Q_LOWER
    model.upperPositionLimit[:n] = desc.Q_UPPER
    model.velocityLimit[:n] = desc.DQ_LIMIT
    model.effortLimit[:n] = desc.TAU_LIMIT
    armature = np.zeros(model.nv)
    armature[:n] = desc.ARMATURE
    armature[n:] = desc.FINGER_ARMATURE
    model.armature = armature
    damping = np.zeros(model.nv)
    damping[:n] = desc.DAMPING
    damping[n:] = desc.FINGER_DAMPING
    model.damping = damping
    if base_pose is not None:
        # Re-root at the mount: joint 1 and every frame fixed to the universe move with it.
        model.jointPlacements[1] = base_pose * model.jointPlacements[1]
        for frame in model.frames:
            if frame.parentJoint == 0 and frame.name != "universe":
                frame.placement = base_pose * frame.placement
    return model


@dataclass
class Terms:
    """Dynamics of the arm joints at one state (world frame, SI units).

    ``mass`` (7x7, kg m^2, armature included), ``nle`` (7, N m: Coriolis, centrifugal and
    gravity torques), ``jacobian`` (6x7: linear rows then angular rows of the TCP, expressed
    in the world frame at the TCP origin), ``tcp`` (the TCP pose in the world).
    """

    mass: np.ndarray
    nle: np.ndarray
    jacobian: np.ndarray
    tcp: pin.SE3


class Fr3Dynamics:
    """Pinocchio dynamics of the FR3 evaluated for the controller, one call per physics step."""

    def __init__(self, base_pose: pin.SE3 | None = None) -> None:
        self.model = build_model(base_pose)
        self.data = self.model.createData()
        self.tcp_id = self.model.getFrameId(TCP_FRAME)
        self.flange_id = self.model.getFrameId(FLANGE_FRAME)
        self._lower = np.tril_indices(desc.ARM_DOF, -1)
        self._q = np.zeros(self.model.nq)
        self._v = np.zeros(self.model.nv)  # the fingers are treated as at rest

    def full_state(self, q_arm: np.ndarray, finger: float) -> np.ndarray:
        """The 9-vector configuration: arm joints (rad) and each finger's travel (m)."""
        return np.concatenate([q_arm, [finger, finger]])

    def terms(
        self, q_arm: np.ndarray, dq_arm: np.ndarray, finger: float = desc.FINGER_TRAVEL
    ) -> Terms:
        """Mass matrix, nonlinear effects, TCP Jacobian and pose at (q, dq) of the arm.

        ``finger`` is each finger's travel (m); the fingers are treated as at rest.
        """
        n = desc.ARM_DOF
        q, v = self._q, self._v  # reused buffers: this runs at every physics step
        q[:n] = q_arm
        q[n:] = finger
        v[:n] = dq_arm
        pin.computeAllTerms(self.model, self.data, q, v)
        jac = pin.getFrameJacobian(
            self.model, self.data, self.tcp_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        mass = self.data.M[:n, :n].copy()  # crba fills the upper triangle only
        mass[self._lower] = mass.T[self._lower]  # (np.triu twice costs 4x as much)
        return Terms(
            mass=mass,
            nle=self.data.nle[:n].copy(),
            jacobian=jac[:, :n],  # a fresh array: getFrameJacobian returns a copy
            tcp=pin.updateFramePlacement(self.model, self.data, self.tcp_id).copy(),
        )

    def gravity(self, q_arm: np.ndarray, finger: float = desc.FINGER_TRAVEL) -> np.ndarray:
        """Gravity torques (N m) of the arm joints."""
        g = pin.computeGeneralizedGravity(self.model, self.data, self.full_state(q_arm, finger))
        return g[: desc.ARM_DOF].copy()

    def tcp_pose(self, q_arm: np.ndarray, finger: float = desc.FINGER_TRAVEL) -> pin.SE3:
        """The TCP pose in the world frame (forward kinematics)."""
        pin.framesForwardKinematics(self.model, self.data, self.full_state(q_arm, finger))
        return pin.SE3(self.data.oMf[self.tcp_id])

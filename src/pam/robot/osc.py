"""The torque laws of the arm: Deoxys' operational-space control and a joint-space PD.

Both are computed-torque laws on the Pinocchio dynamics (:class:`pam.robot.dynamics.Terms`)
and return the seven arm joint torques (N m) before any limit is applied.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pam.robot.dynamics import Terms


@dataclass(frozen=True)
class OscGains:
    """Task-space gains (as accelerations: 1/s^2 and 1/s) and the nullspace posture gains.

    The defaults are Deoxys' OSC defaults (kp 150 translation, 250 rotation, critically
    damped). Errors are clipped so a far target cannot produce a torque spike.
    """

    kp_pos: float = 150.0
    kp_rot: float = 250.0
    damping_ratio: float = 1.0
    kp_null: float = 10.0  # N m/rad, pulls the redundant DoF to the posture
    kd_null: float = 3.0  # N m s/rad
    max_pos_error: float = 0.05  # m
    max_rot_error: float = 0.5  # rad
    kp_joint: float = 100.0  # 1/s^2, joint-space targets and the brake
    # Deoxys' OSC damps towards zero velocity, which lags a moving target by Kd/Kp * v
    # (5 cm at 0.3 m/s with the defaults). True adds the velocity of the interpolated goal
    # as a feedforward term, so a stream of 20 Hz targets is followed within millimetres.
    velocity_feedforward: bool = False
    max_joint_error: float = 0.3  # rad

    def __post_init__(self) -> None:
        for name in ("kp_pos", "kp_rot", "kp_joint", "max_pos_error", "max_rot_error"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")


class OperationalSpaceLaw:
    """Deoxys' OSC: tau = J^T Lambda (Kp e - Kd (v - v_goal)) + N^T tau_posture + nle.

    ``e`` is the TCP pose error in the world frame (position, rotation vector), ``Lambda``
    the task-space inertia, ``N^T`` the dynamically consistent nullspace projector and
    ``tau_posture`` a joint PD towards ``posture`` (rad) for the redundant degree of freedom.
    """

    def __init__(self, gains: OscGains, posture: np.ndarray) -> None:
        self.gains = gains
        self.posture = np.asarray(posture, dtype=float)
        self._kd_pos = 2.0 * gains.damping_ratio * math.sqrt(gains.kp_pos)
        self._kd_rot = 2.0 * gains.damping_ratio * math.sqrt(gains.kp_rot)
        self._acc = np.zeros(6)
        self._lam_reg = 1e-6 * np.eye(6)  # keeps Lambda finite at singularities

    def __call__(
        self,
        terms: Terms,
        position: np.ndarray,
        rotation: np.ndarray,
        q: np.ndarray,
        dq: np.ndarray,
        goal_velocity: np.ndarray | None = None,
    ) -> np.ndarray:
        """Torques driving the TCP to ``position`` (m) and ``rotation`` (3x3), world frame.

        ``goal_velocity`` (6: m/s then rad/s, world) is the feedforward, or ``None``.
        """
        g = self.gains
        tcp = terms.tcp
        e_pos = position - tcp.translation
        e_rot = pin.log3(rotation @ tcp.rotation.T)  # world frame
        e_pos *= min(1.0, g.max_pos_error / max(math.sqrt(e_pos @ e_pos), 1e-12))
        e_rot *= min(1.0, g.max_rot_error / max(math.sqrt(e_rot @ e_rot), 1e-12))
        jac = terms.jacobian
        vel = jac @ dq
        if goal_velocity is not None:
            vel = vel - goal_velocity
        acc = self._acc
        acc[:3] = g.kp_pos * e_pos - self._kd_pos * vel[:3]
        acc[3:] = g.kp_rot * e_rot - self._kd_rot * vel[3:]
        jm = jac @ np.linalg.inv(terms.mass)  # J M^-1
        tau_posture = g.kp_null * (self.posture - q) - g.kd_null * dq
        # With Lambda = (J M^-1 J^T)^-1 and the dynamically consistent nullspace
        # N^T = I - J^T Lambda J M^-1, the law J^T Lambda acc + N^T tau_posture + nle is
        # J^T Lambda (acc - J M^-1 tau_posture) + tau_posture + nle: one 6x6 solve, no 7x7
        # projector (this runs at every physics step).
        force = np.linalg.solve(jm @ jac.T + self._lam_reg, acc - jm @ tau_posture)
        return jac.T @ force + tau_posture + terms.nle


def joint_torque(
    terms: Terms, goal: np.ndarray, q: np.ndarray, dq: np.ndarray, kp: float, max_error: float
) -> np.ndarray:
    """Computed-torque joint PD, critically damped: tau = M (kp e - 2 sqrt(kp) dq) + nle.

    ``goal`` and ``q`` in rad, ``dq`` in rad/s, ``kp`` in 1/s^2; the error is clipped to
    ``max_error`` rad per joint so a far goal cannot produce a torque spike.
    """
    err = np.clip(goal - q, -max_error, max_error)
    return terms.mass @ (kp * err - 2.0 * math.sqrt(kp) * dq) + terms.nle

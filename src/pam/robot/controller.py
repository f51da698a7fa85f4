"""Operational-space control of the simulated FR3, in the manner of Deoxys.

Targets (a TCP pose and a gripper opening) arrive at the 20 Hz control rate; the torque law
runs at every physics step and writes joint torques to the arm's MuJoCo motors. Between two
targets the goal is interpolated over one control period, as Deoxys' interpolator does. The
dynamics (mass matrix, Coriolis and gravity, Jacobian) come from Pinocchio
(:class:`pam.robot.dynamics.Fr3Dynamics`), evaluated at the state MuJoCo reports.

Safety follows the real arm's reflexes (:mod:`pam.robot.safety`): targets outside the
workspace box or the joint limits are refused with a reason; a joint at a position limit, a
joint over its velocity limit, a commanded torque over its torque limit or the TCP pushed out
of the workspace box latches a fault and the arm brakes (holds its joint configuration)
until :meth:`ArmController.reset_fault`; the e-stop brakes the arm until it is released.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from pam.robot import description as desc
from pam.robot.dynamics import Fr3Dynamics, Terms
from pam.robot.fr3 import Fr3Names
from pam.robot.osc import OperationalSpaceLaw, OscGains, joint_torque
from pam.robot.pose import Pose
from pam.robot.safety import JointLimits, Workspace

GRIP_GAP = 0.002  # m between the fingers' command and their opening that means a grasp


@dataclass(frozen=True)
class ControllerConfig:
    """How the arm is controlled and kept safe."""

    workspace: Workspace  # the TCP must stay in this world-frame box
    control_period: float = 0.05  # s between targets (20 Hz, as in the paper)
    gains: OscGains = field(default_factory=OscGains)
    limits: JointLimits = field(default_factory=JointLimits)
    posture: tuple[float, ...] = tuple(desc.Q_HOME)  # nullspace posture, rad
    gripper_speed: float = 0.1  # m/s, opening rate of the Franka Hand
    brake_stiffness: float = 400.0  # 1/s^2, joint hold while braking (e-stop or fault)
    # m the TCP may overshoot the workspace box (tracking, a push) before the Cartesian
    # reflex latches; targets themselves must lie inside the box.
    workspace_margin: float = 0.03

    def __post_init__(self) -> None:
        if self.control_period <= 0:
            raise ValueError(f"control_period must be positive, got {self.control_period}")
        if len(self.posture) != desc.ARM_DOF:
            raise ValueError(f"posture needs {desc.ARM_DOF} joints, got {len(self.posture)}")
        if self.gripper_speed <= 0:
            raise ValueError(f"gripper_speed must be positive, got {self.gripper_speed}")


@dataclass(frozen=True)
class CommandResult:
    """Whether a command was accepted; ``reason`` says why not."""

    accepted: bool
    reason: str = ""


@dataclass(frozen=True)
class ArmState:
    """The arm as :class:`pam.v1.robot_pb2.RobotState` reports it (SI units, world frame).

    ``tau`` is the torque the motors apply (N m); ``ee_pose`` is the TCP between the finger
    pads; ``fault`` is the latched reflex, else the reason the last command was refused, else
    empty.
    """

    time: float
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    ee_pose: Pose
    ee_velocity: np.ndarray  # TCP linear (m/s) and angular (rad/s) velocity, world frame
    gripper_width: float
    estop: bool
    fault: str


class ArmController:
    """Torque control of one FR3 in a MuJoCo model.

    Call :meth:`set_target` (or :meth:`set_joint_target`) at the control rate and
    :meth:`step` once before every ``mujoco.mj_step``. ``data`` must be forward-computed
    (``mj_forward``) when the controller is built.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        names: Fr3Names,
        config: ControllerConfig,
    ) -> None:
        self.model, self.data, self.names, self.config = model, data, names, config
        self._qadr = np.array([model.joint(j).qposadr[0] for j in names.arm_joints])
        self._vadr = np.array([model.joint(j).dofadr[0] for j in names.arm_joints])
        self._finger_qadr = np.array([model.joint(j).qposadr[0] for j in names.finger_joints])
        self._motor = np.array([model.actuator(a).id for a in names.arm_actuators])
        self._gripper = model.actuator(names.gripper_actuator).id
        base = data.body(names.base_body)
        self.dynamics = Fr3Dynamics(pin.SE3(base.xmat.reshape(3, 3).copy(), base.xpos.copy()))
        self._posture = np.array(config.posture)
        self._osc = OperationalSpaceLaw(config.gains, self._posture)
        self._max_dq = config.gains.max_joint_error
        self._outer = config.workspace.grown(config.workspace_margin)
        self._tau = np.zeros(desc.ARM_DOF)
        self._ramp = config.gripper_speed * model.opt.timestep  # m of opening per step
        self._estop = False
        self._fault = ""
        self._refusal = ""
        self._hold = self._q()
        self._width_cmd = float(data.ctrl[self._gripper])
        self._width_goal = self._width_cmd
        self._joint_mode = False
        pose = self._tcp_pose()
        self._from: Pose | np.ndarray = pose
        self._to: Pose | np.ndarray = pose
        self._turn = np.zeros(3)  # rotation vector from _from to _to (their frame), rad
        self._t_set = float(data.time)

    # --- commands (20 Hz) -------------------------------------------------------------
    def set_target(self, pose: Pose, gripper_width: float) -> CommandResult:
        """Command a TCP pose (world frame) and a gripper opening (m, clipped to 0..0.08).

        Refused, with the reason, when the e-stop is engaged, a fault is latched, the pose is
        not finite or its position lies outside the workspace box.
        """
        if (refused := self._refuse_common(gripper_width)) is not None:
            return refused
        position = np.asarray(pose.position, dtype=float)
        quat = np.asarray(pose.quat, dtype=float)
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(quat))):
            return self._refused("target pose is not finite")
        if np.linalg.norm(quat) < 1e-6:
            return self._refused("target quaternion has zero norm")
        if (why := self.config.workspace.violation(position)) is not None:
            return self._refused(f"target outside the workspace: {why}")
        goal = Pose(position.copy(), quat / np.linalg.norm(quat))
        self._from = self._tcp_pose() if self._joint_mode else self._goal_pose()
        self._to = goal
        self._turn = pin.log3(self._from.rotation.T @ goal.rotation)
        self._begin(gripper_width, joint_mode=False)
        return CommandResult(True)

    def set_joint_target(self, q: np.ndarray, gripper_width: float) -> CommandResult:
        """Command the arm joints (rad, base to wrist) and a gripper opening (m).

        Refused when a joint is outside its FR3 position limits or the TCP at ``q`` would
        leave the workspace box (and for the reasons :meth:`set_target` gives).
        """
        if (refused := self._refuse_common(gripper_width)) is not None:
            return refused
        q = np.asarray(q, dtype=float)
        if q.shape != (desc.ARM_DOF,) or not np.all(np.isfinite(q)):
            return self._refused(f"joint target must be {desc.ARM_DOF} finite numbers")
        if (why := self.config.limits.target_violation(q)) is not None:
            return self._refused(why)
        tcp = self.dynamics.tcp_pose(q, self._finger())
        if (why := self.config.workspace.violation(tcp.translation)) is not None:
            return self._refused(f"joint target puts the TCP outside the workspace: {why}")
        self._from = self._current_goal() if self._joint_mode else self._q()
        self._to = q.copy()
        self._begin(gripper_width, joint_mode=True)
        return CommandResult(True)

    def estop(self, engaged: bool) -> None:
        """Engage (brake and hold the current joints) or release the e-stop.

        On release the arm holds where it is: the target becomes the current TCP pose.
        """
        if engaged and not self._estop:
            self._hold = self._q()
        if not engaged and self._estop:
            self._hold_here()
        self._estop = engaged

    def hold(self) -> None:
        """Hold the current TCP pose; the gripper keeps its command, so what it holds stays
        held (commanding the measured opening instead would let go of it)."""
        self._hold_here()

    def reset_fault(self) -> None:
        """Clear a latched reflex (and the note of a command it refused); the arm then holds
        its current pose."""
        self._fault = ""
        self._refusal = ""
        self._hold_here()

    # --- physics rate -------------------------------------------------------------------
    def step(self) -> None:
        """Compute the joint torques for the current state and write them to the motors."""
        q, dq = self._q(), self.data.qvel[self._vadr].copy()
        terms = self.dynamics.terms(q, dq, self._finger())
        tau = None
        if not self._braking():
            if self._joint_mode:
                goal = self._current_goal()
                tau = joint_torque(terms, goal, q, dq, self.config.gains.kp_joint, self._max_dq)
            else:
                position, rotation = self._current_goal()
                velocity = self._goal_velocity() if self.config.gains.velocity_feedforward else None
                tau = self._osc(terms, position, rotation, q, dq, velocity)
            if (fault := self._reflex(q, dq, terms, tau)) is not None:
                self._latch(fault, q)
                tau = None
            else:
                ramp = self._ramp
                self._width_cmd += min(max(self._width_goal - self._width_cmd, -ramp), ramp)
        if tau is None:  # brake: hold the joints where the e-stop or the fault found them
            kp = self.config.brake_stiffness
            tau = joint_torque(terms, self._hold, q, dq, kp, self._max_dq)
            tau = np.clip(tau, -self.config.limits.tau_max, self.config.limits.tau_max)
        self._tau = tau
        self.data.ctrl[self._motor] = tau
        self.data.ctrl[self._gripper] = self._width_cmd

    def _reflex(self, q: np.ndarray, dq: np.ndarray, terms: Terms, tau: np.ndarray) -> str | None:
        """The first reflex the state or the torque command trips, or ``None``."""
        limits = self.config.limits
        tcp = terms.tcp.translation
        if limits.within(q, dq, tau) and self._outer.contains(tcp):
            return None
        if (fault := limits.velocity_fault(dq) or limits.position_fault(q, dq)) is not None:
            return fault
        if (why := self._outer.violation(tcp)) is not None:
            return f"reflex: TCP left the workspace ({why})"
        return limits.torque_fault(tau)

    def state(self) -> ArmState:
        """The arm's state now (see :class:`ArmState`)."""
        q, dq = self._q(), self.data.qvel[self._vadr].copy()
        terms = self.dynamics.terms(q, dq, self._finger())
        return ArmState(
            time=float(self.data.time),
            q=q,
            dq=dq,
            tau=self._tau.copy(),
            ee_pose=Pose.from_se3(terms.tcp),
            ee_velocity=terms.jacobian @ dq,
            gripper_width=self.gripper_width(),
            estop=self._estop,
            fault=self._fault or self._refusal,
        )

    def gripper_width(self) -> float:
        """The opening between the finger pads (m)."""
        return float(self.data.qpos[self._finger_qadr].sum())

    @property
    def gripping(self) -> bool:
        """Whether something holds the fingers apart: they are commanded narrower than they
        stand (a grasp; closing on nothing, they reach the command)."""
        return self._width_cmd < self.gripper_width() - GRIP_GAP

    @property
    def fault(self) -> str:
        """The latched reflex fault, or empty."""
        return self._fault

    @property
    def engaged(self) -> bool:
        """Whether the e-stop is engaged."""
        return self._estop

    # --- internals ------------------------------------------------------------------------
    def _q(self) -> np.ndarray:
        return self.data.qpos[self._qadr].copy()

    def _finger(self) -> float:
        a, b = self.data.qpos[self._finger_qadr]  # the mean, without numpy's overhead
        return float(a + b) / 2.0

    def _tcp_pose(self) -> Pose:
        return Pose.from_se3(self.dynamics.tcp_pose(self._q(), self._finger()))

    def _braking(self) -> bool:
        return self._estop or bool(self._fault)

    def _latch(self, fault: str, q: np.ndarray) -> None:
        self._fault = fault
        self._hold = q.copy()

    def _hold_here(self) -> None:
        pose = self._tcp_pose()
        self._from, self._to, self._joint_mode = pose, pose, False
        self._turn = np.zeros(3)
        self._t_set = float(self.data.time)
        self._width_goal = self._width_cmd

    def _refused(self, reason: str) -> CommandResult:
        self._refusal = f"refused: {reason}"
        return CommandResult(False, reason)

    def _refuse_common(self, gripper_width: float) -> CommandResult | None:
        if self._estop:
            return self._refused("e-stop engaged")
        if self._fault:
            return self._refused(f"fault latched ({self._fault}); reset it first")
        if not np.isfinite(gripper_width):
            return self._refused("gripper width is not finite")
        return None

    def _begin(self, gripper_width: float, joint_mode: bool) -> None:
        self._joint_mode = joint_mode
        self._t_set = float(self.data.time)
        self._width_goal = float(np.clip(gripper_width, 0.0, desc.GRIPPER_MAX_WIDTH))
        self._refusal = ""

    def _progress(self) -> float:
        s = (self.data.time - self._t_set) / self.config.control_period
        return float(min(max(s, 0.0), 1.0))

    def _current_goal(self) -> tuple[np.ndarray, np.ndarray] | np.ndarray:
        """The interpolated goal: (position, rotation matrix), or joint positions."""
        s = self._progress()
        if isinstance(self._to, Pose):
            assert isinstance(self._from, Pose)
            position = (1.0 - s) * self._from.position + s * self._to.position
            if s >= 1.0:
                return position, self._to.rotation
            return position, self._from.rotation @ pin.exp3(s * self._turn)
        assert isinstance(self._from, np.ndarray)
        return (1.0 - s) * self._from + s * self._to

    def _goal_velocity(self) -> np.ndarray:
        """Linear and angular velocity (world frame) of the interpolated pose goal."""
        if self._progress() >= 1.0 or not isinstance(self._to, Pose):
            return np.zeros(6)
        assert isinstance(self._from, Pose)
        period = self.config.control_period
        linear = (self._to.position - self._from.position) / period
        # R(s) = R_from exp(s w): the angular velocity in the world is R_from w / period.
        return np.concatenate([linear, self._from.rotation @ self._turn / period])

    def _goal_pose(self) -> Pose:
        goal = self._current_goal()
        assert isinstance(goal, tuple)
        return Pose.from_matrix(*goal)

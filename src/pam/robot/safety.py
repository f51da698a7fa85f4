"""The arm's reflexes: joint limit checks and the workspace box.

These mirror what the real FR3 does when a command would take it outside its envelope: the
offending command is not executed, the reason is reported, and (for the joint limits) a
fault latches and the arm brakes until the fault is reset.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pam.robot import description as desc


@dataclass(frozen=True)
class Workspace:
    """An axis-aligned box in the world frame (m) that the TCP must stay inside.

    It keeps the end effector off the person and out of the desk: targets outside it are
    refused. ``lower`` and ``upper`` are the box corners in world coordinates.
    """

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self) -> None:
        if len(self.lower) != 3 or len(self.upper) != 3:
            raise ValueError(f"workspace corners must be 3-vectors, got {self.lower}, {self.upper}")
        if any(lo >= hi for lo, hi in zip(self.lower, self.upper, strict=True)):
            raise ValueError(f"workspace lower {self.lower} must be below upper {self.upper}")

    def violation(self, position: np.ndarray) -> str | None:
        """Why ``position`` (world, m) is outside the box, or ``None`` when it is inside."""
        for axis, name in enumerate("xyz"):
            p, lo, hi = position[axis], self.lower[axis], self.upper[axis]
            if p < lo:
                return f"{name}={p:.3f} m below the workspace's {lo:.3f} m"
            if p > hi:
                return f"{name}={p:.3f} m above the workspace's {hi:.3f} m"
        return None

    def contains(self, position: np.ndarray) -> bool:
        """Whether ``position`` (world, m) lies inside the box (boundary included)."""
        return self.violation(position) is None

    def grown(self, margin: float) -> Workspace:
        """The box enlarged by ``margin`` (m) on every side."""
        return Workspace(
            lower=tuple(v - margin for v in self.lower),  # type: ignore[arg-type]
            upper=tuple(v + margin for v in self.upper),  # type: ignore[arg-type]
        )

    @classmethod
    def around(
        cls, base: np.ndarray, reach: float = 0.75, height: float = 0.9, floor: float = 0.01
    ) -> Workspace:
        """A box in front of an arm whose base is at ``base`` (world, m): x from 0.15 m to
        ``reach`` ahead of the base, y within +-``reach``, z from ``floor`` above the mount
        surface to ``height`` above it. Assumes the arm faces world +x."""
        b = np.asarray(base, dtype=float)
        return cls(
            lower=(b[0] + 0.15, b[1] - reach, b[2] + floor),
            upper=(b[0] + reach, b[1] + reach, b[2] + height),
        )


@dataclass(frozen=True)
class JointLimits:
    """FR3 joint limits (rad, rad/s, N m) and the margin (rad) at which the reflex fires."""

    q_lower: np.ndarray = field(default_factory=lambda: desc.Q_LOWER.copy())
    q_upper: np.ndarray = field(default_factory=lambda: desc.Q_UPPER.copy())
    dq_max: np.ndarray = field(default_factory=lambda: desc.DQ_LIMIT.copy())
    tau_max: np.ndarray = field(default_factory=lambda: desc.TAU_LIMIT.copy())
    margin: float = 0.01

    def __post_init__(self) -> None:
        # The bounds the per-step check compares against (it runs at every physics step).
        object.__setattr__(self, "_inner_lower", self.q_lower + self.margin)
        object.__setattr__(self, "_inner_upper", self.q_upper - self.margin)

    def within(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> bool:
        """Whether no joint reflex can trip: every joint inside its position limits less the
        margin, under its velocity limit, and every torque under its limit (the common case,
        a few array comparisons at every physics step)."""
        return bool(
            (np.abs(dq) <= self.dq_max).all()
            and (np.abs(tau) <= self.tau_max).all()
            and (q >= self._inner_lower).all()
            and (q <= self._inner_upper).all()
        )

    def position_fault(self, q: np.ndarray, dq: np.ndarray) -> str | None:
        """A joint within ``margin`` of a position limit and still moving towards it."""
        low = (q < self.q_lower + self.margin) & (dq < 0.0)
        high = (q > self.q_upper - self.margin) & (dq > 0.0)
        if not (low.any() or high.any()):  # the common case, checked at every physics step
            return None
        for i in range(desc.ARM_DOF):
            if q[i] < self.q_lower[i] + self.margin and dq[i] < 0.0:
                return (
                    f"reflex: joint {i + 1} position {q[i]:.4f} rad at its lower limit "
                    f"{self.q_lower[i]:.4f} rad"
                )
            if q[i] > self.q_upper[i] - self.margin and dq[i] > 0.0:
                return (
                    f"reflex: joint {i + 1} position {q[i]:.4f} rad at its upper limit "
                    f"{self.q_upper[i]:.4f} rad"
                )
        return None

    def velocity_fault(self, dq: np.ndarray) -> str | None:
        """A joint moving faster than its FR3 velocity limit."""
        i = int(np.argmax(np.abs(dq) / self.dq_max))
        if abs(dq[i]) > self.dq_max[i]:
            return (
                f"reflex: joint {i + 1} velocity {abs(dq[i]):.3f} rad/s exceeds "
                f"{self.dq_max[i]:.2f} rad/s"
            )
        return None

    def torque_fault(self, tau: np.ndarray) -> str | None:
        """A commanded joint torque beyond the FR3 torque limit."""
        i = int(np.argmax(np.abs(tau) / self.tau_max))
        if abs(tau[i]) > self.tau_max[i]:
            return (
                f"reflex: joint {i + 1} torque {abs(tau[i]):.1f} N m exceeds "
                f"{self.tau_max[i]:.0f} N m"
            )
        return None

    def target_violation(self, q: np.ndarray) -> str | None:
        """Why a joint-space target is outside the position limits, or ``None``."""
        for i in range(desc.ARM_DOF):
            if not self.q_lower[i] <= q[i] <= self.q_upper[i]:
                return (
                    f"joint {i + 1} target {q[i]:.4f} rad outside "
                    f"[{self.q_lower[i]:.4f}, {self.q_upper[i]:.4f}] rad"
                )
        return None

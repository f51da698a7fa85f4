"""The embedded System 1 policy: a model-based pick-and-place skill.

From the object's pose (as the observation gives it) and a destination region, the skill
plans a top-down grasp and a sequence of waypoints: approach above the object, descend,
close, check the grasp, lift, carry, lower into the region, open, retreat. Each segment is a
path (straight, or through via points with its corners rounded) travelled at a cruise speed
with smooth speed-ups and slow-downs, sampled at the 20 Hz control rate and tracked by the
OSC. When a joint nears its velocity limit the skill slows the motion down (a speed
override, as an industrial controller has); it reacts to the measured joint speeds, so a
singularity crossed at speed can still trip a reflex. A descent or a lowering waits while
one of the person's hands (as perception reports them) is near where it goes down.

The plan holds from any start pose: of the equivalent grasp yaws it takes one that keeps
joint 7 inside its range (:mod:`pam.robot.wrist`), the hand travels at the carry height
(rising first when the last task left it low), and an approach or a carry from one side of
the base to the other goes round its front (:mod:`pam.robot.route`). It checks that the
grasp held from the finger opening and from the object following the hand, and ends with an
:class:`pam.robot.policy.Outcome` whose reason names the failure.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pam.robot import description as desc
from pam.robot.policy import Action, Observation, Outcome
from pam.robot.pose import Pose, top_down
from pam.robot.route import BaseFrame, via_points
from pam.robot.safety import Workspace
from pam.robot.wrist import WRIST_MARGIN, choose_yaw

_DOWN = ("descend", "lower")  # the segments that go down to the desk
# m: how far, horizontally, a hand of the person keeps a descent or a lowering waiting
PERSON_CLEARANCE = 0.15
HELD_REACH = 0.1  # m: farther from the TCP, an object is not in the hand (the grasp frame
# sits up to a few cm below the TCP: the fingertips stay off the table)


@dataclass(frozen=True)
class PlaceRegion:
    """A rectangle on a horizontal surface: ``centre`` (x, y, surface z) and half sizes (m),
    world frame, axis-aligned."""

    centre: tuple[float, float, float]
    half_size: tuple[float, float]

    def contains(self, position: np.ndarray, height_tolerance: float = 0.1) -> bool:
        """Whether ``position`` (world, m) is above the rectangle and near the surface."""
        dx, dy = abs(position[0] - self.centre[0]), abs(position[1] - self.centre[1])
        dz = position[2] - self.centre[2]
        return (
            dx <= self.half_size[0] and dy <= self.half_size[1] and -0.01 <= dz <= height_tolerance
        )


@dataclass(frozen=True)
class PickPlaceTask:
    """Pick ``object_name`` (a box of ``half_extents`` m) and place it in ``region``.

    ``held``: the gripper already holds it (a task that failed mid-carry left it there, as
    after the executor was killed): the plan starts from the grasp the hand has."""

    object_name: str
    half_extents: tuple[float, float, float]
    region: PlaceRegion
    text: str = ""  # the catalogue's task string, for the log
    held: bool = False


@dataclass(frozen=True)
class SkillConfig:
    """Motion and check parameters of the skill (m, s, rad)."""

    approach_height: float = 0.12  # above the grasp point, before descending
    lift_height: float = 0.15  # carry height above the table
    speed: float = 0.3  # m/s, cruise speed of the TCP
    turn_speed: float = 1.2  # rad/s, cruise rate of the hand
    ramp_time: float = 0.6  # s to reach the cruise speed (and to stop from it)
    blend: float = 0.05  # m: a routed path's corners are rounded from this far before them
    # Speed override: above ``slow_from`` of a joint's velocity limit (the largest ratio of
    # all joints) the motion slows, linearly down to ``slowest`` of its speed at ``slow_at``.
    slow_from: float = 0.5
    slow_at: float = 0.8
    slowest: float = 0.25
    # m: a descent or a lowering waits (the hand stops) while one of the person's hands
    # (``Observation.person_hands``) is this close, horizontally, to where it goes down
    person_clearance: float = PERSON_CLEARANCE
    settle_tolerance: float = 0.006  # m, how close the TCP must get before the next phase
    settle_timeout: float = 2.5  # s beyond a segment's planned duration
    close_time: float = 0.9  # s to close the gripper
    open_time: float = 0.6  # s to open it
    min_grasp_width: float = 0.005  # m: narrower means the fingers closed on nothing
    slip_distance: float = 0.03  # m the object may drift from the TCP while held
    place_clearance: float = 0.004  # m above the surface when releasing
    timeout: float = 30.0  # s for the whole pick-and-place
    control_period: float = 0.05  # s, 20 Hz
    workspace: Workspace | None = None  # refuse objects/regions outside it
    # rad joint 7 keeps from its limits when the grasp yaw is chosen (pam.robot.wrist)
    wrist_margin: float = WRIST_MARGIN

    def __post_init__(self) -> None:
        for name in ("speed", "turn_speed", "timeout", "control_period", "settle_tolerance"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.ramp_time < 0 or self.blend < 0:
            raise ValueError("ramp_time and blend must not be negative")
        if not 0 < self.slow_from < self.slow_at or not 0 < self.slowest <= 1:
            raise ValueError(
                "the speed override needs 0 < slow_from < slow_at and 0 < slowest <= 1, got "
                f"{self.slow_from}, {self.slow_at}, {self.slowest}"
            )


class _Path:
    """A polyline of TCP positions, sampled densely, with the hand turning from ``start`` to
    ``end`` rotation as the path goes (``turn``: the fraction of the turn done at each
    point); :meth:`pose` at a fraction of its length."""

    def __init__(self, points: np.ndarray, turn: np.ndarray, start: Pose, end: Pose) -> None:
        self.points, self.turn = points, turn
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        self.arc = np.concatenate([[0.0], np.cumsum(steps)])
        self.length = float(self.arc[-1])
        self._r0, self._rel = start.rotation, pin.log3(start.rotation.T @ end.rotation)
        self.angle = float(np.linalg.norm(self._rel))
        # The steepest turn per metre, for the turn-rate bound of the timing.
        dturn = np.abs(np.diff(turn))
        self.turn_per_m = float(np.max(dturn / np.maximum(steps, 1e-9))) if len(steps) else 0.0

    @classmethod
    def through(cls, poses: list[Pose], turn: list[float], blend: float) -> _Path:
        """Straight lines through the positions of ``poses``, each corner rounded by a
        quadratic curve from ``blend`` m before it to ``blend`` m after it (less where a side
        is short); ``turn`` gives the turn fraction at each pose."""
        pts = [p.position for p in poses]
        out_p, out_t = [pts[0]], [turn[0]]
        for i in range(1, len(pts) - 1):
            a, c, b = pts[i - 1], pts[i], pts[i + 1]
            la, lb = np.linalg.norm(c - a), np.linalg.norm(b - c)
            d = min(blend, 0.4 * la, 0.4 * lb)
            if d < 1e-4:
                out_p.append(c)
                out_t.append(turn[i])
                continue
            p0, p2 = c + (a - c) * d / la, c + (b - c) * d / lb
            t0 = turn[i] + (turn[i - 1] - turn[i]) * d / la
            t2 = turn[i] + (turn[i + 1] - turn[i]) * d / lb
            for u in np.linspace(0.0, 1.0, 9):
                out_p.append((1 - u) ** 2 * p0 + 2 * u * (1 - u) * c + u**2 * p2)
                out_t.append(t0 + (t2 - t0) * u)
        out_p.append(pts[-1])
        out_t.append(turn[-1])
        return cls(np.array(out_p), np.array(out_t), poses[0], poses[-1])

    def pose(self, sigma: float) -> Pose:
        s = min(max(sigma, 0.0), 1.0) * self.length
        position = np.array([np.interp(s, self.arc, self.points[:, k]) for k in range(3)])
        turn = float(np.interp(s, self.arc, self.turn)) if self.length > 0 else sigma
        return Pose.from_matrix(position, self._r0 @ pin.exp3(turn * self._rel))


@dataclass
class _Segment:
    name: str
    start: Pose
    end: Pose
    width: float  # gripper command during the segment
    duration: float  # planned motion time at full speed; holds (grip changes) have no path
    settle: bool = True  # wait until the TCP reaches ``end``
    path: _Path | None = None
    cruise: float = 0.0  # s: ``duration`` less one ramp (see :func:`_progress`)
    clock: float = 0.0  # s of the segment's motion done (slower than time under the override)

    def pose(self, clock: float) -> Pose:
        if self.path is None:
            return self.start
        return self.path.pose(_progress(clock, self.cruise, self.duration - self.cruise))


def _progress(t: float, cruise: float, ramp: float) -> float:
    """The fraction of a path done at ``t`` s: speeding up smoothly for ``ramp`` s (the speed
    follows a minimum-jerk step), cruising, slowing down for ``ramp`` s, arriving at
    ``cruise + ramp`` s; ``ramp`` <= ``cruise``."""
    total = cruise + ramp
    if t <= 0.0:
        return 0.0
    if t >= total:
        return 1.0
    if t > cruise:
        return 1.0 - _progress(total - t, cruise, ramp)
    if t < ramp:
        u = t / ramp
        return ramp * u**4 * (2.5 - 3.0 * u + u * u) / cruise  # the integral of the step
    return (t - ramp / 2) / cruise


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


@dataclass
class PickPlaceSkill:
    """Pick-and-place as a :class:`pam.robot.policy.Policy` (call at 20 Hz).

    ``phase`` names the current segment ("approach", "descend", "close", "lift", "carry",
    "lower", "release", "retreat"), then "done" or "failed"; ``outcome`` is set at the end.
    """

    task: PickPlaceTask
    config: SkillConfig = field(default_factory=SkillConfig)
    outcome: Outcome | None = field(default=None, init=False)
    phase: str = field(default="idle", init=False)

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the plan; the next :meth:`act` plans from that observation."""
        self.outcome = None
        self._segments: list[_Segment] = []
        self._index = 0
        self._t_start: float | None = None
        self._last: Action | None = None
        self._grasp_offset = np.zeros(3)
        self._speed = 1.0  # the speed override's factor
        self._t_last = 0.0
        self.phase = "idle"

    # --- Policy ---------------------------------------------------------------------------
    def act(self, observation: Observation) -> Action:
        """The next OSC target; sets :attr:`outcome` when done or failed (then holds still)."""
        t = observation["time"]
        tcp = Pose.from_vector(observation["ee_pose"])
        if self._t_start is None:
            self._t_start = self._t_last = t
            self._last = Action(tcp, observation["gripper_width"])
            if (why := self._plan(observation, tcp)) is not None:
                return self._finish(False, why, t)
        assert self._last is not None
        if self.outcome is not None:
            return self._last
        if t - self._t_start > self.config.timeout:
            return self._finish(False, f"timeout in phase {self.phase}", t)
        if (why := self._check_grasp(observation, tcp)) is not None:
            return self._finish(False, why, t)
        seg = self._segments[self._index]
        dt, self._t_last = t - self._t_last, t
        if seg.path is not None:
            self._override(observation["dq"], dt)
        rate = self._rate(seg, observation)
        seg.clock += rate * dt
        if seg.clock >= seg.duration:
            reached = np.linalg.norm(tcp.position - seg.end.position) < self.config.settle_tolerance
            if not seg.settle or reached:
                if (why := self._on_segment_done(seg, observation)) is not None:
                    return self._finish(False, why, t)
                self._index += 1
                if self._index == len(self._segments):
                    return self._finish_placed(observation, t)
                seg = self._segments[self._index]
                rate = self._rate(seg, observation)
            elif seg.clock > seg.duration + self.config.settle_timeout:
                return self._finish(False, f"timeout: TCP did not reach the {seg.name} pose", t)
        self.phase = seg.name
        self._last = Action(seg.pose(seg.clock + rate * self.config.control_period), seg.width)
        return self._last

    def _rate(self, seg: _Segment, obs: Observation) -> float:
        """How fast ``seg``'s clock runs: holds (grip changes) in real time, motions at the
        speed override's factor, and not at all while a descent or a lowering waits for a
        hand of the person to leave (the hand stops where it is)."""
        if seg.path is None:
            return 1.0
        if seg.name in _DOWN and self._person_near(obs, seg.end):
            return 0.0
        return self._speed

    def _person_near(self, obs: Observation, end: Pose) -> bool:
        """A hand of the person near (:attr:`SkillConfig.person_clearance`) where the
        segment ending at ``end`` goes down. The skill's timeout still runs meanwhile."""
        for hand in obs.get("person_hands", ()):
            if np.linalg.norm(hand[:2] - end.position[:2]) < self.config.person_clearance:
                return True
        return False

    def _override(self, dq: np.ndarray, dt: float) -> None:
        """Update the speed factor for this tick from how near the fastest joint is to its
        limit: it falls within 0.15 s and recovers over one ramp time."""
        cfg = self.config
        ratio = float(np.max(np.abs(dq) / desc.DQ_LIMIT))
        band = (ratio - cfg.slow_from) / (cfg.slow_at - cfg.slow_from)
        wanted = float(np.clip(1.0 - band * (1.0 - cfg.slowest), cfg.slowest, 1.0))
        up, down = dt / max(cfg.ramp_time, 0.05), dt / 0.15
        self._speed = float(np.clip(wanted, self._speed - down, self._speed + up))

    # --- planning -------------------------------------------------------------------------
    def _plan(self, obs: Observation, tcp: Pose) -> str | None:
        cfg, task = self.config, self.task
        if task.object_name not in obs["objects"]:
            return f"unknown object {task.object_name!r}"
        obj = obs["objects"][task.object_name]
        if task.held:
            return self._plan_held(obs, tcp)
        hx, hy, hz = task.half_extents
        # Close across the narrower horizontal side of the box.
        across = 2 * min(hx, hy)
        if across > desc.GRIPPER_MAX_WIDTH - 0.01:
            return f"object {across * 100:.1f} cm wide, the gripper opens to 8 cm"
        # Fingers close along the hand's y axis, at yaw + pi/2: align it with the narrow side.
        obj_yaw = _yaw(obj[3:7])
        yaw = obj_yaw - np.pi / 2 if hx <= hy else obj_yaw
        # Grasps are symmetric under a half turn: take the one that keeps joint 7 inside its
        # range, the nearest the hand's yaw if both do, whatever the arm did before
        # (pam.robot.wrist). A square footprint also allows the quarter turns, taken only
        # when neither keeps the margin (they turn the hand's long side towards whatever
        # the scene placed the object beside).
        region = task.region
        points = [obj[:3], np.array(region.centre)]
        chosen, margin = choose_yaw(
            [yaw, yaw + np.pi], obs["q"], tcp.position, tcp.rotation, points, cfg.wrist_margin
        )
        if margin < cfg.wrist_margin and abs(hx - hy) < 1e-3:
            quarter = [yaw + k * np.pi / 2 for k in range(4)]
            chosen, _ = choose_yaw(
                quarter, obs["q"], tcp.position, tcp.rotation, points, cfg.wrist_margin
            )
        yaw = chosen
        surface = obj[2] - hz
        grasp_z = max(obj[2], surface + 0.015)  # keep the fingertips off the table
        grasp = top_down(np.array([obj[0], obj[1], grasp_z]), yaw)
        above = top_down(grasp.position + [0, 0, cfg.approach_height], yaw)
        carry_z = max(grasp_z, region.centre[2] + hz) + cfg.lift_height
        lift = top_down(np.array([obj[0], obj[1], carry_z]), yaw)
        place_z = region.centre[2] + hz + cfg.place_clearance + (grasp_z - obj[2])
        place = top_down(np.array([region.centre[0], region.centre[1], place_z]), yaw)
        over = top_down(np.array([region.centre[0], region.centre[1], carry_z]), yaw)
        retreat = top_down(place.position + [0, 0, cfg.approach_height], yaw)
        if (why := self._out_of_reach(grasp=grasp, lift=lift, place=place, carry=over)) is not None:
            return why
        opened, closed = desc.GRIPPER_MAX_WIDTH, 0.0
        # The hand travels at the carry height, whatever it did before: from low (where the
        # last task left it) it rises first, clear of the objects standing on the way; lines
        # from one side of the base to the other go round its front (pam.robot.route).
        base = BaseFrame.from_observation(obs["q"], tcp.position, tcp.rotation)
        high = top_down(np.array([obj[0], obj[1], max(above.position[2], carry_z)]), yaw)
        self._segments = [
            self._route("approach", tcp, high, opened, base, z=carry_z),
            self._move("descend", high, grasp, opened),
            self._hold("close", grasp, closed, cfg.close_time),
            self._move("lift", grasp, lift, closed),
            *self._carried(lift, over, place, retreat, base),
        ]
        return None

    def _plan_held(self, obs: Observation, tcp: Pose) -> str | None:
        """Carry what the hand holds: rise to the carry height (the height it holds the
        object at, if higher), carry, lower, release, retreat, keeping the hand's rotation;
        the grasp is checked from the first observation on."""
        cfg, task = self.config, self.task
        obj = obs["objects"][task.object_name][:3]
        self._grasp_offset = obj - tcp.position
        away = float(np.linalg.norm(self._grasp_offset))
        if away > HELD_REACH or obs["gripper_width"] < cfg.min_grasp_width:
            return f"the {task.object_name} is not in the hand ({away * 100:.1f} cm from the TCP)"
        region, hz = task.region, task.half_extents[2]
        carry_z = max(tcp.position[2], region.centre[2] + hz + cfg.lift_height)
        place_z = region.centre[2] + hz + cfg.place_clearance - self._grasp_offset[2]

        def at(x: float, y: float, z: float) -> Pose:
            return Pose(np.array([x, y, z]), tcp.quat)

        lift = at(*tcp.position[:2], carry_z)
        over = at(region.centre[0], region.centre[1], carry_z)
        place = at(region.centre[0], region.centre[1], place_z)
        retreat = at(region.centre[0], region.centre[1], place_z + cfg.approach_height)
        if (why := self._out_of_reach(lift=lift, place=place, carry=over)) is not None:
            return why
        base = BaseFrame.from_observation(obs["q"], tcp.position, tcp.rotation)
        self._segments = [
            self._move("lift", tcp, lift, 0.0),
            *self._carried(lift, over, place, retreat, base),
        ]
        return None

    def _out_of_reach(self, **poses: Pose) -> str | None:
        """Why one of the plan's poses is outside the workspace, or None."""
        if self.config.workspace is not None:
            for name, pose in poses.items():
                if (why := self.config.workspace.violation(pose.position)) is not None:
                    return f"workspace: the {name} pose is out of reach ({why})"
        return None

    def _carried(
        self, lift: Pose, over: Pose, place: Pose, retreat: Pose, base: BaseFrame
    ) -> list[_Segment]:
        """From the lifted grasp: carry, lower, open, retreat."""
        opened, closed = desc.GRIPPER_MAX_WIDTH, 0.0
        return [
            self._route("carry", lift, over, closed, base),
            self._move("lower", over, place, closed),
            self._hold("release", place, opened, self.config.open_time),
            self._move("retreat", place, retreat, opened),
        ]

    def _move(self, name: str, start: Pose, end: Pose, width: float) -> _Segment:
        """A straight segment from ``start`` to ``end``."""
        return self._along(name, [start, end], [0.0, 1.0], width)

    def _along(self, name: str, poses: list[Pose], turn: list[float], width: float) -> _Segment:
        """One segment through ``poses`` (the hand turning as ``turn`` says, from the first
        pose's rotation to the last's), corners rounded, timed so that neither the TCP's
        speed nor the hand's turn rate passes its cruise value."""
        cfg = self.config
        path = _Path.through(poses, turn, cfg.blend)
        cruise = max(
            path.length / cfg.speed,
            path.angle * path.turn_per_m * path.length / cfg.turn_speed,
            0.15,
        )
        ramp = min(cfg.ramp_time, cruise)
        return _Segment(name, poses[0], poses[-1], width, cruise + ramp, path=path, cruise=cruise)

    def _route(
        self, name: str, tcp: Pose, end: Pose, width: float, base: BaseFrame, z: float | None = None
    ) -> _Segment:
        """``tcp`` -> ``end`` in one motion: first straight up to height ``z`` (m) when the TCP
        is lower (clear of the objects standing on the way, the hand not turning), then
        through the via points of :func:`pam.robot.route.via_points`, the hand turning evenly
        along the way; settled at the end only."""
        poses, turn = [tcp], [0.0]
        if z is not None and tcp.position[2] < z - 0.01:
            poses.append(Pose(np.array([*tcp.position[:2], z]), tcp.quat))
            turn.append(0.0)
        start = poses[-1]
        via = via_points(base, start.position, end.position)
        points = [start.position, *via, end.position]
        lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        done = np.cumsum(lengths) / max(float(lengths.sum()), 1e-9)
        poses += [Pose(p, start.quat) for p in via] + [end]
        turn += [float(f) for f in done]
        return self._along(name, poses, turn, width)

    def _hold(self, name: str, pose: Pose, width: float, duration: float) -> _Segment:
        return _Segment(name, pose, pose, width, duration, settle=False)

    # --- checks ---------------------------------------------------------------------------
    def _held(self) -> bool:
        return self._segments[self._index].name in ("lift", "carry", "lower")

    def _check_grasp(self, obs: Observation, tcp: Pose) -> str | None:
        if not self._segments or not self._held():
            return None
        obj = obs["objects"][self.task.object_name][:3]
        drift = np.linalg.norm(obj - tcp.position - self._grasp_offset)
        if drift > self.config.slip_distance:
            return f"grasp slipped: the object is {drift * 100:.1f} cm from where it was held"
        if obs["gripper_width"] < self.config.min_grasp_width:
            return "grasp slipped: the fingers closed on nothing"
        return None

    def _on_segment_done(self, seg: _Segment, obs: Observation) -> str | None:
        if seg.name != "close":
            return None
        width = obs["gripper_width"]
        if width < self.config.min_grasp_width:
            return f"grasp missed: the fingers closed to {width * 1000:.1f} mm"
        tcp = Pose.from_vector(obs["ee_pose"])
        self._grasp_offset = obs["objects"][self.task.object_name][:3] - tcp.position
        return None

    def _finish_placed(self, obs: Observation, t: float) -> Action:
        obj = obs["objects"][self.task.object_name][:3]
        if not self.task.region.contains(obj):
            c = self.task.region.centre
            return self._finish(
                False,
                f"placed outside the region: object at ({obj[0]:.3f}, {obj[1]:.3f}, {obj[2]:.3f}),"
                f" region centre ({c[0]:.3f}, {c[1]:.3f})",
                t,
            )
        return self._finish(True, "", t)

    def _finish(self, success: bool, reason: str, t: float) -> Action:
        assert self._last is not None and self._t_start is not None
        self.outcome = Outcome(success, reason, t - self._t_start)
        self.phase = "done" if success else "failed"
        return self._last


@dataclass
class WithdrawSkill(PickPlaceSkill):
    """Back to the home pose with the gripper open: what the arm does after a task it gave
    up (the person took the object, a cancel, a failed grasp) while it holds nothing.

    A task left unfinished can leave the arm anywhere and, the FR3 being redundant, in an
    unusual elbow posture; the next task planned from there can reach its object with the
    forearm in the way (measured: a descent blocked by link 5 on the laptop, and joint-2
    torque reflexes after each recovery). From the home pose the OSC's nullspace returns
    the elbow to the home posture. The hand rises to the home height first, then goes
    round the base's front (:func:`pam.robot.route.via_points`), in one motion named
    "home". ``task`` is unused (the withdraw serves no object)."""

    task: PickPlaceTask | None = None  # type: ignore[assignment]

    def _plan(self, obs: Observation, tcp: Pose) -> str | None:
        base = BaseFrame.from_observation(obs["q"], tcp.position, tcp.rotation)
        home = Pose.from_matrix(*base.tcp_at(desc.Q_HOME))
        opened = desc.GRIPPER_MAX_WIDTH
        self._segments = [self._route("home", tcp, home, opened, base, z=float(home.position[2]))]
        return None

    def _check_grasp(self, obs: Observation, tcp: Pose) -> str | None:
        return None

    def _finish_placed(self, obs: Observation, t: float) -> Action:
        return self._finish(True, "", t)

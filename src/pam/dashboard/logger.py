"""``DashboardLogger``: one method per bus message, each logging rerun entities once per change.

Timelines: ``run`` (cumulative simulated seconds, the days end to end: :class:`RunClock`,
the default), ``day`` (sequence) and ``sim`` (seconds of the day). Entity paths (the
blueprint lays them out):

* ``camera/left_back``, ``camera/right_back``, ``camera/wrist``: one video stream per view
  (the 1 fps ``back_pair`` feed split in two; raw views as they come, at most 1 fps)
* ``memory/graph`` (labelled transitions, current state and fired rule highlighted),
  ``memory/text`` (the current state's block first), ``memory/version`` (TextLog, stamped
  when the version reached the dashboard: the end of the day the reflector read),
  ``memory/phase`` (StateChange: the phase the predictor believes the person is in)
* ``decisions`` (TextLog when the decision changes), ``decisions/task`` (StateChange, one
  colour per task), ``tasks/dispatched`` and ``tasks/outcomes`` (TextLog; a veto once)
* ``scene/events`` (TextLog), ``scene/person`` (TextDocument) and ``scene/person_state``
  (StateChange of posture and activity)
* ``world/...``: the desk, objects, the person and the arm (:mod:`pam.dashboard.scene3d`)
* ``arm/joints/{q,dq,tau}``, ``arm/gripper_width``, ``arm/estop`` (Scalars, when they
  change), ``arm/status`` (StateChange: ok / e-stop / fault)
* ``metrics/{precision,recall,f1,first_fire_s}``: Scalars at each day's end, when the
  day folder robot_sim wrote has its ``truth/``
* ``run/days`` (TextLog of day starts and ends), ``dashboard`` (the dashboard's warnings)

Call every method from one thread.
"""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path

import numpy as np
import rerun as rr

from pam.dashboard import scene3d
from pam.dashboard.graph import graph_archetypes
from pam.dashboard.timeline import RunClock
from pam.dashboard.video import CameraViews, decode_jpeg, split_pair, video_available
from pam.memory.model import FsmMemory
from pam.memory.render import render
from pam.memory.store import MemoryVersion
from pam.v1 import common_pb2, decision_pb2, perception_pb2, robot_pb2

_ROBOT_KINDS = {"robot_pick", "robot_place", "robot_refused"}
_PLACE = {v.number: v.name.removeprefix("OBJECT_PLACE_").lower() for v in perception_pb2.ObjectPlace.DESCRIPTOR.values}  # fmt: skip
# Tolerances below which a value counts as unchanged (and is not logged again).
POS_TOL = 0.003  # m
Q_TOL = 1e-3  # rad
TAU_TOL = 0.5  # N m
WIDTH_TOL = 0.0005  # m
TRAIL_STEP = 0.01  # m between trail points
TRAIL_EVERY_S = 1.0  # simulated seconds between two logs of the trail while the arm moves


def current_first(memory: FsmMemory, text: str, current: str | None) -> str:
    """``text`` (the rendered memory) with the current state's block copied to the top, so
    the panel opens where the person is."""
    if current is None:
        return text
    marker = f"### State `{current}`"
    start = text.find(marker)
    if start < 0:
        return text
    end = text.find("\n### State", start + len(marker))
    block = text[start : end if end >= 0 else len(text)].strip()
    return f"## Now\n{block}\n\n---\n\n{text}"


class DashboardLogger:
    """Logs bus messages into ``rec``; ``counts`` says how many of each it received.

    ``routine`` (a shipped name or a path) gives the objects their shapes and colours and the
    tasks their names; ``codec`` is ``"av1"``, ``"h264"`` or ``"jpeg"`` for the camera views;
    ``frame_period_s`` is the least simulated time between two logged frames of a view.
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        *,
        routine: str | Path | None = None,
        codec: str | None = None,
        frame_period_s: float = 0.999,
        trail: int = 150,
    ) -> None:
        self.rec = rec
        self.clock = RunClock()
        self.views = CameraViews(rec, codec or ("av1" if video_available() else "jpeg"))
        self.arm_view = scene3d.ArmView(rec)
        self.frame_period_s = frame_period_s
        self.memory: MemoryVersion | None = None
        self.fsm_state: str | None = None
        self.fired: str | None = None
        self.counts: dict[str, int] = {}
        self.decisions: dict[int, dict[int, decision_pb2.Decision]] = {}
        self.scores: dict[int, dict] = {}
        self._day = 0
        self._last: dict[str, object] = {"arm/fault": ""}  # the last value logged, per entity
        self._run = 0.0
        self._frame_t: dict[str, tuple[int, float]] = {}
        self._raw_views: set[str] = set()
        self._trail: deque[tuple[float, float, float]] = deque(maxlen=trail)
        self._trail_t = -math.inf
        self.objects: dict = {}
        self.tasks: list[str] = []
        if routine is not None:
            from pam.sim.routine import load_routine

            r = load_routine(routine)
            self.objects = {o.name: o for o in r.objects}
            self.tasks = [t.action for t in r.catalog.tasks]
        scene3d.log_static_desk(rec)
        self._log_styles()

    # -- time ------------------------------------------------------------------------

    def _at(self, t: common_pb2.SimTime, kind: str | None) -> float:
        if kind is not None:
            self.counts[kind] = self.counts.get(kind, 0) + 1
        run = self.clock.run_s(t)
        if t.day > self._day:
            self._new_day(t.day, run)
        self._set(run, t.day, t.t_s)
        return run

    def _set(self, run: float, day: int, t_s: float) -> None:
        self._run = run
        self.rec.set_time("run", duration=run)
        self.rec.set_time("day", sequence=day)
        self.rec.set_time("sim", duration=t_s)

    def _at_now(self) -> None:
        """The latest time seen (for what comes from outside the bus: memory, warnings)."""
        day = self.clock.day
        self._set(self.clock.now, day, self.clock.end.get(day, 0.0))

    def _new_day(self, day: int, run: float) -> None:
        self._day = day
        self._set(self.clock.start[day], day, 0.0)
        self.rec.log("run/days", rr.TextLog(f"day {day} starts (run {run:.0f} s)"))
        self._trail.clear()
        self._trail_t = -math.inf
        self.rec.log("world/arm/trail", rr.Clear(recursive=False))

    def _changed(self, key: str, value: object) -> bool:
        if self._last.get(key, object()) == value:
            return False
        self._last[key] = value
        return True

    def _log_styles(self) -> None:
        """Static series names and state colours, so the plots read without a legend hunt."""
        rec = self.rec
        for path, names in {
            "arm/joints/q": [f"q{i}" for i in range(1, 8)],
            "arm/joints/dq": [f"dq{i}" for i in range(1, 8)],
            "arm/joints/tau": [f"tau{i}" for i in range(1, 8)],
        }.items():
            rec.log(path, rr.SeriesLines(names=names), static=True)
        for name in ("precision", "recall", "f1", "first_fire_s"):
            rec.log(
                f"metrics/{name}",
                rr.SeriesLines(names=[name]),
                rr.SeriesPoints(names=[name], marker_sizes=[4.0]),
                static=True,
            )
        rec.log("arm/gripper_width", rr.SeriesLines(names=["gripper width (m)"]), static=True)
        rec.log("arm/estop", rr.SeriesLines(names=["e-stop"]), static=True)
        labels = ["NO_ACT"] + [f"T{i + 1}" for i in range(len(self.tasks))]
        palette = [(120, 120, 120)] + [_task_color(i) for i in range(len(self.tasks))]
        rec.log(
            "decisions/task",
            rr.StateConfiguration(values=labels, labels=labels, colors=palette),
            static=True,
        )
        rec.log(
            "arm/status",
            rr.StateConfiguration(
                values=["ok", "e-stop", "fault"],
                colors=[(60, 160, 90), (220, 50, 50), (230, 150, 40)],
            ),
            static=True,
        )

    # -- bus messages --------------------------------------------------------------------

    def frame(self, frame: perception_pb2.Frame) -> None:
        """A camera frame: the ``back_pair`` feed is split in its two views."""
        t = frame.time
        views = ["left_back", "right_back"] if frame.view == "back_pair" else [frame.view]
        views = [v for v in views if frame.view != "back_pair" or v not in self._raw_views]
        if frame.view != "back_pair":
            self._raw_views.add(frame.view)
        due = [v for v in views if self._due(v, t)]
        if not due:
            return
        rgb = self._rgb(frame)
        if rgb is None:
            self.note(f"frame of view {frame.view!r} does not decode")
            return
        run = self._at(t, "frame")
        images = dict(zip(["left_back", "right_back"], split_pair(rgb), strict=True)) if frame.view == "back_pair" else {frame.view: rgb}  # fmt: skip
        for view in due:
            self.views.log(view, images[view], t.day, lambda: self._set(run, t.day, t.t_s))

    def _due(self, view: str, t: common_pb2.SimTime) -> bool:
        last = self._frame_t.get(view)
        if last is not None and last[0] == t.day and t.t_s - last[1] < self.frame_period_s:
            return False
        self._frame_t[view] = (t.day, t.t_s)
        return True

    @staticmethod
    def _rgb(frame: perception_pb2.Frame) -> np.ndarray | None:
        if frame.encoding == perception_pb2.IMAGE_ENCODING_RGB8:
            n = frame.width * frame.height * 3
            if len(frame.data) != n:
                return None
            return np.frombuffer(frame.data, np.uint8).reshape(frame.height, frame.width, 3)
        return decode_jpeg(frame.data)

    def scene_event(self, event: perception_pb2.SceneEvent) -> None:
        self._at(event.time, "event")
        objects = ", ".join(event.objects)
        text = f"{event.caption} ({event.kind}{': ' + objects if objects else ''})"
        self.rec.log("scene/events", rr.TextLog(text, level=rr.TextLogLevel.INFO))
        if event.kind in _ROBOT_KINDS:
            level = rr.TextLogLevel.WARN if event.kind == "robot_refused" else rr.TextLogLevel.INFO
            self.rec.log(
                "tasks/outcomes", rr.TextLog(f"{event.kind}: {event.caption}", level=level)
            )

    def decision(self, d: decision_pb2.Decision) -> None:
        self._at(d.time, "decision")
        self.decisions.setdefault(d.time.day, {})[round(d.time.t_s)] = d
        task = "NO_ACT" if d.task_index < 0 else f"T{d.task_index + 1} {d.action}"
        key = (d.task_index, d.fsm_state, d.veto, d.error, d.dispatched, d.memory_version)
        if self._changed("decisions", key):
            lines = [task, f"observation: {d.observation}", f"reasoning: {d.reasoning}"]
            for label, value in (("state", d.fsm_state), ("veto", d.veto), ("error", d.error), ("memory", d.memory_version)):  # fmt: skip
                if value:
                    lines.append(f"{label}: {value}")
            level = rr.TextLogLevel.ERROR if d.error else rr.TextLogLevel.INFO
            self.rec.log("decisions", rr.TextLog("\n".join(lines), level=level))
        label = "NO_ACT" if d.task_index < 0 else f"T{d.task_index + 1}"
        if self._changed("decisions/task", label):
            self.rec.log("decisions/task", rr.StateChange(state=label))
        if d.dispatched:
            self.rec.log("tasks/dispatched", rr.TextLog(f"dispatched {task}"))
        veto = (d.task_index, d.veto) if d.task_index >= 0 and d.veto else None
        if self._changed("tasks/veto", veto) and veto is not None:
            self.rec.log(
                "tasks/dispatched",
                rr.TextLog(f"vetoed {task}: {d.veto}", level=rr.TextLogLevel.WARN),
            )
        state = d.fsm_state or self.fsm_state
        fired = self.fired if state == self.fsm_state else None  # a new phase: none yet
        if d.dispatched and d.task_index >= 0:
            fired = d.action
        if state != self.fsm_state and state:
            self.rec.log("memory/phase", rr.StateChange(state=state))
        if (state, fired) != (self.fsm_state, self.fired):
            self.fsm_state, self.fired = state, fired
            self._log_memory()

    def arm(self, state: robot_pb2.RobotState) -> None:
        self._at(state.time, "arm")
        p, o = state.ee_pose.position, state.ee_pose.orientation
        xyz = (p.x, p.y, p.z)
        quat = (o.x, o.y, o.z, o.w) if (o.w or o.x or o.y or o.z) else (0.0, 0.0, 0.0, 1.0)
        status = "fault" if state.fault else "e-stop" if state.estop else "ok"
        last = self._last
        q = list(state.q)
        if len(q) >= 7 and scene3d.moved(last.get("q"), q, Q_TOL):
            last["q"] = q
            self.arm_view.links(q, state.gripper_width / 2)
            self.rec.log("arm/joints/q", rr.Scalars(q[:7]))
        for name, values, tol in (("dq", list(state.dq), Q_TOL), ("tau", list(state.tau), TAU_TOL)):
            if len(values) >= 7 and scene3d.moved(last.get(name), values, tol):
                last[name] = values
                self.rec.log(f"arm/joints/{name}", rr.Scalars(values[:7]))
        ee = (*xyz, *quat, state.gripper_width)
        alarm = status != "ok"
        if scene3d.moved(last.get("ee"), ee, POS_TOL) or last.get("ee_alarm") != alarm:
            last["ee"], last["ee_alarm"] = ee, alarm
            self.arm_view.ee(xyz, quat, state.gripper_width, alarm, fingers="q" not in last)
        self._step("arm/gripper_width", state.gripper_width, WIDTH_TOL)
        self._step("arm/estop", 1.0 if state.estop else 0.0, 0.5)
        if self._changed("arm/status", status):
            self.rec.log("arm/status", rr.StateChange(state=status))
        if self._changed("arm/fault", state.fault):
            text = f"fault: {state.fault}" if state.fault else "fault cleared"
            self.rec.log("arm/fault", rr.TextLog(text, level=rr.TextLogLevel.WARN))
        self._trail_point(xyz, state.time.t_s)

    def _step(self, path: str, value: float, tol: float) -> None:
        """A scalar logged when it changes; its old value again just before the change, so
        the plot shows steps, not ramps."""
        last = self._last.get(path)
        if last is not None and abs(value - last) <= tol:  # type: ignore[operator]
            return
        self._last[path] = value
        if last is not None:
            run = self._run
            self.rec.set_time("run", duration=run - 1e-3)
            self.rec.log(path, rr.Scalars([last]))
            self.rec.set_time("run", duration=run)
        self.rec.log(path, rr.Scalars([value]))

    def _trail_point(self, xyz: tuple[float, float, float], t_s: float) -> None:
        if self._trail and math.dist(self._trail[-1], xyz) < TRAIL_STEP:
            return
        self._trail.append(xyz)
        if len(self._trail) > 1 and t_s - self._trail_t >= TRAIL_EVERY_S:
            self._trail_t = t_s
            self.rec.log(
                "world/arm/trail",
                rr.LineStrips3D([list(self._trail)], radii=0.003, colors=[(60, 160, 220)]),
            )

    def scene_state(self, state: perception_pb2.SceneState) -> None:
        self._at(state.time, "state")
        for o in state.objects:
            path = f"world/objects/{o.name}"
            if o.place == perception_pb2.OBJECT_PLACE_GONE:
                if self._changed(path, None):
                    self.rec.log(path, rr.Clear(recursive=False))
                continue
            p, r = o.pose.position, o.pose.orientation
            quat = (r.x, r.y, r.z, r.w) if (r.w or r.x or r.y or r.z) else (0.0, 0.0, 0.0, 1.0)
            pose = (p.x, p.y, p.z, *quat)
            if scene3d.moved(self._last.get(path), pose, POS_TOL):  # type: ignore[arg-type]
                self._last[path] = pose
                self.rec.log(
                    path, scene3d.object_archetype(self.objects.get(o.name), o.name, pose[:3], quat)
                )
        p = state.person
        person = (p.posture, p.activity, tuple(p.holding))
        if self._changed("scene/person", person):
            places = ", ".join(
                f"{o.name}: {_PLACE.get(o.place, '?')}" for o in state.objects if o.name
            )
            self.rec.log(
                "scene/person",
                rr.TextDocument(
                    f"**{p.posture or 'unknown'}**, {p.activity or 'idle'}; holding: "
                    f"{', '.join(p.holding) or 'nothing'}\n\nobjects: {places}",
                    media_type=rr.MediaType.MARKDOWN,
                ),
            )
            self.rec.log(
                "scene/person_state", rr.StateChange(state=[p.posture or "?", p.activity or "idle"])
            )
            strips = scene3d.person_strips(p.posture, p.activity)
            if strips:
                self.rec.log(
                    "world/person", rr.LineStrips3D(strips, radii=0.04, colors=[scene3d.PERSON])
                )
            else:
                self.rec.log("world/person", rr.Clear(recursive=False))

    def day_end(self, end: decision_pb2.DayEnd) -> None:
        """The day is over: its end on the timeline, and its score when robot_sim's day folder
        (with ``truth/``) is at ``end.recording_dir``."""
        self.counts["day_end"] = self.counts.get("day_end", 0) + 1
        run = self.clock.day_ended(end.time)
        self._set(run, end.time.day, end.time.t_s)
        self.rec.log("run/days", rr.TextLog(f"day {end.time.day} ends at {end.time.t_s:.0f} s"))
        folder = Path(end.recording_dir) if end.recording_dir else None
        if folder is None or not (folder / "truth").is_dir():
            return
        from pam.eval.day_score import score_day

        try:
            row = score_day(folder, self.decisions.get(end.time.day, {}))
        except (OSError, ValueError, KeyError) as exc:
            self.note(f"day {end.time.day}: cannot score {folder}: {exc}")
            return
        self.scores[end.time.day] = row
        for name in ("precision", "recall", "f1"):
            self.rec.log(f"metrics/{name}", rr.Scalars([row[name]]))
        if row["first_fire_delay_s"] is not None:
            self.rec.log("metrics/first_fire_s", rr.Scalars([row["first_fire_delay_s"]]))
        self.rec.log(
            "run/days",
            rr.TextLog(
                f"day {end.time.day}: P {row['precision']:.2f} R {row['recall']:.2f} "
                f"F1 {row['f1']:.2f}, {row['dispatched']} dispatched"
            ),
        )

    def memory_version(self, version: MemoryVersion, t: common_pb2.SimTime | None = None) -> None:
        """A version of the memory, stamped at ``t`` or else the latest time seen (a new
        version arrives after the day the reflector read has ended: that day's end)."""
        self.memory = version
        self.counts["memory"] = self.counts.get("memory", 0) + 1
        if t is not None:
            self._at(t, None)
        else:
            self._at_now()
        info = version.info
        self.rec.log(
            "memory/version",
            rr.TextLog(
                f"{version.key.user}/{version.key.name}@{version.version} by {info.author}: {info.reason}"
            ),
        )
        self._log_memory()

    def _log_memory(self) -> None:
        if self.memory is None:
            return
        memory = self.memory.memory
        fsm = isinstance(memory, FsmMemory)
        text = render(memory, current_state=self.fsm_state if fsm else None)
        if fsm:
            text = current_first(memory, text, self.fsm_state)
        self.rec.log("memory/text", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN))
        if fsm:
            nodes, edges = graph_archetypes(memory, self.fsm_state, self.fired)
            self.rec.log("memory/graph", nodes, edges)

    def note(self, text: str) -> None:
        """A dashboard-side problem (the memory service unreachable, ...)."""
        self._at_now()
        self.rec.log("dashboard", rr.TextLog(text, level=rr.TextLogLevel.WARN))


def _task_color(i: int) -> tuple[int, int, int]:
    """A distinct colour per task index (golden-angle hues)."""
    import colorsys

    r, g, b = colorsys.hsv_to_rgb((i * 0.618034) % 1.0, 0.65, 0.9)
    return (round(255 * r), round(255 * g), round(255 * b))

"""``DashboardLogger``: one method per bus message, each logging rerun entities.

Entity paths (the blueprint lays them out):

* ``camera/feed`` (and ``camera/<view>``): EncodedImage JPEGs
* ``memory/graph``: GraphNodes + GraphEdges (FSM memories), ``memory/text``: the memory as
  the predictor's prompt sees it (TextDocument), ``memory/version``: TextLog per version
* ``decisions``: TextLog per decision (observation, reasoning, task, veto, error),
  ``decisions/task_index``: Scalars (-1 = NO_ACT)
* ``tasks/dispatched`` and ``tasks/outcomes``: TextLog (robot_pick/place/refused events)
* ``scene/events``: TextLog per scene event, ``scene/person``: TextDocument
* ``world/arm/ee``: Transform3D + Points3D of the end effector, ``world/arm/path``: its trail,
  ``world/objects``: Points3D with labels

Every message sets the ``sim`` timeline (seconds of the day) and the ``day`` sequence first.
Call every method from one thread.
"""

from __future__ import annotations

from collections import deque

import rerun as rr
import rerun.blueprint as rrb

from pam.dashboard.graph import graph_archetypes
from pam.memory.model import FsmMemory
from pam.memory.render import render
from pam.memory.store import MemoryVersion
from pam.v1 import common_pb2, decision_pb2, perception_pb2, robot_pb2

_ROBOT_KINDS = {"robot_pick", "robot_place", "robot_refused"}
_MIME = {
    perception_pb2.IMAGE_ENCODING_JPEG: "image/jpeg",
    perception_pb2.IMAGE_ENCODING_PNG: "image/png",
}


def blueprint() -> rrb.Blueprint:
    """The dashboard layout: camera and 3D world left, memory graph and logs right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(origin="/camera", name="Camera feed"),
                rrb.Spatial3DView(origin="/world", name="Arm and objects"),
            ),
            rrb.Vertical(
                rrb.GraphView(origin="/memory/graph", name="Memory (FSM)"),
                rrb.TextDocumentView(origin="/memory/text", name="Memory (prompt)"),
                rrb.TextLogView(origin="/decisions", name="Decisions"),
                rrb.TextLogView(origin="/tasks", name="Tasks"),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(expanded=False),
    )


class DashboardLogger:
    """Logs bus messages into ``rec``; ``counts`` says how many of each it logged."""

    def __init__(self, rec: rr.RecordingStream, trail: int = 200) -> None:
        self.rec = rec
        self.memory: MemoryVersion | None = None
        self.fsm_state: str | None = None
        self.counts: dict[str, int] = {}
        self._trail: deque[tuple[float, float, float]] = deque(maxlen=trail)

    def _at(self, t: common_pb2.SimTime, kind: str) -> None:
        self.rec.set_time("day", sequence=t.day)
        self.rec.set_time("sim", duration=t.t_s)
        self.counts[kind] = self.counts.get(kind, 0) + 1

    def frame(self, frame: perception_pb2.Frame) -> None:
        mime = _MIME.get(frame.encoding)
        if mime is None:
            return  # raw RGB is not sent to the dashboard
        self._at(frame.time, "frame")
        path = "camera/feed" if frame.view == "back_pair" else f"camera/{frame.view}"
        self.rec.log(path, rr.EncodedImage(contents=frame.data, media_type=mime))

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
        task = "NO_ACT" if d.task_index < 0 else f"T{d.task_index + 1} {d.action}"
        lines = [f"{task}", f"observation: {d.observation}", f"reasoning: {d.reasoning}"]
        if d.fsm_state:
            lines.append(f"state: {d.fsm_state}")
        if d.veto:
            lines.append(f"veto: {d.veto}")
        if d.error:
            lines.append(f"error: {d.error}")
        if d.memory_version:
            lines.append(f"memory: {d.memory_version}")
        level = rr.TextLogLevel.ERROR if d.error else rr.TextLogLevel.INFO
        self.rec.log("decisions", rr.TextLog("\n".join(lines), level=level))
        self.rec.log("decisions/task_index", rr.Scalars([float(d.task_index)]))
        if d.dispatched:
            self.rec.log("tasks/dispatched", rr.TextLog(f"dispatched {task}"))
        elif d.task_index >= 0 and d.veto:
            self.rec.log(
                "tasks/dispatched",
                rr.TextLog(f"vetoed {task}: {d.veto}", level=rr.TextLogLevel.WARN),
            )
        if d.fsm_state and d.fsm_state != self.fsm_state:
            self.fsm_state = d.fsm_state
            self._log_memory()

    def arm(self, state: robot_pb2.RobotState) -> None:
        self._at(state.time, "arm")
        p, q = state.ee_pose.position, state.ee_pose.orientation
        xyz = (p.x, p.y, p.z)
        quat = rr.Quaternion(xyzw=[q.x, q.y, q.z, q.w if (q.w or q.x or q.y or q.z) else 1.0])
        self.rec.log("world/arm/ee", rr.Transform3D(translation=xyz, quaternion=quat))
        color = (220, 50, 50) if state.estop or state.fault else (60, 160, 220)
        self.rec.log("world/arm/ee/point", rr.Points3D([(0, 0, 0)], radii=0.02, colors=[color]))
        self._trail.append(xyz)
        if len(self._trail) > 1:
            self.rec.log("world/arm/path", rr.LineStrips3D([list(self._trail)], radii=0.003))

    def scene_state(self, state: perception_pb2.SceneState) -> None:
        self._at(state.time, "state")
        objs = [o for o in state.objects if o.place != perception_pb2.OBJECT_PLACE_GONE]
        self.rec.log(
            "world/objects",
            rr.Points3D(
                [(o.pose.position.x, o.pose.position.y, o.pose.position.z) for o in objs],
                labels=[o.name for o in objs],
                radii=0.025,
            ),
        )
        p = state.person
        self.rec.log(
            "scene/person",
            rr.TextDocument(
                f"{p.posture}, {p.activity}; holding: {', '.join(p.holding) or 'nothing'}"
            ),
        )

    def memory_version(self, version: MemoryVersion, t: common_pb2.SimTime | None = None) -> None:
        self.memory = version
        self._at(t or common_pb2.SimTime(day=1, t_s=0.0), "memory")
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
        text = render(
            memory, current_state=self.fsm_state if isinstance(memory, FsmMemory) else None
        )
        self.rec.log("memory/text", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN))
        if isinstance(memory, FsmMemory):
            nodes, edges = graph_archetypes(memory, self.fsm_state)
            self.rec.log("memory/graph", nodes, edges)

    def note(self, text: str) -> None:
        """A dashboard-side problem (the memory service unreachable, ...)."""
        self.rec.log("dashboard", rr.TextLog(text, level=rr.TextLogLevel.WARN))

"""The dashboard's layout, readable at a glance, on the ``run`` timeline (days end to end).

Left: the three camera views side by side (each labelled), the 3D desk below them, the arm's
plots in tabs under it. Middle: the memory graph, large, over the memory text. Right: the
decisions as lanes (one colour per task), the phase and the person, the decision log beside
the task log, scene events, and the per-day scores that grow as the days end.
"""

from __future__ import annotations

import rerun as rr
import rerun.blueprint as rrb

CAMERAS = (("left_back", "Left back camera"), ("right_back", "Right back camera"), ("wrist", "Wrist camera"))  # fmt: skip


def _window(before_s: float, after_s: float) -> rr.TimeRange:
    """From ``before_s`` to ``after_s`` seconds around the time cursor."""
    return rr.TimeRange(
        start=rr.TimeRangeBoundary.cursor_relative(seconds=before_s),
        end=rr.TimeRangeBoundary.cursor_relative(seconds=after_s),
    )


# The per-day scores are read across the whole run, not around the cursor.
WHOLE_RUN = rrb.TimeAxis(
    view_range=rr.TimeRange(
        start=rr.TimeRangeBoundary.infinite(), end=rr.TimeRangeBoundary.infinite()
    )
)


def blueprint() -> rrb.Blueprint:
    cameras = rrb.Horizontal(
        *(rrb.Spatial2DView(origin=f"/camera/{view}", name=name) for view, name in CAMERAS)
    )
    arm_plots = rrb.Tabs(
        rrb.TimeSeriesView(
            origin="/arm", contents=["/arm/gripper_width", "/arm/estop"], name="Gripper, e-stop"
        ),
        rrb.TimeSeriesView(origin="/arm/joints/q", name="Joints q (rad)"),
        rrb.TimeSeriesView(origin="/arm/joints/dq", name="Joints dq (rad/s)"),
        rrb.TimeSeriesView(origin="/arm/joints/tau", name="Joint torques (N m)"),
    )
    left = rrb.Vertical(
        cameras,
        rrb.Spatial3DView(origin="/world", name="Desk, arm, person"),
        arm_plots,
        row_shares=[2, 3, 2],
    )
    memory = rrb.Vertical(
        rrb.GraphView(
            origin="/memory/graph",
            name="Memory (FSM): current state, fired rule",
            # The nodes keep the positions they are logged with (states on a circle, stable
            # across versions, labels at the edges' midpoints): no force layout moves them.
            force_link=rrb.archetypes.ForceLink(enabled=False),
            force_many_body=rrb.archetypes.ForceManyBody(enabled=False),
            force_position=rrb.archetypes.ForcePosition(enabled=False),
            force_collision_radius=rrb.archetypes.ForceCollisionRadius(enabled=False),
            force_center=rrb.archetypes.ForceCenter(enabled=False),
        ),
        rrb.TextDocumentView(origin="/memory/text", name="Memory (prompt), current state first"),
        rrb.TextLogView(origin="/memory/version", name="Memory versions"),
        row_shares=[5, 3, 1],
    )
    lanes = rrb.StateTimelineView(
        origin="/",
        contents=["/decisions/task", "/memory/phase", "/scene/person_state", "/arm/status"],
        name="Decisions, phase, person, arm (the last 5 min)",
        time_view=rrb.TimeAxis(view_range=_window(-300.0, 15.0)),
    )
    logs = rrb.Horizontal(
        rrb.TextLogView(origin="/decisions", contents="/decisions", name="Decisions"),
        rrb.Vertical(
            rrb.TextLogView(origin="/tasks", name="Tasks"),
            rrb.TextLogView(origin="/scene/events", name="Scene events"),
        ),
    )
    scores = rrb.Horizontal(
        rrb.TimeSeriesView(
            origin="/metrics",
            contents=["/metrics/precision", "/metrics/recall", "/metrics/f1"],
            name="P / R / F1 per day",
            axis_y=rrb.ScalarAxis(range=(0.0, 1.0)),
            axis_x=WHOLE_RUN,
        ),
        rrb.TimeSeriesView(
            origin="/metrics",
            contents="/metrics/first_fire_s",
            name="First-fire delay (s)",
            axis_x=WHOLE_RUN,
        ),
    )
    right = rrb.Vertical(
        lanes,
        rrb.Horizontal(
            rrb.TextDocumentView(origin="/scene/person", name="Person and objects"),
            rrb.TextLogView(origin="/run", name="Days"),
            rrb.TextLogView(origin="/dashboard", name="Dashboard warnings"),
        ),
        logs,
        scores,
        row_shares=[2, 1, 4, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, memory, right, column_shares=[4, 3, 4]),
        rrb.TimePanel(timeline="run", expanded=True),
        # Room for the panels; both side panels open again from the viewer's top bar.
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


# The entities the panels above show (what a recording must hold for none to stay empty).
PANEL_ENTITIES = (
    *(f"camera/{view}" for view, _ in CAMERAS),
    "world/desk", "world/storage", "world/trash", "world/person", "world/arm/ee",
    "world/arm/trail", "world/objects/bowl",
    "arm/joints/q", "arm/joints/dq", "arm/joints/tau", "arm/gripper_width", "arm/estop",
    "memory/graph", "memory/text", "memory/version",
    "decisions", "decisions/task", "memory/phase", "scene/person_state", "arm/status",
    "tasks/dispatched", "tasks/outcomes", "scene/events", "scene/person", "run/days",
)  # fmt: skip

"""The memory as a rerun graph: FSM states are nodes, transitions are edges, and the state
the predictor believes the person is in is highlighted."""

from __future__ import annotations

import math

import rerun as rr

from pam.memory.model import FsmMemory

CURRENT = (255, 140, 0)  # orange: the current state
OTHER = (110, 140, 190)
INITIAL = (90, 170, 110)


def graph_archetypes(memory: FsmMemory, current: str | None) -> tuple[rr.GraphNodes, rr.GraphEdges]:
    """Nodes on a circle (stable positions across versions), edges labelled by transition."""
    ids = [s.id for s in memory.states]
    n = max(1, len(ids))
    positions = [
        (200.0 * math.cos(2 * math.pi * i / n), 200.0 * math.sin(2 * math.pi * i / n))
        for i in range(len(ids))
    ]
    colors = [
        CURRENT if s == current else INITIAL if s == memory.initial_state else OTHER for s in ids
    ]
    labels = [f"[{s}]" if s == current else s for s in ids]
    radii = [18.0 if s == current else 12.0 for s in ids]
    nodes = rr.GraphNodes(ids, positions=positions, colors=colors, labels=labels, radii=radii)
    edges = rr.GraphEdges(
        [(s.id, t.to) for s in memory.states for t in s.next], graph_type="directed"
    )
    return nodes, edges

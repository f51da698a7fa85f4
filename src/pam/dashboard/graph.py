"""The memory as a rerun graph: FSM states are nodes, transitions are labelled edges, the
state the predictor believes the person is in and the rule that just fired are highlighted.

rerun's graph edges carry no labels, so each transition goes through a small label node at
its midpoint (``<from>-><to>``) that reads the transition's ``on`` text. The rule that fired
hangs off the current state as its own node, labelled with the rule's action.
"""

from __future__ import annotations

import math

import rerun as rr

from pam.memory.model import FsmMemory

CURRENT = (255, 140, 0)  # orange: the current state
OTHER = (110, 140, 190)
INITIAL = (90, 170, 110)
LABEL = (170, 170, 170)  # transition label nodes
FIRED = (220, 40, 60)  # the rule that just fired
RADIUS = 260.0
LABEL_CHARS = 34


def short(text: str, n: int = LABEL_CHARS) -> str:
    text = " ".join(text.split())
    return text if len(text) <= n else text[: n - 1] + "…"


def graph_archetypes(
    memory: FsmMemory, current: str | None, fired: str | None = None
) -> tuple[rr.GraphNodes, rr.GraphEdges]:
    """Nodes on a circle (stable positions across versions), transitions labelled.

    ``fired`` is the action of the rule of ``current`` that just fired, if one did.
    """
    ids = [s.id for s in memory.states]
    n = max(1, len(ids))
    pos = {
        s: (RADIUS * math.cos(2 * math.pi * i / n), RADIUS * math.sin(2 * math.pi * i / n))
        for i, s in enumerate(ids)
    }
    node_ids, positions, colors, labels, radii = [], [], [], [], []

    def node(nid: str, xy: tuple[float, float], color, label: str, radius: float) -> None:
        node_ids.append(nid)
        positions.append(xy)
        colors.append(color)
        labels.append(label)
        radii.append(radius)

    for s in ids:
        color = CURRENT if s == current else INITIAL if s == memory.initial_state else OTHER
        node(s, pos[s], color, f"[{s}]" if s == current else s, 22.0 if s == current else 14.0)
    edges = []
    for s in memory.states:
        for t in s.next:
            if t.to not in pos:
                continue
            (x0, y0), (x1, y1) = pos[s.id], pos[t.to]
            # Offset the label to the left of the direction of travel, so that a -> b and
            # b -> a get two label nodes, not one on top of the other.
            dx, dy = x1 - x0, y1 - y0
            norm = math.hypot(dx, dy) or 1.0
            mid = ((x0 + x1) / 2 - 30 * dy / norm, (y0 + y1) / 2 + 30 * dx / norm)
            if s.id == t.to:  # a self-loop: the label sits outside the circle
                mid = (x0 * 1.3, y0 * 1.3)
            label_id = f"{s.id}->{t.to}"
            node(label_id, mid, LABEL, short(t.on), 4.0)
            edges += [(s.id, label_id), (label_id, t.to)]
    if fired and current in pos:
        x, y = pos[current]
        rule_id = f"{current}:fired"
        node(rule_id, (x * 0.6, y * 0.6), FIRED, f"fired: {short(fired)}", 10.0)
        edges.append((current, rule_id))
    nodes = rr.GraphNodes(
        node_ids, positions=positions, colors=colors, labels=labels, radii=radii, show_labels=True
    )
    return nodes, rr.GraphEdges(edges, graph_type="directed")

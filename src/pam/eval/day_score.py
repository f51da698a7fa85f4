"""``score_day``: per-frame metrics of one live (closed-loop) day from its decisions.

The live stack's days are lived by robot_sim with the predictor's decisions acting on them;
the day folder robot_sim writes (``truth/`` included) and the decisions seen on the bus are
all it takes to score one. ``pam demo`` prints the row after each day and the dashboard plots
it as the day ends.
"""

from __future__ import annotations

from pathlib import Path

from pam.day import load_day
from pam.eval.metrics import Occurrence, first_fires, frame_metrics, mean_delay
from pam.memory.catalog import NO_ACT
from pam.predictor.step import TOO_LATE
from pam.v1 import decision_pb2


def score_day(day_dir: Path, decisions: dict[int, decision_pb2.Decision]) -> dict:
    """Per-frame metrics of one closed-loop day: the system's output is the task it chose when
    the safety rules let it (what it dispatched or would have, had the arm been free, or fast
    enough to start it: ``TOO_LATE``)."""
    day = load_day(day_dir, check_frames=False)
    truth = day.truth.label_indices(day.catalog)
    pred = []
    for i in range(len(truth)):
        d = decisions.get(round(i / day.fps))
        arm = d is not None and ("running" in d.veto or d.veto.startswith(TOO_LATE))
        ok = d is not None and d.task_index != NO_ACT and (not d.veto or arm)
        pred.append(d.task_index if ok else NO_ACT)
    m = frame_metrics(truth, pred, len(day.catalog))
    occ = [Occurrence(o.task_index, o.appropriate_from, o.deadline) for o in day.truth.occurrences]
    fires = first_fires(occ, [(i / day.fps, p) for i, p in enumerate(pred)])
    actions = day.truth.actions
    robot = [a for a in actions if a.actor == "robot" and a.result == "done"]
    undone = [
        a for a in actions if a.actor == "person" and a.reaction and a.kind not in ("skip", "wait")
    ]
    return {
        "precision": m.precision,
        "recall": m.recall,
        "f1": m.f1,
        "no_act_f1": m.no_act.f1,
        "first_fire_delay_s": mean_delay(fires),
        "decisions": len(decisions),
        "dispatched": sum(d.dispatched for d in decisions.values()),
        "stale_ticks_skipped": sum(d.dropped_ticks for d in decisions.values()),
        "model_calls": sum(d.model_calls for d in decisions.values()),
        "prompt_tokens": sum(d.prompt_tokens for d in decisions.values()),
        "completion_tokens": sum(d.completion_tokens for d in decisions.values()),
        "robot_tasks_done": len(robot),
        "person_undid": len(undone),
        "frames": len(truth),
    }

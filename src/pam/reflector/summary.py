"""The day's summary for the reflector: what the person and the robot each did, in order.

Built only from what was perceived (``DayObservation``): the scene events as perception
worded them, the moves the tracker saw (an object taken out of storage, put back, thrown
away) and the robot's own dispatches with their outcomes. It says nothing about routine
phases or annotation windows: the reflector must find the phases itself, as the paper's
reflector does from video.
"""

from __future__ import annotations

from pam.perception import DayObservation
from pam.perception.timeline import Timeline

_PLACE = {
    "storage": "the storage area",
    "desk": "the desk",
    "near_person": "the desk next to the person",
    "trash": "the trash can",
    "gone": "outside the scene",
    "hand": "the person's hand",
}
_OUTCOME = {
    "dispatched": "would have done:",  # a replayed day: nothing was carried out
    "accepted": "started:",
    "refused": "was refused:",
    "succeeded": "did:",
    "failed": "failed:",
}


def clock(t: float) -> str:
    m, s = divmod(int(round(t)), 60)
    return f"{m:02d}:{s:02d}"


def day_summary(day: DayObservation) -> str:
    """An ordered, timed account of the day, from perception and the robot's own log."""
    lines: list[tuple[float, str]] = []
    seen: set[tuple[int, str]] = set()
    for e in day.events:
        key = (round(e.t), e.caption)
        if key in seen:
            continue
        seen.add(key)
        lines.append((e.t, f"{clock(e.t)} {e.caption}"))
    timeline = Timeline(day.states)
    for name in timeline.objects:
        label = name.replace("_", " ")
        for m in timeline.moves(name):
            if m.source == "storage" or m.to in ("storage", "trash"):
                span = f"{clock(m.start)}-{clock(m.end)}"
                where = _PLACE.get(m.to, m.to)
                lines.append(
                    (m.start, f"{span} Person moved the {label} from {_PLACE[m.source]} to {where}")
                    if m.source in _PLACE
                    else (m.start, f"{span} Person moved the {label} to {where}")
                )
    runs: list[tuple[float, float, int, str, str]] = []
    for r in sorted(day.robot, key=lambda r: r.t):
        if runs and runs[-1][2:4] == (r.task_index, r.outcome) and r.t - runs[-1][1] <= 1.5:
            runs[-1] = (runs[-1][0], r.t, r.task_index, r.outcome, r.reason)
        else:
            runs.append((r.t, r.t, r.task_index, r.outcome, r.reason))
    for t0, t1, k, outcome, reason in runs:
        span = clock(t0) if round(t0) == round(t1) else f"{clock(t0)}-{clock(t1)}"
        why = f" ({reason})" if reason else ""
        lines.append((t0, f"{span} Robot {_OUTCOME[outcome]} {day.catalog[k].action}{why}"))
    lines.sort(key=lambda x: x[0])
    return "\n".join(text for _, text in lines)

"""The day's summary for the reflector: what the person and the robot each did, in order.

Built from the day's action log (who did what, when) and System 2's decisions. It says
nothing about routine phases or annotation windows: the reflector must find the phases
itself, as the paper's reflector does from video.
"""

from __future__ import annotations

from collections.abc import Sequence

from pam.memory.catalog import TaskCatalog
from pam.sim.actions import ActionRecord

_VERBS = {
    "enter": "arrives at the desk",
    "leave": "leaves the desk",
    "sit_down": "sits down at the desk",
    "stand_up": "stands up",
    "place": "places {o} on the desk",
    "fetch_from_storage": "fetches {o} from the storage area",
    "take": "picks up {o}",
    "pour": "pours {o}",
    "eat": "eats from {o}",
    "drink": "drinks from {o}",
    "use": "uses {o}",
    "take_pill": "takes a pill from {o}",
    "wipe": "wipes their mouth with {o}",
    "type": "types on {o}",
    "open": "opens {o}",
    "close": "closes {o}",
    "set_aside": "sets {o} aside",
    "put_back": "puts {o} back in the storage area",
    "throw_away": "throws {o} in the trash can",
}
_DEST = {
    "near_person": "next to the person",
    "storage": "in the storage area",
    "trash": "in the trash can",
    "desk": "on the desk",
}


def clock(t: float) -> str:
    m, s = divmod(int(round(t)), 60)
    return f"{m:02d}:{s:02d}"


def _objects(objs: Sequence[str]) -> str:
    names = [f"the {o.replace('_', ' ')}" for o in objs]
    return " into ".join(names[:2]) if len(names) == 2 else ", ".join(names) or "something"


def _line(a: ActionRecord) -> str | None:
    span = f"{clock(a.t_start)}-{clock(a.t_end)}"
    if a.actor == "robot":
        what = f"the {a.objects[0].replace('_', ' ')}" if a.objects else "an object"
        if a.result == "refused":
            return f"{span} Robot did not take {what}: {a.reason}"
        return f"{span} Robot picked up {what} and placed it {_DEST.get(a.destination or '', a.destination)}"
    if a.kind in ("idle", "wait", "skip"):
        if a.kind == "idle":
            return None
        why = f" ({a.reaction})" if a.reaction else ""
        return f"{span} Person {'waited' if a.kind == 'wait' else 'skipped a step'}{why}"
    verb = _VERBS.get(a.kind, a.kind.replace("_", " ") + " {o}")
    text = f"{span} Person " + verb.format(o=_objects(a.objects))
    if a.reaction:
        text += f" (because {a.reaction})"
    return text


def day_summary(
    actions: Sequence[ActionRecord],
    decisions: Sequence[tuple[float, int]] = (),
    catalog: TaskCatalog | None = None,
    *,
    replayed: bool = False,
) -> str:
    """An ordered, timed account of the day. ``replayed``: the robot did not act physically,
    so its decisions are reported as what it would have done."""
    lines = [(a.t_start, line) for a in actions if (line := _line(a))]
    if catalog is not None and decisions:
        runs: list[tuple[float, float, int]] = []
        for t, k in sorted(decisions):
            if runs and runs[-1][2] == k and t - runs[-1][1] <= 1.5:
                runs[-1] = (runs[-1][0], t, k)
            else:
                runs.append((t, t, k))
        verb = "would have dispatched" if replayed else "dispatched"
        for t0, t1, k in runs:
            span = clock(t0) if t0 == t1 else f"{clock(t0)}-{clock(t1)}"
            lines.append((t0, f"{span} Robot {verb}: {catalog[k].action}"))
    lines.sort(key=lambda x: x[0])
    return "\n".join(text for _, text in lines)

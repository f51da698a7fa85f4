"""What the tracker saw over a day, cleaned of its glitches: places, holds, activities, posture.

The reflector reasons about a day from what perception reported. The tracker's scene
states are noisy (a place wrong for a moment, a hold seen late), so ``Timeline`` accepts
a report only once it has held for ``settle_s`` and stamps the change at the moment it
began. From the cleaned per-object place segments it reads the person's moves: an object
taken out of storage, put back, thrown away, used on the desk, left behind.

One hold can be several things in a row (taken out of storage, then used at once, then
carried back): the perceived events about the held object reported during it split it, and
only its first part (from storage) and its last part (into storage or the trash) count as
transport.

``signature(t)`` says what changed around a moment (an object picked up, let go, moved, a
visible state changed, the posture): a description of an event in no one's words, which the
reflector records with each cue it writes and the predictor compares with what it sees, so
a cue is recognised however perception words it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from pam.perception.model import ON_DESK, SceneState

SETTLE_S = 1.0  # a report must hold this long to be believed
# An event is reported up to a few seconds late, a change seen up to a second and a half
# late: the changes of an event lie in [t - SIGNATURE_BEFORE_S, t + SIGNATURE_AFTER_S].
SIGNATURE_BEFORE_S = 3.5
SIGNATURE_AFTER_S = 2.0
# Objects do not jump between resting places: a move that no hand or gripper made (from
# the desk straight into storage, say) is a detector's mistake unless it lasts this long.
JUMP_SETTLE_S = 5.0
_CARRIERS = frozenset({"hand", "gripper"})
MIN_ACTIVITY_S = 4.0  # a hold or touch this long, on the desk, is an activity (not a gesture)
# Where a hold that starts is a transport (fetching, carrying in), not a use.
OUT_OF_REACH = frozenset({"storage", "gone", "trash"})


@dataclass(frozen=True)
class Segment:
    """An object at one place (with or without the person's hands on it) from ``start``."""

    start: float
    end: float
    place: str
    touched: bool


@dataclass(frozen=True)
class Move:
    """The person moved an object: held from ``start``, let go at ``end`` at ``to``."""

    name: str
    start: float
    end: float
    source: str  # where it was when the hold began
    to: str  # where it was let go ('hand' at the end of the day: still held)


@dataclass(frozen=True)
class Activity:
    """The person busy with ``name`` (held or touched on the desk) from ``start`` to ``end``."""

    name: str
    start: float
    end: float


def _settled(
    reports: Sequence[tuple[float, tuple]], settle_s: float, jump_s: float | None = None
) -> list[tuple[float, tuple]]:
    """(time, value) changes, keeping only values that held for ``settle_s``. With
    ``jump_s``, values are (place, touched) and a change of resting place that nothing
    carried must hold for ``jump_s``."""
    out: list[tuple[float, tuple]] = []
    cand: tuple[float, tuple] | None = None
    for t, value in reports:
        if out and value == out[-1][1]:
            cand = None
            continue
        if cand is None or cand[1] != value:
            cand = (t, value)
        need = settle_s
        if jump_s is not None and out:
            before, after = out[-1][1][0], value[0]
            if before != after and before not in _CARRIERS and after not in _CARRIERS:
                need = jump_s
        if not out or t - cand[0] + 1e-9 >= need:
            out.append(cand)
            cand = None
    return out


class Timeline:
    """A day's tracker reports, settled: per-object segments, moves, activities, posture."""

    def __init__(
        self,
        states: Sequence[SceneState],
        marks: Mapping[str, Sequence[float]] | None = None,
        settle_s: float = SETTLE_S,
    ) -> None:
        """``marks``: per object (tracker name), when perceived events about it were reported."""
        self.end = states[-1].t if states else 0.0
        self.marks = {k: sorted(v) for k, v in (marks or {}).items()}
        per: dict[str, list[tuple[float, tuple]]] = {}
        looks: dict[str, list[tuple[float, tuple]]] = {}
        postures: list[tuple[float, tuple]] = []
        for s in states:
            postures.append((s.t, (s.posture,)))
            held = set(s.holding)
            for o in s.objects:
                touched = o.touched or o.name in held or o.place == "hand"
                per.setdefault(o.name, []).append((s.t, (o.place, touched)))
                looks.setdefault(o.name, []).append((s.t, (o.state,)))
        # Each object's visible state ('open', 'empty'), settled like its place.
        self.looks = {n: [(t, v[0]) for t, v in _settled(r, settle_s)] for n, r in looks.items()}
        self.segments: dict[str, list[Segment]] = {}
        for name, reports in per.items():
            changes = _settled(reports, settle_s, JUMP_SETTLE_S)
            segs = []
            for i, (t, (place, touched)) in enumerate(changes):
                end = changes[i + 1][0] if i + 1 < len(changes) else self.end
                segs.append(Segment(t, end, place, touched))
            self.segments[name] = segs
        self.postures = [(t, v[0]) for t, v in _settled(postures, settle_s)]

    @property
    def objects(self) -> list[str]:
        return list(self.segments)

    def signature(
        self, t: float, before: float = SIGNATURE_BEFORE_S, after: float = SIGNATURE_AFTER_S
    ) -> frozenset[str]:
        """What changed in [t - before, t + after]: tokens such as 'jug:hand>near_person'
        (a move), 'jug:touch+' / 'jug:touch-' (hands on, off), 'jug:state>empty' and
        'posture>seated'; and what the person had in hand just then ('hold:jug'). Empty when
        nothing changed and nothing was held (or nothing was tracked)."""
        lo, hi = t - before, t + after
        out: set[str] = set()
        for name, segs in self.segments.items():
            if any(s.place == "hand" and s.start <= t + 0.5 and s.end >= t - 1.0 for s in segs):
                out.add(f"hold:{name}")
        for name, segs in self.segments.items():
            for prev, seg in zip(segs, segs[1:], strict=False):
                if not lo <= seg.start <= hi:
                    continue
                if seg.place != prev.place:
                    out.add(f"{name}:{prev.place}>{seg.place}")
                elif seg.touched != prev.touched:
                    out.add(f"{name}:touch{'+' if seg.touched else '-'}")
        for name, changes in self.looks.items():
            for (_, a), (tb, b) in zip(changes, changes[1:], strict=False):
                if lo <= tb <= hi and a != b and b:
                    out.add(f"{name}:state>{b}")
        for (_, a), (tb, b) in zip(self.postures, self.postures[1:], strict=False):
            if lo <= tb <= hi and a != b:
                out.add(f"posture>{b}")
        return frozenset(out)

    def place_at(self, name: str, t: float) -> str | None:
        seg = self.segment_at(name, t)
        return seg.place if seg else None

    def segment_at(self, name: str, t: float) -> Segment | None:
        out = None
        for seg in self.segments.get(name, ()):
            if seg.start <= t + 1e-9:
                out = seg
        return out

    def held_at(self, name: str, t: float) -> bool:
        seg = self.segment_at(name, t)
        return bool(seg and seg.touched)

    def split(self, move: Move) -> tuple[tuple[float, float] | None, tuple[float, float] | None]:
        """(transport, use) parts of a hold: the part up to the first event reported in it is
        transport when it began in storage or out of the scene; the part after the last one
        is transport when it ended in storage or the trash; the rest is use."""
        # An event reported just before the tracker saw the hold end is about that end.
        last = move.end - 2 * SETTLE_S
        inner = [t for t in self.marks.get(move.name, ()) if move.start + 0.5 < t < last]
        a, b = move.start, move.end
        transport = None
        if move.source in OUT_OF_REACH:
            cut = inner[0] if inner else b
            transport, a = (move.start, cut), cut
        if move.to in ("storage", "trash"):
            cut = inner[-1] if inner and inner[-1] > a else a
            transport = (transport[0] if transport else cut, move.end)
            b = cut
        return transport, ((a, b) if b - a > 1e-9 else None)

    def moves(self, name: str) -> list[Move]:
        """Every hold of ``name`` that carried it somewhere (or let it go where it was)."""
        out = []
        segs = self.segments.get(name, [])
        for i, seg in enumerate(segs):
            if seg.place != "hand":
                continue
            source = segs[i - 1].place if i > 0 else "gone"
            to = segs[i + 1].place if i + 1 < len(segs) else "hand"
            out.append(Move(name, seg.start, seg.end, source, to))
        return out

    def activities(self, min_s: float = MIN_ACTIVITY_S, step: float = 0.5) -> list[Activity]:
        """What the person was busy with, in time order: holds and touches on the desk that
        are not transport (from storage or out of the scene, or into storage or the trash).
        At each moment a held object wins over a touched one, and the latest begun wins."""
        spans: list[tuple[float, float, int]] = []
        names: list[str] = []
        for name, segs in self.segments.items():
            for seg in segs:
                if seg.touched and seg.place in ON_DESK:
                    spans.append((seg.start, seg.end, 0))
                    names.append(name)
            for m in self.moves(name):
                _, use = self.split(m)
                if use is not None:
                    spans.append((use[0], use[1], 1))
                    names.append(name)
        runs: list[list] = []  # [name, start, end]
        n = int(self.end / step) + 1
        for k in range(n):
            t = k * step
            live = [
                (held, start, names[j])
                for j, (start, end, held) in enumerate(spans)
                if start <= t < end
            ]
            focus = max(live)[2] if live else None
            if runs and runs[-1][0] == focus:
                runs[-1][2] = t + step
            else:
                runs.append([focus, t, t + step])
        out: list[Activity] = []
        for name, start, end in runs:
            if name is None or end - start + 1e-9 < min_s:
                continue
            if out and out[-1].name == name and start - out[-1].end < min_s:
                out[-1] = Activity(name, out[-1].start, end)
            else:
                out.append(Activity(name, start, end))
        return out

    def seated_spans(self) -> list[tuple[float, float]]:
        """When the person was seated."""
        out = []
        for i, (t, posture) in enumerate(self.postures):
            end = self.postures[i + 1][0] if i + 1 < len(self.postures) else self.end
            if posture == "seated":
                out.append((t, end))
        return out

    def left_at(self) -> float | None:
        """When the person got up for good (stood up after their last seated span, or left)."""
        spans = self.seated_spans()
        if spans:
            return spans[-1][1] if spans[-1][1] < self.end else None
        for t, posture in reversed(self.postures):
            if posture == "absent":
                return t
        return None

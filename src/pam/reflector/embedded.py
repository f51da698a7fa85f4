"""The ``embedded`` reflector: appendix F's rules applied by an algorithm to what was perceived.

No model server. It reads only the day's ``DayObservation``: the perceived scene events,
the tracker's scene states (cleaned of glitches by ``Timeline``), the robot's own
dispatches and outcomes, and the person's feedback. Then it writes the next memory:

1. **Phases** (FSM only): what the person was busy with, from the tracker (an object held
   or touched on the desk for a while, not carried to or from storage), one phase per
   object of activity; the time before the first is ``arriving`` and the time after the
   person gets up for good is ``leaving``. A phase that recurs after what it first
   followed is the same state (a loop); one that recurs in another context (after another
   phase) is another state, so the same cue can call for different help in each. Where
   the prior memory already goes from the phase before to a state of the object, the
   phase is that state, whatever the day's first context was; and where the prior enters
   the object's state only after another activity that today comes before the object
   later on, the day's first activity with it is another context (``_name_taken``: a
   container carried in on arriving is not the same container eaten from after a pour).
   A transition fires on the event perceived as the next phase began.
2. **Take-over opportunities**: every move of the person's that a catalogue task could
   have done for them, read from the tracker: an object taken out of storage (bring it),
   put back into storage (put it away), thrown in the trash (discard it), and an object the
   person used and left on the desk when they went (clear it). Rules only ever mirror these.
3. **Cues**: for each opportunity, a perceived event before the person acted that
   the person produces whether or not the robot helps, at least ``ROBOT_LEAD_S`` before
   they acted where one is (a later cue leaves the robot no time). To bring something, the
   latest such event; to put something away or throw it out, the earliest one about the
   object itself after the person was last done with it (let go of it, on the desk), if
   nothing like it was seen earlier in the same phase (that day, for the list memory)
   while the person still had use for the object, else the latest (``_Day.preferred``).
   Never a robot event,
   never an event of taking, fetching, putting back or throwing away (the robot may
   pre-empt those; read from the event's structured kind, else from its words, and from
   the tracker: a transport that ends as the event is reported), never a sitting down or
   standing up whose change of posture the tracker did not see (a misreport), never one
   about objects the tracker follows of which it saw none change or in hand around it (a
   report with nothing behind it: an invented event, which no other day repeats), and not one
   in which the person is busy with the rule's own object (same-object triggers are
   forbidden; letting go of it, as after using it, is allowed for putting it away). The
   rule goes into the phase in which its cue occurred. To bring something when no valid
   event was perceived since the last fetch, the report of that fetch is the cue, where a
   task of the robot's brings what it fetched: the predictor reads the robot bringing it as
   the same moment (``_Day._handed_over``). Its provenance spans from the cue to the moment help stopped being
   useful (the person acted; for a leftover, the person left), which bounds how long the
   predictor keeps the task due after its cue.
4. **Updates**: a rule whose action the person still did themselves, with no dispatch of
   it in time, is broadened with the latest valid cue it does not cover yet (the old cues
   stay), or duplicated into the phase where today's cue happened; a rule whose task the
   robot carried out and the person undid is removed; feedback that asks the robot not to
   handle an object removes the rules that do (``_apply_feedback``); nothing is removed
   because it did not occur. In the FSM memory, a rule that was asked for in time but
   whose task the person did only after going through another phase (the routine
   changed: a new activity now comes between the cue and the person's own move) moves
   from the phase it fired in to today's cue in the new phase (``_Day._recue``); a rule
   that fired in time on a cue that today came in a phase the memory did not have is
   copied into it (``_Day._into_new_phase``).
5. **Feedback**: the text is cut into sentences (at . ! ? ; and line breaks). A sentence
   that asks the robot to stop doing something (``_STOP``: don't, do not, never, stop, no
   longer, no need, not, or leave ... alone) and names the object of a catalogue task (by
   its name or an alias) removes every rule, in every phase, whose task moves that object,
   whatever the verb or place the sentence says. Every other sentence, and one whose
   objects no rule moves, changes nothing and is reported in ``Reflection.unused_feedback``.

Nothing here knows a routine, an object or a caption bank: object names come from the
catalogue and from perception, event classes from ``pam.predictor.cues``.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

from pam.memory.catalog import TaskCatalog
from pam.memory.model import (
    FsmMemory,
    ListMemory,
    Memory,
    Provenance,
    Rule,
    RuleMeta,
    State,
    Transition,
)
from pam.perception import ON_DESK, DayObservation, SceneEvent
from pam.perception.timeline import OUT_OF_REACH, Timeline
from pam.predictor.cues import CueProfile, Vocabulary, conflict, profile_event, profile_text
from pam.predictor.matcher import DEFAULT_THRESHOLD, Embedder, with_signature
from pam.reflector.reflection import MemoryKind, Reflection

BRING, STORE, DISCARD = "next to the person", "in the designated storage area", "in the trash can"
# A perceived event may be reported this late (s); a tracker change up to SETTLE_S later.
REPORT_SLACK_S = 3.0
# Event classes that open an activity phase, and the leaving phase.
BEGIN = frozenset({"start", "open", "take", "sit", "arrive"})
GO = frozenset({"stand", "leave"})
MAX_CLAUSES = 6  # a trigger longer than this stops growing (it would match almost anything)
# A cue must come this long before the person's own move for the robot to be of help (about
# one pick-and-place of the embedded skill); later ones are written only when none is earlier.
ROBOT_LEAD_S = 5.0
# Two reports this close together are of one moment (a lid opened and work begun on it).
CO_REPORT_S = 1.5
# s: a report of letting go of an object may precede the tracker's settled release by this
LETGO_SLACK_S = 2.0
RELEASE = frozenset({"stop", "place"})  # classes that report letting go (cues.FAMILY)
UNDO_WINDOW_S = 60.0  # the person moving a delivered object away this soon undoes it
# A sentence of feedback that asks the robot to stop doing something (’ as typed on phones).
_STOP = re.compile(
    r"\b(don[’']?t|do not|never|stop|no longer|no need|not)\b|\bleave\b.*\balone\b",
    re.IGNORECASE,
)
_SENTENCE_END = re.compile(r"[.!?;\n]+")


@dataclass(frozen=True)
class Opportunity:
    """A moment the robot could have taken over: ``task`` before ``t`` (when the person acted)."""

    task: int
    t: float
    lower: float  # cues before this are about an earlier use of the object
    obj: str  # the tracker's name of the object
    leftover: bool  # an object left on the desk, not an action the person performed
    until: float | None = None  # help stayed useful until then (a leftover: the person left)

    @property
    def end(self) -> float:
        """Until when taking over was useful (recorded in the rule's provenance)."""
        return self.t if self.until is None else max(self.t, self.until)


@dataclass(frozen=True)
class Phase:
    phase: str
    start: float
    first: SceneEvent | None  # the event perceived as it began (its transition fires on it)
    obj: str = ""  # the object the person was busy with ('' for arriving / leaving)
    after: str = ""  # what it followed, where that makes it another state than the first

    @property
    def first_caption(self) -> str:
        return self.first.caption if self.first else ""


def phase_id(name: str) -> str:
    """The state id of the phase spent busy with ``name``: 'with_<name>'."""
    words = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")
    return f"with_{words}" if words else "busy"


def context_id(name: str, before: str, first_before: str | None) -> str:
    """The state id of an activity with ``name`` that follows ``before`` (an object or
    'arriving'): 'with_<name>' where it follows what its first occurrence followed, else
    'with_<name>_after_<before>' (always, for ``first_before`` None: the plain name is
    another context's)."""
    pid = phase_id(name)
    if before == first_before:
        return pid
    return f"{pid}_after_{phase_id(before).removeprefix('with_')}"


def phase_at(phases: Sequence[Phase], t: float) -> str:
    current = phases[0].phase
    for p in phases:
        if p.start <= t + 1e-9:
            current = p.phase
    return current


class EmbeddedReflector:
    """A ``Reflector`` for one memory kind that needs no model server."""

    def __init__(
        self,
        kind: MemoryKind,
        catalog: TaskCatalog,
        *,
        embedder: Embedder | None = None,
        threshold: float = DEFAULT_THRESHOLD,
    ) -> None:
        if kind not in ("fsm", "list"):
            raise ValueError(f"kind must be 'fsm' or 'list', got {kind!r}")
        self.kind = kind
        self.catalog = catalog
        self.embedder = embedder or Embedder()
        self.threshold = threshold

    # --- the Reflector protocol ---------------------------------------------------------

    def reflect(self, day: DayObservation, prior: Memory | None) -> Reflection:
        start = time.perf_counter()
        if day.catalog.actions != self.catalog.actions:
            return Reflection(prior, error="bad_input: the day's task catalogue is not this one")
        work = _Day(self, day)
        memory = work.reflect(prior)
        return Reflection(
            memory,
            reasoning="\n".join(work.notes),
            wall_s=time.perf_counter() - start,
            unused_feedback=tuple(work.unused_feedback),
        )

    def task_of(self, name: str, location: str) -> int | None:
        """The catalogue task that moves the object ``name`` (a tracker label) to ``location``."""
        return self.catalog.index_of(
            f"Pick up the {name.replace('_', ' ')} and place it {location}."
        )


class _Day:
    """One reflection: the day's perception, read once, and the rules being edited."""

    def __init__(self, owner: EmbeddedReflector, day: DayObservation) -> None:
        self.r = owner
        self.day = day
        self.kind = owner.kind
        self.catalog = owner.catalog
        self.notes: list[str] = []  # what the reflection did and why (its reasoning trace)
        self.unused_feedback: list[str] = []  # sentences of feedback that changed nothing
        self.vocab = Vocabulary(owner.catalog, [o for e in day.events for o in e.objects])
        self.profiles = {id(e): profile_event(e, self.vocab) for e in day.events}
        self.events = sorted(
            (e for e in day.events if not self.profiles[id(e)].by_robot), key=lambda e: e.t
        )
        self.vocab.add(o.name for s in day.states for o in s.objects)
        tracked = {o.name for s in day.states for o in s.objects}
        marks = {
            n: [e.t for e in self.events if self.vocab.key(n) in self.profiles[id(e)].objects]
            for n in tracked
        }
        self.timeline = Timeline(day.states, marks)
        # Moves the robot could have made instead (fetching from storage, putting back,
        # throwing away, where the catalogue has the task): an event reported during one
        # may not be seen once it helps.
        carried = [
            (m, part)
            for n in self.timeline.objects
            for m in self.timeline.moves(n)
            if (where := _move_location(m.source, m.to)) is not None
            and self.r.task_of(n, where) is not None
            and (part := self.timeline.split(m)[0]) is not None
        ]
        self._transports = sorted(part for _, part in carried)
        self._fetches = [part for m, part in carried if m.source == "storage"]
        self._cues: dict[Opportunity, list[SceneEvent]] = {}  # cues(), once per opportunity
        self.activities = self.timeline.activities()

    def profile(self, e: SceneEvent) -> CueProfile:
        return self.profiles[id(e)]

    def _tasked(self, e: SceneEvent, location: str) -> bool:
        """Whether the catalogue has a task to move an object ``e`` names to ``location``
        (or ``e`` names no object it knows)."""
        objects = self.profile(e).objects
        return not objects or any(
            t.object in objects and t.location == location for t in self.catalog
        )

    # --- what the person did ------------------------------------------------------------

    def opportunities(self) -> list[Opportunity]:
        tl = self.timeline
        fetches = sorted(m.start for n in tl.objects for m in tl.moves(n) if m.source == "storage")
        left = tl.left_at()
        out: list[Opportunity] = []
        for name in tl.objects:
            moves = tl.moves(name)
            last_use = 0.0
            for m in moves:
                where = _move_location(m.source, m.to)
                if where == BRING:
                    task = self.r.task_of(name, BRING)
                    lower = max((t for t in fetches if t < m.start - 1e-6), default=0.0)
                    if task is not None:
                        out.append(Opportunity(task, m.start, lower, name, False))
                elif where is not None and m.source not in OUT_OF_REACH:
                    task = self.r.task_of(name, where)
                    if task is not None:
                        lower = max(last_use, self._last_touched(name, m.start))
                        out.append(Opportunity(task, m.start, lower, name, False))
                last_use = m.end
            out.extend(self._leftover(name, moves, left))
        return sorted(out, key=lambda o: o.t)

    def _last_touched(self, name: str, before: float) -> float:
        """When the person last let go of ``name`` on the desk (eating from it, typing on it)
        at least a second before ``before``; 0 if they never touched it there."""
        segs = self.timeline.segments.get(name, [])
        return max(
            (s.end for s in segs if s.touched and s.place in ON_DESK and s.end < before - 1.0),
            default=0.0,
        )

    def _leftover(self, name: str, moves, left: float | None) -> list[Opportunity]:
        """An object the person used and left on the desk when they went."""
        segs = self.timeline.segments.get(name, [])
        if left is None or not segs or segs[-1].place not in ON_DESK:
            return []
        used = [m for m in moves if m.source not in OUT_OF_REACH and m.to in ON_DESK]
        if not used:
            return []
        last = used[-1]
        for location in (DISCARD, STORE):
            task = self.r.task_of(name, location)
            if task is not None:
                # Cues after it was picked up for the last time (not the moment it was).
                return [Opportunity(task, last.end, last.start + 1.0, name, True, left)]
        return []

    def _preemptable(self, e: SceneEvent) -> bool:
        """Whether ``e`` reports a move the robot could pre-empt: putting back or throwing
        away (its kind or words say so), taking something that the tracker shows coming out
        of storage, or, when neither kind nor words say what happened, any event reported
        during (or just after: reports are late) such a move."""
        groups = self.profile(e).groups

        def during(parts) -> bool:
            return any(a - 1.0 <= e.t <= b + REPORT_SLACK_S for a, b in parts if a is not None)

        if groups & {"store", "trash"}:  # unless no task of the robot's makes that move
            return ("store" in groups and self._tasked(e, STORE)) or (
                "trash" in groups and self._tasked(e, DISCARD)
            )
        if "take" in groups:
            return during(self._fetches) if self.day.states else self._tasked(e, BRING)
        return not groups and during(self._transports)

    def _posture_unseen(self, e: SceneEvent) -> bool:
        """Whether ``e`` says the person sat down or stood up and the tracker, which follows
        the posture, saw no such change around it (a misreported event)."""
        if not self.day.states or not self.profile(e).groups & {"sit", "stand"}:
            return False
        return not any(x.startswith("posture>") for x in self.timeline.signature(e.t))

    def _objects_unseen(self, e: SceneEvent) -> bool:
        """Whether ``e`` is about objects the tracker follows and it saw none of them change
        around it (picked up, let go, moved, touched, turned into another state) nor in the
        person's hands: a report with nothing behind it (an invented event, or one about the
        wrong object), which another day will not repeat."""
        if not self.day.states:
            return False
        named = set(self.profile(e).objects)
        tracked = {self.vocab.key(n): n for n in self.timeline.objects}
        seen = [tracked[k] for k in named if k in tracked]
        if not seen:
            return False
        # 'hold:jug', 'jug:hand>desk', 'jug:touch+', 'jug:state>empty' are all about the jug
        about = {x.removeprefix("hold:").split(":")[0] for x in self.timeline.signature(e.t)}
        return not about & set(seen)

    def _busy_with(self, name: str, e: SceneEvent) -> bool:
        """Whether the person is busy with ``name`` as ``e`` is reported (holding it, and not
        letting go of it just then: releasing an object is not being in motion with it)."""
        if not self.timeline.held_at(name, e.t + 0.5):
            return False
        return not any(
            e.t - REPORT_SLACK_S <= m.end <= e.t + 1.5 for m in self.timeline.moves(name)
        )

    def cues(self, opp: Opportunity) -> list[SceneEvent]:
        """Valid cues for an opportunity, latest first."""
        if opp not in self._cues:
            self._cues[opp] = self._valid_cues(opp)
        return list(self._cues[opp])

    def _valid_cues(self, opp: Opportunity) -> list[SceneEvent]:
        bringing = self.catalog[opp.task].location == BRING
        key = self.vocab.key(opp.obj)
        out = []
        for e in self.events:
            about = key in self.profile(e).objects
            # A leftover's own release may be reported late; other cues must come before.
            hi = opp.t + (REPORT_SLACK_S if about else 1.0) if opp.leftover else opp.t
            # The report of letting go of the object itself may come before the tracker
            # settled on that release: it is the moment the person was done with it.
            lo = opp.lower
            if about and not bringing and self.profile(e).groups & RELEASE:
                lo -= LETGO_SLACK_S
            if not lo <= e.t < hi + 1e-9:
                continue
            if self._preemptable(e) or self._posture_unseen(e) or self._objects_unseen(e):
                continue
            if about and (bringing or self._busy_with(opp.obj, e)):
                continue
            out.append(e)
        return sorted(out, key=lambda e: e.t, reverse=True)

    def preferred(self, opp: Opportunity, phases: Sequence[Phase]) -> list[SceneEvent]:
        """An opportunity's valid cues, the one to write first. To bring something: the
        latest that leaves the robot time, or the beginning of the activity it came in when
        that activity foresaw the need (``_began``). To put something away or
        throw it out: the earliest reliable one after the person was last done with it (as
        soon as help is useful), then the rest, latest first. A cue is unreliable when an
        event like it was seen earlier, in the same phase (FSM) or that day (list), before
        the person used the object again: it did not mean they were done then."""
        cands = self.cues(opp)
        if not opp.leftover:  # a cue too close to the person's own move leaves no time to help
            timely = [c for c in cands if opp.t - c.t >= ROBOT_LEAD_S]
            cands = timely + [c for c in cands if c not in timely]
        if self.catalog[opp.task].location == BRING:
            first = self._began(opp, cands[0]) if cands else None
            return [first, *(c for c in cands if c is not first)] if first else cands
        key = self.vocab.key(opp.obj)
        own = [
            c
            for c in reversed(cands)
            if key in self.profile(c).objects and self._reliable(c, opp, phases)
        ]
        return own + [c for c in cands if c not in own]

    def _handed_over(self, opp: Opportunity) -> list[SceneEvent]:
        """To bring something when nothing valid was perceived since the last fetch: the
        reports of that fetch, when a task of the robot's brings what it fetched. A fetch is
        no cue of its own (the robot may make it, and the report is then not seen), but
        the predictor reads the robot's delivery of that object as the same moment
        (``pam.predictor.embedded``), so the cue holds whoever fetches it."""
        if self.catalog[opp.task].location != BRING or opp.lower <= 0:
            return []
        key = self.vocab.key(opp.obj)
        fetches = [
            (self.vocab.key(n), m)
            for n in self.timeline.objects
            if self.vocab.key(n) != key and self.r.task_of(n, BRING) is not None
            for m in self.timeline.moves(n)
            if abs(m.start - opp.lower) < 1e-6
        ]
        out = [
            e
            for fetched, m in fetches
            for e in self.events
            if m.start - 1.0 <= e.t <= min(m.end + REPORT_SLACK_S, opp.t - ROBOT_LEAD_S)
            and "take" in profile_text(e.caption, self.vocab).groups  # as the predictor reads it
            and fetched in self.profile(e).objects
            and key not in self.profile(e).objects
            and not self._objects_unseen(e)
        ]
        if out:
            self.notes.append(
                f"{self.catalog[opp.task].id} at {opp.t:.0f}s: cued on the fetch before it"
            )
        return sorted(out, key=lambda e: e.t, reverse=True)

    def _used_with(self, opp: Opportunity) -> set[str]:
        """The objects the person used a fetched object with, as it was held (named with it
        in the events reported then: what they poured it into, say)."""
        key = self.vocab.key(opp.obj)
        move = next((m for m in self.timeline.moves(opp.obj) if abs(m.start - opp.t) < 1e-6), None)
        if move is None:
            return set()
        return {
            o
            for e in self.events
            if move.start - 1.0 <= e.t <= move.end + REPORT_SLACK_S
            and key in self.profile(e).objects
            for o in self.profile(e).objects
            if o != key
        }

    def _began(self, opp: Opportunity, cue: SceneEvent) -> SceneEvent | None:
        """To bring something: when ``cue`` came during an activity that also served what
        the fetched object was then used with (one thing poured into a container the fetched
        one goes into next), the need was foreseeable as that activity began. The first
        valid cue reported then about both, if any."""
        partners = self._used_with(opp)
        named = self.profile(cue).objects
        for act in self.activities:
            key = self.vocab.key(act.name)
            if key not in named or not act.start <= cue.t <= act.end + REPORT_SLACK_S:
                continue
            began = [
                e
                for e in self.cues(opp)
                if act.start - REPORT_SLACK_S <= e.t < cue.t
                and key in self.profile(e).objects
                and not partners.isdisjoint(self.profile(e).objects)
            ]
            if began:
                return min(began, key=lambda e: e.t)
        return None

    def _reliable(self, cue: SceneEvent, opp: Opportunity, phases: Sequence[Phase]) -> bool:
        where = phase_at(phases, cue.t)
        sig = self.timeline.signature(cue.t)
        for e in self.events:
            if e.t >= opp.lower - 1e-6:
                break
            if e is cue:  # a release reported before the tracker settled it
                continue
            if self.kind == "fsm" and phase_at(phases, e.t) != where:
                continue
            if conflict(self.profile(cue), self.profile(e)):
                continue
            score = self.r.embedder.similarity(cue.caption, e.caption)
            score = with_signature(score, sig, self.timeline.signature(e.t))
            if score >= self.r.threshold:
                return False
        return True

    # --- phases ---------------------------------------------------------------------------

    def phases(self, prior: Memory | None = None) -> list[Phase]:
        """The day's phases in order (consecutive activities with one object merged). A
        phase starts when the event that announces it was perceived (the one its transition
        fires on), so a rule on that very event belongs to the phase it opens, as the
        predictor sees it. An object's activity that recurs after the same phase as its
        first occurrence of the day is the same state (a loop); after another phase it is
        another state (``context_id``), so one cue can call for different help in each.
        Where ``prior`` already goes from the phase before to a state of this object, that
        state it is, so a name holds from day to day (a day that misses an object's first
        context does not give the first name to the second)."""
        out = [Phase("arriving", 0.0, None)]
        known = _entered(prior)  # (state, object's phase id) -> the state it goes to
        came_from, goes_to = _neighbours(prior)  # state -> activities before / after it
        first_after: dict[str, str | None] = {}  # object -> what its first activity followed
        acts = self.activities
        for i, act in enumerate(acts):
            if act.name == out[-1].obj:
                continue
            before = out[-1].obj or out[-1].phase
            pid = known.get((out[-1].phase, phase_id(act.name)))
            if act.name not in first_after:
                taken = pid is None and _name_taken(acts, i, before, came_from, goes_to)
                first_after[act.name] = None if taken else before
            first = first_after[act.name]
            if pid is None:
                pid = context_id(act.name, before, first)
            event = self._announcing(act.start, act.name, BEGIN)
            start = max(out[-1].start, min(act.start, event.t)) if event else act.start
            after = before if "_after_" in pid else ""
            out.append(Phase(pid, start, event, act.name, after))
        left = self.timeline.left_at()
        if left is not None and left > out[-1].start and len(out) > 1:
            event = self._announcing(left, "", GO)
            start = max(out[-1].start, min(left, event.t)) if event else left
            out.append(Phase("leaving", start, event))
        return out

    def _announcing(self, t: float, name: str, classes: frozenset[str]) -> SceneEvent | None:
        """The event perceived as a phase began at ``t``: one about its object (``name``) and
        of the classes that begin something, preferably; never one the robot may pre-empt."""
        near = [
            e
            for e in self.events
            if t - REPORT_SLACK_S <= e.t <= t + REPORT_SLACK_S + 2.0 and not self._preemptable(e)
        ]
        if not near:  # nothing reported as it began: the next event that was
            near = [e for e in self.events if t < e.t <= t + 15.0 and not self._preemptable(e)]
            near = near[:1]
        if not near:
            return None
        key = self.vocab.key(name) if name else None

        def rank(e: SceneEvent) -> tuple:
            prof = self.profile(e)
            return (
                bool(key) and prof.first_object == key,
                bool(prof.groups & classes),
                not (prof.groups - classes),
                -abs(e.t - t),
            )

        return max(near, key=rank)

    # --- the update -----------------------------------------------------------------------

    def reflect(self, prior: Memory | None) -> Memory:
        phases = self.phases(prior) if self.kind == "fsm" else [Phase("arriving", 0.0, None)]
        rules = self._rules_by_phase(prior, phases)
        known = set(rules)  # the phases the prior memory has rules or a state for
        if isinstance(prior, FsmMemory):
            known |= set(prior.state_ids)
        for opp in self.opportunities():
            tid = self.catalog[opp.task].id
            cands = self.preferred(opp, phases) or self._handed_over(opp)
            if not cands:
                self.notes.append(f"{tid} at {opp.t:.0f}s: no valid cue")
                continue
            action = self.catalog[opp.task].action
            existing = [
                (ph, r)
                for ph, rs in rules.items()
                for r in rs
                if self.catalog.index_of(r.action) == opp.task
            ]
            if not existing:
                cue = cands[0]
                ph = phase_at(phases, cue.t) if self.kind == "fsm" else None
                rule = self._with_co_reported(
                    self._new_rule(cue, action, opp.end), cue, cands, opp, phases
                )
                rules.setdefault(ph, []).append(rule)
                self.notes.append(f"add {tid} on '{rule.trigger}' in {ph}")
                continue
            if self._fired_in_time(opp):
                if self.kind == "fsm":
                    self._recue(rules, existing, cands, phases, action, opp)
                    self._into_new_phase(rules, known, existing, cands, phases, action, opp)
                self._keep_alternatives(rules, cands, phases, opp)
                continue
            self._broaden(rules, existing, cands, phases, action, opp)
        self._remove_undone(phases, rules)
        self._apply_feedback(rules)
        return self._assemble(prior, rules, phases)

    def _provenance(self, cue: SceneEvent, t1: float) -> Provenance:
        """The evidence for a cue: the span from it to ``t1``, its words and its signature."""
        d = self.day.day
        return Provenance(
            day=d,
            t_start_s=round(cue.t, 1),
            t_end_s=round(max(cue.t, t1), 1),
            reflection=f"day{d}-{self.kind}",
            cue=cue.caption,
            signature=tuple(sorted(self.timeline.signature(cue.t))),
        )

    def _new_rule(self, cue: SceneEvent, action: str, t1: float) -> Rule:
        return Rule(
            trigger=cue.caption,
            action=action,
            meta=RuleMeta(provenance=(self._provenance(cue, t1),)),
        )

    def _with_cue(self, rule: Rule, cue: SceneEvent, t1: float) -> Rule:
        """``rule`` with ``cue`` as one more alternative, and its evidence up to ``t1``."""
        meta = rule.meta or RuleMeta()
        prov = self._provenance(cue, t1)
        return replace(
            rule.with_clause(cue.caption), meta=replace(meta, provenance=(*meta.provenance, prov))
        )

    def _covers(self, rule: Rule, event: SceneEvent) -> bool:
        cap = self.profile(event)
        for clause in rule.clauses:
            if conflict(profile_text(clause, self.vocab), cap):
                continue
            if self.r.embedder.similarity(clause, event.caption) >= self.r.threshold:
                return True
        return False

    def _asked_since(self, opp: Opportunity, since: float) -> float | None:
        """When the robot was first asked for ``opp``'s task from ``since`` until the person
        acted (a leftover: until a second after they left it), if it was."""
        end = opp.t + (1 if opp.leftover else 0)
        return min(
            (t for t, k in self.day.dispatches if k == opp.task and since <= t < end),
            default=None,
        )

    def _fired_at(self, opp: Opportunity) -> float | None:
        """When the robot was first asked for ``opp``'s task in time, if it was."""
        return self._asked_since(opp, opp.lower)

    def _fired_in_time(self, opp: Opportunity) -> bool:
        return self._fired_at(opp) is not None

    def _first_asked(self, opp: Opportunity) -> float | None:
        """When the robot was first asked for ``opp``'s task since the object last came to
        rest before the person acted, however early that was."""
        since = max((m.end for m in self.timeline.moves(opp.obj) if m.end < opp.t), default=0.0)
        return self._asked_since(opp, since)

    def _recue(self, rules, existing, cands, phases, action, opp) -> None:
        """A rule fired, but the person went through another phase before they acted: the
        routine changed (a new activity now comes between the cue and the person's move).
        The rule moves from the phase it first fired in to today's cue in that new phase
        (where the rule is already, it only leaves the phase it fired in)."""
        fired = self._first_asked(opp)
        cue = cands[0]
        if fired is None or cue.t <= fired:
            return
        ph, was = phase_at(phases, cue.t), phase_at(phases, fired)
        if ph == was:
            return
        kept = [r for r in rules.get(was, []) if self.catalog.index_of(r.action) != opp.task]
        if len(kept) == len(rules.get(was, [])):
            return  # what fired was not this phase's rule: leave it
        rules[was] = kept
        tid = self.catalog[opp.task].id
        if any(p == ph for p, _ in existing):
            self.notes.append(f"drop {tid} from {was}: it is due only in {ph} now")
            return
        rules.setdefault(ph, []).append(self._new_rule(cue, action, opp.end))
        self.notes.append(f"move {tid} from {was} to {ph} on '{cue.caption}'")

    def _with_co_reported(self, rule: Rule, cue: SceneEvent, cands, opp, phases) -> Rule:
        """``rule`` with the other valid cues reported about the same moment as ``cue`` (within
        ``CO_REPORT_S``, in the same phase) as alternatives, so that a day on which one of
        the reports is missed still gets the help: a lid 'opened' and the work on it
        'begun' at once. To bring something, the beginning of the activity that foresaw the
        need and the cue it stands for are alternatives too (``_began``). To put something
        away or throw it out, only reports about that object, and only reliable ones
        (``_reliable``: nothing like it was seen while the person still had use for it)."""
        ph = phase_at(phases, cue.t)
        storing = self.catalog[opp.task].location != BRING
        key = self.vocab.key(opp.obj)
        # To bring something, also the cue the beginning of an activity stands for, or the
        # beginning that stands for this cue (``_began``): a day may miss either report.
        same_activity: set[int] = set()
        if not storing:
            began = self._began(opp, cue)
            same_activity = {id(c) for c in cands if c is began or self._began(opp, c) is cue}
        for c in cands:
            if c is cue or phase_at(phases, c.t) != ph:
                continue
            if abs(c.t - cue.t) > CO_REPORT_S and id(c) not in same_activity:
                continue
            if len(rule.clauses) >= MAX_CLAUSES or self._covers(rule, c):
                continue
            if storing and not (key in self.profile(c).objects and self._reliable(c, opp, phases)):
                continue
            rule = self._with_cue(rule, c, opp.end)
            self.notes.append(f"alternative for {self.catalog[opp.task].id}: '{c.caption}'")
        return rule

    def _keep_alternatives(self, rules, cands, phases, opp) -> None:
        """A rule fired in time on a cue seen today: the valid cues reported with that one
        join it as alternatives (``_with_co_reported``)."""
        for ph, rs in rules.items():
            for k, rule in enumerate(rs):
                if self.catalog.index_of(rule.action) != opp.task:
                    continue
                cue = next((c for c in cands if self._covers(rule, c)), None)
                if cue is None or (self.kind == "fsm" and phase_at(phases, cue.t) != ph):
                    continue
                rs[k] = self._with_co_reported(rule, cue, cands, opp, phases)

    def _into_new_phase(self, rules, known, existing, cands, phases, action, opp) -> None:
        """A rule fired in time on a cue that today came in a phase the memory did not have
        (an activity seen for the first time, as an object handled on arriving): the rule
        is copied there, on today's cue, so that a day that goes through that phase again
        still gets the help."""
        cue = next((c for c in cands if any(self._covers(r, c) for _, r in existing)), None)
        if cue is None:
            return
        ph = phase_at(phases, cue.t)
        if ph in known or any(
            self.catalog.index_of(r.action) == opp.task for r in rules.get(ph, [])
        ):
            return
        rules.setdefault(ph, []).append(self._new_rule(cue, action, opp.end))
        self.notes.append(f"copy {self.catalog[opp.task].id} into the new {ph} on '{cue.caption}'")

    def _broaden(self, rules, existing, cands, phases, action, opp) -> None:
        tid = self.catalog[opp.task].id
        for cue in cands:
            ph = phase_at(phases, cue.t) if self.kind == "fsm" else None
            here = [r for p, r in existing if p == ph]
            if not here:  # the cue happens in a phase the rule is not in: duplicate it there
                rules.setdefault(ph, []).append(self._new_rule(cue, action, opp.end))
                self.notes.append(f"duplicate {tid} into {ph} on '{cue.caption}'")
                return
            rule = here[0]
            if self._covers(rule, cue):
                continue
            if len(rule.clauses) >= MAX_CLAUSES:
                return
            new = self._with_cue(rule, cue, opp.end)
            lst = rules[ph]
            lst[lst.index(rule)] = new
            self.notes.append(f"broaden {tid} in {ph} with '{cue.caption}'")
            return

    def _remove_undone(self, phases, rules) -> None:
        """A task the robot carried out and the person reverted: the rule that asked was wrong."""
        tl = self.timeline
        for out in self.day.robot:
            if out.outcome not in ("accepted", "succeeded"):
                continue
            task = self.catalog[out.task_index]
            names = [n for n in tl.objects if self.r.task_of(n, task.location) == out.task_index]
            dest = {BRING: ON_DESK, STORE: {"storage"}, DISCARD: {"trash"}}[task.location]
            for name in names:
                segs = tl.segments[name]
                delivered = next(
                    (
                        s.start
                        for i, s in enumerate(segs)
                        if s.start >= out.t
                        and s.place in dest
                        and i
                        and segs[i - 1].place == "gripper"
                    ),
                    None,
                )
                if delivered is None:
                    continue
                # Undone: the person's next move of it takes it away again, soon and without
                # using it first (pouring from what was brought, then putting it back, is
                # the routine, not a refusal of the help).
                first = next((m for m in tl.moves(name) if m.start > delivered), None)
                undone = (
                    first is not None
                    and first.start - delivered < UNDO_WINDOW_S
                    and first.source in dest
                    and first.to not in dest
                    and tl.split(first)[1] is None
                )
                if not undone:
                    continue
                ph = phase_at(phases, out.t) if self.kind == "fsm" else None
                before = len(rules.get(ph, []))
                rules[ph] = [
                    x
                    for x in rules.get(ph, [])
                    if self.catalog.index_of(x.action) != out.task_index
                ]
                if len(rules[ph]) < before:
                    self.notes.append(f"remove {task.id} from {ph}: the person undid it")

    def _apply_feedback(self, rules) -> None:
        """Remove the rules of the tasks a sentence asks the robot to stop (see the module
        docstring, step 5); note the sentences that changed nothing as unused."""
        for sentence in (s.strip() for s in _SENTENCE_END.split(self.day.feedback or "")):
            if not sentence:
                continue
            named = set(self.vocab.objects_in(sentence))
            tasks = [i for i, task in enumerate(self.catalog) if task.object in named]
            if not _STOP.search(sentence):
                self._unused(sentence, "it asks the robot to stop nothing")
                continue
            if not tasks:
                self._unused(sentence, "it names no object of the task catalogue")
                continue
            removed = False
            for i in tasks:
                for ph in rules:
                    kept = [r for r in rules[ph] if self.catalog.index_of(r.action) != i]
                    if len(kept) < len(rules[ph]):
                        self.notes.append(f"feedback: remove {self.catalog[i].id} from {ph}")
                        removed = True
                    rules[ph] = kept
            if not removed:
                self._unused(sentence, "no rule in the memory moves what it names")

    def _unused(self, sentence: str, why: str) -> None:
        self.unused_feedback.append(sentence)
        self.notes.append(f"feedback unused ({why}): {sentence}")

    def _rules_by_phase(self, prior: Memory | None, phases) -> dict[str | None, list[Rule]]:
        out: dict[str | None, list[Rule]] = {}
        if isinstance(prior, FsmMemory) and self.kind == "fsm":
            for s in prior.states:
                out[s.id] = list(s.rules)
        elif isinstance(prior, ListMemory) and self.kind == "list":
            out[None] = list(prior.rules)
        elif prior is not None:  # a memory of the other kind: keep its rules, re-homed
            home = phases[0].phase if self.kind == "fsm" else None
            for ph, r in prior.iter_rules():
                out.setdefault(ph if self.kind == "fsm" and ph else home, []).append(r)
        return out

    def _assemble(self, prior, rules, phases) -> Memory:
        if self.kind == "list":
            return ListMemory(rules=tuple(r for rs in rules.values() for r in rs))
        states: dict[str, State] = {}
        if isinstance(prior, FsmMemory):
            states = {s.id: s for s in prior.states}
        for p in phases:
            states.setdefault(p.phase, State(id=p.phase, description=_describe(p)))
        for a, b in zip(phases, phases[1:], strict=False):
            st = states[a.phase]
            if b.phase in {t.to for t in st.next} or b.phase == a.phase:
                continue
            if b.first:
                meta = RuleMeta(provenance=(self._provenance(b.first, b.first.t),))
                step = Transition(to=b.phase, on=b.first.caption, meta=meta)
            else:  # nothing perceived as it began: the cue it is entered on elsewhere, so
                # that a phase new today does not become a dead end on a day like this
                step = next((t for s in states.values() for t in s.next if t.to == b.phase), None)
                if step is None:
                    continue
            states[a.phase] = replace(st, next=(*st.next, step))
        for ph, rs in rules.items():
            ph = ph or phases[0].phase
            states[ph] = (
                replace(states[ph], rules=tuple(rs))
                if ph in states
                else State(id=ph, rules=tuple(rs))
            )
        initial = prior.initial_state if isinstance(prior, FsmMemory) else phases[0].phase
        return FsmMemory(initial_state=initial, states=tuple(states.values()))


def _move_location(source: str, to: str) -> str | None:
    """The catalogue location of the task that would make a move of the person's from
    ``source`` to ``to`` for them (fetch, put back, throw away), or None."""
    if source == "storage" and to != "storage":
        return BRING
    if to in ("storage", "trash"):
        return STORE if to == "storage" else DISCARD
    return None


def _entered(prior: Memory | None) -> dict[tuple[str, str], str]:
    """(state, 'with_<object>') -> the first state of that object ``prior`` goes to from it."""
    out: dict[tuple[str, str], str] = {}
    if isinstance(prior, FsmMemory):
        for st in prior.states:
            for t in st.next:
                out.setdefault((st.id, t.to.split("_after_")[0]), t.to)
    return out


def _name_taken(acts, i: int, before: str, came_from, goes_to) -> bool:
    """Whether the plain state name of ``acts[i]``, the object's first activity of the day
    (after ``before``), belongs to another context. Only where the prior memory enters that
    state after other activities than ``before``; then it does if the object's activity
    comes back later today after one of those (that later one is the known state: what is
    carried in on arriving is not the same thing used after another activity), or if what
    follows it today is not what follows the known state either (a book closed before
    leaving is not the one opened before the work). A new activity inserted before a known
    one (a routine change) keeps the known one's name: what follows it is the same."""
    name = acts[i].name
    known = came_from.get(phase_id(name), set())
    if not known or _base(before) in known:
        return False
    later = {_base(acts[j - 1].name) for j in range(i + 1, len(acts)) if acts[j].name == name}
    if later & known:
        return True
    nxt = next((a.name for a in acts[i + 1 :] if a.name != name), "leaving")
    then = goes_to.get(phase_id(name), set())
    return bool(then) and _base(nxt) not in then


def _base(activity: str) -> str:
    """'jar' for the activity or state 'jar', 'with_jar' or 'with_jar_after_x'."""
    return phase_id(activity.split("_after_")[0].removeprefix("with_")).removeprefix("with_")


def _neighbours(prior: Memory | None) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """What ``prior`` enters each state after, and what it goes on to from it, as the
    activities those states are busy with ('jar' for 'with_jar' and 'with_jar_after_x')."""
    came_from: dict[str, set[str]] = {}
    goes_to: dict[str, set[str]] = {}
    if isinstance(prior, FsmMemory):
        for st in prior.states:
            goes_to[st.id] = {_base(t.to) for t in st.next}
            for t in st.next:
                came_from.setdefault(t.to, set()).add(_base(st.id))
    return came_from, goes_to


def _describe(p: Phase) -> str:
    if p.phase == "arriving":
        return "The person arrives and settles at the desk."
    if p.phase == "leaving":
        return "The person gets up and leaves the desk."
    busy = f"The person is busy with the {p.obj.replace('_', ' ')}"
    if not p.after:
        return busy + "."
    if p.after == "arriving":
        return f"{busy} as they arrive."
    return f"{busy} again, after the {p.after.replace('_', ' ')}."

"""The ``embedded`` reflector: appendix F's rules applied by an algorithm to the day's logs.

No model server. It reads the perceived scene events (what a camera-based perception
module reported), the action log (what the person and the robot did) and System 2's
decisions, and writes the next memory:

1. **Phases** (FSM only): the day is segmented by the person's sustained activities: a
   durative activity of a new kind (pouring, eating, typing, wiping, drinking, ...) starts
   a new phase, named by that activity; the time before the first one is ``arriving`` and
   the time after the person stands up to go is ``leaving``. A phase that recurs is the
   same state (working -> cleaning_up -> working is a loop). Transitions fire on the
   first event of the next phase.
2. **Take-over opportunities**: every pick-and-place the person performed that is a
   catalogue task (fetching an object from storage, putting it back, throwing it away),
   and every used-up object the person left on the desk whose catalogue task would clear
   it. Rules only ever mirror these (never invented actions).
3. **Cues**: for each opportunity, the latest event before the person acted that the person
   produces whether or not the robot helps (never fetching, taking, putting back or
   throwing away, which the robot may pre-empt; never a robot event), and not one in which
   the person is in motion with the rule's own object (same-object triggers are
   forbidden; releasing it, "finishes pouring the cereal", is allowed for putting it away).
   The rule goes into the phase in which its cue occurred.
4. **Updates**: a rule whose action the person still did themselves, with no dispatch of
   it in time, is broadened with the latest valid cue it does not cover yet (the old cues
   stay), or duplicated into the phase where today's cue happened; a rule that fired and
   was undone by the person is removed; feedback that asks the robot not to handle an
   object removes the rules that do; nothing is removed because it did not occur today.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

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
from pam.predictor.cues import conflict, profile
from pam.predictor.matcher import DEFAULT_THRESHOLD, Embedder
from pam.reflector.reflection import DayMaterial, MemoryKind, Reflection
from pam.sim.actions import ActionRecord
from pam.sim.dataset import Day, load_day
from pam.sim.events import SceneEvent

# A person action that a catalogue task can take over, and where it leaves the object.
TAKEOVER = {
    "fetch_from_storage": "next to the person",
    "put_back": "in the designated storage area",
    "throw_away": "in the trash can",
}
# Events the robot may pre-empt: a trigger on them might never be observed once it helps.
PREEMPTABLE = {"take", "fetch_from_storage", "put_back", "throw_away"}
# Events in which the person is in motion with the objects named.
IN_MOTION = {"take", "fetch_from_storage", "put_back", "throw_away", "pour_start", "eat_start",
             "drink_start", "use_start", "wipe_start", "take_pill"}  # fmt: skip
# Sustained activities and the phase each starts.
PHASE_OF = {"pour": "preparing_food", "eat": "eating", "drink": "drinking", "type": "working",
            "wipe": "cleaning_up", "use": "using_objects", "take_pill": "taking_medication"}  # fmt: skip
DESCRIPTIONS = {
    "arriving": "The person arrives and settles at the desk.",
    "preparing_food": "The person prepares food.",
    "eating": "The person eats.",
    "drinking": "The person drinks.",
    "working": "The person works on the laptop.",
    "cleaning_up": "The person cleans up.",
    "using_objects": "The person uses objects on the desk.",
    "taking_medication": "The person takes their medication.",
    "leaving": "The person gets up and leaves the desk.",
}
USED_UP = {"used", "empty"}
MAX_CLAUSES = 6  # a trigger longer than this stops growing (it would match almost anything)
_NEGATION = re.compile(r"\b(don'?t|do not|never|stop|no need|not)\b", re.IGNORECASE)


@dataclass(frozen=True)
class Opportunity:
    """A moment the robot could have taken over: ``task`` before ``t`` (when the person acted)."""

    task: int
    t: float
    lower: float  # cues before this are about an earlier use of the object
    leftover: bool  # an object left on the desk, not an action the person performed


@dataclass(frozen=True)
class Segment:
    phase: str
    start: float
    first_caption: str


def _person_events(day: Day) -> list[SceneEvent]:
    return sorted((e for e in day.events if e.actor == "person"), key=lambda e: e.time)


def segment(events: Sequence[SceneEvent]) -> list[Segment]:
    """The day's phases in order (consecutive duplicates merged)."""
    segs = [Segment("arriving", 0.0, "")]
    for e in events:
        base = e.kind.removesuffix("_start")
        phase = None
        if e.kind in ("stand_up", "leave") and segs[-1].phase != "arriving":
            phase = "leaving"
        elif (e.kind.endswith("_start") or e.kind == "take_pill") and base in PHASE_OF:
            phase = PHASE_OF[base]
        if phase and phase != segs[-1].phase and segs[-1].phase != "leaving":
            segs.append(Segment(phase, e.time, e.caption))
    return segs


def phase_at(segs: Sequence[Segment], t: float) -> str:
    current = segs[0].phase
    for s in segs:
        if s.start <= t:
            current = s.phase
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
        self._objects = {i: self._object_names(i) for i in range(len(catalog))}

    def _object_names(self, i: int) -> set[str]:
        t = self.catalog[i]
        names = {t.object, *t.aliases}
        return {n.replace(" ", "_") for n in names} | {n for n in names}

    # --- the Reflector protocol ---------------------------------------------------------

    def reflect(self, day: DayMaterial, prior: Memory | None) -> Reflection:
        start = time.perf_counter()
        if day.day_dir is None:
            return Reflection(prior, error="bad_input: the embedded reflector needs the day folder")
        try:
            logs = load_day(Path(day.day_dir), check_frames=False)
            memory = self._reflect(logs, day, prior)
        except ValueError as exc:  # a bad day folder: keep the prior memory
            return Reflection(prior, error=f"bad_input: {exc}", wall_s=time.perf_counter() - start)
        return Reflection(memory, reasoning=self._notes_text(), wall_s=time.perf_counter() - start)

    # --- internals ----------------------------------------------------------------------

    def _task_of(self, obj: str, location: str) -> int | None:
        for i, t in enumerate(self.catalog):
            if t.location == location and obj in self._objects[i]:
                return i
        return None

    def opportunities(self, day: Day) -> list[Opportunity]:
        events = _person_events(day)
        person = [a for a in day.actions if a.actor == "person"]
        out: list[Opportunity] = []
        last_fetch = 0.0  # what made the person want X happened after they got the previous thing
        for a in person:
            loc = TAKEOVER.get(a.kind)
            if loc is None or not a.objects:
                continue
            task = self._task_of(a.objects[0], loc)
            if task is not None:
                lower = self._lower(events, a.objects[0], a.t_start)
                if a.kind == "fetch_from_storage":
                    lower = max(lower, last_fetch)
                out.append(Opportunity(task, a.t_start, lower, False))
            if a.kind == "fetch_from_storage":
                last_fetch = a.t_start
        out.extend(self._leftovers(day, person, events))
        return sorted(out, key=lambda o: o.t)

    def _lower(self, events: Sequence[SceneEvent], obj: str, t: float) -> float:
        """The last time before ``t`` the person was in motion with ``obj`` (0 if never)."""
        times = [e.time for e in events if e.time < t and e.kind in IN_MOTION and obj in e.objects]
        return max(times, default=0.0)

    def _leftovers(
        self, day: Day, person: Sequence[ActionRecord], events: Sequence[SceneEvent]
    ) -> list[Opportunity]:
        """Used-up objects the person set down and never touched again."""
        out = []
        for i, a in enumerate(person):
            for obj, state in a.sets.items():
                if state not in USED_UP:
                    continue
                later = [b for b in person[i + 1 :] if obj in b.objects]
                if later and any(b.kind in TAKEOVER for b in later):
                    continue  # the person cleared it: that is an action opportunity instead
                placed = [b for b in later if b.kind in ("place", "set_aside")]
                when = placed[0].t_end if placed else a.t_end
                for loc in ("in the trash can", "in the designated storage area"):
                    task = self._task_of(obj, loc)
                    if task is not None:
                        out.append(Opportunity(task, when, self._lower(events, obj, when), True))
                        break
        return out

    def cues(self, day: Day, opp: Opportunity) -> list[SceneEvent]:
        """Valid cues for an opportunity, latest first."""
        task = self.catalog[opp.task]
        names = self._objects[opp.task]
        bringing = task.location == "next to the person"
        out = []
        for e in _person_events(day):
            if not (opp.lower <= e.time < opp.t or (opp.leftover and e.time == opp.t)):
                continue
            if e.kind in PREEMPTABLE or e.kind == "ongoing":
                continue
            same = bool(names & set(e.objects))
            if same and (bringing or e.kind in IN_MOTION):
                continue
            out.append(e)
        return sorted(out, key=lambda e: e.time, reverse=True)

    def _covers(self, rule: Rule, caption: str) -> bool:
        cap = profile(caption)
        for clause in rule.clauses:
            if conflict(profile(clause), cap):
                continue
            if self.embedder.similarity(clause, caption) >= self.threshold:
                return True
        return False

    def _fired_in_time(self, decisions: Sequence[tuple[float, int]], opp: Opportunity) -> bool:
        return any(
            k == opp.task and opp.lower <= t < opp.t + (1 if opp.leftover else 0)
            for t, k in decisions
        )

    def _reflect(self, day: Day, material: DayMaterial, prior: Memory | None) -> Memory:
        self._notes: list[str] = []
        segs = segment(_person_events(day))
        rules = self._rules_by_phase(prior)
        order = [s.phase for s in segs]
        for opp in self.opportunities(day):
            cands = self.cues(day, opp)
            if not cands:
                self._notes.append(f"{self.catalog[opp.task].id} at {opp.t:.0f}s: no valid cue")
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
                ph = phase_at(segs, cue.time) if self.kind == "fsm" else None
                rules.setdefault(ph, []).append(
                    self._new_rule(cue.caption, action, material.day, cue.time, opp.t)
                )
                self._notes.append(f"add {self.catalog[opp.task].id} on '{cue.caption}' in {ph}")
                continue
            if self._fired_in_time(material.decisions, opp):
                continue
            self._broaden(rules, existing, cands, segs, action, material.day, opp)
        self._remove_undone(day, segs, rules)
        self._apply_feedback(material.feedback, rules)
        return self._assemble(prior, rules, segs, order)

    def _new_rule(self, cue: str, action: str, day: int, t0: float, t1: float) -> Rule:
        prov = Provenance(
            day=day,
            t_start_s=round(t0, 1),
            t_end_s=round(max(t0, t1), 1),
            reflection=f"day{day}-{self.kind}",
        )
        return Rule(trigger=cue, action=action, meta=RuleMeta(provenance=(prov,)))

    def _broaden(self, rules, existing, cands, segs, action, day, opp) -> None:
        tid = self.catalog[opp.task].id
        for cue in cands:
            ph = phase_at(segs, cue.time) if self.kind == "fsm" else None
            here = [r for p, r in existing if p == ph]
            if not here:  # the cue happens in a phase the rule is not in: duplicate it there
                rules.setdefault(ph, []).append(
                    self._new_rule(cue.caption, action, day, cue.time, opp.t)
                )
                self._notes.append(f"duplicate {tid} into {ph} on '{cue.caption}'")
                return
            rule = here[0]
            if self._covers(rule, cue.caption):
                continue
            if len(rule.clauses) >= MAX_CLAUSES:
                return
            new = rule.with_clause(cue.caption)
            meta = rule.meta or RuleMeta()
            prov = Provenance(
                day=day,
                t_start_s=round(cue.time, 1),
                t_end_s=round(opp.t, 1),
                reflection=f"day{day}-{self.kind}",
            )
            new = replace(new, meta=replace(meta, provenance=(*meta.provenance, prov)))
            lst = rules[ph]
            lst[lst.index(rule)] = new
            self._notes.append(f"broaden {tid} in {ph} with '{cue.caption}'")
            return

    def _remove_undone(self, day: Day, segs, rules) -> None:
        """A robot pick-and-place the person reverted: the rule that asked for it was wrong."""
        robot = [a for a in day.actions if a.actor == "robot" and a.result == "done" and a.objects]
        person = [
            a
            for a in day.actions
            if a.actor == "person" and a.reaction and a.kind not in ("skip", "wait")
        ]
        dest = {
            "near_person": "next to the person",
            "storage": "in the designated storage area",
            "trash": "in the trash can",
        }
        for r in robot:
            task = self._task_of(r.objects[0], dest.get(r.destination or "", ""))
            if task is None:
                continue
            undone = any(p.t_start >= r.t_end and r.objects[0] in p.objects for p in person)
            if not undone:
                continue
            ph = phase_at(segs, r.t_start) if self.kind == "fsm" else None
            before = len(rules.get(ph, []))
            rules[ph] = [x for x in rules.get(ph, []) if self.catalog.index_of(x.action) != task]
            if len(rules[ph]) < before:
                self._notes.append(f"remove {self.catalog[task].id} from {ph}: the person undid it")

    def _apply_feedback(self, feedback: str, rules) -> None:
        for sentence in re.split(r"[.!?;\n]+", feedback or ""):
            if not _NEGATION.search(sentence):
                continue
            low = sentence.lower()
            for i in range(len(self.catalog)):
                if any(n.replace("_", " ") in low for n in self._objects[i]):
                    for ph in rules:
                        kept = [r for r in rules[ph] if self.catalog.index_of(r.action) != i]
                        if len(kept) < len(rules[ph]):
                            self._notes.append(f"feedback: remove {self.catalog[i].id} from {ph}")
                        rules[ph] = kept

    def _rules_by_phase(self, prior: Memory | None) -> dict[str | None, list[Rule]]:
        out: dict[str | None, list[Rule]] = {}
        if isinstance(prior, FsmMemory) and self.kind == "fsm":
            for s in prior.states:
                out[s.id] = list(s.rules)
        elif isinstance(prior, ListMemory) and self.kind == "list":
            out[None] = list(prior.rules)
        elif prior is not None:  # a memory of the other kind: keep its rules, re-homed
            for ph, r in prior.iter_rules():
                out.setdefault(ph if self.kind == "fsm" else None, []).append(r)
        return out

    def _assemble(self, prior, rules, segs, order) -> Memory:
        if self.kind == "list":
            return ListMemory(rules=tuple(r for rs in rules.values() for r in rs))
        states: dict[str, State] = {}
        if isinstance(prior, FsmMemory):
            states = {s.id: s for s in prior.states}
        for s in segs:
            states.setdefault(
                s.phase,
                State(id=s.phase, description=DESCRIPTIONS.get(s.phase, s.phase.replace("_", " "))),
            )
        for a, b in zip(segs, segs[1:], strict=False):
            st = states[a.phase]
            if b.phase not in {t.to for t in st.next} and b.phase != a.phase:
                states[a.phase] = replace(
                    st, next=(*st.next, Transition(to=b.phase, on=b.first_caption))
                )
        for ph, rs in rules.items():
            if ph is None:  # rules from a list memory: put them where today's day starts
                ph = segs[0].phase
            states[ph] = (
                replace(states[ph], rules=tuple(rs))
                if ph in states
                else State(id=ph, rules=tuple(rs))
            )
        initial = prior.initial_state if isinstance(prior, FsmMemory) else segs[0].phase
        return FsmMemory(initial_state=initial, states=tuple(states.values()))

    def _notes_text(self) -> str:
        return "\n".join(self._notes)

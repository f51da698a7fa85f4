"""The ``embedded`` backend of System 2: perceived scene events and sentence embeddings, no model server.

It reads the events perceived in the same window a VLM would see as frames (their
captions, and their structured fields where perception gives them) and follows the same
memory semantics as the prompts:

- FSM memory: it tracks the phase through the transitions: an event matching a
  transition's ``on`` out of the current phase moves it on; one matching a transition out
  of a phase the current one leads to moves there (the transition into that phase was
  missed), unless the event is also like one that enters the current phase, or begins
  nothing (arriving, sitting down, letting go of something: no sign of what the person is
  now busy with). A match of a transition further away never moves it: phases that recur
  in other contexts share their entry cues. The rules of the current phase fire on an
  ordinary match, and so do those of the phases it leads to (a phase's first cue may be
  seen before its entry is) and of the phase just left, for the events up to the one that
  left it; rules of other phases never do (the same cue may call for other help there).
  The current phase's rules rank first among cues seen at the same time.
- List memory: every rule, everywhere, on an ordinary match.
- No memory: only generic common sense (``generic_memory``), on a strong match.

Among the rules that match (the action must be a catalogue task) and the tasks still due,
the one whose cue came last wins; the others follow as alternatives (the decision step takes
the first the safety rules allow).

A task whose rule fired stays due after its cue has left the window, as a VLM would still
see it in its frames, while all of these hold (``_Due``):

- no longer than the rule's own evidence says help stayed useful: the longest span from a
  cue to the person acting in its provenance, plus ``HOLD_SLACK_S`` (a rule without
  provenance is not held at all, so hand-written and baseline memories behave as before);
- the tracker still sees the task's object where it was when the cue fired (not yet where
  the task would put it), and nobody holds or touches it (the person has not started
  doing it); a person seated when the cue fired is still seated;
- no later event has the person taking, putting back or throwing away that object;
- its cue, while still in the window, still matches the rule once the tracker has settled
  what changed around it (the same words about an object that turned into another state
  than the cue's are withdrawn a tick later; ``pam.predictor.matcher.with_signature``).

A cue whose provenance saw an object turn into a visible state ('<object>:state>empty'),
or the person sit down or get up ('posture>seated'), is also met by the tracker seeing the
same change when no event about it (the object; the posture) was reported around it (perception misses reports; the scene state still shows the
change): once the new state has held ``SILENT_HOLD_S``, the change counts as the cue, at
the ordinary threshold, from the time it happened. A change that did not last that long is
a tracker's glitch. ``wake_at`` tells a gate in front when such a change will be ripe.

A cue of the person fetching an object is also met when the robot brought that object
next to the person (a succeeded task in the window's robot outcomes): the robot's help
removes the person's fetch, and the reflector cues a bring on a fetch only where nothing
else was perceived before it.

The same bound holds for a rule whose cue is still in the window: a rule with provenance
does not fire on a cue older than that. By then the person had acted on every day it
records; a robot that starts now (after a task that kept it busy, say) races them for the
object. A released task is not held again on a cue older than its release. Candidates are ranked
by the time of their cue, the most recent first (the freshest need, as the paper's labels
rank overlapping windows), then, on one cue, the task whose evidence says the person did it
soonest after it (the earliest deadline), then by score.
Hard safety rules are not applied here: ``SafetyFilter`` applies them to every backend.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from pam.memory.catalog import NO_ACT, TaskCatalog
from pam.memory.model import FsmMemory, ListMemory, Memory, Rule, split_clauses
from pam.perception import Observation, SceneEvent
from pam.perception.timeline import SETTLE_S, SIGNATURE_AFTER_S, SIGNATURE_BEFORE_S, Timeline
from pam.predictor.cues import CueProfile, Vocabulary, profile_event, profile_text
from pam.predictor.matcher import (
    DEFAULT_THRESHOLD,
    VETOED,
    TriggerMatcher,
    cue_signatures,
    with_signature,
)
from pam.predictor.prediction import Prediction
from pam.predictor.safety import destination
from pam.predictor.window import WINDOW_S

# Near-verbatim: the upper part of the measured paraphrase scores (0.48-0.97, see
# pam.predictor.matcher); used where the prompts say "only if clearly appropriate".
STRONG_THRESHOLD = 0.8
# A fired task stays due this much longer than its rule's evidence says help was useful
# (events are reported up to 3 s late), and never longer than HOLD_MAX_S after its cue.
HOLD_SLACK_S = 3.0
HOLD_MAX_S = 60.0
# An object's visible state seen to change with no event about it reported (the report
# was missed) stands for a cue that recorded that change once the new state has held this
# long: past the settling of the tracker, and past the reports that come a little late.
SILENT_HOLD_S = SIGNATURE_AFTER_S + SETTLE_S
# Event classes in which the person does a task's move themselves.
_DOING = frozenset({"take", "store", "trash"})
# Event classes that begin no activity: where the person is, and letting go of something.
_NO_ENTRY = frozenset({"arrive", "sit", "stand", "leave", "stop", "place"})


def _changed(signature: frozenset[str]) -> frozenset[str]:
    """The tokens of a signature that an unreported change can stand for: an object turning
    into another visible state, the person sitting down or getting up."""
    return frozenset(x for x in signature if ":state>" in x or x.startswith("posture>"))


def _provenance_spans(rule: Rule) -> list[float]:
    """The spans from a cue to the person acting that ``rule``'s provenance records."""
    return [p.t_end_s - p.t_start_s for p in (rule.meta.provenance if rule.meta else ())]


def soonest_span(rule: Rule) -> float:
    """The shortest span from a cue to the person acting that ``rule``'s provenance
    records (how soon after its cue the person may do the task themselves); 0 without
    provenance."""
    return min(_provenance_spans(rule), default=0.0)


def hold_span(rule: Rule) -> float:
    """How long after its cue ``rule``'s task stays due at most: the longest span from a cue
    to the person acting that its provenance records, plus slack; 0 without provenance."""
    spans = _provenance_spans(rule)
    if not spans:
        return 0.0
    return min(HOLD_MAX_S, max(spans) + HOLD_SLACK_S)


def _seated(window: Observation) -> bool:
    """Whether the tracker sees the person seated at the window's tick."""
    return window.state is not None and window.state.posture == "seated"


@dataclass(frozen=True)
class _Due:
    """A task whose rule fired: until when it may stay due, and the scene it fired in."""

    cue_t: float
    until: float
    place: str | None  # where the tracker saw the task's object when the cue fired
    seated: bool  # whether the tracker saw the person seated then
    rule: int  # the position of the rule that fired


def generic_memory(catalog: TaskCatalog) -> ListMemory:
    """Common sense with no knowledge of this user: put away what the person is done with.

    Built from the catalogue alone (no routine, no labels), in this module's own words:
    every task that stores or discards an object gets cues of the person being finished
    with that object. Tasks that bring something to the person get none, as nothing in a
    generic scene says what this person wants next.
    """
    rules = []
    for task in catalog:
        obj = task.parsed.object_key
        if task.location == "in the designated storage area":
            cues = (f"The person has no more use for the {obj}", f"The {obj} is left unused")
        elif task.location == "in the trash can":
            cues = (f"The person has used up the {obj}", f"The used {obj} is left lying there")
        else:
            continue
        rules.append(Rule(trigger=" or ".join(cues), action=task.action))
    return ListMemory(rules=tuple(rules))


@dataclass(frozen=True)
class EmbeddedConfig:
    threshold: float = DEFAULT_THRESHOLD  # an ordinary match (current phase, list memory)
    strong_threshold: float = STRONG_THRESHOLD  # the no-memory baseline's common sense
    window_s: float = WINDOW_S

    def __post_init__(self) -> None:
        if not 0 < self.threshold <= self.strong_threshold <= 1:
            raise ValueError(
                f"need 0 < threshold <= strong_threshold <= 1, got {self.threshold}, {self.strong_threshold}"
            )
        if self.window_s <= 0:
            raise ValueError(f"window_s must be positive, got {self.window_s}")


class EmbeddedPredictor:
    """A ``TaskPredictor`` that needs no model server (the default for the demo and CI)."""

    def __init__(
        self,
        catalog: TaskCatalog,
        memory: Memory | None = None,
        config: EmbeddedConfig | None = None,
        *,
        matcher: TriggerMatcher | None = None,
    ) -> None:
        self.catalog = catalog
        self.config = config or EmbeddedConfig()
        self._matcher = matcher or TriggerMatcher()
        # The objects the guard can name: the catalogue's, then whatever perception reports.
        self.vocab = Vocabulary(catalog)
        self._matcher.vocab = self.vocab
        self._lock = threading.Lock()
        self._memory: Memory | None = None
        self._state: str | None = None
        self._last_t = -math.inf
        self._signatures: dict[int, frozenset] = {}
        self._sig_cache: dict[tuple[float, str], frozenset] = {}  # final signatures, per day
        self._fresh: dict[tuple[float, str], frozenset] = {}
        self._due: dict[int, _Due] = {}  # fired tasks that may stay due
        self._released: dict[int, float] = {}  # task -> when its hold last ended
        self._spans: dict[int, float] = {}  # rule position -> its hold span
        self._soonest: dict[int, float] = {}  # rule position -> its soonest span
        # rule position -> (cue, its signature, its ``_changed`` tokens) of the cues that saw
        # an object change state or the person's posture change
        self._state_cues: dict[int, list[tuple[str, frozenset[str], frozenset[str]]]] = {}
        # unreported changes: (when, 'object:state>new' or 'posture>new', what changed around it)
        self._silent: list[tuple[float, str, frozenset[str]]] = []
        self._wake: float | None = None  # when a pending unreported change will have held
        self._next: dict[str, frozenset[str]] = {}  # phase -> the phases it leads to
        self._left: tuple[str | None, float] = (None, -math.inf)  # phase last left, and when
        self._entries: dict[str, tuple[str, ...]] = {}  # phase -> the cues that enter it
        self._about: dict[str, str] = {}  # phase -> its description (what the person does)
        self._phase_objects: set[str] = set()  # objects of the events seen in this phase
        self.calls = 0
        self.set_memory(memory)

    @property
    def state(self) -> str | None:
        """The phase the person is believed to be in (FSM memory only)."""
        return self._state

    def set_memory(self, memory: Memory | None) -> None:
        with self._lock:
            self._memory = memory
            self._matcher.set_memory(memory if memory is not None else generic_memory(self.catalog))
            self._spans = {k: hold_span(r) for k, (_, _, r) in enumerate(self._matcher.rules)}
            self._soonest = {k: soonest_span(r) for k, (_, _, r) in enumerate(self._matcher.rules)}
            self._state_cues = {}
            for k, (_, _, r) in enumerate(self._matcher.rules):
                pairs = zip(r.clauses, cue_signatures(r.clauses, r.meta), strict=True)
                found = [(c, sig, _changed(sig)) for c, sig in pairs if _changed(sig)]
                if found:
                    self._state_cues[k] = found
            self._due.clear()
            self._next = (
                {st.id: frozenset(t.to for t in st.next) for st in memory.states}
                if isinstance(memory, FsmMemory)
                else {}
            )
            self._entries = {}
            self._about = {}
            if isinstance(memory, FsmMemory):
                self._about = {st.id: st.description for st in memory.states}
                for st in memory.states:
                    for t in st.next:
                        self._entries[t.to] = (*self._entries.get(t.to, ()), *split_clauses(t.on))
            if isinstance(memory, FsmMemory):
                if self._state not in memory.state_ids:
                    self._state = memory.initial_state
            else:
                self._state = None

    def reset(self) -> None:
        with self._lock:
            self._last_t = -math.inf
            self._sig_cache.clear()
            self._due.clear()
            self._released.clear()
            self._left = (None, -math.inf)
            self._phase_objects = set()
            self._state = (
                self._memory.initial_state if isinstance(self._memory, FsmMemory) else None
            )

    def predict(self, window: Observation) -> Prediction:
        with self._lock:
            self.calls += 1
            recent = [
                e
                for e in window.events
                if e.t > window.t - self.config.window_s and e.t <= window.t
            ]
            self.vocab.add(o for e in recent for o in e.objects)
            if window.state is not None:
                self.vocab.add(o.name for o in window.state.objects)
            self._signatures = self._changes(window, recent)
            self._silent = self._silent_changes(window)
            if isinstance(self._memory, FsmMemory):
                self._follow_transitions([e for e in recent if e.t > self._last_t])
            self._release(window, [e for e in recent if e.t > self._last_t])
            self._last_t = max(self._last_t, window.t)
            return self._decide(recent, window)

    def _changes(self, window: Observation, recent: list[SceneEvent]) -> dict[int, frozenset]:
        """What the tracker saw change around each recent event (when the memory can use it).

        An event's signature is final once the tracker has had time to see its changes;
        until then it is recomputed each tick from the window's recent reports."""
        if not window.states or not self._matcher.has_signatures:
            return {}
        settled = window.t - SIGNATURE_AFTER_S - 2 * SETTLE_S
        todo = [e for e in recent if (e.t, e.caption) not in self._sig_cache]
        if todo:
            lo = min(e.t for e in todo) - SIGNATURE_BEFORE_S - 2 * SETTLE_S
            timeline = Timeline([s for s in window.states if s.t >= lo])
            for e in todo:
                sig = timeline.signature(e.t)
                if e.t <= settled:
                    self._sig_cache[(e.t, e.caption)] = sig
                else:
                    self._fresh[(e.t, e.caption)] = sig
        out = {}
        for e in recent:
            key = (e.t, e.caption)
            out[id(e)] = self._sig_cache.get(key) or self._fresh.get(key, frozenset())
        self._fresh.clear()
        return out

    def _silent_changes(self, window: Observation) -> list[tuple[float, str, frozenset[str]]]:
        """The changes in the window that a rule's cue recorded (an object's visible state,
        the person's posture) and that no event reported since a little before them is about
        (the report was missed), once the new value has held ``SILENT_HOLD_S``: (when, the
        change's token, what changed around it). A change that has not held that long yet
        sets ``wake_at``."""
        self._wake = None
        if not self._state_cues or not window.states:
            return []
        lo = window.t - self.config.window_s
        timeline = Timeline(
            [s for s in window.states if s.t >= lo - SIGNATURE_BEFORE_S - 2 * SETTLE_S]
        )
        wanted = {
            x for cues in self._state_cues.values() for _, _, changed in cues for x in changed
        }
        # (token prefix, settled (time, value) changes, the object key; None: the posture)
        series: list[tuple[str, list, str | None]] = [
            (f"{name}:state>", changes, self.vocab.key(name))
            for name, changes in timeline.looks.items()
        ]
        series.append(("posture>", timeline.postures, None))
        profiles: list[tuple[float, CueProfile]] | None = None  # read once, when needed

        def reports(p: CueProfile, key: str | None) -> bool:
            return key in p.objects if key is not None else bool(p.groups & {"sit", "stand"})

        out = []
        for prefix, changes, key in series:
            ends = [t for t, _ in changes[2:]] + [math.inf]
            for (_, was), (t, now), end in zip(changes, changes[1:], ends, strict=False):
                token = f"{prefix}{now}"
                if was == now or not now or t <= lo or token not in wanted:
                    continue
                if end - t < SILENT_HOLD_S:
                    continue  # it did not last: a tracker's glitch
                if profiles is None:
                    profiles = [(e.t, profile_event(e, self.vocab)) for e in window.events]
                if any(et >= t - SIGNATURE_BEFORE_S and reports(p, key) for et, p in profiles):
                    continue  # reported: the cue is matched on that event's words
                if window.t - t < SILENT_HOLD_S - 1e-6:
                    due = t + SILENT_HOLD_S
                    self._wake = due if self._wake is None else min(self._wake, due)
                    continue
                out.append((t, token, timeline.signature(t)))
        return out

    @property
    def wake_at(self) -> float | None:
        """When this predictor's answer may change with nothing new in its input: a state
        change it saw that no event reported, once it has held ``SILENT_HOLD_S`` (a gate in
        front asks it again then; ``pam.predictor.gate``). None when nothing is pending."""
        return self._wake

    def _silent_hit(self, pos: int) -> tuple[float, float, str] | None:
        """The latest unreported state change that stands for one of rule ``pos``'s cues: the
        cue saw the same object turn into the same state (and nothing the signatures
        disagree on). (when, the ordinary threshold as its score, why), or None."""
        best = None
        for clause, sig, turned in self._state_cues.get(pos, ()):
            for t, token, seen in self._silent:
                if token not in turned or not turned <= seen:
                    continue
                if with_signature(self.config.threshold, sig, seen) <= VETOED:
                    continue
                if best is None or t > best[0]:
                    what = ", ".join(sorted(turned))
                    best = (
                        t,
                        self.config.threshold,
                        f"unreported {what}, as at the cue '{clause}'",
                    )
        return best

    def _sigs(self, events: list[SceneEvent]) -> list[frozenset] | None:
        if not self._signatures:
            return None
        return [self._signatures.get(id(e), frozenset()) for e in events]

    # --- internals ---------------------------------------------------------------------

    def _follow_transitions(self, new_events: list[SceneEvent]) -> None:
        """Move through the FSM on each new event, in time order (see ``_move``)."""
        assert isinstance(self._memory, FsmMemory)
        for event in sorted(new_events, key=lambda e: e.t):
            prof = profile_event(event, self.vocab)
            objects = set() if prof.by_robot else set(prof.objects)  # the robot's own work
            matches = self._matcher.match_transitions([event], self._sigs([event]))
            moved = self._move(
                [
                    (
                        src,
                        tr.to,
                        m.score if src == self._state or self._may_skip_on(tr.on, prof) else VETOED,
                    )
                    for (src, _, tr), m in zip(self._matcher.transitions, matches, strict=True)
                ],
                may_skip=not self._continues_phase(objects),
            )
            if moved is not None and moved != self._state:
                self._left = (self._state, event.t)
                self._state = moved
                self._phase_objects = set()
            else:
                self._phase_objects |= objects

    def _may_skip_on(self, cue: str, event: CueProfile) -> bool:
        """Whether ``event`` may stand for the missed entry cue ``cue`` of a phase further on.
        Not an event that begins nothing (``_NO_ENTRY``): one that only says where the
        person is (arriving, sitting down, getting up, leaving) or that they let go of
        something, unless the cue says so too: walking up with an object and putting it
        down is no sign that the person is now in the phase of using it, further on."""
        said = event.groups & _NO_ENTRY
        return not said or bool(self._matcher.cue_profile(cue).groups & said)

    def _continues_phase(self, objects: set[str]) -> bool:
        """Whether an event about ``objects`` goes on with the current phase: one of them is
        named by a cue that enters the phase (opening a box, then working with it) or is the
        first object its description names (what the person is busy with in it), and no event
        about another object was seen since (the person may then have gone through a phase
        whose entry was missed)."""
        entry = {
            o
            for cue in self._entries.get(self._state or "", ())
            for o in profile_text(cue, self.vocab).objects
        }
        entry.update(profile_text(self._about.get(self._state or "", ""), self.vocab).objects[:1])
        return bool(objects & entry) and self._phase_objects <= entry

    def _move(self, scored: list[tuple[str, str, float]], may_skip: bool = True) -> str | None:
        """The phase an event moves to, from (source, target, score) of every transition,
        on an ordinary match: out of the current phase; else out of a phase it leads to
        (the transition into that one was missed), unless the event is also like one that
        enters the current phase or goes on with its object (``may_skip`` False): then it
        goes on with this phase and skips nothing (working with a box just opened is not
        the box's phase that comes back later, after another). Never on a
        match elsewhere: phases that recur in other contexts share their entry cues, and a
        jump on one of them loses the phase for good."""
        need = self.config.threshold
        if not may_skip or any(to == self._state and score >= need for _, to, score in scored):
            ahead: frozenset[str] = frozenset()
        else:
            ahead = self._next.get(self._state or "", frozenset())
        here = [(score, to) for src, to, score in scored if src == self._state and score >= need]
        skip = [(score, to) for src, to, score in scored if src in ahead and score >= need]
        best = max(here or skip, default=None)
        return best[1] if best else None

    def _object_place(self, index: int, window: Observation) -> tuple[str | None, bool]:
        """Where the tracker sees task ``index``'s object now, and whether it is held."""
        if window.state is None:
            return None, False
        key = self.catalog[index].object
        held = any(self.vocab.key(h) == key for h in window.state.held)
        for o in window.state.objects:
            if self.vocab.key(o.name) == key:
                return o.place, held or o.place == "hand"
        return None, held

    def _release(self, window: Observation, new_events: list[SceneEvent]) -> None:
        """Drop the fired tasks that are no longer due (see the module docstring)."""
        if not self._due:
            return
        doing = [p for p in (profile_event(e, self.vocab) for e in new_events) if not p.by_robot]
        doing = [p for p in doing if p.groups & _DOING]
        stood_up = window.state is not None and not _seated(window)
        for k, due in list(self._due.items()):
            place, held = self._object_place(k, window)
            obj = self.catalog[k].object
            if (
                window.t > due.until
                or held
                or (due.place is not None and place is not None and place != due.place)
                or (due.seated and stood_up)
                or any(obj in p.objects for p in doing)
            ):
                del self._due[k]
                self._released[k] = window.t

    def _handed(self, window: Observation) -> list[tuple[float, str]]:
        """(when, object key) of what the robot brought next to the person in the window."""
        out = []
        for o in window.robot:
            if o.outcome == "succeeded" and 0 <= o.task_index < len(self.catalog):
                task = self.catalog[o.task_index]
                if destination(task.location) == "near_person":
                    out.append((o.t, task.object))
        return out

    def _brought(self, rule: Rule, handed: list[tuple[float, str]]) -> tuple[float, str] | None:
        """The latest of ``handed`` that stands for one of ``rule``'s cues: a cue of the
        person taking an object (fetching it) is met when the robot brought it instead
        (the reflector writes such a cue only where nothing else was seen; see
        ``pam.reflector.embedded``). (when, the cue), or None."""
        best = None
        for clause in rule.clauses:
            prof = self._matcher.cue_profile(clause)
            if "take" not in prof.groups or prof.by_robot:
                continue
            for t, key in handed:
                if key in prof.objects and (best is None or t > best[0]):
                    best = (t, clause)
        return best

    def _decide(self, recent: list[SceneEvent], window: Observation) -> Prediction:
        observation = recent[-1].caption if recent else "Nothing new happened in the last seconds."
        handed = self._handed(window) if self._memory is not None else []
        if not recent and not self._due and not handed and not self._silent:
            return Prediction.no_act(observation=observation, reasoning="no recent events")
        # task -> (its cue's time, nearness of its phase, score), and why
        found: dict[int, tuple[tuple[float, int, float], str, float | None]] = {}
        fresh = self.config.threshold if self._memory is not None else None
        matches = self._matcher.match_rules(recent, self._sigs(recent), fresh)
        for pos, ((state, _, rule), m) in enumerate(zip(self._matcher.rules, matches, strict=True)):
            index = self.catalog.index_of(rule.action)
            if index is None:
                continue
            hit = None
            if m.caption_index >= 0:
                hit = (
                    recent[m.caption_index].t,
                    m.score,
                    f"'{m.caption}' matches the cue '{m.cue}'",
                )
            brought = self._brought(rule, handed) if handed else None
            if brought is not None and (
                hit is None or hit[1] < self.config.threshold or brought[0] > hit[0]
            ):
                why = f"the robot brought what the cue '{brought[1]}' fetches"
                hit = (brought[0], self.config.threshold, why)
            if self._silent and (hit is None or hit[1] < self.config.threshold):
                hit = self._silent_hit(pos) or hit
            if hit is None:
                continue
            cue_t, score, said = hit
            span = self._spans.get(pos, 0.0)
            if span > 0 and window.t - cue_t > span:
                continue  # later than the person ever waited: they are about to act
            near = self._nearness(state, cue_t)
            if near is None or score < near[1]:
                continue
            # On one cue, the task the person did soonest after it comes first.
            key = (cue_t, -near[0], -self._spans.get(pos, 0.0), score)
            if index not in found or key > found[index][0]:
                why = f"{near[2]}: {said} ({score:.2f})"
                found[index] = (key, why, self._start_by(pos, cue_t))
            self._hold(index, cue_t, self._spans.get(pos, 0.0), window, pos)
        self._withdrawn(recent, matches, window)
        rank = {k: v[0] for k, v in found.items()}
        for k, due in self._due.items():
            rank.setdefault(k, (due.cue_t, -2, -math.inf, -math.inf))
        if not rank:
            where = f" in phase {self._state}" if self._state else ""
            return Prediction.no_act(observation=observation, reasoning=f"no rule fires{where}")
        order = sorted(rank, key=lambda k: rank[k], reverse=True)
        top = order[0]
        if top in found:
            _, why, start_by = found[top]
        else:
            due = self._due[top]
            why = f"still due {window.t - due.cue_t:.0f} s after a cue at {due.cue_t:.0f} s"
            start_by = self._start_by(due.rule, due.cue_t)
        return Prediction(
            observation=observation,
            reasoning=why,
            task_index=top,
            alternatives=tuple(order[1:]),
            start_by=start_by,
        )

    def _start_by(self, pos: int, cue_t: float) -> float | None:
        """When the person may do rule ``pos``'s task themselves at the soonest, after a
        cue at ``cue_t`` (``soonest_span``); None without provenance."""
        soonest = self._soonest.get(pos, 0.0)
        return cue_t + soonest if soonest > 0 else None

    def _nearness(self, state: str | None, cue_t: float) -> tuple[int, float, str] | None:
        """Whether a rule of phase ``state`` may fire on a cue seen at ``cue_t``: how near
        its phase is to the tracked one (0: this phase, a list memory, common sense; 1: a
        phase this one leads to, whose cue may be seen before its entry is, or the phase
        just left, for the events up to the one that left it), the score its cue needs, and
        where it comes from; None for a phase further away (what a cue means there is not
        what it means here)."""
        cfg = self.config
        if self._memory is None:
            return 0, cfg.strong_threshold, "common sense"
        if not isinstance(self._memory, FsmMemory):
            return 0, cfg.threshold, "list memory"
        if state == self._state:
            return 0, cfg.threshold, f"phase {state}"
        if state in self._next.get(self._state or "", ()):
            return 1, cfg.threshold, f"phase {state} (next after {self._state})"
        left, at = self._left
        if state == left and cue_t <= at + 1e-6:
            return 1, cfg.threshold, f"phase {state} (left at {at:.0f} s)"
        return None

    def _withdrawn(self, recent: list[SceneEvent], matches, window: Observation) -> None:
        """Release a held task whose cue, still in the window, no longer matches its rule: what
        the tracker has seen settle since says it was something else (the object turned into
        another state than the one the cue recorded)."""
        for k, due in list(self._due.items()):
            if not any(abs(e.t - due.cue_t) < 1e-6 for e in recent):
                continue
            if matches[due.rule].score < self.config.threshold:
                del self._due[k]
                self._released[k] = window.t

    def _hold(self, index: int, cue_t: float, span: float, window: Observation, rule: int) -> None:
        """Keep task ``index``, asked for by rule ``rule``, due after its cue at ``cue_t`` (for
        ``span`` s at most)."""
        if span <= 0 or cue_t < self._released.get(index, -math.inf):
            return
        old = self._due.get(index)
        if old is not None and old.cue_t >= cue_t:
            return
        place, held = self._object_place(index, window)
        if held or (place is not None and place == destination(self.catalog[index].location)):
            return
        self._due[index] = _Due(cue_t, cue_t + span, place, _seated(window), rule)


__all__ = [
    "NO_ACT",
    "HOLD_MAX_S",
    "HOLD_SLACK_S",
    "STRONG_THRESHOLD",
    "WINDOW_S",
    "EmbeddedConfig",
    "EmbeddedPredictor",
    "generic_memory",
    "hold_span",
    "soonest_span",
]

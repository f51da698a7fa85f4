"""The ``embedded`` backend of System 2: perceived scene events and sentence embeddings, no model server.

It reads the events perceived in the same window a VLM would see as frames (their
captions, and their structured fields where perception gives them) and follows the same
memory semantics as the prompts:

- FSM memory: it tracks the phase through the transitions (an event matching a
  transition's ``on`` out of the current phase moves it on; a strong match of another
  phase's transition re-synchronises it). The current phase's rules fire on an ordinary
  match; rules of other phases only on a strong one.
- List memory: every rule, everywhere, on an ordinary match.
- No memory: only generic common sense (``generic_memory``), on a strong match.

Among the rules that match, the best score wins; the action must be a catalogue task.
Hard safety rules are not applied here: ``SafetyFilter`` applies them to every backend.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from pam.memory.catalog import NO_ACT, TaskCatalog
from pam.memory.model import FsmMemory, ListMemory, Memory, Rule
from pam.perception import Observation, SceneEvent
from pam.perception.timeline import SETTLE_S, SIGNATURE_AFTER_S, SIGNATURE_BEFORE_S, Timeline
from pam.predictor.cues import Vocabulary
from pam.predictor.matcher import DEFAULT_THRESHOLD, TriggerMatcher
from pam.predictor.prediction import Prediction
from pam.predictor.window import WINDOW_S

# Near-verbatim: the upper part of the measured paraphrase scores (0.48-0.97, see
# pam.predictor.matcher); used where the prompts say "only if clearly appropriate".
STRONG_THRESHOLD = 0.8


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
    strong_threshold: float = STRONG_THRESHOLD  # other phases, and the no-memory baseline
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
            if isinstance(memory, FsmMemory):
                if self._state not in memory.state_ids:
                    self._state = memory.initial_state
            else:
                self._state = None

    def reset(self) -> None:
        with self._lock:
            self._last_t = -math.inf
            self._sig_cache.clear()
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
            if isinstance(self._memory, FsmMemory):
                self._follow_transitions([e for e in recent if e.t > self._last_t])
            self._last_t = max(self._last_t, window.t)
            return self._decide(recent)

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

    def _sigs(self, events: list[SceneEvent]) -> list[frozenset] | None:
        if not self._signatures:
            return None
        return [self._signatures.get(id(e), frozenset()) for e in events]

    # --- internals ---------------------------------------------------------------------

    def _follow_transitions(self, new_events: list[SceneEvent]) -> None:
        """Move through the FSM on each new event, in time order."""
        assert isinstance(self._memory, FsmMemory)
        cfg = self.config
        for event in sorted(new_events, key=lambda e: e.t):
            matches = self._matcher.match_transitions([event], self._sigs([event]))
            here: list[tuple[float, str]] = []
            elsewhere: list[tuple[float, str]] = []
            for (src, _, tr), m in zip(self._matcher.transitions, matches, strict=True):
                if src == self._state and m.score >= cfg.threshold:
                    here.append((m.score, tr.to))
                elif src != self._state and m.score >= cfg.strong_threshold:
                    elsewhere.append((m.score, tr.to))
            best_here = max(here, default=None)
            best_elsewhere = max(elsewhere, default=None)
            if best_here is not None:
                self._state = best_here[1]
            elif best_elsewhere is not None:
                self._state = best_elsewhere[1]

    def _decide(self, recent: list[SceneEvent]) -> Prediction:
        cfg = self.config
        observation = recent[-1].caption if recent else "Nothing new happened in the last seconds."
        if not recent:
            return Prediction.no_act(observation=observation, reasoning="no recent events")
        found: dict[int, tuple[float, str]] = {}  # task -> its best score and why
        for (state, _, rule), m in zip(
            self._matcher.rules, self._matcher.match_rules(recent, self._sigs(recent)), strict=True
        ):
            if self._memory is None:
                need, where = cfg.strong_threshold, "common sense"
            elif isinstance(self._memory, FsmMemory):
                here = state == self._state
                need = cfg.threshold if here else cfg.strong_threshold
                where = f"phase {state}" + (
                    "" if here else f" (strong match outside {self._state})"
                )
            else:
                need, where = cfg.threshold, "list memory"
            if m.score < need:
                continue
            index = self.catalog.index_of(rule.action)
            if index is None:
                continue
            if index not in found or m.score > found[index][0]:
                reason = f"{where}: '{m.caption}' matches the cue '{m.cue}' ({m.score:.2f})"
                found[index] = (m.score, reason)
        if not found:
            where = f" in phase {self._state}" if self._state else ""
            return Prediction.no_act(observation=observation, reasoning=f"no rule fires{where}")
        ranked = sorted(found, key=lambda k: -found[k][0])
        return Prediction(
            observation=observation,
            reasoning=found[ranked[0]][1],
            task_index=ranked[0],
            alternatives=tuple(ranked[1:]),
        )


__all__ = [
    "NO_ACT",
    "STRONG_THRESHOLD",
    "WINDOW_S",
    "EmbeddedConfig",
    "EmbeddedPredictor",
    "generic_memory",
]

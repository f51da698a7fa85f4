"""Ask the model less: a gate in front of any ``TaskPredictor`` that calls it only on news.

The paper asks the VLM once per 1 Hz tick. Most ticks bring nothing the last call had not
seen: the same events in the window, the same perceived scene, the same phase. The model
is then asked the same question again and (up to sampling) gives the same answer.
``GatedPredictor`` asks the model only when the tick's ``Observation`` holds something new
since its last call, and otherwise repeats that call's prediction.

What counts as new (``Reason``; the first that holds is the tick's reason):

- ``first``: no call yet since ``reset`` (the start of the day).
- ``memory``: ``set_memory`` gave a new memory since the last call.
- ``retry``: the last call's answer was an error (a timeout, no JSON): it is no answer.
- ``event``: a perceived scene event in the window that no earlier call saw.
- ``outcome``: a robot outcome the robot's own decision does not explain (refused,
  succeeded, failed). ``dispatched`` and ``accepted`` are the echo of the decision this
  gate let through, and not news.
- ``scene``: what the tracker reports, once it has held ``SETTLE_S`` (as
  ``pam.perception.timeline`` believes a report), differs from what it reported at the
  last call: the person's posture, hands and activity, each object's place, contact and
  visible state (``scene_key``; positions and timestamps are ignored). A glitch shorter
  than that is no news; a change is news the tick it is believed, which is also when
  what changed around an event (its signature) is known.
- ``phase``: the phase the wrapped predictor tracks in an FSM memory (its ``state``)
  differs from what it was after the last call (a new memory can reset it between calls).
- ``evidence``: the last call chose a task and an event it saw has left the window:
  the evidence for acting is gone, ask again. (When it chose NO_ACT, events leaving the
  window cannot make a rule fire, and NO_ACT stands.)
- ``blind``: the window has no tracker report, so a change could go unseen (frames
  only, or a captioner with no tracker): every such tick goes to the model.
- ``wake``: the wrapped predictor said its answer may change by now with nothing new in
  its input (its ``wake_at``: the embedded backend, after a state change that no event
  reported, once that change has held long enough to act on).
- ``heartbeat``: ``max_skip_s`` has passed since the last call (off by default).

Two things a gate might try to guess it leaves to the model: whether a new event is close
to some rule's cue (every new event is asked: the gate has no matcher of its own, and one
that guessed wrong would silence a rule), and when a pending task's window opens (a
repeated decision goes through the hard rules each tick, below).

Why repeat the last decision rather than answer NO_ACT: the skipped tick's input is the
last call's, so its answer is the one the model would give again; a cue seen at t still
holds at t+1 while its event stays in the window, and the ungated model keeps answering
the task on every one of those ticks. A pending task (due, but vetoed because the person
holds the object) stays pending the same way: the repeated prediction goes through
``decide`` and the hard safety rules on every tick, with that tick's scene, so it is
dispatched the tick the veto lifts, as the ungated model's would be.

A repeated dispatch is not dispatched twice: the hard rules see every tick's decision,
and ``SafetyFilter`` vetoes a task that is already running on System 1 (``decide``'s
``running_task``, which ``PredictorLoop`` tracks) or whose object is already where the
task leaves it. When the task ends, its outcome is news and the model is asked again.

The gate reads only what System 2 may see (the Observation's events, tracker report and
robot outcomes; the wrapped predictor's phase) and knows nothing of any scenario. It
counts ``ticks``, ``model_calls`` (the calls let through), ``skipped`` and the calls per
reason (``reasons``), over its whole life (``reset`` does not clear them).
"""

from __future__ import annotations

import threading
from collections import Counter
from dataclasses import dataclass
from typing import Any, Literal

from pam.memory.model import Memory
from pam.perception import Observation, SceneEvent, SceneState
from pam.perception.timeline import SETTLE_S
from pam.predictor.prediction import Prediction, TaskPredictor

Reason = Literal[
    "first",
    "memory",
    "retry",
    "event",
    "outcome",
    "scene",
    "phase",
    "evidence",
    "blind",
    "wake",
    "heartbeat",
]
REASONS: tuple[str, ...] = Reason.__args__  # type: ignore[attr-defined]
# Outcomes that are the robot's own decision coming back, not news from the world.
ECHO_OUTCOMES = frozenset({"dispatched", "accepted"})
# Event keys are kept this long after their time (seconds): longer than any window.
SEEN_KEEP_S = 120.0


@dataclass(frozen=True)
class GateConfig:
    """The gate's settings."""

    # Ask at least this often (s) even when nothing changed; None: only on news. A safety
    # net for perception that misses changes; each second of it costs 1/max_skip_s calls.
    max_skip_s: float | None = None

    def __post_init__(self) -> None:
        if self.max_skip_s is not None and self.max_skip_s <= 0:
            raise ValueError(f"max_skip_s must be positive or None, got {self.max_skip_s}")


def _event_key(e: SceneEvent) -> tuple[float, str, str]:
    return (round(e.t, 3), e.caption, e.kind)


def scene_key(state: SceneState | None) -> tuple | None:
    """What a tracker report says, without where exactly or when (two reports that say the
    same give the same key)."""
    if state is None:
        return None
    objects = tuple(sorted((o.name, o.place, o.touched, o.state) for o in state.objects))
    return (state.posture, tuple(sorted(state.holding)), state.activity, objects)


def model_calls(predictor: TaskPredictor) -> int | None:
    """The model calls ``predictor`` counts itself (a gate's), or None when it asks its
    model on every tick (then the ticks are the calls)."""
    calls = getattr(predictor, "model_calls", None)
    return calls if isinstance(calls, int) else None


def calls_since(predictor: TaskPredictor, before: int | None, ticks: int) -> int:
    """Model calls since ``before`` (``model_calls`` then) over ``ticks`` ticks: the gate's
    count where it keeps one, else one call per tick."""
    after = model_calls(predictor)
    return ticks if after is None else after - (before or 0)


def settled_scene(window: Observation, settle_s: float = SETTLE_S) -> tuple | None:
    """The ``scene_key`` the window's tracker reports have agreed on for ``settle_s`` up to
    the tick, or None while the latest one is still settling (a tracker glitch, or a change
    not yet believed: ``pam.perception.timeline`` believes a report once it has held)."""
    states = window.states or ((window.state,) if window.state is not None else ())
    if not states:
        return None
    key = scene_key(states[-1])
    since = states[-1].t
    for s in reversed(states):
        if scene_key(s) != key:
            break
        since = s.t
    return key if window.t - since >= settle_s - 1e-6 else None


class GatedPredictor:
    """A ``TaskPredictor`` that calls ``inner`` only on ticks with something new (module doc).

    Counters: ``ticks`` (predict calls), ``model_calls`` (calls let through to ``inner``),
    ``skipped`` (ticks answered by repeating) and ``reasons`` (calls per ``Reason``);
    ``last_reason`` is the latest tick's reason, None when it was skipped.
    """

    def __init__(self, inner: TaskPredictor, config: GateConfig | None = None) -> None:
        self.inner = inner
        self.config = config or GateConfig()
        self._lock = threading.Lock()
        self.ticks = 0
        self.model_calls = 0
        self.reasons: Counter[str] = Counter()
        self.last_reason: str | None = None
        self._clear()

    def _clear(self) -> None:
        self._last: Prediction | None = None
        self._last_t = 0.0
        self._seen: dict[tuple[float, str, str], float] = {}  # event key -> its time
        self._evidence: frozenset[tuple[float, str, str]] = frozenset()
        self._outcomes: set[tuple[float, int, str]] = set()
        self._scene: tuple | None = None
        self._phase: str | None = None
        self._memory_changed = False

    # --- what the wrapped predictor shows -------------------------------------------

    @property
    def state(self) -> str | None:
        """The wrapped predictor's phase (FSM memory), for the decision's log."""
        return getattr(self.inner, "state", None)

    @property
    def stats(self) -> Any:
        """The wrapped predictor's cost counters (tokens of a VLM client), or None."""
        return getattr(self.inner, "stats", None)

    @property
    def skipped(self) -> int:
        """Ticks answered by repeating the last prediction."""
        return self.ticks - self.model_calls

    @property
    def call_fraction(self) -> float:
        """Model calls per tick so far (1.0 before the first tick)."""
        return self.model_calls / self.ticks if self.ticks else 1.0

    # --- the TaskPredictor contract -------------------------------------------------

    def set_memory(self, memory: Memory | None) -> None:
        self.inner.set_memory(memory)
        with self._lock:
            self._memory_changed = True

    def reset(self) -> None:
        """A new day: forget what was seen, so the first tick is asked (counters kept)."""
        self.inner.reset()
        with self._lock:
            self._clear()

    def predict(self, window: Observation) -> Prediction:
        """``inner``'s answer when the window holds news, else the last answer repeated."""
        with self._lock:
            self.ticks += 1
            reason = self._news(window)
            self.last_reason = reason
            if reason is None:
                assert self._last is not None
                return self._last
            self.model_calls += 1
            self.reasons[reason] += 1
            self._remember(window)
        # Outside the lock: the call may be a slow model request.
        prediction = self.inner.predict(window)
        with self._lock:
            self._last = prediction
            self._last_t = window.t
            self._phase = self.state
            self._evidence = frozenset(_event_key(e) for e in window.events)
        return prediction

    # --- internals ------------------------------------------------------------------

    def _news(self, window: Observation) -> str | None:
        """Why this tick must go to the model, or None when the last answer still holds."""
        last = self._last
        if last is None:
            return "first"
        if self._memory_changed:
            return "memory"
        if last.error is not None:
            return "retry"
        keys = [_event_key(e) for e in window.events]
        if any(k not in self._seen for k in keys):
            return "event"
        if any(
            (r.t, r.task_index, r.outcome) not in self._outcomes
            for r in window.robot
            if r.outcome not in ECHO_OUTCOMES
        ):
            return "outcome"
        if window.state is None:
            return "blind"
        settled = settled_scene(window)
        if settled is not None and settled != self._scene:
            return "scene"
        if self.state != self._phase:
            return "phase"
        if not last.is_no_act and not self._evidence <= set(keys):
            return "evidence"
        wake = getattr(self.inner, "wake_at", None)
        if isinstance(wake, float) and self._last_t < wake <= window.t + 1e-6:
            return "wake"
        skip = self.config.max_skip_s
        if skip is not None and window.t - self._last_t >= skip:
            return "heartbeat"
        return None

    def _remember(self, window: Observation) -> None:
        """What the call about to be made sees, so the next ticks can tell what is new."""
        self._memory_changed = False
        for e in window.events:
            self._seen[_event_key(e)] = e.t
        for k in [k for k, t in self._seen.items() if t < window.t - SEEN_KEEP_S]:
            del self._seen[k]
        self._outcomes = {(r.t, r.task_index, r.outcome) for r in window.robot}
        settled = settled_scene(window)
        if settled is not None:
            self._scene = settled

    def __repr__(self) -> str:
        return (
            f"GatedPredictor({type(self.inner).__name__}, ticks={self.ticks}, "
            f"model_calls={self.model_calls}, skipped={self.skipped})"
        )


__all__ = [
    "ECHO_OUTCOMES",
    "REASONS",
    "GateConfig",
    "GatedPredictor",
    "Reason",
    "calls_since",
    "model_calls",
    "scene_key",
]

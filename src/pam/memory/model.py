"""The two memory kinds of the paper, as immutable values.

FSM memory (section 3.2, Fig. 17): ``initial_state`` and ``states``; each state has an
``id``, a ``description``, ``rules`` of ``{trigger, action}`` and ``next`` transitions of
``{to, on}``. List memory (the ablation, Fig. 18): ``rules`` only.

A trigger is one or more observable cues joined by `` or ``. The reflector broadens a
trigger by appending a cue and never drops the old ones, so ``Rule.with_clause`` keeps
every existing clause.

Beyond the paper, a rule may carry ``RuleMeta`` (provenance and counters). It is part of
the stored value but not of what a prompt shows unless asked.

Values are frozen dataclasses holding tuples, so a version read from the store cannot be
changed by accident; build a new one with ``dataclasses.replace`` or the helpers here.
Construct them through ``pam.memory.codec`` (which validates) when the data comes from
outside.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Literal

_OR = re.compile(r"(?:^|\s+)or(?:\s+|$)", re.IGNORECASE)


def split_clauses(trigger: str) -> tuple[str, ...]:
    """The cues of a trigger: 'A or B or C' -> ('A', 'B', 'C'). Whitespace is collapsed."""
    return tuple(" ".join(c.split()) for c in _OR.split(trigger.strip()))


def join_clauses(clauses: tuple[str, ...] | list[str]) -> str:
    return " or ".join(clauses)


def _clause_key(clause: str) -> str:
    return " ".join(clause.lower().rstrip(".").split())


@dataclass(frozen=True)
class Provenance:
    """The span of one day's video that justified a rule, and the reflection that wrote it.

    ``cue`` is the trigger clause (or transition event) this evidence added, and
    ``signature`` what perception saw change as it happened (tokens such as
    'jug:hand>near_person', 'posture>seated'; ``pam.perception.timeline``): a description of
    the moment in no one's words, for backends that compare it with what they see.
    """

    day: int  # 1-based
    t_start_s: float
    t_end_s: float
    reflection: str = ""
    cue: str = ""
    signature: tuple[str, ...] = ()


@dataclass(frozen=True)
class RuleMeta:
    """Optional bookkeeping: where the rule came from and how it fared."""

    provenance: tuple[Provenance, ...] = ()
    times_fired: int = 0
    times_undone: int = 0


@dataclass(frozen=True)
class Rule:
    """A production rule: when the trigger is observed, dispatch the action."""

    trigger: str
    action: str
    meta: RuleMeta | None = None

    @property
    def clauses(self) -> tuple[str, ...]:
        return split_clauses(self.trigger)

    def with_clause(self, clause: str) -> Rule:
        """This rule with ``clause`` appended by ``or``; unchanged if an equal cue is present."""
        clause = " ".join(clause.split())
        if not clause:
            raise ValueError("cannot add an empty cue to a trigger")
        if _clause_key(clause) in {_clause_key(c) for c in self.clauses}:
            return self
        return replace(self, trigger=f"{self.trigger} or {clause}")

    def without_meta(self) -> Rule:
        return replace(self, meta=None) if self.meta is not None else self


@dataclass(frozen=True)
class Transition:
    """Move to state ``to`` when the event ``on`` is observed."""

    to: str
    on: str
    meta: RuleMeta | None = None  # where the event came from (provenance), like a rule's


@dataclass(frozen=True)
class State:
    """One phase of the routine, its rules and its outgoing transitions."""

    id: str
    description: str = ""
    rules: tuple[Rule, ...] = ()
    next: tuple[Transition, ...] = ()

    @property
    def is_terminal(self) -> bool:
        return not self.next


@dataclass(frozen=True)
class FsmMemory:
    """PAM proper: a finite-state machine over the user's activity phases."""

    initial_state: str
    states: tuple[State, ...] = field(default_factory=tuple)
    kind: Literal["fsm"] = field(default="fsm", init=False)

    def state(self, state_id: str) -> State:
        for s in self.states:
            if s.id == state_id:
                return s
        raise KeyError(f"no state {state_id!r}; states: {[s.id for s in self.states]}")

    @property
    def state_ids(self) -> list[str]:
        return [s.id for s in self.states]

    def iter_rules(self) -> Iterator[tuple[str, Rule]]:
        """Every (state id, rule) pair, in order."""
        for s in self.states:
            for r in s.rules:
                yield s.id, r

    @property
    def n_rules(self) -> int:
        return sum(len(s.rules) for s in self.states)

    def replace_state(self, new: State) -> FsmMemory:
        """This memory with the state of the same id replaced (or appended if new)."""
        if new.id in self.state_ids:
            states = tuple(new if s.id == new.id else s for s in self.states)
        else:
            states = (*self.states, new)
        return replace(self, states=states)


@dataclass(frozen=True)
class ListMemory:
    """The flat-list ablation: rules with no phases."""

    rules: tuple[Rule, ...] = ()
    kind: Literal["list"] = field(default="list", init=False)

    def iter_rules(self) -> Iterator[tuple[str | None, Rule]]:
        for r in self.rules:
            yield None, r

    @property
    def n_rules(self) -> int:
        return len(self.rules)


Memory = FsmMemory | ListMemory

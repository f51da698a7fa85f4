"""A structural diff between two memories: what a reflection changed (the paper's Fig. 12).

States, rules and transitions added, removed or changed; for a changed rule, the trigger
cues added and removed; a rule that left one state and appeared in another is reported
as moved. Rules are matched by their action (object and location, ignoring case and
articles), transitions by their target state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pam.memory.action import ActionFormatError, parse_action
from pam.memory.model import FsmMemory, ListMemory, Memory, Rule, State, Transition


def _action_key(action: str) -> str:
    try:
        a = parse_action(action)
        return f"{a.object_key}|{a.location}"
    except ActionFormatError:
        return " ".join(action.lower().split())


def _clause_key(c: str) -> str:
    return " ".join(c.lower().rstrip(".").split())


@dataclass(frozen=True)
class RuleChange:
    """The same action with a different trigger."""

    action: str
    old_trigger: str
    new_trigger: str
    clauses_added: tuple[str, ...]
    clauses_removed: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "action": self.action,
            "old_trigger": self.old_trigger,
            "new_trigger": self.new_trigger,
            "clauses_added": list(self.clauses_added),
            "clauses_removed": list(self.clauses_removed),
        }


@dataclass
class RulesDiff:
    added: list[Rule] = field(default_factory=list)
    removed: list[Rule] = field(default_factory=list)
    changed: list[RuleChange] = field(default_factory=list)

    @property
    def empty(self) -> bool:
        return not (self.added or self.removed or self.changed)

    def to_dict(self) -> dict[str, Any]:
        return {
            "added": [{"trigger": r.trigger, "action": r.action} for r in self.added],
            "removed": [{"trigger": r.trigger, "action": r.action} for r in self.removed],
            "changed": [c.to_dict() for c in self.changed],
        }


@dataclass
class StateDiff:
    """What changed in one state. status: 'added', 'removed' or 'changed'."""

    id: str
    status: str
    old_description: str | None = None
    new_description: str | None = None
    rules: RulesDiff = field(default_factory=RulesDiff)
    transitions_added: list[Transition] = field(default_factory=list)
    transitions_removed: list[Transition] = field(default_factory=list)
    transitions_changed: list[tuple[str, str, str]] = field(default_factory=list)  # (to, old, new)

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "status": self.status,
            "old_description": self.old_description,
            "new_description": self.new_description,
            "rules": self.rules.to_dict(),
            "transitions_added": [{"to": t.to, "on": t.on} for t in self.transitions_added],
            "transitions_removed": [{"to": t.to, "on": t.on} for t in self.transitions_removed],
            "transitions_changed": [
                {"to": to, "old_on": a, "new_on": b} for to, a, b in self.transitions_changed
            ],
        }


@dataclass
class MemoryDiff:
    """The structural difference from ``old`` to ``new``."""

    old_kind: str | None
    new_kind: str
    initial_state: tuple[str, str] | None = None  # (old, new) when it changed
    states: list[StateDiff] = field(default_factory=list)  # FSM memories
    rules: RulesDiff = field(default_factory=RulesDiff)  # list memories
    moved: list[tuple[str, str, str]] = field(default_factory=list)  # (action, from, to)

    @property
    def empty(self) -> bool:
        return (
            self.old_kind == self.new_kind
            and self.initial_state is None
            and not self.states
            and self.rules.empty
            and not self.moved
        )

    def counts(self) -> dict[str, int]:
        """Totals, handy for plots: states/rules/transitions added and removed, cues added."""
        rds = [self.rules] + [s.rules for s in self.states]
        return {
            "states_added": sum(s.status == "added" for s in self.states),
            "states_removed": sum(s.status == "removed" for s in self.states),
            "rules_added": sum(len(r.added) for r in rds),
            "rules_removed": sum(len(r.removed) for r in rds),
            "rules_changed": sum(len(r.changed) for r in rds),
            "rules_moved": len(self.moved),
            "clauses_added": sum(len(c.clauses_added) for r in rds for c in r.changed),
            "transitions_added": sum(len(s.transitions_added) for s in self.states),
            "transitions_removed": sum(len(s.transitions_removed) for s in self.states),
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "old_kind": self.old_kind,
            "new_kind": self.new_kind,
            "initial_state": list(self.initial_state) if self.initial_state else None,
            "states": [s.to_dict() for s in self.states],
            "rules": self.rules.to_dict(),
            "moved": [{"action": a, "from": f, "to": t} for a, f, t in self.moved],
            "counts": self.counts(),
        }

    def format(self, title: str = "") -> str:
        """A readable listing: '+' added, '-' removed, '~' changed, '>' moved."""
        out = [title] if title else []
        if self.empty:
            out.append("(no changes)")
            return "\n".join(out)
        if self.old_kind != self.new_kind:
            out.append(f"~ kind: {self.old_kind or 'none'} -> {self.new_kind}")
        if self.initial_state:
            out.append(f"~ initial_state: {self.initial_state[0]} -> {self.initial_state[1]}")
        _format_rules(out, self.rules, indent="")
        mark = {"added": "+", "removed": "-", "changed": "~"}
        for s in self.states:
            desc = s.new_description if s.status != "removed" else s.old_description
            out.append(
                f"{mark[s.status]} state {s.id}"
                + (f": {desc}" if desc and s.status != "changed" else "")
            )
            if s.status == "changed" and s.old_description != s.new_description:
                out.append(f"    ~ description: {s.old_description!r} -> {s.new_description!r}")
            _format_rules(out, s.rules, indent="    ")
            for t in s.transitions_added:
                out.append(f"    + next -> {t.to} on {t.on!r}")
            for t in s.transitions_removed:
                out.append(f"    - next -> {t.to} on {t.on!r}")
            for to, a, b in s.transitions_changed:
                out.append(f"    ~ next -> {to}: on {a!r} -> {b!r}")
        for action, src, dst in self.moved:
            out.append(f"> rule moved {src} -> {dst}: {action}")
        return "\n".join(out)


def _format_rules(out: list[str], rd: RulesDiff, indent: str) -> None:
    for r in rd.added:
        out.append(f"{indent}+ rule: {r.trigger!r} -> {r.action}")
    for r in rd.removed:
        out.append(f"{indent}- rule: {r.trigger!r} -> {r.action}")
    for c in rd.changed:
        out.append(f"{indent}~ rule: {c.action}")
        for cl in c.clauses_added:
            out.append(f"{indent}    + or {cl!r}")
        for cl in c.clauses_removed:
            out.append(f"{indent}    - cue {cl!r}")


def _diff_rules(old: tuple[Rule, ...], new: tuple[Rule, ...]) -> RulesDiff:
    rd = RulesDiff()
    by_key: dict[str, list[Rule]] = {}
    for r in old:
        by_key.setdefault(_action_key(r.action), []).append(r)
    for r in new:
        bucket = by_key.get(_action_key(r.action))
        if not bucket:
            rd.added.append(r)
            continue
        o = bucket.pop(0)
        if " ".join(o.trigger.split()) != " ".join(r.trigger.split()):
            old_c = {_clause_key(c) for c in o.clauses}
            new_c = {_clause_key(c) for c in r.clauses}
            rd.changed.append(
                RuleChange(
                    action=r.action,
                    old_trigger=o.trigger,
                    new_trigger=r.trigger,
                    clauses_added=tuple(c for c in r.clauses if _clause_key(c) not in old_c),
                    clauses_removed=tuple(c for c in o.clauses if _clause_key(c) not in new_c),
                )
            )
    for bucket in by_key.values():
        rd.removed.extend(bucket)
    return rd


def _diff_state(old: State, new: State) -> StateDiff | None:
    sd = StateDiff(
        id=new.id,
        status="changed",
        old_description=old.description,
        new_description=new.description,
    )
    sd.rules = _diff_rules(old.rules, new.rules)
    old_t = {t.to: t for t in old.next}
    new_t = {t.to: t for t in new.next}
    for to, t in new_t.items():
        if to not in old_t:
            sd.transitions_added.append(t)
        elif " ".join(old_t[to].on.split()) != " ".join(t.on.split()):
            sd.transitions_changed.append((to, old_t[to].on, t.on))
    sd.transitions_removed = [t for to, t in old_t.items() if to not in new_t]
    unchanged = (
        old.description == new.description
        and sd.rules.empty
        and not (sd.transitions_added or sd.transitions_removed or sd.transitions_changed)
    )
    return None if unchanged else sd


def _find_moves(md: MemoryDiff) -> None:
    removed = [(s, r) for s in md.states for r in s.rules.removed]
    for s_new in md.states:
        for r in list(s_new.rules.added):
            for s_old, r_old in removed:
                if s_old is s_new or _action_key(r_old.action) != _action_key(r.action):
                    continue
                if r_old not in s_old.rules.removed:
                    continue
                s_old.rules.removed.remove(r_old)
                s_new.rules.added.remove(r)
                md.moved.append((r.action, s_old.id, s_new.id))
                break
    # States that only differed by the moved rules are no longer changed.
    md.states = [
        s
        for s in md.states
        if s.status != "changed"
        or not s.rules.empty
        or s.old_description != s.new_description
        or s.transitions_added
        or s.transitions_removed
        or s.transitions_changed
    ]


def diff(old: Memory | None, new: Memory) -> MemoryDiff:
    """What changed from ``old`` (None: nothing yet) to ``new``."""
    old_kind = old.kind if old is not None else None
    md = MemoryDiff(old_kind=old_kind, new_kind=new.kind)
    if isinstance(new, ListMemory):
        old_rules = old.rules if isinstance(old, ListMemory) else ()
        md.rules = _diff_rules(old_rules, new.rules)
        if isinstance(old, FsmMemory):  # kind changed: everything in the FSM is gone
            md.states = [_removed_state(s) for s in old.states]
        return md
    old_states = {s.id: s for s in old.states} if isinstance(old, FsmMemory) else {}
    if isinstance(old, ListMemory):
        md.rules = _diff_rules(old.rules, ())
    if isinstance(old, FsmMemory) and old.initial_state != new.initial_state:
        md.initial_state = (old.initial_state, new.initial_state)
    for s in new.states:
        if s.id not in old_states:
            sd = StateDiff(id=s.id, status="added", new_description=s.description)
            sd.rules.added = list(s.rules)
            sd.transitions_added = list(s.next)
            md.states.append(sd)
        else:
            sd = _diff_state(old_states[s.id], s)
            if sd is not None:
                md.states.append(sd)
    new_ids = {s.id for s in new.states}
    md.states.extend(_removed_state(s) for s in old_states.values() if s.id not in new_ids)
    _find_moves(md)
    return md


def _removed_state(s: State) -> StateDiff:
    sd = StateDiff(id=s.id, status="removed", old_description=s.description)
    sd.rules.removed = list(s.rules)
    sd.transitions_removed = list(s.next)
    return sd

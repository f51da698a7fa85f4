"""Validation of memory data as it arrives (a VLM's JSON, a file, a gRPC request).

Works on the plain data (dicts and lists), so that a wrong type is reported at the exact
path, e.g. ``states[2].next[0].to: unknown state 'eatting' (did you mean 'eating'?)``.
Errors make a memory unusable; warnings (an unreachable state, a duplicate rule, an
unknown field, which is dropped) do not.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from pam.memory.action import ActionFormatError, parse_action
from pam.memory.model import split_clauses

STATE_ID = re.compile(r"^[a-z][a-z0-9]*(?:_[a-z0-9]+)*$")

# Bounds that keep a memory promptable and a request small. A real routine has a handful
# of phases and tens of rules; these leave an order of magnitude of room.
MAX_STATES = 64
MAX_RULES = 512
MAX_TRANSITIONS_PER_STATE = 32
MAX_TEXT = 1000

_FSM_FIELDS = {"initial_state", "states", "kind"}
_LIST_FIELDS = {"rules", "kind"}
_STATE_FIELDS = {"id", "description", "rules", "next"}
_RULE_FIELDS = {"trigger", "action", "meta"}
_TRANSITION_FIELDS = {"to", "on", "meta"}
_META_FIELDS = {"provenance", "times_fired", "times_undone"}
_PROVENANCE_FIELDS = {"day", "t_start_s", "t_end_s", "reflection", "cue", "signature"}
MAX_SIGNATURE = 64  # tokens in one provenance signature


@dataclass(frozen=True)
class Issue:
    """One finding at a path such as ``states[1].rules[0].action``."""

    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


@dataclass
class Report:
    """All errors and warnings of one validation run."""

    kind: str | None = None  # "fsm", "list", or None when it could not be told
    errors: list[Issue] = field(default_factory=list)
    warnings: list[Issue] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.errors

    def error(self, path: str, message: str) -> None:
        self.errors.append(Issue(path, message))

    def warn(self, path: str, message: str) -> None:
        self.warnings.append(Issue(path, message))


class MemoryValidationError(ValueError):
    """The memory is invalid; ``errors`` lists every problem found."""

    def __init__(self, errors: Sequence[Issue], source: str = "") -> None:
        self.errors = list(errors)
        self.source = source
        head = f"{source}: " if source else ""
        lines = "\n".join(f"  {e}" for e in self.errors)
        super().__init__(f"{head}invalid memory ({len(self.errors)} error(s)):\n{lines}")


def _type_name(value: Any) -> str:
    return {dict: "mapping", list: "list", str: "string", bool: "boolean", type(None): "null"}.get(
        type(value), type(value).__name__
    )


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _is_list(value: Any) -> bool:
    return isinstance(value, Sequence) and not isinstance(value, str | bytes)


def _text(rep: Report, data: Mapping, path: str, key: str, *, required: bool) -> str | None:
    p = _join(path, key)
    if key not in data or data[key] is None:
        if required:
            rep.error(p, "missing")
        return None
    value = data[key]
    if not isinstance(value, str):
        rep.error(p, f"expected a string, got {_type_name(value)}")
        return None
    if len(value) > MAX_TEXT:
        rep.error(p, f"too long ({len(value)} characters, at most {MAX_TEXT})")
        return None
    return value


def _unknown(rep: Report, data: Mapping, path: str, allowed: set[str]) -> None:
    for key in data:
        if key not in allowed:
            rep.warn(_join(path, str(key)), "unknown field (ignored)")


def _normalize_on_key(data: Mapping) -> Mapping:
    """YAML 1.1 reads an unquoted ``on:`` key as the boolean True; accept it as 'on'."""
    if True in data and "on" not in data:
        data = {("on" if k is True else k): v for k, v in data.items()}
    return data


def _check_meta(rep: Report, meta: Any, path: str) -> None:
    if meta is None:
        return
    if not isinstance(meta, Mapping):
        rep.error(path, f"expected a mapping, got {_type_name(meta)}")
        return
    _unknown(rep, meta, path, _META_FIELDS)
    for key in ("times_fired", "times_undone"):
        if key in meta:
            v = meta[key]
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                rep.error(_join(path, key), f"expected a non-negative integer, got {v!r}")
    prov = meta.get("provenance", [])
    if not _is_list(prov):
        rep.error(_join(path, "provenance"), f"expected a list, got {_type_name(prov)}")
        return
    for i, p in enumerate(prov):
        pp = _join(_join(path, "provenance"), i)
        if not isinstance(p, Mapping):
            rep.error(pp, f"expected a mapping, got {_type_name(p)}")
            continue
        _unknown(rep, p, pp, _PROVENANCE_FIELDS)
        day = p.get("day")
        if not isinstance(day, int) or isinstance(day, bool) or day < 1:
            rep.error(_join(pp, "day"), f"expected a day number >= 1, got {day!r}")
        times = []
        for key in ("t_start_s", "t_end_s"):
            v = p.get(key, 0.0)
            if not isinstance(v, int | float) or isinstance(v, bool) or v < 0:
                rep.error(_join(pp, key), f"expected seconds >= 0, got {v!r}")
            else:
                times.append(float(v))
        if len(times) == 2 and times[0] > times[1]:
            rep.error(pp, f"t_start_s {times[0]} is after t_end_s {times[1]}")
        for key in ("reflection", "cue"):
            if key in p and not isinstance(p[key], str):
                rep.error(_join(pp, key), f"expected a string, got {_type_name(p[key])}")
            elif key in p and len(p[key]) > MAX_TEXT:
                rep.error(
                    _join(pp, key), f"too long ({len(p[key])} characters, at most {MAX_TEXT})"
                )
        sig = p.get("signature", [])
        if not _is_list(sig) or not all(isinstance(x, str) and len(x) <= 200 for x in sig):
            rep.error(_join(pp, "signature"), "expected a list of short strings")
        elif len(sig) > MAX_SIGNATURE:
            rep.error(
                _join(pp, "signature"), f"too long ({len(sig)} tokens, at most {MAX_SIGNATURE})"
            )


def _check_rule(rep: Report, rule: Any, path: str) -> tuple[str, str] | None:
    """Validate one rule; return its (trigger, action) key for duplicate detection."""
    if not isinstance(rule, Mapping):
        rep.error(path, f"expected a mapping with 'trigger' and 'action', got {_type_name(rule)}")
        return None
    _unknown(rep, rule, path, _RULE_FIELDS)
    trigger = _text(rep, rule, path, "trigger", required=True)
    action = _text(rep, rule, path, "action", required=True)
    if trigger is not None:
        if not trigger.strip():
            rep.error(_join(path, "trigger"), "empty trigger")
        elif any(not c for c in split_clauses(trigger)):
            rep.error(_join(path, "trigger"), f"empty cue in {trigger!r} (a dangling 'or')")
    if action is not None:
        try:
            parse_action(action)
        except ActionFormatError as exc:
            rep.error(_join(path, "action"), str(exc))
    _check_meta(rep, rule.get("meta"), _join(path, "meta"))
    if trigger is None or action is None:
        return None
    return (" ".join(trigger.lower().split()), " ".join(action.lower().rstrip(".").split()))


def _check_rules(rep: Report, rules: Any, path: str) -> int:
    if rules is None:
        return 0
    if not _is_list(rules):
        rep.error(path, f"expected a list of rules, got {_type_name(rules)}")
        return 0
    seen: dict[tuple[str, str], int] = {}
    for i, rule in enumerate(rules):
        key = _check_rule(rep, rule, _join(path, i))
        if key is None:
            continue
        if key in seen:
            rep.warn(_join(path, i), f"duplicate of rule [{seen[key]}]")
        else:
            seen[key] = i
    return len(rules)


def _validate_list(rep: Report, data: Mapping) -> None:
    _unknown(rep, data, "", _LIST_FIELDS)
    n = _check_rules(rep, data.get("rules"), "rules")
    if n > MAX_RULES:
        rep.error("rules", f"too many rules ({n}, at most {MAX_RULES})")


def _validate_fsm(rep: Report, data: Mapping) -> None:
    _unknown(rep, data, "", _FSM_FIELDS)
    initial = _text(rep, data, "", "initial_state", required=True)
    states = data.get("states")
    if states is None:
        rep.error("states", "missing")
        return
    if not _is_list(states):
        rep.error("states", f"expected a list of states, got {_type_name(states)}")
        return
    if not states:
        rep.error("states", "an FSM memory needs at least one state")
    if len(states) > MAX_STATES:
        rep.error("states", f"too many states ({len(states)}, at most {MAX_STATES})")

    ids: dict[str, int] = {}
    edges: list[tuple[str, str, str]] = []  # (from id, to id, path of 'to')
    n_rules = 0
    for i, st in enumerate(states):
        sp = _join("states", i)
        if not isinstance(st, Mapping):
            rep.error(sp, f"expected a mapping, got {_type_name(st)}")
            continue
        _unknown(rep, st, sp, _STATE_FIELDS)
        sid = _text(rep, st, sp, "id", required=True)
        if sid is not None:
            if not STATE_ID.match(sid):
                rep.error(
                    _join(sp, "id"), f"{sid!r} is not a snake_case id (e.g. 'meal_preparation')"
                )
            elif sid in ids:
                rep.error(_join(sp, "id"), f"duplicate state id {sid!r} (also states[{ids[sid]}])")
            else:
                ids[sid] = i
        _text(rep, st, sp, "description", required=False)
        n_rules += _check_rules(rep, st.get("rules"), _join(sp, "rules"))
        nxt = st.get("next")
        if nxt is None:
            continue
        np_ = _join(sp, "next")
        if not _is_list(nxt):
            rep.error(np_, f"expected a list of transitions, got {_type_name(nxt)}")
            continue
        if len(nxt) > MAX_TRANSITIONS_PER_STATE:
            rep.error(
                np_, f"too many transitions ({len(nxt)}, at most {MAX_TRANSITIONS_PER_STATE})"
            )
        seen_edges: set[tuple[str, str]] = set()
        for j, tr in enumerate(nxt):
            tp = _join(np_, j)
            if not isinstance(tr, Mapping):
                rep.error(tp, f"expected a mapping with 'to' and 'on', got {_type_name(tr)}")
                continue
            tr = _normalize_on_key(tr)
            _unknown(rep, tr, tp, _TRANSITION_FIELDS)
            to = _text(rep, tr, tp, "to", required=True)
            on = _text(rep, tr, tp, "on", required=True)
            if on is not None and not on.strip():
                rep.error(_join(tp, "on"), "empty transition event")
            _check_meta(rep, tr.get("meta"), _join(tp, "meta"))
            if to is not None and sid is not None:
                edges.append((sid, to, _join(tp, "to")))
                key = (to, " ".join((on or "").lower().split()))
                if key in seen_edges:
                    rep.warn(tp, "duplicate transition")
                seen_edges.add(key)
    if n_rules > MAX_RULES:
        rep.error("states", f"too many rules in all ({n_rules}, at most {MAX_RULES})")

    known = list(ids)
    for _, to, path in edges:
        if to not in ids:
            rep.error(path, f"unknown state {to!r}{_did_you_mean(to, known)}")
    if initial is not None and ids:
        if initial not in ids:
            rep.error("initial_state", f"unknown state {initial!r}{_did_you_mean(initial, known)}")
        else:
            reachable = {initial}
            frontier = [initial]
            adj: dict[str, list[str]] = {}
            for a, b, _ in edges:
                adj.setdefault(a, []).append(b)
            while frontier:
                for b in adj.get(frontier.pop(), []):
                    if b in ids and b not in reachable:
                        reachable.add(b)
                        frontier.append(b)
            for sid, i in ids.items():
                if sid not in reachable:
                    rep.warn(_join("states", i), f"state {sid!r} is unreachable from {initial!r}")


def _did_you_mean(name: str, known: list[str]) -> str:
    close = difflib.get_close_matches(name, known, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def memory_kind(data: Any) -> str | None:
    """'fsm', 'list', or None when the data is neither."""
    if not isinstance(data, Mapping):
        return None
    declared = data.get("kind")
    if declared in ("fsm", "list"):
        return declared
    if "states" in data or "initial_state" in data:
        return "fsm"
    if "rules" in data:
        return "list"
    return None


def validate(data: Any) -> Report:
    """Validate memory data (FSM or list); never raises."""
    rep = Report()
    if not isinstance(data, Mapping):
        rep.error("", f"expected a mapping (an FSM or list memory), got {_type_name(data)}")
        return rep
    if "kind" in data and data["kind"] not in ("fsm", "list"):
        rep.error("kind", f"expected 'fsm' or 'list', got {data['kind']!r}")
        return rep
    has_fsm = "states" in data or "initial_state" in data
    if has_fsm and "rules" in data:
        rep.error("", "has both 'states' (FSM memory) and top-level 'rules' (list memory)")
        return rep
    kind = memory_kind(data)
    if kind is None:
        rep.error("", "expected 'initial_state' and 'states' (FSM memory) or 'rules' (list memory)")
        return rep
    rep.kind = kind
    if kind == "fsm":
        _validate_fsm(rep, data)
    else:
        if has_fsm:
            rep.error("kind", "declared 'list' but has 'states'")
            return rep
        _validate_list(rep, data)
    return rep

"""Memories to and from plain data, JSON and YAML, losslessly.

``from_dict`` validates first and raises ``MemoryValidationError`` with every error, so
nothing invalid becomes a ``Memory``. ``to_dict`` writes the paper's field names in the
paper's order; ``meta`` appears only on rules that have it (and only if asked), so a
memory without metadata serialises exactly as the paper's JSON.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from pam import datafile
from pam.datafile import DataFileError, Format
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
from pam.memory.validate import MemoryValidationError, Report, _normalize_on_key, validate


class MemoryFormatError(DataFileError):
    """The text is not well-formed JSON or YAML (or the file cannot be read); names the file
    and the line, or the field of a number that is not finite."""


# --- dicts -------------------------------------------------------------------------------


def _meta_from(data: Mapping | None) -> RuleMeta | None:
    if data is None:
        return None
    prov = tuple(
        Provenance(
            day=int(p["day"]),
            t_start_s=float(p.get("t_start_s", 0.0)),
            t_end_s=float(p.get("t_end_s", 0.0)),
            reflection=str(p.get("reflection", "")),
            cue=str(p.get("cue", "")),
            signature=tuple(str(x) for x in p.get("signature") or ()),
        )
        for p in data.get("provenance", [])
    )
    return RuleMeta(
        provenance=prov,
        times_fired=int(data.get("times_fired", 0)),
        times_undone=int(data.get("times_undone", 0)),
    )


def _rules_from(data: Any) -> tuple[Rule, ...]:
    return tuple(
        Rule(trigger=r["trigger"], action=r["action"], meta=_meta_from(r.get("meta")))
        for r in (data or [])
    )


def from_dict(data: Any, *, source: str = "") -> Memory:
    """Validate and build a memory; raises MemoryValidationError listing every error."""
    report = validate(data)
    if not report.ok:
        raise MemoryValidationError(report.errors, source)
    return _build(data, report)


def _build(data: Mapping, report: Report) -> Memory:
    if report.kind == "list":
        return ListMemory(rules=_rules_from(data.get("rules")))
    states = []
    for st in data["states"]:
        nxt = tuple(
            Transition(to=t["to"], on=t["on"], meta=_meta_from(t.get("meta")))
            for t in map(_normalize_on_key, st.get("next") or [])
        )
        states.append(
            State(
                id=st["id"],
                description=st.get("description") or "",
                rules=_rules_from(st.get("rules")),
                next=nxt,
            )
        )
    return FsmMemory(initial_state=data["initial_state"], states=tuple(states))


def _meta_to(meta: RuleMeta) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if meta.provenance:
        out["provenance"] = [
            {
                "day": p.day,
                "t_start_s": p.t_start_s,
                "t_end_s": p.t_end_s,
                **({"reflection": p.reflection} if p.reflection else {}),
                **({"cue": p.cue} if p.cue else {}),
                **({"signature": list(p.signature)} if p.signature else {}),
            }
            for p in meta.provenance
        ]
    out["times_fired"] = meta.times_fired
    out["times_undone"] = meta.times_undone
    return out


def _rule_to(rule: Rule, include_meta: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"trigger": rule.trigger, "action": rule.action}
    if include_meta and rule.meta is not None:
        out["meta"] = _meta_to(rule.meta)
    return out


def _transition_to(t: Transition, include_meta: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"to": t.to, "on": t.on}
    if include_meta and t.meta is not None:
        out["meta"] = _meta_to(t.meta)
    return out


def to_dict(memory: Memory, *, include_meta: bool = True) -> dict[str, Any]:
    """Plain data in the paper's schema (plus ``meta`` where present, if include_meta)."""
    if isinstance(memory, ListMemory):
        return {"rules": [_rule_to(r, include_meta) for r in memory.rules]}
    return {
        "initial_state": memory.initial_state,
        "states": [
            {
                "id": s.id,
                "description": s.description,
                "rules": [_rule_to(r, include_meta) for r in s.rules],
                "next": [_transition_to(t, include_meta) for t in s.next],
            }
            for s in memory.states
        ],
    }


def strip_meta(memory: Memory) -> Memory:
    """The same memory with every rule's metadata removed."""
    return from_dict(to_dict(memory, include_meta=False))


# --- text --------------------------------------------------------------------------------


def parse_text(text: str, fmt: Format, source: str = "<text>") -> Any:
    """Parse JSON or YAML into plain data (``pam.datafile``'s checks: depth, finite numbers,
    YAML 1.2 booleans so ``on:`` stays 'on'); raises MemoryFormatError with the line."""
    try:
        return datafile.parse(text, fmt, source)
    except DataFileError as exc:
        raise _format_error(exc) from None


def read_data(path: str | Path) -> Any:
    """A memory file's plain data, not yet validated (format by extension)."""
    try:
        return datafile.load(path)
    except DataFileError as exc:
        raise _format_error(exc) from None


def _format_error(exc: DataFileError) -> MemoryFormatError:
    return MemoryFormatError(exc.file, exc.message, line=exc.line, field=exc.field)


def loads(text: str, fmt: Format = "json", *, source: str = "") -> Memory:
    """Parse and validate a memory from JSON or YAML text."""
    return from_dict(parse_text(text, fmt, source or "<text>"), source=source)


def dumps(memory: Memory, fmt: Format = "json", *, include_meta: bool = True) -> str:
    data = to_dict(memory, include_meta=include_meta)
    if fmt == "json":
        return json.dumps(data, indent=2, ensure_ascii=False) + "\n"
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=100)


def format_of(path: str | Path) -> Format:
    """'yaml' for .yaml/.yml, 'json' for .json; ValueError (a MemoryFormatError) otherwise."""
    try:
        return datafile.format_of(path)
    except DataFileError as exc:
        raise _format_error(exc) from None


def load(path: str | Path) -> Memory:
    """Read and validate a memory file (.json, .yaml or .yml)."""
    return from_dict(read_data(path), source=str(path))


def save(memory: Memory, path: str | Path, *, include_meta: bool = True) -> None:
    """Write a memory atomically (temp file + rename), format by extension."""
    path = Path(path)
    text = dumps(memory, format_of(path), include_meta=include_meta)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)

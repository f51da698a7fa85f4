"""The evaluation's conditions: the paper's baselines, its memory variants and ablations.

A condition says which predictor runs and what memory it reads: none (zero-shot,
event-driven, LIT), a list memory or an FSM memory that the reflector updates every
night (``evolving``), or one that is built once and then frozen. The transfer
experiment (appendix D.2) adds conditions that start from another routine's memory.
"""

from __future__ import annotations

from dataclasses import dataclass

from pam.memory.model import Memory


@dataclass(frozen=True)
class Condition:
    name: str
    label: str  # as the report and the plots name it
    memory_kind: str | None  # None: no memory; "list" or "fsm"
    evolving: bool = True  # reflect after every day (False: frozen after the first build)
    predictor: str = "memory"  # "memory", "event_driven" or "lit"
    start: Memory | None = None  # transfer: the source routine's last memory
    build: bool = True  # build from the training day when there is no start memory


MAIN: dict[str, Condition] = {
    c.name: c
    for c in (
        Condition("zero_shot", "Zero-shot", None),
        Condition("event_driven", "Event-driven", None, predictor="event_driven"),
        Condition("lit", "LIT", None, predictor="lit"),
        Condition("list", "Ours (list memory)", "list"),
        Condition("fsm", "Ours (FSM memory)", "fsm"),
        Condition("fsm_frozen", "FSM frozen @ day 1", "fsm", evolving=False),
    )
}
DEFAULT_CONDITIONS = tuple(MAIN)


def parse_conditions(text: str | None) -> tuple[str, ...]:
    """'fsm,list' -> ('fsm', 'list'); unknown names are an error with the valid ones."""
    if not text:
        return DEFAULT_CONDITIONS
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in MAIN]
    if bad:
        raise ValueError(f"unknown condition(s) {bad}; choose from {','.join(MAIN)}")
    if len(set(names)) != len(names):
        raise ValueError(f"condition listed twice in {text!r}")
    return names


def transfer_conditions(source: Memory | None, src: str) -> tuple[Condition, ...]:
    """Appendix D.2: zero-shot, scratch-evolving, source-frozen, source-evolving."""
    return (
        Condition("zero_shot", "Zero-shot", None),
        Condition("scratch_evolving", "Memory(Scratch)-Evolving", "fsm"),
        Condition(
            "source_frozen",
            f"Memory({src})-Frozen",
            "fsm",
            evolving=False,
            start=source,
            build=False,
        ),
        Condition("source_evolving", f"Memory({src})-Evolving", "fsm", start=source, build=False),
    )

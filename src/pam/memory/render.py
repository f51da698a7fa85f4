"""A memory as the text block a prompt embeds (the paper's {fsm_block} / {rules_block}).

Metadata (provenance, counters) stays out unless ``include_meta`` is set. The embedded
predictor and the dashboard may pass ``current_state`` to mark the phase the person is
believed to be in; the VLM prompts do not, as the paper leaves the phase to the model.
"""

from __future__ import annotations

from pam.memory.model import FsmMemory, ListMemory, Memory, Rule


def _meta_note(rule: Rule) -> str:
    m = rule.meta
    if m is None:
        return ""
    parts = [f"fired {m.times_fired}x", f"undone {m.times_undone}x"]
    if m.provenance:
        p = m.provenance[-1]
        parts.append(f"seen day {p.day} at {p.t_start_s:.0f}-{p.t_end_s:.0f}s")
    return f"    ({', '.join(parts)})"


def _rule_lines(rule: Rule, bullet: str, pad: str, include_meta: bool) -> list[str]:
    lines = [f"{bullet}Trigger: {rule.trigger}", f"{pad}Action: {rule.action}"]
    if include_meta and rule.meta is not None:
        lines.append(pad + _meta_note(rule).strip())
    return lines


def render_fsm(
    memory: FsmMemory, *, include_meta: bool = False, current_state: str | None = None
) -> str:
    lines = [
        "## Procedural memory (finite-state machine over the user's routine)",
        f"Initial state: {memory.initial_state}",
    ]
    for s in memory.states:
        mark = "  <- current" if s.id == current_state else ""
        lines.append("")
        lines.append(f"### State `{s.id}`{mark}")
        if s.description:
            lines.append(f"Description: {s.description}")
        if s.rules:
            lines.append("Rules:")
            for r in s.rules:
                lines.extend(_rule_lines(r, "- ", "  ", include_meta))
        else:
            lines.append("Rules: none")
        if s.next:
            lines.append("Transitions:")
            lines.extend(f"- to `{t.to}` when: {t.on}" for t in s.next)
        else:
            lines.append("Transitions: none (terminal state)")
    return "\n".join(lines)


def render_list(memory: ListMemory, *, include_meta: bool = False) -> str:
    lines = ["## Procedural memory (flat list of rules)"]
    if not memory.rules:
        lines.append("No rules yet.")
    for i, r in enumerate(memory.rules, start=1):
        lines.extend(_rule_lines(r, f"{i}. ", " " * (len(str(i)) + 2), include_meta))
    return "\n".join(lines)


def render(
    memory: Memory | None, *, include_meta: bool = False, current_state: str | None = None
) -> str:
    """The prompt block for any memory; an empty string when there is none."""
    if memory is None:
        return ""
    if isinstance(memory, FsmMemory):
        return render_fsm(memory, include_meta=include_meta, current_state=current_state)
    return render_list(memory, include_meta=include_meta)

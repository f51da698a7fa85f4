"""Reading the reflector model's answer: a memory JSON, checked before it can become a version.

The answer may arrive fenced or amid prose, and, from a server without a reasoning
parser, behind a ``<think>...</think>`` block. ``read_memory`` extracts the object and
validates it with ``pam.memory.codec.from_dict``, plus two checks of its own: the memory
is of the kind asked for, and (given a catalogue) every action is one of its tasks.
"""

from __future__ import annotations

import re

from pam.memory.catalog import TaskCatalog
from pam.memory.codec import from_dict
from pam.memory.model import FsmMemory, Memory
from pam.memory.validate import Issue, MemoryValidationError
from pam.reflector.reflection import MemoryKind
from pam.vlm.json_text import extract_json_object

# The characters of an answer that are read: the reflector may answer up to 32,768 tokens
# (about 130 KB of JSON), so the cap is well above that and still bounds a runaway answer.
MAX_ANSWER_CHARS = 1024 * 1024
_THINK = re.compile(r"^\s*(?:<think>)?(?P<think>.*?)</think>\s*", re.DOTALL)


def split_thinking(content: str, reasoning: str = "") -> tuple[str, str]:
    """(answer, reasoning): a leading '<think>...</think>' in ``content`` moves to the reasoning."""
    m = _THINK.match(content)
    if m is None:
        return content, reasoning
    think = m.group("think").strip()
    return content[m.end() :], "\n".join(p for p in (reasoning, think) if p)


def read_memory(
    text: str, kind: MemoryKind, catalog: TaskCatalog | None = None
) -> tuple[Memory | None, list[Issue]]:
    """The memory in ``text`` and no issues, or None and every issue found."""
    prefer = "states" if kind == "fsm" else "rules"
    obj, err = extract_json_object(text, prefer_key=prefer, max_chars=MAX_ANSWER_CHARS)
    if obj is None:
        return None, [Issue("", f"{err}; answer with the memory as one JSON object")]
    try:
        memory = from_dict(obj, source="answer")
    except MemoryValidationError as exc:
        return None, list(exc.errors)
    except Exception as exc:  # a validator gap must not crash the reflection
        return None, [Issue("", f"unreadable memory ({type(exc).__name__}: {exc})")]
    issues: list[Issue] = []
    if memory.kind != kind:
        want = "an FSM memory (initial_state, states)" if kind == "fsm" else "a list memory (rules)"
        issues.append(Issue("", f"expected {want}, got a {memory.kind} memory"))
    if catalog is not None:
        issues += _catalog_issues(memory, catalog)
    return (None, issues) if issues else (memory, [])


def _catalog_issues(memory: Memory, catalog: TaskCatalog) -> list[Issue]:
    issues = []
    choices = "; ".join(catalog.actions)
    if isinstance(memory, FsmMemory):
        located = [
            (f"states[{i}].rules[{j}].action", r.action)
            for i, s in enumerate(memory.states)
            for j, r in enumerate(s.rules)
        ]
    else:
        located = [(f"rules[{j}].action", r.action) for j, r in enumerate(memory.rules)]
    for path, action in located:
        if catalog.index_of(action) is None:
            issues.append(
                Issue(path, f"{action!r} is not a task the robot can do; use one of: {choices}")
            )
    return issues

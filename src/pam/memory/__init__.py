"""The PAM memory model: FSM and list memories, validation, diff, prompt rendering, catalogues.

Typical use::

    from pam import memory
    m = memory.load("day1.yaml")              # validates; MemoryValidationError lists every error
    print(memory.render(m))                   # the block a prompt embeds
    print(memory.diff(old, m).format())       # what a reflection changed
"""

from pam.memory.action import LOCATIONS, Action, ActionFormatError, parse_action
from pam.memory.catalog import NO_ACT, NO_ACT_LABEL, Task, TaskCatalog, builtin_catalog
from pam.memory.codec import (
    MemoryFormatError,
    dumps,
    format_of,
    from_dict,
    load,
    loads,
    save,
    strip_meta,
    to_dict,
)
from pam.memory.diff import MemoryDiff, diff
from pam.memory.model import (
    FsmMemory,
    ListMemory,
    Memory,
    Provenance,
    Rule,
    RuleMeta,
    State,
    Transition,
    join_clauses,
    split_clauses,
)
from pam.memory.render import render
from pam.memory.validate import Issue, MemoryValidationError, Report, validate

__all__ = [
    "LOCATIONS",
    "NO_ACT",
    "NO_ACT_LABEL",
    "Action",
    "ActionFormatError",
    "FsmMemory",
    "Issue",
    "ListMemory",
    "Memory",
    "MemoryDiff",
    "MemoryFormatError",
    "MemoryValidationError",
    "Provenance",
    "Report",
    "Rule",
    "RuleMeta",
    "State",
    "Task",
    "TaskCatalog",
    "Transition",
    "builtin_catalog",
    "diff",
    "dumps",
    "format_of",
    "from_dict",
    "join_clauses",
    "load",
    "loads",
    "parse_action",
    "render",
    "save",
    "split_clauses",
    "strip_meta",
    "to_dict",
    "validate",
]

"""The predictor's system prompts, one per memory variant, and the user turn of a tick.

Written for this project after the structure and rules of the paper's appendix E (role;
environment; assistance goals; inputs; objective, with the held-object rule; the memory
and how to use it; available tasks; output requirements; output schema). The memory
block is ``pam.memory.render``, the task block ``TaskCatalog.render``.
"""

from __future__ import annotations

from typing import Any, Literal

from pam.memory.catalog import TaskCatalog
from pam.memory.model import FsmMemory, ListMemory, Memory
from pam.memory.render import render
from pam.perception import WINDOW_SIZE, WINDOW_STRIDE_S, Observation
from pam.vlm.images import data_url

Variant = Literal["none", "list", "fsm"]


def desk_environment(catalog: TaskCatalog) -> str:
    """The Environment block: the desk, and the storage area with the catalogue's objects."""
    stored = ("next to the person", "in the designated storage area")
    names = list(dict.fromkeys(t.parsed.object for t in catalog if t.location in stored))
    desk = "- A single person uses a personal desk for ordinary daily activities."
    if not names:
        return desk + "\n- The designated storage area is a corner of that desk."
    listed = ", ".join(names[:-1]) + f" and {names[-1]}" if len(names) > 1 else names[0]
    return (
        f"{desk}\n- The designated storage area is a corner of that desk; {listed} "
        f"{'are' if len(names) > 1 else 'is'} kept there when nobody is using "
        f"{'them' if len(names) > 1 else 'it'}."
    )


PREDICTION_SCHEMA: dict[str, Any] = {
    "title": "prediction",
    "type": "object",
    "properties": {
        "observation": {"type": "string"},
        "reasoning": {"type": "string"},
        "task_index": {"type": "integer"},
    },
    "required": ["observation", "reasoning", "task_index"],
    "additionalProperties": False,
}

_ROLE = "You decide, moment by moment, whether a household robot should step in to help a person at home."

_GOALS = """# What helping means here
- Handing the person an object they are about to need.
- Putting away an object the person seems to be done with.
- Any other pick-and-place step that what you see actually justifies."""

_INPUTS = """## Inputs
- Up to {window} camera frames taken {stride} s apart, oldest first, and the clock time
  at which the last one was taken. Every frame shows two back-facing cameras side by side: left_back
  on the left half, right_back on the right half."""

_MEMORY_INPUT = "\n- A procedural MEMORY of this person's routine, distilled from earlier days."

_OBJECTIVE = """## Objective
- Choose at most one task, by its index, and only when it fits the situation in the last
  (current) frame and the robot could start it right now{with_memory}.
- A task that fits the situation does not get in the person's way. When nothing should be
  done at this moment, answer `task_index = -1`.
- An object in the person's hand, or that they are touching, is off limits to the robot
  until they have put it down on the desk."""

_LIST_MEMORY = """## Memory
- This memory is a plain list of rules, each a (trigger, action) pair in natural language.
  A trigger is one short statement of a visible moment that should set the action off;
  several alternative cues may be joined by "or".
- Use the memory as guidance rather than as an exact pattern: if a rule's action clearly
  suits the current scene, it may fire even when its trigger is worded differently from
  what you see.

{memory_block}"""

_FSM_MEMORY = """## Memory
- This memory is a finite-state machine over the person's routine. Each state is one
  phase of the routine; the rules inside a state say how the robot helps during that
  phase; transitions name the events that move the routine from one phase to the next.
  A trigger is one short statement of a visible moment; alternative cues are joined by "or".
- Read the memory as a whole: you need not settle on a single state. Use the state
  descriptions, the rules of each state and the transitions together to judge whether
  some rule applies to the current scene.
- Use the memory as guidance rather than as an exact pattern: if a rule's action clearly
  suits the current scene, it may fire even when its wording or its state does not match
  what you see word for word.

{memory_block}"""

_REFERENCE = {
    "none": "",
    "list": ", citing the memory rule involved",
    "fsm": ", citing the phase or rule of the memory involved",
}

_OUTPUT = """## Available Tasks
{tasks_block}

## Output Requirements
- `observation`: one short sentence on the current scene: the objects that matter, the person, what changed.
- `reasoning`: one short sentence on whether a task should start now and why{reference}.
- `task_index`: `-1` to do nothing, otherwise the index of one of the Available Tasks.

## Output Schema
Reply with a single JSON object only, with no text around it and no code fences.
{{
  "observation": "<one short sentence on the relevant scene>",
  "reasoning": "<one short sentence on whether acting right now would help{reference}>",
  "task_index": <integer: -1 = do nothing, otherwise 0..{last_index}>
}}"""


def reflow(text: str) -> str:
    """Join the hard-wrapped continuation lines of each '- ' bullet into one line.

    The templates here are wrapped for reading in the source; the model gets one line per
    bullet. Lines that do not continue a bullet (JSON, headings, tables) are kept as they are.
    """
    out: list[str] = []
    in_bullet = False
    for line in text.split("\n"):
        if in_bullet and line.startswith("  ") and line.strip() and not line.startswith("   "):
            out[-1] += " " + line.strip()
            continue
        in_bullet = line.startswith("- ")
        out.append(line)
    return "\n".join(out)


def variant_of(memory: Memory | None) -> Variant:
    """'none', 'list' or 'fsm': which prompt a memory calls for."""
    if memory is None:
        return "none"
    if isinstance(memory, FsmMemory):
        return "fsm"
    if isinstance(memory, ListMemory):
        return "list"
    raise TypeError(f"not a memory: {type(memory).__name__}")


_INPUTS, _OBJECTIVE, _LIST_MEMORY, _FSM_MEMORY, _OUTPUT = (
    reflow(t) for t in (_INPUTS, _OBJECTIVE, _LIST_MEMORY, _FSM_MEMORY, _OUTPUT)
)


def system_prompt(
    memory: Memory | None,
    catalog: TaskCatalog,
    *,
    environment: str | None = None,
    window: int = WINDOW_SIZE,
) -> str:
    """The system prompt for ``memory``'s variant (no memory: the zero-shot baseline).

    ``environment`` replaces the Environment block (default: ``desk_environment(catalog)``).
    """
    variant = variant_of(memory)
    environment = environment or desk_environment(catalog)
    parts = [
        _ROLE,
        "",
        f"# Environment\n{reflow(environment)}",
        "",
        _GOALS,
        "",
        _INPUTS.format(window=window, stride=WINDOW_STRIDE_S),
    ]
    if variant != "none":
        parts[-1] += _MEMORY_INPUT
    with_memory = "" if variant == "none" else ", given the frames and the memory"
    parts += ["", _OBJECTIVE.format(with_memory=with_memory)]
    if variant == "list":
        parts += ["", _LIST_MEMORY.format(memory_block=render(memory))]
    elif variant == "fsm":
        parts += ["", _FSM_MEMORY.format(memory_block=render(memory))]
    parts += [
        "",
        _OUTPUT.format(
            tasks_block=catalog.render(), reference=_REFERENCE[variant], last_index=len(catalog) - 1
        ),
    ]
    return "\n".join(parts)


def user_content(window: Observation) -> list[dict[str, Any]]:
    """The user turn of one tick: the time, then each frame labelled by its offset, oldest first."""
    n = len(window.frames)
    content: list[dict[str, Any]] = [
        {
            "type": "text",
            "text": f"Current time (last frame): {window.clock_text}. {n} frame(s) follow, oldest first.",
        }
    ]
    for offset, frame in zip(window.frame_offsets_s, window.frames, strict=True):
        label = "current frame (t)" if offset == 0 else f"t{offset} s"
        content.append({"type": "text", "text": f"Frame at {label}:"})
        content.append({"type": "image_url", "image_url": {"url": data_url(frame)}})
    content.append({"type": "text", "text": "Proactively help the user before they ask."})
    return content

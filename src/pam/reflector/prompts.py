"""The reflector's system prompts (build / update, list / FSM) and its user turns.

Written for this project after the structure and rules of the paper's appendix F: role,
environment, assistance goals, inputs, task, (for FSM) the memory structure, the build or
update instructions, what the fields mean, and the JSON to answer with.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from pam.memory.action import LOCATIONS
from pam.memory.catalog import TaskCatalog
from pam.memory.codec import to_dict
from pam.memory.model import Memory
from pam.memory.validate import Issue
from pam.predictor.prompts import desk_environment, reflow
from pam.reflector.reflection import MemoryKind
from pam.vlm.images import data_url

_ROLE = (
    "You watch a person's day at their desk and turn it into a procedural memory: the moments "
    "at which a household robot ought to step in, and what it ought to do then."
)

_GOALS = """# What helping means here
- Handing the person an object they are about to need.
- Putting away an object the person seems to be done with.
- Any other pick-and-place step that the observed behaviour actually justifies."""

_VIDEO = (
    "the day's video, from two back-facing cameras shown side by side in each frame "
    "(left_back | right_back), frames in time order"
)

_INPUTS_BUILD = f"""# Inputs
- Training video: {_VIDEO}.
- This is the first day: there is no earlier memory, no summary and no feedback yet."""

_INPUTS_UPDATE = f"""# Inputs
- Current memory: the {{memory_what}} the robot worked with today.
- Today's video: {_VIDEO}.
- Summary: what the person and what the robot did today, in time order.
- Feedback: what the person told us about today; it may be missing."""

_STRUCTURE = """# Memory structure
This memory takes the form of a hybrid finite-state machine.
- The day is cut into PHASES, in the order they happen; each phase is one state. A state is
  a distinct activity (preparing food, eating, working), not a passing moment.
- Each state holds the PRODUCTION RULES that apply while the routine is in that phase; a
  rule is a (trigger, action) pair in natural language. A state may have no rule (the person
  is just eating) or several (several cues, each calling for a different step); the evidence
  decides how many.
- The same (trigger, action) pair may sit in several states when the step fits several
  phases; copy it into each of them rather than forcing it into one.
- TRANSITIONS between states are events: each `next` entry is (to: <state id>, on: <event>).
  A transition is not a robot action. A state with no way out has `next: []`.
- One state, and only one, is the `initial_state`."""

_CORE = """- Begin by listing, explicitly, every pick-and-place action the person performed
  {source}. For each one, work out how the robot could have done it for them instead (bringing the
  object over before it is needed, or putting it away once it is no longer used). Build the
  rules on these take-over opportunities only.
- A rule's action must mirror an action the person really performed {source}:
  the same object, the same destination, the same movement. Never make up an action, however
  likely it may seem for home robots at large.
- Same-object triggers are forbidden. When a trigger shows the person already busy with an
  object (reaching for it, picking it up, pouring it), the rule's action must move a
  DIFFERENT object. "Person reaches for the jug" cannot start fetching the jug: the person
  is getting it already and the robot would be late. "Person sets the saucepan down after
  draining it" can start fetching the jug, since the person is occupied with something else.
- Once the memory is in use, the person will count on the robot. A trigger such as "the
  person grabs X", "the person goes to get X" or "the person carries X over" may then never
  be seen, because the
  robot took X first. Every trigger must be a cue the person produces whether or not the
  robot helps: sitting down at the desk, setting down something they have finished with,
  finishing or throwing away a consumable, opening a wrapper only they can open.
- An object in the person's hand, or that they are touching, is off limits to the robot
  until they have put it down on the desk."""

_BUILD = """- Find EVERY moment at which the robot could usefully act and write one rule for each,
  from observable cues only. A routine usually needs several rules, except in stretches
  where the person only receives (eating, for instance).
- A longer list that covers more take-over moments beats a shorter one, provided every
  rule mirrors something the person really did today."""

_BUILD_FSM = """- Find the natural phases of the day and order them as they happen. Inside each phase,
  find every moment at which the robot could usefully act and write one rule for each.
- Put transitions on observable events that end one phase and start the next.
- The phase the day starts in is the `initial_state`; `next.to` must always be an existing
  state id, and a final phase has `next: []`."""

_UPDATE = """- Default to ADDING a rule whenever the summary shows the person doing a pick-and-place
  action the robot could take over and the memory does not cover yet. A rule that needs
  refining later is better than a missed chance: lean towards more rules.
- Revise a rule whose trigger or action is too strict, too vague, unclear, or in some other
  way not what a helpful robot would do.
- Only when a memory rule's action appears in the summary as done by the PERSON (not the
  robot): the trigger was most likely too narrow, so the robot never fired and the person
  did it themselves. For that rule alone, broaden the trigger by appending another observable
  cue with " or "{move}. Keep every existing cue exactly as written; only append.
- Delete a {unit} only if it is plainly wrong: it fired, its action did not fit, and the
  person undid it. Never remove one just because its cue did not happen today.
- Feedback from the person is authoritative: follow it over your own judgement."""

_UPDATE_FSM = """- Add a state when the video shows a distinct phase the memory does not model yet.
- Adjust a state's description, rules or transitions that are too strict, too vague or
  unclear.
- `initial_state` must be an existing state id, and so must every `next.to`."""

_FIELDS = """# What the fields mean
- trigger: one short natural-language statement of the visible moment that should fire the
  action; alternative cues are joined by " or ". It must stand on its own: a robot reading
  only the trigger, with no other context, should find the action an obvious response.
- action: the robot's step, written exactly as `Pick up <object> and place it <location>.`
  where <location> is one of: {locations}.{catalog}"""

_STRUCTURE, _CORE, _BUILD, _BUILD_FSM, _UPDATE, _UPDATE_FSM, _FIELDS = (
    reflow(t) for t in (_STRUCTURE, _CORE, _BUILD, _BUILD_FSM, _UPDATE, _UPDATE_FSM, _FIELDS)
)

_LIST_SCHEMA = """{
  "rules": [
    {"trigger": "<statement>", "action": "<canonical action>"}
  ]
}"""
_FSM_SCHEMA = """{
  "initial_state": "<state_id>",
  "states": [
    {
      "id": "<snake_case id>",
      "description": "<one sentence>",
      "rules": [{"trigger": "<statement>", "action": "<canonical action>"}],
      "next": [{"to": "<state_id>", "on": "<event>"}]
    }
  ]
}"""


def system_prompt(
    kind: MemoryKind,
    *,
    update: bool,
    catalog: TaskCatalog | None = None,
    environment: str | None = None,
) -> str:
    """The reflector's system prompt for building (``update=False``) or updating a memory.

    ``environment`` replaces the Environment block (default: from the catalogue's objects).
    """
    fsm = kind == "fsm"
    if environment is None:
        environment = (
            desk_environment(catalog)
            if catalog is not None
            else "- A single person uses a personal desk for ordinary daily activities."
        )
    source = "in today's video and summary" if update else "in this video"
    what = (
        "finite-state machine (states, their rules, transitions)"
        if fsm
        else "list of (trigger, action) rules"
    )
    task = (
        f"- UPDATE the {what}, using the current memory together with the video, the summary "
        "and the feedback of today."
        if update
        else f"- From the training video, BUILD the {what} FROM SCRATCH."
    )
    task += "\n- The robot relies on it in the days to come, so make it as useful to the person as it can be."
    parts = [
        _ROLE,
        f"# Environment\n{reflow(environment)}",
        _GOALS,
        _INPUTS_UPDATE.format(memory_what=what) if update else _INPUTS_BUILD,
        f"# Task\n{task}",
    ]
    if fsm:
        parts.append(_STRUCTURE)
    steps = [_CORE.format(source=source)]
    if update:
        move = ", or also move or copy the rule into the phase where it belongs" if fsm else ""
        steps += [_UPDATE.format(move=move, unit="state or rule" if fsm else "rule")]
        if fsm:
            steps.append(_UPDATE_FSM)
    else:
        steps.append(_BUILD_FSM if fsm else _BUILD)
        if fsm:
            steps.append(_BUILD)
    heading = "# Update instructions" if update else "# Build instructions"
    parts.append(heading + "\n" + "\n".join(steps))
    listed = ""
    if catalog is not None:
        actions = "\n".join(f"  - {a}" for a in catalog.actions)
        listed = (
            f"\n- The robot can carry out only these actions; use them word for word:\n{actions}"
        )
    parts.append(
        _FIELDS.format(locations=", ".join(f"`{loc}`" for loc in LOCATIONS), catalog=listed)
    )
    schema = _FSM_SCHEMA if fsm else _LIST_SCHEMA
    parts.append(f"# Output: a single JSON object, without markdown or any comment\n{schema}")
    return "\n\n".join(parts)


def user_content(
    day: int, frames: Sequence[bytes], prior: Memory | None, summary: str, feedback: str
) -> list[dict[str, Any]]:
    """The user turn: the day, (for an update) the memory, summary and feedback, then the frames."""
    lines = [f"Day {day}."]
    if prior is not None:
        memory_json = json.dumps(to_dict(prior, include_meta=False), indent=2, ensure_ascii=False)
        lines += ["", "Current memory:", memory_json]
        lines += ["", "Summary of today:", summary.strip() or "(no summary)"]
        lines += ["", "Feedback from the person:", feedback.strip() or "(none)"]
    elif feedback.strip():
        lines += ["", "Feedback from the person:", feedback.strip()]
    lines += [
        "",
        f"Today's video: {len(frames)} frames sampled uniformly over the day, oldest first.",
    ]
    content: list[dict[str, Any]] = [{"type": "text", "text": "\n".join(lines)}]
    content += [{"type": "image_url", "image_url": {"url": data_url(f)}} for f in frames]
    return content


def repair_request(issues: Sequence[Issue | str]) -> str:
    """The follow-up turn that sends validation errors back to the model."""
    listed = "\n".join(f"- {i}" for i in issues)
    return (
        "The memory you answered cannot be used; these problems were found:\n"
        f"{listed}\n"
        "Answer again with the whole corrected memory as one JSON object in the same schema, "
        "following the same instructions. No markdown, no commentary."
    )

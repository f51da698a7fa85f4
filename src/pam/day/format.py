"""The day folder format (``pam.day/v2``): file names and the schema of every line.

A day is a folder with two parts (docs/day-format.md). The perceived part is what a robot
has: ``meta.json``, ``events.jsonl`` (the perceived scene events), ``scene.jsonl`` (the
tracker's scene states), ``robot.jsonl`` (the robot's own dispatches and outcomes) and
``frames/``. The truth part, under ``truth/``, is what only a simulator or an annotator has:
``annotation.json`` (task occurrences, label counts, the day variant), ``labels.csv``,
``actions.jsonl``, ``state.jsonl`` (the true scene state) and ``events.jsonl`` (the true,
noise-free events). A user's recorded day has only the perceived part.
"""

from __future__ import annotations

from typing import Any

from pam.perception import ACTORS, OUTCOMES, PLACES, POSTURES

DAY_FORMAT = "pam.day/v2"
VIEWS = ("pair", "left_back", "right_back")
FRAME_PATTERN = "frames/{view}/{index:06d}.jpg"

META = "meta.json"
EVENTS = "events.jsonl"
SCENE = "scene.jsonl"
ROBOT = "robot.jsonl"
TRUTH_DIR = "truth"
ANNOTATION = "truth/annotation.json"
LABELS = "truth/labels.csv"
ACTIONS = "truth/actions.jsonl"
TRUE_STATE = "truth/state.jsonl"
TRUE_EVENTS = "truth/events.jsonl"

_TIME = {
    "type": "object",
    "required": ["day", "t_s"],
    "properties": {
        "day": {"type": "integer", "minimum": 1},
        "t_s": {"type": "number", "minimum": 0},
    },
}
_STRINGS = {"type": "array", "items": {"type": "string"}}

META_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["format", "source", "routine", "day", "fps", "frames", "rendered", "catalog"],
    "properties": {
        "format": {"enum": [DAY_FORMAT]},
        "source": {"enum": ["sim", "recording"]},
        "routine": {"type": "string"},
        "day": {"type": "integer", "minimum": 1},
        "fps": {"type": "number", "exclusiveMinimum": 0},
        "frames": {"type": "integer", "minimum": 0},
        "duration_s": {"type": "number", "minimum": 0},
        "rendered": {"type": "boolean"},
        "views": _STRINGS,
        "width": {"type": ["integer", "null"], "minimum": 1},
        "height": {"type": ["integer", "null"], "minimum": 1},
        "catalog": {"type": "object", "required": ["name", "tasks"]},
        "perception": {"type": "object"},
    },
}
EVENT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["time", "caption"],
    "properties": {
        "time": _TIME,
        "caption": {"type": "string"},
        "kind": {"type": "string"},
        "actor": {"enum": [*ACTORS, ""]},
        "objects": _STRINGS,
    },
}
_OBJECT = {
    "type": "object",
    "required": ["name", "place"],
    "properties": {
        "name": {"type": "string", "minLength": 1},
        "place": {"enum": list(PLACES)},
        "touched_by_person": {"type": "boolean"},
        "state": {"type": "string"},
    },
}
SCENE_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["time", "person", "objects"],
    "properties": {
        "time": _TIME,
        "person": {
            "type": "object",
            "required": ["posture", "holding"],
            "properties": {
                "posture": {"enum": list(POSTURES)},
                "activity": {"type": "string"},
                "holding": _STRINGS,
            },
        },
        "objects": {"type": "array", "items": _OBJECT},
    },
}
ROBOT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["time", "task_index", "outcome"],
    "properties": {
        "time": _TIME,
        "task_index": {"type": "integer", "minimum": 0},
        "action": {"type": "string"},
        "outcome": {"enum": list(OUTCOMES)},
        "reason": {"type": "string"},
    },
}

# --- the truth part -------------------------------------------------------------------------

_OCCURRENCE = {
    "type": "object",
    "required": [
        "task_id",
        "task_index",
        "object",
        "appropriate_from",
        "appropriate_until",
        "person_done",
        "done_by",
    ],
    "properties": {
        "task_id": {"type": "string", "minLength": 1},
        "task_index": {"type": "integer", "minimum": 0},
        "object": {"type": "string"},
        "appropriate_from": {"type": "number", "minimum": 0},
        "appropriate_until": {"type": "number", "minimum": 0},
        "person_done": {"type": ["number", "null"]},
        "done_by": {"anyOf": [{"enum": ["person", "robot"]}, {"type": "null"}]},
    },
}
ANNOTATION_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["labels", "occurrences"],
    "properties": {
        "labels": _STRINGS,
        "label_counts": {
            "type": "object",
            "additionalProperties": {"type": "integer", "minimum": 0},
        },
        "occurrences": {"type": "array", "items": _OCCURRENCE},
        "variant": {"type": ["string", "null"]},
    },
}
ACTION_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["t_start", "t_end", "actor", "kind", "objects"],
    "properties": {
        "t_start": {"type": "number", "minimum": 0},
        "t_end": {"type": "number", "minimum": 0},
        "actor": {"enum": list(ACTORS)},
        "kind": {"type": "string", "minLength": 1},
        "objects": _STRINGS,
        "sets": {"type": "object", "additionalProperties": {"type": "string"}},
    },
}
TRUE_STATE_SCHEMA: dict[str, Any] = SCENE_SCHEMA
TRUE_EVENT_SCHEMA: dict[str, Any] = EVENT_SCHEMA

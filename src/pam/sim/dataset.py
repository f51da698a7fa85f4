"""Day folders (``pam.day/v1``): writing a simulated day and loading any day.

A day is a folder (docs/day-format.md): ``meta.json``, ``labels.csv``, ``events.jsonl``,
``actions.jsonl``, ``state.jsonl`` and ``frames/{pair,left_back,right_back}/NNNNNN.jpg``.
The simulator writes it; an importer makes one from a real recording (then ``state.jsonl``
may be absent); the evaluation and the reflector read it with ``load_day``, which checks
every file and names the file, the line and the field of the first problem it finds.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pam.memory.catalog import TaskCatalog
from pam.sim.actions import ActionRecord
from pam.sim.annotation import NO_ACT, TaskOccurrence
from pam.sim.events import SceneEvent
from pam.sim.schema import SchemaValidator

DAY_FORMAT = "pam.day/v1"
VIEWS = ("pair", "left_back", "right_back")
FRAME_PATTERN = "frames/{view}/{index:06d}.jpg"

_TIME = {
    "type": "object",
    "required": ["day", "t_s"],
    "properties": {
        "day": {"type": "integer", "minimum": 1},
        "t_s": {"type": "number", "minimum": 0},
    },
}
_STRINGS = {"type": "array", "items": {"type": "string"}}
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
META_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": [
        "format",
        "source",
        "routine",
        "day",
        "fps",
        "frames",
        "rendered",
        "catalog",
        "occurrences",
    ],
    "properties": {
        "format": {"enum": [DAY_FORMAT]},
        "source": {"enum": ["sim", "recording"]},
        "routine": {"type": "string"},
        "day": {"type": "integer", "minimum": 1},
        "seed": {"type": ["integer", "string", "null"]},
        "variant": {"type": ["string", "null"]},
        "fps": {"type": "number", "exclusiveMinimum": 0},
        "frames": {"type": "integer", "minimum": 0},
        "rendered": {"type": "boolean"},
        "views": _STRINGS,
        "width": {"type": ["integer", "null"], "minimum": 1},
        "height": {"type": ["integer", "null"], "minimum": 1},
        "catalog": {"type": "object", "required": ["name", "tasks"]},
        "label_counts": {
            "type": "object",
            "additionalProperties": {"type": "integer", "minimum": 0},
        },
        "occurrences": {"type": "array", "items": _OCCURRENCE},
    },
}
EVENT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["time", "caption", "kind", "actor", "objects"],
    "properties": {
        "time": _TIME,
        "caption": {"type": "string"},
        "kind": {"type": "string", "minLength": 1},
        "actor": {"enum": ["person", "robot"]},
        "objects": _STRINGS,
    },
}
ACTION_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["t_start", "t_end", "actor", "kind", "objects"],
    "properties": {
        "t_start": {"type": "number", "minimum": 0},
        "t_end": {"type": "number", "minimum": 0},
        "actor": {"enum": ["person", "robot"]},
        "kind": {"type": "string", "minLength": 1},
        "objects": _STRINGS,
        "sets": {"type": "object", "additionalProperties": {"type": "string"}},
    },
}
STATE_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["time", "person", "objects"],
    "properties": {
        "time": _TIME,
        "person": {
            "type": "object",
            "required": ["posture", "activity", "holding"],
            "properties": {
                "posture": {"enum": ["absent", "standing", "seated"]},
                "activity": {"type": "string"},
                "holding": _STRINGS,
            },
        },
        "objects": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["name", "place"],
                "properties": {
                    "name": {"type": "string"},
                    "place": {
                        "enum": [
                            "storage",
                            "desk",
                            "near_person",
                            "hand",
                            "gripper",
                            "trash",
                            "gone",
                        ]
                    },
                    "touched_by_person": {"type": "boolean"},
                    "state": {"type": "string"},
                },
            },
        },
    },
}


class DayFormatError(ValueError):
    """A day folder that does not follow pam.day/v1: names the file, line and field."""

    def __init__(
        self, file: Path | str, message: str, *, line: int | None = None, field: str = ""
    ) -> None:
        self.file = str(file)
        self.line = line
        self.field = field
        where = self.file + (f":{line}" if line is not None else "")
        super().__init__(f"{where}: {field + ': ' if field else ''}{message}")


@dataclass(frozen=True)
class FrameLabel:
    """The label of one frame: NO_ACT or a task id, at ``t_s`` seconds."""

    frame: int
    t_s: float
    label: str


@dataclass(frozen=True)
class Day:
    """A loaded day folder. ``states()`` streams state.jsonl (large) on demand."""

    path: Path
    meta: Mapping[str, Any]
    catalog: TaskCatalog
    labels: tuple[FrameLabel, ...]
    events: tuple[SceneEvent, ...]
    actions: tuple[ActionRecord, ...]
    occurrences: tuple[TaskOccurrence, ...]

    @property
    def fps(self) -> float:
        return float(self.meta["fps"])

    @property
    def n_frames(self) -> int:
        return int(self.meta["frames"])

    @property
    def rendered(self) -> bool:
        return bool(self.meta["rendered"])

    def frame_path(self, index: int, view: str = "pair") -> Path:
        """The JPEG of frame ``index`` ('pair' is left_back and right_back side by side)."""
        if view not in VIEWS:
            raise ValueError(f"unknown view {view!r}; expected one of {VIEWS}")
        return self.path / FRAME_PATTERN.format(view=view, index=index)

    def states(self) -> Iterator[dict[str, Any]]:
        """The per-tick states (validated as they are read); empty when the file is absent."""
        path = self.path / "state.jsonl"
        if path.exists():
            yield from _read_jsonl(path, SchemaValidator(STATE_SCHEMA))


def sha256_text(text: str) -> str:
    """Hex SHA-256 of a text (meta.json's routine_sha256)."""
    return hashlib.sha256(text.encode()).hexdigest()


def _read_jsonl(path: Path, validator: SchemaValidator) -> Iterator[dict[str, Any]]:
    with path.open() as fh:
        for n, line in enumerate(fh, 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                raise DayFormatError(path, f"not valid JSON ({exc.msg})", line=n) from None
            issues = validator.issues(record)
            if issues:
                raise DayFormatError(path, issues[0].message, line=n, field=issues[0].path)
            yield record


def load_day(path: str | Path, *, check_frames: bool = True) -> Day:
    """Load and validate a day folder (pam.day/v1); raises DayFormatError naming the problem."""
    root = Path(path)
    if not root.is_dir():
        raise DayFormatError(root, "not a directory")
    meta_path = root / "meta.json"
    if not meta_path.exists():
        raise DayFormatError(meta_path, "missing (every day folder has meta.json)")
    try:
        meta = json.loads(meta_path.read_text())
    except json.JSONDecodeError as exc:
        raise DayFormatError(meta_path, f"not valid JSON ({exc.msg})", line=exc.lineno) from None
    issues = SchemaValidator(META_SCHEMA).issues(meta)
    if issues:
        raise DayFormatError(meta_path, issues[0].message, field=issues[0].path)
    try:
        catalog = TaskCatalog.from_dict(meta["catalog"], source="catalog")
    except ValueError as exc:
        raise DayFormatError(meta_path, str(exc), field="catalog") from None
    known = set(catalog.labels)
    for i, occ in enumerate(meta["occurrences"]):
        if occ["task_id"] not in known:
            raise DayFormatError(
                meta_path,
                f"unknown task {occ['task_id']!r}; catalogue has {sorted(known)}",
                field=f"occurrences[{i}].task_id",
            )
        if occ["appropriate_until"] < occ["appropriate_from"]:
            raise DayFormatError(
                meta_path,
                "appropriate_until is before appropriate_from",
                field=f"occurrences[{i}].appropriate_until",
            )
    labels = _load_labels(root / "labels.csv", known, int(meta["frames"]))
    events = tuple(
        SceneEvent(
            r["time"]["day"],
            float(r["time"]["t_s"]),
            r["caption"],
            r["kind"],
            r["actor"],
            tuple(r["objects"]),
        )
        for r in _read_jsonl(_required(root / "events.jsonl"), SchemaValidator(EVENT_SCHEMA))
    )
    actions_path = root / "actions.jsonl"
    if meta["source"] == "sim":
        _required(actions_path)
        _required(root / "state.jsonl")
    actions = (
        tuple(
            ActionRecord.from_json(r)
            for r in _read_jsonl(actions_path, SchemaValidator(ACTION_SCHEMA))
        )
        if actions_path.exists()
        else ()
    )
    if meta["rendered"] and check_frames:
        for view in meta.get("views", ["pair"]):
            for index in range(int(meta["frames"])):
                frame = root / FRAME_PATTERN.format(view=view, index=index)
                if not frame.exists():
                    raise DayFormatError(
                        frame, f"missing: meta.json says {meta['frames']} rendered frames"
                    )
    return Day(
        path=root,
        meta=meta,
        catalog=catalog,
        labels=labels,
        events=events,
        actions=actions,
        occurrences=tuple(TaskOccurrence.from_json(o) for o in meta["occurrences"]),
    )


def _required(path: Path) -> Path:
    if not path.exists():
        raise DayFormatError(path, "missing")
    return path


def _load_labels(path: Path, known: set[str], frames: int) -> tuple[FrameLabel, ...]:
    _required(path)
    out = []
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames != ["frame", "t_s", "label"]:
            raise DayFormatError(
                path, f"expected the header frame,t_s,label, got {reader.fieldnames}", line=1
            )
        for n, row in enumerate(reader, 2):
            try:
                frame, t_s = int(row["frame"]), float(row["t_s"])
            except (TypeError, ValueError):
                raise DayFormatError(
                    path, f"expected an integer frame and a number t_s, got {row}", line=n
                ) from None
            if frame != len(out):
                raise DayFormatError(
                    path, f"expected frame {len(out)}, got {frame}", line=n, field="frame"
                )
            if row["label"] not in known:
                raise DayFormatError(
                    path,
                    f"unknown label {row['label']!r}; expected one of {sorted(known)}",
                    line=n,
                    field="label",
                )
            out.append(FrameLabel(frame, t_s, row["label"]))
    if len(out) != frames:
        raise DayFormatError(path, f"{len(out)} labelled frames, but meta.json says {frames}")
    return tuple(out)


def labels_csv(labels: list[str], fps: float) -> str:
    """labels.csv text: one row per frame."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["frame", "t_s", "label"])
    for i, label in enumerate(labels):
        writer.writerow([i, f"{i / fps:.3f}", label])
    return buf.getvalue()


def jsonl(records: list[dict[str, Any]]) -> str:
    """Compact, key-ordered JSON lines (byte-stable for the same records)."""
    return "".join(json.dumps(r, separators=(",", ":"), sort_keys=False) + "\n" for r in records)


__all__ = ["NO_ACT", "Day", "DayFormatError", "FrameLabel", "load_day"]

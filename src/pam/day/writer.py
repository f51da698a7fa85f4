"""Writing day folders (``pam.day/v2``): the simulator, robot_sim and the camera use these.

A day is written into ``.day_NN.partial`` and renamed to ``day_NN`` when complete
(``DayWriter``), so a reader never sees half a day and a crash leaves nothing behind.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import shutil
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from pam.day import format as fmt
from pam.day.truth import ActionRecord, TaskOccurrence
from pam.memory.catalog import TaskCatalog
from pam.perception import RobotOutcome, SceneEvent, SceneState


def jsonl(records: Iterable[Mapping[str, Any]]) -> str:
    """Compact, key-ordered JSON lines (byte-stable for the same records)."""
    return "".join(json.dumps(r, separators=(",", ":"), sort_keys=False) + "\n" for r in records)


def labels_csv(labels: Sequence[str], fps: float) -> str:
    """labels.csv text: one row per frame."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["frame", "t_s", "label"])
    for i, label in enumerate(labels):
        writer.writerow([i, f"{i / fps:.3f}", label])
    return buf.getvalue()


def sha256_text(text: str) -> str:
    """Hex SHA-256 of a text (a routine's hash in truth/annotation.json)."""
    return hashlib.sha256(text.encode()).hexdigest()


def perceived_meta(
    *,
    source: str,
    routine: str,
    day: int,
    fps: float,
    frames: int,
    catalog: TaskCatalog,
    size: tuple[int, int] | None,
    perception: Mapping[str, Any] | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """meta.json: what the robot knows about the day (no wall-clock fields: same day, same bytes).

    ``size`` is one view's (width, height) when the day has frames, else None.
    """
    return {
        "format": fmt.DAY_FORMAT,
        "source": source,
        "routine": routine,
        "day": day,
        "fps": fps,
        "frames": frames,
        "duration_s": round((frames - 1) / fps, 3) if frames else 0.0,
        "rendered": size is not None,
        "views": list(fmt.VIEWS) if size is not None else [],
        "width": size[0] if size else None,
        "height": size[1] if size else None,
        "frame_pattern": fmt.FRAME_PATTERN,
        "catalog": catalog.to_dict(),
        "perception": dict(perception or {}),
        **extra,
    }


def write_perceived(
    folder: Path,
    meta: Mapping[str, Any],
    events: Sequence[SceneEvent],
    states: Sequence[SceneState] = (),
    robot: Sequence[RobotOutcome] = (),
) -> None:
    """meta.json, events.jsonl, scene.jsonl (when there are states) and robot.jsonl."""
    day = int(meta["day"])
    (folder / fmt.EVENTS).write_text(jsonl(e.to_json(day) for e in events))
    if states:
        (folder / fmt.SCENE).write_text(jsonl(s.to_json(day) for s in states))
    (folder / fmt.ROBOT).write_text(jsonl(r.to_json(day) for r in robot))
    (folder / fmt.META).write_text(json.dumps(meta, indent=2) + "\n")


def write_truth(
    folder: Path,
    *,
    day: int,
    fps: float,
    labels: Sequence[str],
    occurrences: Sequence[TaskOccurrence],
    label_counts: Mapping[str, int],
    class_names: Sequence[str],
    actions: Sequence[ActionRecord] = (),
    states: Sequence[Mapping[str, Any]] = (),
    events: Sequence[SceneEvent] = (),
    **annotation: Any,
) -> None:
    """The truth/ part: annotation.json, labels.csv, actions.jsonl, state.jsonl, events.jsonl."""
    truth = folder / fmt.TRUTH_DIR
    truth.mkdir(parents=True, exist_ok=True)
    (folder / fmt.LABELS).write_text(labels_csv(labels, fps))
    (folder / fmt.ACTIONS).write_text(jsonl(a.to_json() for a in actions))
    if states:
        (folder / fmt.TRUE_STATE).write_text(jsonl(states))
    if events:
        (folder / fmt.TRUE_EVENTS).write_text(jsonl(e.to_json(day) for e in events))
    doc = {
        **annotation,
        "labels": list(class_names),
        "label_counts": dict(label_counts),
        "occurrences": [o.to_json() for o in occurrences],
    }
    (folder / fmt.ANNOTATION).write_text(json.dumps(doc, indent=2) + "\n")


class DayWriter:
    """``with DayWriter(root, 3) as folder:`` writes ``root/day_03`` whole or not at all."""

    def __init__(self, root: Path, day: int) -> None:
        self.root = Path(root)
        self.final = self.root / f"day_{day:02d}"
        self.partial = self.root / f".day_{day:02d}.partial"

    def __enter__(self) -> Path:
        if self.partial.exists():
            shutil.rmtree(self.partial)
        self.partial.mkdir(parents=True)
        return self.partial

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            shutil.rmtree(self.partial, ignore_errors=True)  # never leave half a day behind
            return
        finish(self.partial, self.final)


def finish(partial: Path, final: Path) -> Path:
    """Rename a complete partial folder into place (replacing an older copy of the day)."""
    if final.exists():
        shutil.rmtree(final)
    partial.rename(final)
    return final

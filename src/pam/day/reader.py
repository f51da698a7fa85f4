"""Reading day folders (``pam.day/v2``): the perceived part, and the truth part on request.

``load_day`` reads and checks everything System 2 may see (meta.json, events.jsonl,
scene.jsonl, robot.jsonl, the frames); ``Day.truth`` reads the ground truth under
``truth/`` only when something asks for it (the scorer, the simulator's tests). Every
problem raises ``DayFormatError`` naming the file, the line and the field.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from pam import datafile
from pam.datafile import DataFileError
from pam.day import format as fmt
from pam.day.truth import ActionRecord, FrameLabel, TaskOccurrence
from pam.memory.catalog import NO_ACT, NO_ACT_LABEL, TaskCatalog
from pam.perception import DayObservation, RobotOutcome, SceneEvent, SceneState
from pam.schema import SchemaValidator


class DayFormatError(DataFileError):
    """A day folder that does not follow pam.day/v2: names the file, line and field."""


@dataclass(frozen=True)
class DayTruth:
    """The ground truth of a day: labels, task occurrences, the action log, the true state."""

    path: Path
    annotation: Mapping[str, Any]
    labels: tuple[FrameLabel, ...]
    occurrences: tuple[TaskOccurrence, ...]
    actions: tuple[ActionRecord, ...]

    def label_indices(self, catalog: TaskCatalog) -> list[int]:
        """Each frame's label as a catalogue index (``pam.memory.catalog.NO_ACT`` = -1)."""
        index = {t.id: i for i, t in enumerate(catalog)}
        return [NO_ACT if lab.label == NO_ACT_LABEL else index[lab.label] for lab in self.labels]

    def states(self) -> Iterator[dict[str, Any]]:
        """The true per-tick scene states (simulated days), streamed; empty when absent."""
        path = self.path / fmt.TRUE_STATE
        if path.exists():
            yield from read_jsonl(path, SchemaValidator(fmt.TRUE_STATE_SCHEMA))

    def events(self) -> list[SceneEvent]:
        """The true, noise-free events (simulated days); empty when absent."""
        path = self.path / fmt.TRUE_EVENTS
        if not path.exists():
            return []
        return [
            SceneEvent.from_json(r) for r in read_jsonl(path, SchemaValidator(fmt.EVENT_SCHEMA))
        ]


@dataclass(frozen=True)
class Day:
    """A loaded day folder: what the robot perceived. ``truth`` is read on first use."""

    path: Path
    meta: Mapping[str, Any]
    catalog: TaskCatalog
    events: tuple[SceneEvent, ...]
    states: tuple[SceneState, ...]  # the tracker's reports, in time order (may be empty)
    robot: tuple[RobotOutcome, ...]

    @property
    def day(self) -> int:
        return int(self.meta["day"])

    @property
    def fps(self) -> float:
        return float(self.meta["fps"])

    @property
    def n_frames(self) -> int:
        return int(self.meta["frames"])

    @property
    def rendered(self) -> bool:
        return bool(self.meta["rendered"])

    @property
    def duration_s(self) -> float:
        return float(self.meta.get("duration_s", max(self.n_frames - 1, 0) / self.fps))

    def frame_path(self, index: int, view: str = "pair") -> Path:
        """The JPEG of frame ``index`` ('pair' is left_back and right_back side by side)."""
        if view not in fmt.VIEWS:
            raise ValueError(f"unknown view {view!r}; expected one of {fmt.VIEWS}")
        return self.path / fmt.FRAME_PATTERN.format(view=view, index=index)

    def frame_paths(self, view: str = "pair") -> list[Path]:
        """Every frame of the day (empty when the day was not rendered)."""
        return [self.frame_path(i, view) for i in range(self.n_frames)] if self.rendered else []

    @property
    def has_truth(self) -> bool:
        return (self.path / fmt.LABELS).exists()

    @cached_property
    def truth(self) -> DayTruth:
        """The day's ground truth; DayFormatError when the day has none (a plain recording)."""
        return load_truth(self.path, self.catalog, self.n_frames)

    def observation(
        self,
        *,
        feedback: str = "",
        robot: tuple[RobotOutcome, ...] | None = None,
        replayed: bool = False,
        frames: bool = True,
    ) -> DayObservation:
        """The day as a reflector may see it (``robot`` replaces the recorded outcomes)."""
        return DayObservation(
            day=self.day,
            catalog=self.catalog,
            events=self.events,
            states=self.states,
            robot=self.robot if robot is None else robot,
            frames=self.frame_paths() if frames else (),
            fps=self.fps,
            duration_s=self.duration_s,
            feedback=feedback,
            replayed=replayed,
        )


def read_jsonl(path: Path, validator: SchemaValidator) -> Iterator[dict[str, Any]]:
    """The records of a JSON-lines file, each checked; DayFormatError at the first bad line."""
    try:
        for n, record in datafile.iter_json_lines(path):
            issues = validator.issues(record)
            if issues:
                raise DayFormatError(path, issues[0].message, line=n, field=issues[0].path)
            yield record
    except DayFormatError:
        raise
    except DataFileError as exc:
        raise _as_day_error(exc) from None


def _as_day_error(exc: DataFileError) -> DayFormatError:
    return DayFormatError(exc.file, exc.message, line=exc.line, field=exc.field)


def _read_json(path: Path) -> Any:
    if not path.exists():
        raise DayFormatError(path, "missing")
    try:
        return datafile.parse_json(datafile.read_text(path), path)
    except DataFileError as exc:
        raise _as_day_error(exc) from None


def _required(path: Path) -> Path:
    if not path.exists():
        raise DayFormatError(path, "missing")
    return path


def load_day(path: str | Path, *, check_frames: bool = True) -> Day:
    """Load and check the perceived part of a day folder; DayFormatError names the problem."""
    root = Path(path)
    if not root.is_dir():
        raise DayFormatError(root, "not a folder" if root.exists() else "no such folder")
    meta_path = root / fmt.META
    meta = _read_json(meta_path)
    if isinstance(meta, dict) and meta.get("format") not in (None, fmt.DAY_FORMAT):
        raise DayFormatError(
            meta_path,
            f"format {meta.get('format')!r} is not {fmt.DAY_FORMAT!r}; regenerate the day "
            "(pam sim generate) or record it again",
            field="format",
        )
    issues = SchemaValidator(fmt.META_SCHEMA).issues(meta)
    if issues:
        raise DayFormatError(meta_path, issues[0].message, field=issues[0].path)
    try:
        catalog = TaskCatalog.from_dict(meta["catalog"], source="catalog")
    except ValueError as exc:
        raise DayFormatError(meta_path, str(exc), field="catalog") from None
    events = tuple(
        sorted(
            (
                SceneEvent.from_json(r)
                for r in read_jsonl(_required(root / fmt.EVENTS), SchemaValidator(fmt.EVENT_SCHEMA))
            ),
            key=lambda e: e.t,
        )
    )
    scene = root / fmt.SCENE
    states = (
        tuple(SceneState.from_json(r) for r in read_jsonl(scene, SchemaValidator(fmt.SCENE_SCHEMA)))
        if scene.exists()
        else ()
    )
    robot_path = root / fmt.ROBOT
    robot = ()
    if robot_path.exists():
        robot = tuple(
            RobotOutcome.from_json(r)
            for r in read_jsonl(robot_path, SchemaValidator(fmt.ROBOT_SCHEMA))
        )
        for n, r in enumerate(robot, 1):
            if r.task_index >= len(catalog):
                raise DayFormatError(
                    robot_path,
                    f"no task {r.task_index} in the catalogue",
                    line=n,
                    field="task_index",
                )
    if meta["rendered"] and check_frames:
        for view in meta.get("views", ["pair"]):
            for index in range(int(meta["frames"])):
                frame = root / fmt.FRAME_PATTERN.format(view=view, index=index)
                if not frame.exists():
                    raise DayFormatError(
                        frame, f"missing: meta.json says {meta['frames']} rendered frames"
                    )
    return Day(root, meta, catalog, events, states, robot)


def load_truth(root: Path, catalog: TaskCatalog, n_frames: int) -> DayTruth:
    """The truth part of a day folder (``truth/``), checked against its catalogue."""
    ann_path = root / fmt.ANNOTATION
    if not (root / fmt.LABELS).exists() and not ann_path.exists():
        raise DayFormatError(
            root / fmt.TRUTH_DIR,
            "missing: this day has no ground truth (labels and task occurrences); "
            "annotate it (docs/day-format.md) to score it",
        )
    annotation = _read_json(ann_path)
    issues = SchemaValidator(fmt.ANNOTATION_SCHEMA).issues(annotation)
    if issues:
        raise DayFormatError(ann_path, issues[0].message, field=issues[0].path)
    known = set(catalog.labels)
    for i, occ in enumerate(annotation["occurrences"]):
        if occ["task_id"] not in known:
            raise DayFormatError(
                ann_path,
                f"unknown task {occ['task_id']!r}; catalogue has {sorted(known)}",
                field=f"occurrences[{i}].task_id",
            )
        if occ["appropriate_until"] < occ["appropriate_from"]:
            raise DayFormatError(
                ann_path,
                "appropriate_until is before appropriate_from",
                field=f"occurrences[{i}].appropriate_until",
            )
    labels = _load_labels(root / fmt.LABELS, known, n_frames)
    actions_path = root / fmt.ACTIONS
    actions = (
        tuple(
            ActionRecord.from_json(r)
            for r in read_jsonl(actions_path, SchemaValidator(fmt.ACTION_SCHEMA))
        )
        if actions_path.exists()
        else ()
    )
    return DayTruth(
        path=root,
        annotation=annotation,
        labels=labels,
        occurrences=tuple(TaskOccurrence.from_json(o) for o in annotation["occurrences"]),
        actions=actions,
    )


def _load_labels(path: Path, known: set[str], frames: int) -> tuple[FrameLabel, ...]:
    _required(path)
    out = []
    try:
        with path.open(newline="", encoding="utf-8") as fh:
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
                if not math.isfinite(t_s):
                    raise DayFormatError(
                        path, f"must be a finite number, got {row['t_s']}", line=n, field="t_s"
                    )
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
    except UnicodeDecodeError:
        raise DayFormatError(path, "not UTF-8 text") from None
    except csv.Error as exc:  # a NUL byte, a field over the csv module's size limit
        raise DayFormatError(path, f"not valid CSV ({exc})") from None
    except OSError as exc:
        raise DayFormatError(path, f"cannot be read ({exc.strerror or exc})") from None
    if len(out) != frames:
        raise DayFormatError(path, f"{len(out)} labelled frames, but meta.json says {frames}")
    return tuple(out)

"""``DayRecorder``: writes what the robot perceived as pam.day/v2 day folders (docs/day-format.md).

Each day is recorded into ``.day_NN.partial`` (frames at the feed rate, events.jsonl and
the tracker's scene.jsonl appended line by line) and renamed to ``day_NN`` when the day
ends, so a reader never sees half a day. A camera that is killed and restarted mid-day resumes the partial folder (and adds each event once, whatever the
order it arrives in: live or from robot_sim's event history). At the
end, frames that were never received (the camera was down) are filled with the nearest
earlier frame so that frame ``i`` exists for every ``i``; ``meta.json`` lists them under
``gaps`` so a consumer can tell. A recording has only the perceived part (no ``truth/``):
the reflector reads it; the evaluation scores simulated or annotated days.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import IO

from pam.day import FRAME_PATTERN, VIEWS, perceived_meta
from pam.memory.catalog import TaskCatalog
from pam.perception import wire
from pam.v1 import perception_pb2

_DAY_DIR = re.compile(r"^day_(\d+)$")


def event_record(event: perception_pb2.SceneEvent) -> dict:
    """A SceneEvent as an events.jsonl line (the fields of pam.v1.SceneEvent)."""
    return wire.event_from_pb(event).to_json(event.time.day)


def _event_key(record: dict) -> tuple:
    return (record["time"]["day"], record["time"]["t_s"], record["kind"], record["caption"])


def _lines(path: Path) -> list[str]:
    return [ln for ln in path.read_text().splitlines() if ln.strip()] if path.exists() else []


class _Day:
    """One day being recorded (its partial folder)."""

    def __init__(self, root: Path, day: int) -> None:
        self.day = day
        self.final = root / f"day_{day:02d}"
        self.partial = root / f".day_{day:02d}.partial"
        self.resumed = self.partial.exists()
        for view in VIEWS:
            (self.partial / "frames" / view).mkdir(parents=True, exist_ok=True)
        # A frame counts only when every view of it is on disk: a camera killed between two
        # views' writes leaves an incomplete frame, which the gap-fill then replaces.
        self.indices = {
            int(p.stem)
            for p in (self.partial / "frames" / "pair").glob("*.jpg")
            if p.stem.isdigit()
            and all(
                (self.partial / FRAME_PATTERN.format(view=v, index=int(p.stem))).exists()
                for v in VIEWS
            )
        }
        events = self.partial / "events.jsonl"
        # What is already recorded, so that catching up after a restart adds no duplicate.
        self.seen = {_event_key(json.loads(line)) for line in _lines(events)}
        self.events: IO[str] = events.open("a")
        scene = self.partial / "scene.jsonl"
        lines = _lines(scene)
        self.last_state_t = json.loads(lines[-1])["time"]["t_s"] if lines else -1.0
        self.states: IO[str] = scene.open("a")
        self.size: tuple[int, int] | None = None

    def close(self) -> None:
        self.events.close()
        self.states.close()


class DayRecorder:
    """Records days under ``root``; keeps the newest ``retention_days`` (0 = all)."""

    def __init__(
        self, root: Path, catalog: TaskCatalog, fps: float, retention_days: int = 7
    ) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.catalog = catalog
        self.fps = fps
        self.retention_days = retention_days
        self._day: _Day | None = None

    @property
    def current_day(self) -> int | None:
        return self._day.day if self._day else None

    def _open(self, day: int) -> _Day | None:
        """The day being recorded, switching (and finalising the previous one) on a new day."""
        if self._day is not None and self._day.day == day:
            return self._day
        if self._day is not None and day < self._day.day:
            return None  # late data of a finished day
        if self._day is not None:
            self.finish(self._day.day)
        if (self.root / f"day_{day:02d}").exists():
            return None  # a finished day is never rewritten
        self._day = _Day(self.root, day)
        return self._day

    def frame(self, day: int, index: int, views: dict[str, bytes], size: tuple[int, int]) -> None:
        """Write frame ``index`` (JPEG bytes per view: 'pair', 'left_back', 'right_back')."""
        d = self._open(day)
        if d is None:
            return
        # Each view is written whole (temp file + rename), the pair last.
        for view in sorted(views, key=lambda v: v == "pair"):
            path = d.partial / FRAME_PATTERN.format(view=view, index=index)
            tmp = path.with_suffix(".tmp")
            tmp.write_bytes(views[view])
            tmp.replace(path)
        d.indices.add(index)
        d.size = size

    def event(self, event: perception_pb2.SceneEvent) -> bool:
        """Append a scene event to its day; False if it is recorded already (or too late)."""
        d = self._open(event.time.day)
        if d is None:
            return False
        record = event_record(event)
        if _event_key(record) in d.seen:
            return False
        d.seen.add(_event_key(record))
        d.events.write(json.dumps(record) + "\n")
        d.events.flush()
        return True

    def state(self, state: perception_pb2.SceneState) -> bool:
        """Append the tracker's scene state to its day (in time order; later repeats dropped)."""
        d = self._open(state.time.day)
        if d is None or state.time.t_s <= d.last_state_t:
            return False
        d.last_state_t = state.time.t_s
        record = wire.state_from_pb(state).to_json(state.time.day)
        d.states.write(json.dumps(record, separators=(",", ":")) + "\n")
        d.states.flush()
        return True

    def finish(self, day: int, end_t: float | None = None) -> Path | None:
        """Finalise ``day`` (gap-fill, meta.json, labels.csv, rename); its folder, or None."""
        d = self._day
        if d is None or d.day != day:
            return None
        self._day = None
        d.close()
        events = d.partial / "events.jsonl"
        # Caught-up events arrive after live ones: store the day's events in time order.
        records = sorted((json.loads(ln) for ln in _lines(events)), key=lambda r: r["time"]["t_s"])
        events.write_text("".join(json.dumps(r) + "\n" for r in records))
        n = max(d.indices) + 1 if d.indices else 0
        if end_t is not None and d.indices:
            n = max(n, int(end_t * self.fps + 1e-6) + 1)
        gaps = [i for i in range(n) if i not in d.indices]
        for i in gaps:
            donor = max((j for j in d.indices if j < i), default=None)
            if donor is None:
                donor = min(j for j in d.indices if j > i)
            for view in VIEWS:
                src = d.partial / FRAME_PATTERN.format(view=view, index=donor)
                if src.exists():
                    shutil.copyfile(src, d.partial / FRAME_PATTERN.format(view=view, index=i))
        meta = perceived_meta(
            source="recording",
            routine=self.catalog.name,
            day=day,
            fps=self.fps,
            frames=n,
            catalog=self.catalog,
            size=(d.size or (None, None)) if n else None,
            gaps=gaps,
            resumed=d.resumed,
        )
        (d.partial / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
        d.partial.rename(d.final)
        self._apply_retention()
        return d.final.resolve()

    def close(self) -> None:
        """Stop recording, leaving the current day's partial folder to resume."""
        if self._day is not None:
            self._day.close()
            self._day = None

    def _apply_retention(self) -> None:
        if self.retention_days <= 0:
            return
        days = sorted(
            (int(m.group(1)), p)
            for p in self.root.iterdir()
            if p.is_dir() and (m := _DAY_DIR.match(p.name))
        )
        for _, path in days[: -self.retention_days]:
            shutil.rmtree(path, ignore_errors=True)

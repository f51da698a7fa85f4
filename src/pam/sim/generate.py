"""Generating day datasets: play a routine for N days and write one folder per day.

``generate`` validates the routine before anything is written, writes each day into a
temporary folder and renames it when complete (a crash never leaves half a day), and
returns a ``DaySummary`` per day for the Table-2 style report (``format_table``).
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from pam.day import DayWriter, perceived_meta, write_perceived, write_truth
from pam.day.format import FRAME_PATTERN, VIEWS
from pam.day.writer import sha256_text
from pam.perception import RobotOutcome
from pam.sim.annotation import label_counts
from pam.sim.desk import DayResult, DeskSim
from pam.sim.perception import Perception
from pam.sim.routine import Routine, load_routine


@dataclass(frozen=True)
class RenderConfig:
    """Frame rendering: per-view size in pixels and JPEG quality."""

    width: int = 320
    height: int = 240
    quality: int = 90

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ValueError(
                f"width and height must be in 16..4096, got {self.width}x{self.height}"
            )
        if not 1 <= self.quality <= 100:
            raise ValueError(f"quality must be in 1..100, got {self.quality}")


@dataclass(frozen=True)
class DaySummary:
    """One generated day: where it is and its per-class frame counts (Table 2)."""

    day: int
    variant: str
    path: Path
    frames: int
    counts: dict[str, int]
    occurrences: int


class FrameWriter:
    """Renders the scene at each frame tick and writes the three JPEG views.

    Most frames of a desk day show the scene as the frame before did (nine in ten on the
    shipped routines); those are not rendered again: the previous frame's JPEGs are written
    as they are, the same bytes a new render would give (``DeskScene.pose_key``)."""

    def __init__(self, routine: Routine, folder: Path, render: RenderConfig) -> None:
        from PIL import Image  # noqa: F401  (fail early when pillow is missing)

        from pam.sim.scene import DeskScene

        self.scene = DeskScene(routine.objects, render.width, render.height)
        self.folder = folder
        self.quality = render.quality
        self.index = 0
        self._last: tuple[bytes, list[bytes]] | None = None  # pose key, JPEGs in VIEWS order
        self.rendered = 0  # frames actually rendered (the rest repeat the one before)
        for view in VIEWS:
            (folder / "frames" / view).mkdir(parents=True, exist_ok=True)

    def __call__(self, sim: DeskSim) -> None:
        from PIL import Image

        self.scene.update(sim.world)
        key = self.scene.pose_key()
        if self._last is None or self._last[0] != key:
            left, right, pair = self.scene.render_pair()
            jpegs = []
            for image in (pair, left, right):
                buf = io.BytesIO()
                Image.fromarray(image).save(buf, format="JPEG", quality=self.quality)
                jpegs.append(buf.getvalue())
            self._last = (key, jpegs)
            self.rendered += 1
        for view, jpeg in zip(VIEWS, self._last[1], strict=True):
            (self.folder / FRAME_PATTERN.format(view=view, index=self.index)).write_bytes(jpeg)
        self.index += 1

    def close(self) -> None:
        self.scene.close()


def write_logs(
    folder: Path,
    routine: Routine,
    sim: DeskSim,
    result: DayResult,
    seed: int,
    render: RenderConfig | None = None,
    robot: Sequence[RobotOutcome] = (),
) -> dict:
    """Write a finished day's perceived part and its truth into ``folder``; returns meta.json.

    ``robot`` are the robot's own dispatches and outcomes (robot.jsonl) of a closed-loop day.

    ``generate_day`` uses it for days the person lives alone; a closed-loop run (a robot
    acting through ``sim.pick_place``) uses it to save its day in the same format.
    """
    meta = perceived_meta(
        source="sim",
        routine=routine.name,
        day=result.day,
        fps=result.fps,
        frames=result.n_frames,
        catalog=routine.catalog,
        size=(render.width, render.height) if render is not None else None,
        perception=sim.perception.to_json(),
        tick_hz=routine.tick_hz,
    )
    write_perceived(folder, meta, result.events, sim.perceived_states, robot)
    variant = routine.variants[result.plan.variant]
    write_truth(
        folder,
        day=result.day,
        fps=result.fps,
        labels=result.labels,
        occurrences=result.occurrences,
        label_counts=label_counts(result.labels, routine.catalog),
        class_names=routine.catalog.labels,
        actions=result.actions,
        states=sim.states,
        events=result.true_events,
        routine_sha256=sha256_text(json.dumps(routine.raw, sort_keys=True, default=str)),
        seed=seed,
        day_seed=result.plan.seed,
        variant=variant.name,
        variant_description=variant.description,
        routine_change=variant.routine_change,
    )
    return meta


def generate_day(
    routine: Routine,
    day: int,
    seed: int,
    out: Path,
    *,
    render: RenderConfig | None = None,
    perception: Perception | None = None,
    variant: str | None = None,
    on_frame: Callable[[], None] | None = None,
) -> DaySummary:
    """Simulate one day (no robot) and write its folder ``out/day_NN``."""
    sim = DeskSim(routine, variant, seed, day=day, perception=perception)
    writer: FrameWriter | None = None

    def frame(s: DeskSim) -> None:
        if writer is not None:
            writer(s)
        if on_frame is not None:
            on_frame()

    sim.on_frame = frame
    days = DayWriter(out, day)
    with days as tmp:
        try:
            if render is not None:
                writer = FrameWriter(routine, tmp, render)
            result = sim.run()
        finally:
            if writer is not None:
                writer.close()
        write_logs(tmp, routine, sim, result, seed, render)
    return DaySummary(
        day,
        result.plan.variant,
        days.final,
        result.n_frames,
        label_counts(result.labels, routine.catalog),
        len(result.occurrences),
    )


def generate(
    routine: Routine | str | Path,
    days: int,
    seed: int,
    out: str | Path,
    *,
    render: RenderConfig | None = None,
    perception: Perception | None = None,
    variants: list[str] | None = None,
    progress: bool = False,
) -> list[DaySummary]:
    """Generate ``days`` days into ``out`` (day_01, ...); variants default to the routine's ``days``."""
    if days < 1:
        raise ValueError(f"days must be >= 1, got {days}")
    if not isinstance(routine, Routine):
        routine = load_routine(routine)
    for v in variants or ():
        if v not in routine.variants:
            raise KeyError(
                f"no variant {v!r} in routine {routine.name!r}; known: {sorted(routine.variants)}"
            )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = [
        variants[(d - 1) % len(variants)] if variants else routine.day_variant(d)
        for d in range(1, days + 1)
    ]
    bar = None
    if progress:
        from tqdm import tqdm

        estimate = sum(
            round(sum(s.ticks for s in routine.plan(v, f"{seed}/{d}").steps) / routine.tick_hz) + 1
            for d, v in enumerate(names, 1)
        )
        bar = tqdm(total=estimate, unit="frame", desc=routine.name, leave=False)
    summaries = []
    try:
        for d, v in enumerate(names, 1):
            if bar is not None:
                bar.set_postfix_str(f"day {d}/{days} ({v})")
            tick = bar.update if bar is not None else None
            summaries.append(
                generate_day(
                    routine,
                    d,
                    seed,
                    out,
                    render=render,
                    perception=perception,
                    variant=v,
                    on_frame=(lambda b=tick: b(1)) if tick else None,
                )
            )
    finally:
        if bar is not None:
            bar.close()
    return summaries


def format_table(summaries: list[DaySummary], labels: list[str]) -> str:
    """Per-day frame and label counts, as the paper's Table 2 (NO_ACT, then the tasks)."""
    classes = ["NO_ACT", *[x for x in labels if x != "NO_ACT"]]
    head = ["Day", "Variant", "Frames", *classes]
    rows = [
        [str(s.day), s.variant, str(s.frames), *(str(s.counts.get(c, 0)) for c in classes)]
        for s in summaries
    ]
    total = [
        "Total",
        "",
        str(sum(s.frames for s in summaries)),
        *(str(sum(s.counts.get(c, 0) for s in summaries)) for c in classes),
    ]
    table = [head, *rows, total]
    widths = [max(len(r[i]) for r in table) for i in range(len(head))]
    lines = [
        "  ".join(
            cell.rjust(w) if i != 1 else cell.ljust(w)
            for i, (cell, w) in enumerate(zip(r, widths, strict=True))
        )
        for r in table
    ]
    lines.insert(1, "-" * len(lines[0]))
    lines.insert(len(lines) - 1, "-" * len(lines[0]))
    return "\n".join(lines)

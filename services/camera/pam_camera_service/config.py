"""``CameraConfig``: everything one camera process needs, validated on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from pam.bus.session import ZenohConfig

SOURCE_KINDS = ("zenoh", "day", "opencv")


@dataclass(frozen=True)
class Source:
    """Where frames come from: 'zenoh' (robot_sim's raw views), 'day:DIR' (a recorded day
    folder, replayed) or 'opencv:SPEC' (SPEC: a device index, 'L,R' two devices, or a video
    file; one device feeds both views)."""

    kind: str
    arg: str = ""

    @classmethod
    def parse(cls, text: str) -> Source:
        kind, _, arg = text.partition(":")
        if kind not in SOURCE_KINDS:
            raise ValueError(f"source must be zenoh, day:DIR or opencv:INDEX, got {text!r}")
        if kind != "zenoh" and not arg:
            raise ValueError(f"source {kind!r} needs an argument ({kind}:...), got {text!r}")
        if kind == "day" and not Path(arg).is_dir():
            raise ValueError(f"day folder not found: {arg!r}")
        return cls(kind, arg)


@dataclass(frozen=True)
class CameraConfig:
    """Settings of one camera process."""

    source: Source = field(default_factory=lambda: Source("zenoh"))
    # The feed System 2 reads, in frames per simulated second (the paper's setup: 1).
    feed_fps: float = 1.0
    jpeg_quality: int = 85
    # Two views pair when their stamps are within this many seconds of the feed instant.
    pair_tolerance_s: float = 0.25
    # Record each day here (pam.day/v1, frames at feed_fps + events.jsonl); None: no recording.
    record_dir: Path | None = None
    # Keep only the newest N recorded days (0 = keep all): a day is a few MB per hour at 1 fps.
    retention_days: int = 7
    # The task catalogue written into meta.json (a shipped name or a YAML file).
    catalog: str = "scenario_a"
    # Replay speed for day:DIR sources (simulated seconds per wall second; 0 = max).
    speed: float = 1.0
    # Raw frame rate of opencv sources (and the day index they stamp).
    raw_fps: float = 30.0
    day: int = 1
    # Stop after this many feed frames (a step limit for CI); None = until the source ends
    # (day replay) or SIGTERM.
    max_feed_frames: int | None = None
    robot: str = "desk"
    zenoh: ZenohConfig = field(default_factory=ZenohConfig)

    def __post_init__(self) -> None:
        if not 0 < self.feed_fps <= 30:
            raise ValueError(f"feed_fps must be in (0, 30], got {self.feed_fps}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be in 1..100, got {self.jpeg_quality}")
        if not 0 < self.pair_tolerance_s <= 5:
            raise ValueError(f"pair_tolerance_s must be in (0, 5], got {self.pair_tolerance_s}")
        if self.record_dir is not None:
            object.__setattr__(self, "record_dir", Path(self.record_dir))
        if self.retention_days < 0:
            raise ValueError(f"retention_days must be >= 0, got {self.retention_days}")
        if not (math.isfinite(self.speed) and 0 <= self.speed <= 10_000):
            raise ValueError(f"speed must be between 0 (max) and 10000, got {self.speed}")
        if not 0 < self.raw_fps <= 120:
            raise ValueError(f"raw_fps must be in (0, 120], got {self.raw_fps}")
        if self.day < 1:
            raise ValueError(f"day must be >= 1, got {self.day}")
        if self.max_feed_frames is not None and self.max_feed_frames < 1:
            raise ValueError(f"max_feed_frames must be >= 1, got {self.max_feed_frames}")
        if not self.robot or "/" in self.robot or "*" in self.robot:
            raise ValueError(f"robot must be a plain name (no '/' or '*'), got {self.robot!r}")

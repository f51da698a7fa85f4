"""``RobotSimConfig``: everything one robot_sim process needs, validated on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from pam.bus.session import ZenohConfig

ARMS = ("scripted", "physical")


def parse_rate(text: str) -> float:
    """'4' -> 4.0 simulated seconds per wall second; '0' or 'max' -> 0.0 (as fast as possible)."""
    if text.strip().lower() == "max":
        return 0.0
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"rate must be a number or 'max', got {text!r}") from None
    return value


def parse_size(text: str) -> tuple[int, int]:
    """'640x480' -> (640, 480)."""
    w, sep, h = text.lower().partition("x")
    if not sep or not w.isdigit() or not h.isdigit():
        raise ValueError(f"render size must look like WIDTHxHEIGHT (e.g. 320x240), got {text!r}")
    return int(w), int(h)


@dataclass(frozen=True)
class RobotSimConfig:
    """Settings of one robot_sim process."""

    # A shipped routine name ('scenario_a') or a routine YAML file.
    routine: str = "scenario_a"
    # The first day to play (1-based) and how many consecutive days.
    day: int = 1
    days: int = 1
    seed: int = 0
    # A routine variant for every day; None: the routine's own variant of each day.
    variant: str | None = None
    # Simulated seconds per wall second; 0 = as fast as possible (tests, batch runs).
    rate: float = 1.0
    # Per-view render size; None = no renders (the feed then needs another frame source).
    render: tuple[int, int] | None = None
    # Raw views per simulated second. The world changes at the routine's tick rate (10 Hz),
    # so above that frames repeat (same pixels, new stamp); 640x480 renders cost ~40 ms per
    # view on a CPU, so real time at 30 fps needs a GPU renderer.
    render_fps: float = 10.0
    # With renders: also the wrist view (view 'wrist', the FR3's wrist camera; the LeRobot
    # policy's third camera, the dashboard's wrist panel); one more render per frame.
    wrist: bool = True
    jpeg_quality: int = 85
    # Stop after this many ticks in all (a step limit for CI); None = play the days out.
    max_steps: int | None = None
    # Write each played day here (a pam.day/v2 folder without frames: what was perceived,
    # and the truth under truth/ for scoring).
    out: Path | None = None
    # After the last day: keep the process (and its liveliness token) until SIGTERM,
    # so a supervisor does not restart it; False: exit.
    hold: bool = False
    robot: str = "desk"
    zenoh: ZenohConfig = field(default_factory=ZenohConfig)
    # What the bus gets is what a perception module would report: 'realistic' (the
    # evaluation's noise: missed, late and invented events, a tracker's late changes and
    # glitches) or 'perfect'. The truth goes only to the ground-truth folder (``out``).
    perception: str = "realistic"
    # The caption bank the events are worded from (a shipped name or a file), and whether
    # events carry their structured fields (False: text only, as a plain captioner).
    captions: str = "default"
    caption_only: bool = False
    # 'scripted': the DeskSim arm, asked on sim/pick_place (fast). 'physical': the FR3 in
    # MuJoCo with the OSC beside the day, commanded on arm/command (ArmCommand, 20 Hz).
    arm: str = "scripted"
    # Lockstep (``pam.bus.lockstep``): a tick only once every participant (camera,
    # predictor, executor) acked the last one, so a seed gives the same day at any load;
    # ``rate`` then caps the speed. False: the free-running clock (real time).
    lockstep: bool = False
    # Participants to wait for before a day's first tick (a stack started together).
    lockstep_expect: tuple[str, ...] = ()
    # Wall seconds one tick waits for a silent participant before going on without it.
    lockstep_timeout: float = 60.0

    def __post_init__(self) -> None:
        if self.day < 1:
            raise ValueError(f"day must be >= 1, got {self.day}")
        if not 1 <= self.days <= 1000:
            raise ValueError(f"days must be between 1 and 1000, got {self.days}")
        if not (math.isfinite(self.rate) and 0 <= self.rate <= 10_000):
            raise ValueError(f"rate must be between 0 (max) and 10000, got {self.rate}")
        if self.render is not None:
            w, h = self.render
            if not (16 <= w <= 4096 and 16 <= h <= 4096):
                raise ValueError(f"render size must be in 16..4096, got {w}x{h}")
        if not 0 < self.render_fps <= 120:
            raise ValueError(f"render_fps must be in (0, 120], got {self.render_fps}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be in 1..100, got {self.jpeg_quality}")
        if self.max_steps is not None and self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {self.max_steps}")
        if self.out is not None:
            object.__setattr__(self, "out", Path(self.out))
        from pam.sim.perception import PERCEPTION_PRESETS

        if self.perception not in PERCEPTION_PRESETS:
            raise ValueError(
                f"perception must be one of {sorted(PERCEPTION_PRESETS)}, got {self.perception!r}"
            )
        if self.arm not in ARMS:
            raise ValueError(f"arm must be one of {', '.join(ARMS)}, got {self.arm!r}")
        if not (math.isfinite(self.lockstep_timeout) and 0 < self.lockstep_timeout <= 3600):
            raise ValueError(
                f"lockstep_timeout must be in (0, 3600] s, got {self.lockstep_timeout}"
            )
        for name in self.lockstep_expect:
            if not name or "/" in name or "*" in name:
                raise ValueError(f"lockstep participant must be a plain name, got {name!r}")
        if self.lockstep_expect and not self.lockstep:
            raise ValueError("lockstep_expect needs lockstep (--lockstep)")
        if not self.robot or "/" in self.robot or "*" in self.robot:
            raise ValueError(f"robot must be a plain name (no '/' or '*'), got {self.robot!r}")

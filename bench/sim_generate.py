"""Time a 5-day generation of a routine, with and without rendering.

    MUJOCO_GL=egl PYTHONPATH=src .venv/bin/python bench/sim_generate.py [--routine scenario_a]
        [--days 5] [--width 320] [--height 240] [--skip-render]

Prints wall time, frames, frames per second and the simulated-to-wall time ratio.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from pam.sim.generate import RenderConfig, format_table, generate
from pam.sim.routine import load_routine


def _run(routine, days: int, seed: int, render: RenderConfig | None) -> tuple[float, int, list]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summaries = generate(routine, days, seed, Path(tmp), render=render)
        return time.perf_counter() - t0, sum(s.frames for s in summaries), summaries


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--routine", default="scenario_a")
    parser.add_argument("--days", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--skip-render", action="store_true", help="only the --no-render timing")
    args = parser.parse_args()
    routine = load_routine(args.routine)
    modes = [("no render", None)]
    if not args.skip_render:
        modes.append(
            (f"render {args.width}x{args.height} x2 views", RenderConfig(args.width, args.height))
        )
    summaries = []
    for label, render in modes:
        wall, frames, summaries = _run(routine, args.days, args.seed, render)
        print(
            f"{routine.name} {args.days} days, {label}: {wall:.2f} s wall, {frames} frames, "
            f"{frames / wall:.1f} frames/s, {frames / wall:.0f}x real time at 1 fps"
        )
    print(format_table(summaries, routine.catalog.labels))


if __name__ == "__main__":
    main()

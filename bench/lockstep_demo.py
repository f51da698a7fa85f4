"""The live stack's days in lockstep, twice, and once free running: per-day F1 and wall time.

The lockstep runs must print the same F1 row for row (one seed, the same days at any load);
the free-running run is today's clock at ``--rate`` for comparison (its days differ with the
load). Each run is `make demo`'s Part 1 (``pam.demo.stack``) without the dashboard.

    python bench/lockstep_demo.py [--days 3] [--rate 20] [--max-steps N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from pam.demo.stack import DemoConfig, run


def one_run(days: int, lockstep: bool, rate: float, max_steps: int | None) -> tuple[list, float]:
    with tempfile.TemporaryDirectory() as tmp:
        cfg = DemoConfig(out=Path(tmp), days=days, rate=rate, lockstep=lockstep,
                         dashboard=False, max_steps=max_steps)  # fmt: skip
        t0 = time.monotonic()
        rows = run(cfg, echo=lambda s: None)
        return rows, time.monotonic() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=int, default=3)
    ap.add_argument("--rate", type=float, default=20.0, help="the free-running run's rate")
    ap.add_argument("--max-steps", type=int, help="cut each day after N ticks")
    args = ap.parse_args()
    runs = [
        ("lockstep, full speed (1)", True, 0.0),
        ("lockstep, full speed (2)", True, 0.0),
        (f"free running at {args.rate:g}x", False, args.rate),
    ]
    results = []
    for name, lockstep, rate in runs:
        rows, wall = one_run(args.days, lockstep, rate, args.max_steps)
        results.append(rows)
        f1 = "  ".join(f"{r['f1']:.3f}" for r in rows)
        days = "  ".join(f"{r['wall_s']:.0f}" for r in rows)
        print(f"{name:<26} F1 by day {f1}   wall {wall:.0f} s (by day {days} s)", flush=True)
    same = [r["f1"] for r in results[0]] == [r["f1"] for r in results[1]]
    print(f"lockstep runs identical: {same}")


if __name__ == "__main__":
    main()

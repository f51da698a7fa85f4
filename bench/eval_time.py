"""Wall time of the paper's evaluation (issue 5): the full default run and per condition-day.

    python bench/eval_time.py [--routine scenario_a] [--seeds 3] [--days 5]

Runs `pam eval` into a temporary folder and prints its wall time, then the mean prediction
and reflection time per condition-day from the records it wrote.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--routine", default="scenario_a")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--days", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "eval"
        cmd = [sys.executable, "-m", "pam.cli.main", "eval", "--routine", args.routine, "--days", str(args.days),
               "--seeds", str(args.seeds), "--out", str(out), "--quiet", "--no-report"]  # fmt: skip
        t0 = time.monotonic()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        wall = time.monotonic() - t0
        records = [
            json.loads(x) for x in (out / "records.jsonl").read_text().splitlines() if x.strip()
        ]
    by_cond = defaultdict(list)
    for r in records:
        by_cond[r["condition"]].append(r)
    print(f"pam eval --routine {args.routine} --days {args.days} --seeds {args.seeds}: {wall:.1f} s wall, "
          f"{len(records)} condition-days ({wall / len(records):.2f} s each, day generation included)")  # fmt: skip
    print(f"  {'condition':<14} {'predict s/day':>14} {'reflect s/day':>14} {'ticks/s':>9}")
    for cond, rs in by_cond.items():
        pred = statistics.fmean(r["wall_s"] for r in rs)
        refl = statistics.fmean(r.get("reflect_s", 0.0) for r in rs)
        tps = statistics.fmean(r["n_frames"] / r["wall_s"] for r in rs if r["wall_s"] > 0)
        print(f"  {cond:<14} {pred:>14.2f} {refl:>14.2f} {tps:>9.0f}")


if __name__ == "__main__":
    main()

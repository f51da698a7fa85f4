"""Wall time of the paper's evaluation: the full default run of A plus B, on 1 and N cores.

    python bench/eval_time.py [--routines scenario_a,scenario_b] [--seeds 3] [--jobs 1,2]

For each --jobs value, runs the default `pam eval` (6 conditions x --days days x --seeds
seeds, days generated from scratch into a temporary folder) on every routine, prints the
wall time per routine and in all against the target (A plus B in at most 120 s on a
2-core machine), then the mean prediction and reflection time per condition-day. Each
--jobs value's records are checked to be the same as the first's (the result must not
depend on --jobs).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

TARGET_S = 120.0  # A plus B, default evaluation, this 2-core machine
VOLATILE = {"wall_s", "reflect_s"}  # timings: the only fields allowed to differ


def run_eval(routine: str, days: int, seeds: int, jobs: int, out: Path) -> tuple[float, list[dict]]:
    cmd = [sys.executable, "-m", "pam.cli.main", "eval", "--routine", routine, "--days", str(days),
           "--seeds", str(seeds), "--jobs", str(jobs), "--out", str(out), "--quiet", "--no-report"]  # fmt: skip
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    t0 = time.monotonic()
    done = subprocess.run(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env
    )
    if done.returncode != 0:
        sys.exit(f"pam eval --routine {routine} --jobs {jobs} failed:\n{done.stderr[-3000:]}")
    wall = time.monotonic() - t0
    doc = json.loads((out / "metrics.json").read_text())
    return wall, doc["records"]


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--routines", default="scenario_a,scenario_b")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--days", type=int, default=5)
    ap.add_argument("--jobs", default=f"1,{os.cpu_count() or 1}", help="comma-separated")
    args = ap.parse_args()
    routines = [r for r in args.routines.split(",") if r]
    jobs_list = [int(j) for j in args.jobs.split(",") if j]
    first: dict[str, list[dict]] = {}
    print(f"{os.cpu_count()} cores; target: {' plus '.join(routines)} in <= {TARGET_S:.0f} s")
    for jobs in jobs_list:
        total, all_records = 0.0, []
        for routine in routines:
            with tempfile.TemporaryDirectory() as tmp:
                wall, records = run_eval(routine, args.days, args.seeds, jobs, Path(tmp) / "eval")
            total += wall
            all_records += records
            same = ""
            if routine in first:
                strip = [{k: v for k, v in r.items() if k not in VOLATILE} for r in records]
                ref = [{k: v for k, v in r.items() if k not in VOLATILE} for r in first[routine]]
                same = (
                    ", records identical to the first --jobs"
                    if strip == ref
                    else ", RECORDS DIFFER"
                )
            else:
                first[routine] = records
            print(f"--jobs {jobs}: {routine} {wall:.1f} s ({len(records)} condition-days{same})")
        verdict = "meets" if total <= TARGET_S else "misses"
        print(f"--jobs {jobs}: total {total:.1f} s ({verdict} the {TARGET_S:.0f} s target)")
        by_cond = defaultdict(list)
        for r in all_records:
            by_cond[r["condition"]].append(r)
        print(f"  {'condition':<14} {'predict s/day':>14} {'reflect s/day':>14} {'ticks/s':>9}")
        for cond, rs in by_cond.items():
            pred = statistics.fmean(r["wall_s"] for r in rs)
            refl = statistics.fmean(r.get("reflect_s", 0.0) for r in rs)
            tps = statistics.fmean(r["n_frames"] / r["wall_s"] for r in rs if r["wall_s"] > 0)
            print(f"  {cond:<14} {pred:>14.2f} {refl:>14.2f} {tps:>9.0f}")


if __name__ == "__main__":
    main()

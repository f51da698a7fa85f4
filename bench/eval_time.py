"""Wall time of the paper's evaluation: the full default run of A plus B, on 1 and N cores.

    python bench/eval_time.py [--routines scenario_a,scenario_b] [--seeds 3] [--jobs 1,2]

For each --jobs value, runs the default `pam eval` (6 conditions x --days days x --seeds
seeds, days generated from scratch into a temporary folder) on every routine and prints,
per routine and in all: the wall time, the CPU time (user + system of pam eval and its
workers) and what each phase took (generating the days, replaying the chains, the
transfer: wall and CPU seconds, from metrics.json); then the total against the target (A
plus B in at most 120 s of wall time on a 2-core machine) and whether it holds, and the
mean prediction and reflection time per condition-day. Each --jobs value's records are
checked to be the same as the first's (the result must not depend on --jobs).

    python bench/eval_time.py --jobs 2 --records before.json   # on the old code: writes it
    python bench/eval_time.py --jobs 2 --records before.json   # on the new: compares with it

``--records FILE`` checks that a change to the code left every result as it was: the
first time it writes the records (timings aside) there, after that it compares with them.

Wall time depends on what else the machine runs: CPU time says what the run itself cost,
and with N idle cores the wall time is about CPU / N at best.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

TARGET_S = 120.0  # A plus B, default evaluation, this 2-core machine
VOLATILE = {"wall_s", "reflect_s"}  # timings: the only fields allowed to differ


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)  # every finished descendant's
    return usage.ru_utime + usage.ru_stime


def run_eval(
    routine: str, days: int, seeds: int, jobs: int, out: Path
) -> tuple[float, float, dict, list[dict]]:
    """(wall s, CPU s, metrics.json's config, records) of one ``pam eval``."""
    cmd = [sys.executable, "-m", "pam.cli.main", "eval", "--routine", routine, "--days", str(days),
           "--seeds", str(seeds), "--jobs", str(jobs), "--out", str(out), "--quiet", "--no-report"]  # fmt: skip
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    t0, cpu0 = time.monotonic(), _children_cpu()
    done = subprocess.run(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env
    )
    if done.returncode != 0:
        sys.exit(f"pam eval --routine {routine} --jobs {jobs} failed:\n{done.stderr[-3000:]}")
    wall, cpu = time.monotonic() - t0, _children_cpu() - cpu0
    doc = json.loads((out / "metrics.json").read_text())
    return wall, cpu, doc["config"], doc["records"]


def _stripped(records: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in records]


def _phases(config: dict) -> str:
    return ", ".join(
        f"{name} {p['wall_s']:.1f} s wall / {p['cpu_s']:.1f} s CPU ({p['jobs']} jobs)"
        for name, p in config.get("phases", {}).items()
    )


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--routines", default="scenario_a,scenario_b")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--days", type=int, default=5)
    ap.add_argument("--jobs", default=f"1,{os.cpu_count() or 1}", help="comma-separated")
    ap.add_argument("--records", type=Path, help="records to compare with (written if absent)")
    args = ap.parse_args()
    routines = [r for r in args.routines.split(",") if r]
    jobs_list = [int(j) for j in args.jobs.split(",") if j]
    first: dict[str, list[dict]] = {}
    saved = json.loads(args.records.read_text()) if args.records and args.records.exists() else None
    print(f"{os.cpu_count()} cores; target: {' plus '.join(routines)} in <= {TARGET_S:.0f} s")
    for jobs in jobs_list:
        total = total_cpu = 0.0
        all_records: list[dict] = []
        for routine in routines:
            with tempfile.TemporaryDirectory() as tmp:
                wall, cpu, config, records = run_eval(
                    routine, args.days, args.seeds, jobs, Path(tmp) / "eval"
                )
            total += wall
            total_cpu += cpu
            all_records += records
            same = ""
            if routine in first:
                same = (
                    ", records identical to the first --jobs"
                    if _stripped(records) == first[routine]
                    else ", RECORDS DIFFER"
                )
            else:
                first[routine] = _stripped(records)
                if saved is not None:
                    same = (
                        f", records identical to {args.records}"
                        if saved.get(routine) == first[routine]
                        else f", RECORDS DIFFER from {args.records}"
                    )
            print(
                f"--jobs {jobs}: {routine} {wall:.1f} s wall, {cpu:.1f} s CPU "
                f"({len(records)} condition-days{same})"
            )
            print(f"  phases: {_phases(config)}")
        verdict = "meets" if total <= TARGET_S else "MISSES"
        print(
            f"--jobs {jobs}: total {total:.1f} s wall, {total_cpu:.1f} s CPU "
            f"({total_cpu / total:.2f} cores busy); {verdict} the {TARGET_S:.0f} s wall target"
        )
        if args.records and saved is None and jobs == jobs_list[0]:
            args.records.write_text(json.dumps(first))
            print(f"  wrote the records to {args.records}")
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

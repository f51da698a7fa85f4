"""Ask the model less: the same evaluation with and without the gate (``pam eval --gate``).

    python bench/gating.py [--routines scenario_a,scenario_b] [--seeds 3] [--days 5]

For each routine, runs `pam eval` ungated into OUT/<routine>/ungated, then with ``--gate``
into OUT/<routine>/gated on the same days (copied over, so both replay identical days),
with the embedded backend standing in for the model (the gate does not know which model
it wraps). Prints per condition: ticks per day, model calls per day, the call fraction,
mean F1 (over days and seeds) ungated and gated, and the difference; then the target on
each routine: every gated condition at <= 30 % of ticks in model calls, with mean F1
within 0.02 of ungated. The embedded reflector makes no model calls, so a day's
``model_calls`` are the predictor's alone.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONDITIONS = "zero_shot,list,fsm,fsm_frozen"  # the model-backed ones: what the gate wraps
MAX_CALL_FRACTION = 0.30
F1_TOLERANCE = 0.02


def run_eval(routine: str, out: Path, seeds: int, days: int, gate: bool) -> tuple[float, list]:
    cmd = [sys.executable, "-m", "pam.cli.main", "eval", "--routine", routine, "--days", str(days),
           "--seeds", str(seeds), "--conditions", CONDITIONS, "--jobs", "1", "--out", str(out),
           "--quiet", "--no-report", *(["--gate"] if gate else [])]  # fmt: skip
    t0 = time.monotonic()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit(f"pam eval --routine {routine} (gate={gate}) failed:\n{done.stderr[-3000:]}")
    doc = json.loads((out / "metrics.json").read_text())
    return time.monotonic() - t0, [r for r in doc["records"] if r["experiment"] == "main"]


def per_condition(records: list[dict]) -> dict[str, dict[str, float]]:
    """condition -> ticks per day, model calls per day, mean F1 (over days and seeds)."""
    by: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        by[r["condition"]].append(r)
    return {
        c: {
            "ticks": sum(r["n_frames"] for r in rs) / len(rs),
            "calls": sum(r["model_calls"] for r in rs) / len(rs),
            "f1": sum(r["f1"] for r in rs) / len(rs),
        }
        for c, rs in by.items()
    }


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--routines", default="scenario_a,scenario_b")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--days", type=int, default=5)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "bench_gating")
    args = ap.parse_args()
    verdicts: list[tuple[str, bool]] = []
    print(f"seeds {args.seeds}, days {args.days}, embedded backend; conditions {CONDITIONS}")
    for routine in [r for r in args.routines.split(",") if r]:
        base = args.out / routine
        wall_u, plain = run_eval(routine, base / "ungated", args.seeds, args.days, gate=False)
        if (base / "ungated" / "days").is_dir():  # the very same days for the gated run
            shutil.copytree(base / "ungated" / "days", base / "gated" / "days", dirs_exist_ok=True)
        wall_g, gated = run_eval(routine, base / "gated", args.seeds, args.days, gate=True)
        u, g = per_condition(plain), per_condition(gated)
        print(f"\n== {routine} (ungated {wall_u:.0f} s, gated {wall_g:.0f} s)")
        print(
            f"{'condition':<12} {'ticks/day':>9} {'calls/day':>9} {'fraction':>8} "
            f"{'F1 ungated':>10} {'F1 gated':>8} {'delta':>7}"
        )
        for c in sorted(u):
            a, b = u[c], g[c]
            fraction = b["calls"] / b["ticks"]
            delta = b["f1"] - a["f1"]
            print(
                f"{c:<12} {b['ticks']:9.1f} {b['calls']:9.1f} {fraction:8.3f} "
                f"{a['f1']:10.3f} {b['f1']:8.3f} {delta:+7.3f}"
            )
            verdicts.append(
                (
                    f"{routine}: {c} at {fraction:.1%} of ticks (<= {MAX_CALL_FRACTION:.0%}), "
                    f"F1 {delta:+.3f} (within {F1_TOLERANCE})",
                    fraction <= MAX_CALL_FRACTION and abs(delta) <= F1_TOLERANCE,
                )
            )
    print()
    for text, ok in verdicts:
        print(f"[{'ok' if ok else 'MISS'}] {text}")
    return 0 if all(ok for _, ok in verdicts) else 1


if __name__ == "__main__":
    os.environ.setdefault("MUJOCO_GL", "egl")
    raise SystemExit(main())

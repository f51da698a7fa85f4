"""Benchmark of the skill controller at the desk: per-task success and skill duration.

Run: ``PYTHONPATH=src python bench/skill_trials.py [--trials 10] [--seed 0] [--out DIR]``.
For each task of Scenario A and B it runs the seeded trials of :mod:`pam.sim.trials`
(closed loop with the simulated person, the FR3 through the OSC, the embedded skill) and
prints successes / trials, the mean and max skill duration (simulated s) of the successful
trials, the wall time per trial and the held-object verdicts. Prints figures only; nothing
here is asserted by the tests (tests/sim/test_trials.py checks the criteria).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pam.sim.routine import load_routine
from pam.sim.trials import TrialConfig, TrialResult, run_trials, write_report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10, help="seeded trials per task")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--routines", default="scenario_a,scenario_b")
    parser.add_argument("--tasks", default="", help="task ids, e.g. T1,T5 (default: all)")
    parser.add_argument("--out", default=None, help="also write DIR/<routine>/trials.json")
    args = parser.parse_args()
    tasks = tuple(t for t in args.tasks.split(",") if t)
    for name in args.routines.split(","):
        routine = load_routine(name)
        config = TrialConfig(trials=args.trials, seed=args.seed, tasks=tasks)
        wall = time.perf_counter()
        summaries = run_trials(routine, config)
        wall = time.perf_counter() - wall
        print(f"\n{name}: {args.trials} seeded trials per task, seed {args.seed} ({wall:.0f} s)")
        print(
            f"{'task':5} {'success':8} {'mean s':>7} {'max s':>6} {'wall/trial':>10}  held object"
        )
        for s in summaries:
            wins = [r for r in s.results if r.outcome == "success"]
            seeded: list[TrialResult] = [r for r in s.results if r.trial >= 0]
            durations = [r.duration for r in wins]
            mean = f"{np.mean(durations):.1f}" if durations else "-"
            worst = f"{np.max(durations):.1f}" if durations else "-"
            per = np.mean([r.wall_s for r in seeded]) if seeded else 0.0
            held = ", ".join(s.refusals) or "-"
            print(
                f"{s.task:5} {s.successes:>2}/{s.trials:<5} {mean:>7} {worst:>6} {per:>9.1f}s  {held}"
            )
            for f in s.failures:
                print(f"      {f}")
        if args.out:
            write_report(summaries, f"{args.out}/{name}", {"routine": name, "seed": args.seed})


if __name__ == "__main__":
    main()

"""System 2 on any routine, in any wording: the perception-boundary targets, printed.

For each routine (Scenario A, Scenario B, and the held-out routines of tests/data/heldout,
written for testing and never tuned on) it runs the evaluation with the shipped caption
bank and with the held-out one, each also with captions alone (no kind, actor or objects),
under the evaluation's default perception noise, and prints:

- per condition, the mean F1 over days and seeds for each way of perceiving;
- the wording target: with the held-out bank, each memory condition (list, fsm, fsm_frozen)
  within 0.05 of the shipped one;
- the captions-alone target: in the held-out bank's words, FSM within 0.10 of the same days
  with the structured fields;
- the learning target: FSM day-5 F1 above its day-1 F1, on the held-out routine.

    .venv/bin/python bench/generalization.py --seeds 3 --out runs/bench_generalization

Each routine's full report is in OUT/<routine>/report.md (it checks the same targets).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HELDOUT = ROOT / "tests" / "data" / "heldout"
CONDITIONS = "zero_shot,lit,list,fsm,fsm_frozen"
MEMORY_CONDITIONS = ("list", "fsm", "fsm_frozen")  # the wording target is about memories


def _eval(
    routine: str, bank: Path, out: Path, seeds: int, days: int, conditions: str, order: str
) -> dict:
    from pam.cli.main import main

    argv = ["eval", "--routine", routine, "--seeds", str(seeds), "--days", str(days)]
    argv += ["--day-order", order]
    argv += ["--conditions", conditions, "--captions", f"default,{bank}"]
    argv += ["--compare-caption-only", "--out", str(out), "--quiet"]
    with contextlib.redirect_stdout(io.StringIO()):  # its own table; ours is below
        rc = main(argv)
    if rc != 0:
        raise SystemExit(f"pam eval failed ({rc}) for {routine}")
    return json.loads((out / "metrics.json").read_text())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--days", type=int, default=5)
    parser.add_argument("--conditions", default=CONDITIONS)
    parser.add_argument(
        "--day-order", choices=("listed", "rotated"), default="listed", help="see pam eval"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "bench_generalization")
    parser.add_argument(
        "--bank", type=Path, help="another caption bank (default: the held-out one)"
    )
    parser.add_argument(
        "--routines",
        help="comma-separated routines (default: scenario_a, scenario_b and the held-out ones)",
    )
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    from pam.eval.report import (
        CAPTION_ONLY_TOLERANCE,
        WORDING_TOLERANCE,
        _day_f1,
        mean_f1,
    )
    from pam.sim.captions import load_caption_bank

    banks = [args.bank] if args.bank else sorted(HELDOUT.glob("captions_*.yaml"))
    routines = sorted(HELDOUT.glob("routine_*.yaml"))
    if not banks:
        print(f"no held-out bank in {HELDOUT}", file=sys.stderr)
        return 2
    bank = banks[0]
    name = load_caption_bank(str(bank)).name
    wording, text_main, text_bank = (
        f"wording:{name}",
        "caption_only:default",
        f"caption_only:{name}",
    )
    if args.routines:
        cases = [(Path(r).stem.removeprefix("routine_"), r) for r in args.routines.split(",")]
    else:
        cases = [("scenario_a", "scenario_a"), ("scenario_b", "scenario_b")]
        cases += [(r.stem.removeprefix("routine_"), str(r)) for r in routines]
    print(
        f"other bank: {bank} ({name}); seeds {args.seeds}, days {args.days} "
        f"({args.day_order} order)"
    )
    verdicts: list[tuple[str, bool]] = []
    for label, routine in cases:
        t0 = time.perf_counter()
        out = args.out / label if args.day_order == "listed" else args.out / "rotated" / label
        doc = _eval(routine, bank, out, args.seeds, args.days, args.conditions, args.day_order)
        aggs = doc["aggregates"]
        conds = sorted({a["condition"] for a in aggs if a["experiment"] == "main"})
        print(f"\n== {label} ({time.perf_counter() - t0:.0f} s)")
        print(
            f"{'condition':<12} {'shipped':>8} {'other':>9} {'delta':>6}  "
            f"{'text/shipped':>12} {'text/other':>13}"
        )
        for c in conds:
            a, b = mean_f1(aggs, "main", c), mean_f1(aggs, wording, c)
            ta, tb = mean_f1(aggs, text_main, c), mean_f1(aggs, text_bank, c)
            print(f"{c:<12} {a:8.3f} {b:9.3f} {b - a:+6.3f}  {ta:12.3f} {tb:13.3f}")
            if c in MEMORY_CONDITIONS:  # the wording target is about memories
                verdicts.append(
                    (
                        f"{label}: {c} within {WORDING_TOLERANCE} across wordings",
                        abs(b - a) <= WORDING_TOLERANCE,
                    )
                )
        fsm_struct, fsm_text = mean_f1(aggs, wording, "fsm"), mean_f1(aggs, text_bank, "fsm")
        verdicts.append(
            (
                f"{label}: fsm captions alone within {CAPTION_ONLY_TOLERANCE} "
                f"({fsm_text:.3f} vs {fsm_struct:.3f})",
                abs(fsm_text - fsm_struct) <= CAPTION_ONLY_TOLERANCE,
            )
        )
        for exp in ("main", wording, text_bank):
            first, last = _day_f1(aggs, exp, "fsm", 1), _day_f1(aggs, exp, "fsm", args.days)
            print(f"fsm day 1 -> day {args.days} ({exp}): {first:.3f} -> {last:.3f}")
            if label not in ("scenario_a", "scenario_b") and exp == "main":  # a new routine
                verdicts.append((f"{label}: fsm day {args.days} above day 1", last > first))
    print("\ntargets:")
    for text, ok in verdicts:
        print(f"  {'HOLDS' if ok else 'MISSES':6s} {text}")
    held = sum(ok for _, ok in verdicts)
    print(f"{held}/{len(verdicts)} hold")
    return 0


if __name__ == "__main__":
    sys.exit(main())

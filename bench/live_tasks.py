"""The live stack's tasks, end to end: how many the executor accepted and how they ended.

Runs `make demo`'s Part 1 (``pam.demo.stack``, lockstep at full speed, no dashboard) for
``--days`` days of Scenario A with the chosen arm, then reads what the services printed: the executor's end of
every accepted task (``task ID succeeded|failed at t=..s (ACTION): REASON``) and, with the
physical arm, robot_sim's day lines (each reflex that latched, the recoveries and every
contact between the arm and the person). Prints the success rate, the failures by reason,
the contacts and the wall time. Targets (issue 13): >= 95% of accepted tasks succeed, 0
contacts with the person, 0 tasks on held objects.

    python bench/live_tasks.py [--arm physical|scripted] [--days 5] [--seed 0] [--out DIR]
"""

from __future__ import annotations

import argparse
import collections
import re
import tempfile
import time
from pathlib import Path

from pam.demo.stack import DemoConfig, run

TASK = re.compile(r"^task (\w+) (succeeded|failed|cancelled) at t=([\d.]+)s \((.*?)\)(?:: (.*))?$")
CONTACTS = re.compile(r"^robot_sim day (\d+) arm: .*contacts with the person: (.*)$")
LATE = re.compile(r"^robot_sim day (\d+) arm: .*?(\d+) late replies")
REFLEX = re.compile(r"^robot_sim day (\d+) t=([\d.]+)s: (reflex: .*)$")


def reason_class(reason: str) -> str:
    """A failure's reason without its numbers and object (for counting alike ones)."""
    reason = re.sub(r"[-\d.]+", "#", reason)
    return re.sub(r"the (person took or touched) the \w+", r"\1 the object", reason)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arm", choices=("physical", "scripted"), default="physical")
    ap.add_argument("--days", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0, help="the days' seed (make demo's: 0)")
    ap.add_argument("--out", type=Path, help="keep the run here (default: a temporary folder)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        cfg = DemoConfig(
            out=out, days=args.days, arm=args.arm, rate=0.0, dashboard=False, seed=args.seed
        )
        t0 = time.monotonic()
        rows = run(cfg, echo=print)
        wall = time.monotonic() - t0
        logs = out / "logs"
        ends = [m.groups() for line in _lines(logs / "executor.log") if (m := TASK.match(line))]
        day_lines = [line for f in sorted(logs.glob("robot_sim*.log")) for line in _lines(f)]
    ok = sum(1 for e in ends if e[1] == "succeeded")
    failed = collections.Counter(reason_class(e[4] or "") for e in ends if e[1] != "succeeded")
    held = sum(n for r, n in failed.items() if "person took or touched" in r)
    contacts = {int(m[1]): m[2] for line in day_lines if (m := CONTACTS.match(line))}
    reflexes = [m.groups() for line in day_lines if (m := REFLEX.match(line))]
    late = sum(int(m[2]) for line in day_lines if (m := LATE.match(line)))
    print(f"\n{args.arm} arm, {args.days} days of scenario_a (seed {args.seed}) in {wall:.0f} s "
          f"({wall / max(1, args.days):.0f} s a day); mean F1 "
          f"{sum(r['f1'] for r in rows) / max(1, len(rows)):.2f}")  # fmt: skip
    n = len(ends)
    print(f"accepted tasks: {n}; succeeded {ok} ({100 * ok / max(1, n):.0f}%); "
          f"ended because the person took or touched the object: {held}")  # fmt: skip
    if n - held:
        print(f"  of the tasks the person left alone: {ok}/{n - held} "
              f"({100 * ok / (n - held):.0f}%) succeeded")  # fmt: skip
    for reason, count in failed.most_common():
        print(f"  {count:3d} x failed: {reason}")
    for day, t, why in reflexes:
        print(f"  day {day} t={t} s: {why}")
    if args.arm == "physical":
        touched = sum(1 for v in contacts.values() if v != "none")
        print(f"days with a contact between the arm and the person: {touched} of {len(contacts)}")
        print(f"arm periods that went on without the executor's reply: {late} "
              f"(0: the arm never went on without its answer)")  # fmt: skip
        for day, pairs in sorted(contacts.items()):
            if pairs != "none":
                print(f"  day {day}: {pairs}")
    print(f"target >= 95% of accepted tasks succeed: {'met' if ok >= 0.95 * n else 'NOT met'}")


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines() if path.is_file() else []


if __name__ == "__main__":
    main()

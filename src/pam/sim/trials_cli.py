"""``pam sim trials``: seeded pick-and-place trials of a routine's tasks (the paper's Table 1).

pam sim trials --routine scenario_a [--policy skill|lerobot --checkpoint DIR] [--tasks T1,T3]
    --trials 10 --seed 0 [--sequences 3] --out runs/trials
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

from pam.cli.main import EXIT_OK, EXIT_USAGE, CliError
from pam.opengl import HELP as HEADLESS_HELP
from pam.opengl import choose_platform

if TYPE_CHECKING:
    from pam.executor.interface import PolicyFactory
    from pam.memory.catalog import Task
    from pam.sim.arm_scene import ArmDesk
    from pam.sim.trials import PolicyChoice


def register_trials(sub: argparse._SubParsersAction) -> None:
    """Add the ``trials`` subcommand to ``pam sim``."""
    trials = sub.add_parser(
        "trials",
        help="seeded pick-and-place trials of each task with the FR3 at the desk",
        description="Seeded pick-and-place trials of each task with the FR3 at the desk; a "
        f"LeRobot policy sees rendered camera views. {HEADLESS_HELP}",
    )
    trials.add_argument("--routine", required=True, help="a routine YAML file, or scenario_a/b")
    trials.add_argument(
        "--policy", choices=("skill", "lerobot"), default="skill", help="default: skill"
    )
    trials.add_argument("--checkpoint", default=None, help="LeRobot pretrained_model directory")
    trials.add_argument("--device", default="cpu", help="torch device of a LeRobot policy")
    trials.add_argument("--tasks", default="", help="task ids, e.g. T1,T3 (default: all)")
    trials.add_argument("--trials", type=int, default=10, help="seeded trials per task")
    trials.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    trials.add_argument("--no-held", action="store_true", help="skip the held-object trials")
    trials.add_argument(
        "--sequences",
        type=int,
        default=0,
        help="also run N seeded sequences: every task in a random order at one desk",
    )
    trials.add_argument("--out", required=True, help="folder for trials.json")
    trials.add_argument("--quiet", action="store_true", help="no per-trial progress lines")
    trials.set_defaults(func=_trials)


def _trials(args: argparse.Namespace) -> int:
    from pam.sim.cli import _load
    from pam.sim.sequences import run_sequence
    from pam.sim.trials import (
        TrialConfig,
        TrialResult,
        format_table,
        run_trials,
        skill_policy,
        write_report,
    )

    routine = _load(args.routine)
    ids = tuple(t.strip() for t in args.tasks.split(",") if t.strip())
    known = [t.id for t in routine.catalog]
    if unknown := [t for t in ids if t not in known]:
        raise CliError(f"unknown task(s) {unknown} in catalogue {routine.catalog.name!r}: {known}")
    try:
        config = TrialConfig(
            trials=args.trials, seed=args.seed, tasks=ids, held_trial=not args.no_held
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.sequences < 0:
        raise CliError(f"--sequences must be >= 0, got {args.sequences}")
    policy, cameras = skill_policy, False
    if args.policy == "lerobot":
        policy, cameras = _lerobot_policy(args.checkpoint, args.device), True

    def progress(r: TrialResult) -> None:
        if not args.quiet:
            why = "; ".join(r.reasons)
            print(
                f"  {r.task} trial {r.trial}: {r.outcome} {r.duration:.1f} s {why}", file=sys.stderr
            )

    wall = time.perf_counter()
    summaries = run_trials(routine, config, policy, cameras=cameras, progress=progress)
    sequences = [
        run_sequence(routine, args.seed * 1000 + k, config=config, policy=policy)
        for k in range(args.sequences)
    ]
    meta = {
        "routine": routine.name,
        "policy": args.policy,
        "checkpoint": args.checkpoint,
        "seed": args.seed,
        "trials_per_task": args.trials,
        "wall_s": round(time.perf_counter() - wall, 1),
        "sequences": [asdict(r) | {"ok": r.ok} for r in sequences],
    }
    path = write_report(summaries, Path(args.out), meta)
    print(
        f"{routine.name}: {args.policy} policy, {args.trials} trial(s) per task, seed {args.seed}"
    )
    print(format_table(summaries))
    for r in sequences:
        steps = ", ".join(f"{s.task} {s.outcome}" for s in r.steps)
        trouble = "; ".join(
            r.faults
            + r.person_contacts
            + [f"{s.task}: {'; '.join(s.reasons)}" for s in r.steps if s.outcome == "failure"]
        )
        print(f"sequence seed {r.seed}: {'ok' if r.ok else 'FAILED'} [{steps}] {trouble}".rstrip())
    print(f"wrote {path}")
    return EXIT_OK


def _lerobot_policy(checkpoint: str | None, device: str) -> PolicyChoice:
    """The trials' policy choice for a LeRobot checkpoint (exit 2 when unavailable)."""
    if not checkpoint:
        raise CliError("--policy lerobot needs --checkpoint DIR (a pretrained_model directory)")
    choose_platform()  # the policy reads rendered camera views (pam's entry point did this)
    try:
        from pam.executor.lerobot_policy import CheckpointError, LeRobotPolicy
    except ImportError as exc:
        raise CliError(f"the LeRobot adapter is not available: {exc}", EXIT_USAGE) from None
    try:
        loaded = LeRobotPolicy.load(checkpoint, device=device)
    except CheckpointError as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    except ImportError as exc:
        raise CliError(
            f"the LeRobot adapter is not available (install lerobot): {exc}", EXIT_USAGE
        ) from None

    def choose(task: Task, desk: ArmDesk) -> PolicyFactory:
        loaded.workspace = desk.workspace
        return loaded.for_task

    return choose

"""``pam demo``: the main job (the whole stack for five days, then the paper's evaluation)."""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from pam.cli.errors import EXIT_SERVER, EXIT_USAGE, CliError
from pam.opengl import HELP as HEADLESS_HELP


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="the main job: the full stack for five simulated days, then the paper's evaluation",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Part 1 runs every service as its own process (Zenoh peers on loopback through "
        "one router, a SQLite memory service, the executor acting on the simulated desk, the "
        "camera recording each day, the predictor, the reflector and a rerun dashboard) for "
        "--days days of Scenario A: the robot watches, assists, reflects each night and improves. "
        "robot_sim runs in lockstep with the camera, predictor and executor (each tick waits for "
        "them: the same days and F1 on any machine; --free-running for the real-time clock). "
        "Part 2 runs `pam eval` on Scenarios A and B and the A->B / B->A transfer, and writes the "
        "report with the paper's figures. " + HEADLESS_HELP,
        epilog="example: pam demo --out runs/demo\n         pam demo --skip-eval --days 2 --free-running --rate 40",
    )
    p.add_argument(
        "--out", type=Path, default=Path("runs/demo"), help="output folder (default %(default)s)"
    )
    p.add_argument("--days", type=int, default=5, help="days of the live stack (default 5)")
    p.add_argument(
        "--rate",
        type=float,
        help="simulated seconds per wall second, 0 = as fast as the services allow (default: 0 "
        "in lockstep, 20 with --free-running)",
    )
    p.add_argument(
        "--free-running",
        action="store_true",
        help="the free-running clock (robot_sim at --rate whatever the services do; a slow "
        "service skips ticks, so days differ with the load) instead of the default lockstep, "
        "where robot_sim waits at every tick for the camera, predictor and executor and one "
        "seed gives the same days on any machine",
    )
    p.add_argument("--skip-stack", action="store_true", help="only the evaluation")
    p.add_argument("--skip-eval", action="store_true", help="only the live stack")
    p.add_argument(
        "--perception",
        choices=("realistic", "perfect"),
        default="realistic",
        help="what the live stack's perception reports: a realistic module's noisy events and "
        "scene state (default) or the simulator's truth (to attribute a drop to noise)",
    )
    p.add_argument(
        "--arm",
        choices=("scripted", "physical"),
        default="physical",
        help="the live stack's arm: the FR3 in MuJoCo with the OSC and Pinocchio dynamics, "
        "driven by the executor over the bus (ArmCommand/RobotState; default), or robot_sim's "
        "scripted arm, which times a pick-and-place without physics (about twice as fast)",
    )
    p.add_argument(
        "--robots",
        type=int,
        default=1,
        metavar="N",
        help="desks side by side on one bus (default 1): robots demo1..demoN, each with its own "
        "robot_sim, camera, predictor, executor and dashboard under pam/<robot>/..., helping its "
        "own person (users demo1..demoN, one memory each); one router, one memory service (two "
        "replicas on PostgreSQL) and one reflector serve them all",
    )
    p.add_argument(
        "--routine",
        default="scenario_a",
        metavar="NAME[,NAME...]",
        help="the live stack's routine, or one per robot in turn (default %(default)s), e.g. "
        "--robots 2 --routine scenario_a,scenario_b",
    )
    p.add_argument(
        "--db",
        default="auto",
        metavar="auto|sqlite|postgres|URL",
        help="the memory service's database: a SQLite file in --out, a throwaway local "
        "PostgreSQL cluster (needs PostgreSQL's server programs, e.g. Debian's 'postgresql'), "
        "or your server's postgresql:// URL; auto (default): PostgreSQL for several robots "
        "where its programs are found, else SQLite",
    )
    p.add_argument("--eval-seeds", type=int, default=3, help="seeds of the evaluation (default 3)")
    p.add_argument(
        "--vlm-url",
        help="run System 2 (predictor and reflector, live and in the evaluation) on this "
        "OpenAI-compatible server, e.g. http://GPU:8000/v1 (default: the embedded backend)",
    )
    p.add_argument(
        "--vlm-model",
        default="Qwen/Qwen3.5-27B-FP8",
        help="the served model's name (default %(default)s)",
    )
    p.add_argument(
        "--gate",
        action="store_true",
        help="the predictor asks its model only on ticks that bring something new (a new "
        "event, a scene or phase change, a robot outcome) and repeats its decision otherwise",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out: Path = args.out
    if not args.skip_stack:
        from pam.demo.stack import DemoConfig
        from pam.demo.stack import run as run_stack

        rate = args.rate if args.rate is not None else (20.0 if args.free_running else 0.0)
        pace = f"{rate:g}x real time" if rate else "full speed"
        clock = "free-running clock" if args.free_running else "lockstep"
        t0 = time.monotonic()
        try:
            cfg = DemoConfig(
                out=out / "stack",
                days=args.days,
                rate=rate,
                lockstep=not args.free_running,
                perception=args.perception,
                backend="vlm" if args.vlm_url else "embedded",
                vlm_url=args.vlm_url or DemoConfig.vlm_url,
                vlm_model=args.vlm_model,
                gate=args.gate,
                arm=args.arm,
                routine=args.routine,
                robots=args.robots,
                db=args.db,
            )
            from pam.demo.stack import desks
            from pam.sim.routine import load_routine

            for routine in {d.routine for d in desks(cfg)}:
                load_routine(routine)  # an unknown name or a bad file: said now, not mid-day
        except (ValueError, KeyError, FileNotFoundError) as exc:
            why = exc.args[0] if isinstance(exc, KeyError) else exc
            raise CliError(f"demo: {why}", EXIT_USAGE) from None
        out.mkdir(parents=True, exist_ok=True)
        robots = f", {args.robots} robots" if args.robots > 1 else ""
        print(
            f"== Part 1: the live stack, {args.days} days of {args.routine} ({clock}, {pace}{robots})",
            flush=True,
        )
        try:
            run_stack(cfg, echo=lambda s: print(s, flush=True))
        except RuntimeError as exc:
            raise CliError(f"demo: {exc}", EXIT_SERVER) from None
        rrds = sorted((out / "stack").glob("demo*.rrd"))
        shown = ", ".join(str(r) for r in rrds) or "none"
        print(f"   {time.monotonic() - t0:.0f} s; logs in {out / 'stack' / 'logs'}, rerun "
              f"recording {shown} (open with `rerun FILE`)", flush=True)  # fmt: skip
    if not args.skip_eval:
        out.mkdir(parents=True, exist_ok=True)
        print(
            f"\n== Part 2: the paper's evaluation ({args.eval_seeds} seeds, all conditions)",
            flush=True,
        )
        runs = [
            ("scenario_a", None, out / "eval_a"),
            ("scenario_b", "scenario_a", out / "eval_b_and_a2b"),
            ("scenario_a", "scenario_b", out / "eval_b2a"),
        ]
        for routine, source, folder in runs:
            cmd = [
                sys.executable,
                "-m",
                "pam.cli.main",
                "eval",
                "--routine",
                routine,
                "--seeds",
                str(args.eval_seeds),
                "--out",
                str(folder),
                "--quiet",
            ]
            if source:
                cmd += ["--transfer-from", source]
            if args.vlm_url:
                cmd += ["--vlm-url", args.vlm_url, "--vlm-model", args.vlm_model]
            if args.gate:
                cmd += ["--gate"]
            if source and routine == "scenario_a":
                cmd += ["--conditions", "fsm"]  # the main conditions of A already ran above
            t0 = time.monotonic()
            rc = subprocess.call(cmd)
            if rc != 0:
                raise CliError(f"demo: `{' '.join(cmd[2:])}` exited with {rc}", EXIT_SERVER)
            print(
                f"   {routine}{' <- ' + source if source else ''}: {time.monotonic() - t0:.0f} s; report {folder / 'report.md'}",
                flush=True,
            )
    return 0

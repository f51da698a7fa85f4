"""``pam sim``: generate day datasets from a routine, and look at a day.

pam sim generate --routine scenario_a --days 5 --seed 0 --out runs/a [--no-render]
pam sim view runs/a/day_01 [--out sheet.png]
pam sim check ROUTINE_FILE
pam sim trials --routine scenario_a [--tasks T1,T3] --trials 10 --seed 0 --out runs/trials
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pam.cli.main import EXIT_OK, CliError, check_output
from pam.opengl import HELP as HEADLESS_HELP


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("sim", help="the simulated desk: routines and day datasets")
    sub = parser.add_subparsers(dest="sim_command", metavar="SIM_COMMAND", required=True)

    gen = sub.add_parser(
        "generate",
        help="play a routine for N days and write one folder per day",
        description="Play a routine for N days and write one day folder (pam.day/v2) per day, "
        f"with rendered frames unless --no-render. {HEADLESS_HELP}",
    )
    gen.add_argument(
        "--routine",
        required=True,
        help="a routine YAML file, or a shipped one: scenario_a, scenario_b",
    )
    gen.add_argument("--days", type=int, default=5, help="how many days (default 5)")
    gen.add_argument(
        "--seed", type=int, default=0, help="same seed, same days, byte for byte (default 0)"
    )
    gen.add_argument(
        "--out", required=True, help="output folder (day_01, day_02, ... are written in it)"
    )
    gen.add_argument(
        "--variant",
        action="append",
        default=None,
        help="day variant(s) to play instead of the routine's 'days' list (repeatable)",
    )
    gen.add_argument("--no-render", action="store_true", help="skip the frames (fast)")
    gen.add_argument("--width", type=int, default=320, help="width of one camera view in pixels")
    gen.add_argument("--height", type=int, default=240, help="height of one camera view in pixels")
    gen.add_argument("--miss", type=float, default=0.0, help="probability a scene event is missed")
    gen.add_argument(
        "--late", type=float, default=0.0, help="probability a scene event is reported late"
    )
    gen.add_argument(
        "--late-max", type=float, default=3.0, help="largest delay of a late event, seconds"
    )
    gen.add_argument("--spurious", type=float, default=0.0, help="spurious events per minute")
    gen.add_argument(
        "--state-late",
        type=float,
        default=0.0,
        help="probability the tracker sees a change of place, contact or posture late",
    )
    gen.add_argument(
        "--state-late-max", type=float, default=1.5, help="largest such delay, seconds"
    )
    gen.add_argument(
        "--glitches",
        type=float,
        default=0.0,
        help="transient tracker errors per minute (an object at a wrong place, or unseen)",
    )
    gen.add_argument(
        "--captions",
        default="default",
        help="caption bank: a shipped name (default) or a pam.captions/v1 file",
    )
    gen.add_argument(
        "--caption-only",
        action="store_true",
        help="report events as a plain captioner would: text only, no kind, actor or objects",
    )
    gen.add_argument("--quiet", action="store_true", help="no progress bar")
    gen.set_defaults(func=_generate)

    view = sub.add_parser("view", help="write a contact sheet (PNG) of a day folder")
    view.add_argument("day", help="a day folder (day_01)")
    view.add_argument("--out", default=None, help="PNG path (default DAY/contact_sheet.png)")
    view.add_argument(
        "--every", type=int, default=10, help="one thumbnail each N frames (default 10)"
    )
    view.add_argument("--columns", type=int, default=6)
    view.add_argument("--video", default=None, help="also write an MP4 of the day to this path")
    view.set_defaults(func=_view)

    check = sub.add_parser(
        "check", help="validate a routine file (and print its days) or a caption bank"
    )
    check.add_argument("routine", help="a routine file or name, or a pam.captions/v1 file")
    check.set_defaults(func=_check)

    from pam.sim.trials_cli import register_trials

    register_trials(sub)


def _load(name: str):
    from pam.sim.routine import RoutineError, load_routine

    try:
        return load_routine(name)
    except (RoutineError, FileNotFoundError) as exc:
        raise CliError(str(exc)) from None


def _generate(args: argparse.Namespace) -> int:
    from pam.sim.captions import CaptionBankError
    from pam.sim.generate import RenderConfig, format_table, generate
    from pam.sim.perception import Perception, PerceptionNoise

    routine = _load(args.routine)
    check_output(Path(args.out), "--out", folder=True)
    try:
        noise = PerceptionNoise(
            miss=args.miss,
            late=args.late,
            late_max_s=args.late_max,
            spurious_per_min=args.spurious,
            state_late=args.state_late,
            state_late_max_s=args.state_late_max,
            glitch_per_min=args.glitches,
        )
        perception = Perception(noise, args.captions, structured=not args.caption_only)
        render = None if args.no_render else RenderConfig(args.width, args.height)
        summaries = generate(
            routine,
            args.days,
            args.seed,
            args.out,
            render=render,
            perception=perception,
            variants=args.variant,
            progress=not args.quiet and sys.stderr.isatty(),
        )
    except CaptionBankError as exc:
        raise CliError(str(exc)) from None
    except (ValueError, KeyError) as exc:
        raise CliError(str(exc).strip("'\"")) from None
    print(f"{routine.name}: {len(summaries)} day(s), seed {args.seed}, in {args.out}")
    print(format_table(summaries, routine.catalog.labels))
    return EXIT_OK


def _view(args: argparse.Namespace) -> int:
    from pam.day import DayFormatError
    from pam.sim.contact_sheet import contact_sheet, day_video

    try:
        print(contact_sheet(args.day, args.out, every=args.every, columns=args.columns))
        if args.video:
            print(day_video(args.day, args.video))
    except (DayFormatError, ValueError) as exc:
        raise CliError(str(exc)) from None
    return EXIT_OK


def _check(args: argparse.Namespace) -> int:
    if _is_caption_bank(args.routine):
        from pam.sim.captions import CaptionBankError, load_caption_bank

        try:
            bank = load_caption_bank(args.routine)
        except CaptionBankError as exc:
            raise CliError(str(exc)) from None
        n = sum(len(v) for v in bank.templates.values())
        print(
            f"{args.routine}: ok (caption bank {bank.name}, {len(bank.templates)} kinds, {n} templates)"
        )
        return EXIT_OK
    routine = _load(args.routine)
    print(
        f"{routine.source}: ok ({routine.name}, catalogue {routine.catalog.name}, "
        f"{len(routine.steps)} steps, {len(routine.objects)} objects)"
    )
    for name, v in routine.variants.items():
        plan = routine.plan(name, 0)
        seconds = sum(s.ticks for s in plan.steps) / routine.tick_hz
        tag = " (routine change)" if v.routine_change else ""
        print(f"  {name}: ~{seconds:.0f} s{tag}  {v.description}")
    return EXIT_OK


def _is_caption_bank(path: str) -> bool:
    """Whether ``path`` is a file that says it is a caption bank (format pam.captions/v1)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4000)  # the head only: the loader checks the whole file
    except OSError:
        return False
    return b"pam.captions/v1" in head

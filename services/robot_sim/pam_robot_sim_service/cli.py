"""The options of ``pam serve robot_sim``; imported by ``pam.cli.serve_cmd`` (keep it light:
no MuJoCo or OpenCV at import time)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from pam.bus.service import add_zenoh_arguments, stop_on_signals, zenoh_config_from_args
from pam.cli.service import service_main, serving
from pam.opengl import HELP as HEADLESS_HELP
from pam_robot_sim_service.config import ARMS, RobotSimConfig, parse_rate, parse_size


def config_from_args(args: argparse.Namespace) -> RobotSimConfig:
    """The validated config the flags describe (ValueError naming the bad value)."""
    return RobotSimConfig(
        routine=args.routine,
        day=args.day,
        days=args.days,
        seed=args.seed,
        variant=args.variant,
        rate=parse_rate(args.rate),
        render=parse_size(args.render) if args.render else None,
        render_fps=args.render_fps,
        wrist=not args.no_wrist,
        jpeg_quality=args.jpeg_quality,
        max_steps=args.max_steps,
        out=Path(args.out) if args.out else None,
        hold=args.hold,
        robot=args.robot,
        zenoh=zenoh_config_from_args(args),
        perception=args.perception,
        captions=args.captions,
        caption_only=args.caption_only,
        arm=args.arm,
        lockstep=args.lockstep,
        lockstep_expect=tuple(n for n in (args.lockstep_expect or "").split(",") if n),
        lockstep_timeout=args.lockstep_timeout,
    )


def _run(config: RobotSimConfig) -> int:
    from pam_robot_sim_service.service import RobotSimService

    with stop_on_signals() as stop:
        return RobotSimService(config, stop).run()


def register(services: argparse._SubParsersAction) -> None:
    """Add ``robot_sim`` to the ``pam serve`` subparsers."""
    p = services.add_parser(
        "robot_sim",
        help="the simulated desk: scene events, state, renders and the clock on Zenoh",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Play DeskSim days of ROUTINE at RATE times real time and publish them on the "
            "Zenoh bus: scene events, scene state and arm state per tick, left_back, right_back "
            "and wrist renders (with --render), the clock at 10 Hz and DayEnd at the end of each day. "
            "With --lockstep the clock ticks once per simulation tick and the next tick waits "
            "until every lockstep participant (pam/<robot>/lockstep/*: camera, predictor, "
            "executor) acked the last one: the same seed gives the same day at any load. "
            "Answers pick-and-place requests on pam/<robot>/sim/pick_place (--arm scripted) or "
            "simulates the FR3 commanded on pam/<robot>/arm/command (--arm physical). Declares the "
            "liveliness token pam/<robot>/health/robot_sim; stops cleanly on SIGTERM. "
            + HEADLESS_HELP
        ),
        epilog="examples:\n"
        "  pam serve robot_sim --routine scenario_a --day 1 --rate 10 --render 320x240\n"
        "  pam serve robot_sim --rate max --max-steps 600 --zenoh-listen tcp/127.0.0.1:7448\n"
        "  pam serve robot_sim --rate max --lockstep --lockstep-expect camera,predictor,executor",
    )
    p.add_argument("--routine", default="scenario_a", metavar="NAME|FILE", help="routine")
    p.add_argument("--day", type=int, default=1, metavar="N", help="first day (1-based)")
    p.add_argument("--days", type=int, default=1, metavar="K", help="consecutive days to play")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="generation seed")
    p.add_argument("--variant", metavar="V", help="play this variant every day")
    p.add_argument(
        "--rate",
        default="1",
        metavar="R",
        help="simulated seconds per wall second; 0 or 'max' = as fast as possible",
    )
    p.add_argument("--render", metavar="WxH", help="publish renders of this size per view")
    p.add_argument(
        "--perception",
        choices=("realistic", "perfect"),
        default="realistic",
        help="what the bus gets: a realistic perception module's noisy reports (default) "
        "or the simulator's truth without noise",
    )
    p.add_argument(
        "--captions",
        default="default",
        metavar="NAME|FILE",
        help="caption bank the events are worded from (default: the shipped one)",
    )
    p.add_argument(
        "--caption-only",
        action="store_true",
        help="events carry only their caption (no kind, actor or objects)",
    )
    p.add_argument(
        "--render-fps", type=float, default=10.0, metavar="F", help="raw views per sim s"
    )
    p.add_argument(
        "--no-wrist",
        action="store_true",
        help="with --render: only the back views (no wrist view on camera/wrist/raw)",
    )
    p.add_argument("--jpeg-quality", type=int, default=85, metavar="Q", help="1..100")
    p.add_argument("--max-steps", type=int, metavar="N", help="stop after N ticks in all")
    p.add_argument("--out", metavar="DIR", help="write each day's ground truth folder here")
    p.add_argument(
        "--arm",
        choices=ARMS,
        default="scripted",
        help="scripted: DeskSim's arm, asked on sim/pick_place (default, fast); physical: the "
        "FR3 in MuJoCo with the OSC, commanded on arm/command, its RobotState on arm/state",
    )
    p.add_argument("--hold", action="store_true", help="after the last day, stay up until SIGTERM")
    p.add_argument(
        "--lockstep",
        action="store_true",
        help="advance a tick only when every lockstep participant acked the last one "
        "(reproducible days; --rate caps the speed); default: the free-running clock",
    )
    p.add_argument(
        "--lockstep-expect",
        metavar="NAME[,NAME]",
        help="with --lockstep: wait for these participants to join before the first tick",
    )
    p.add_argument(
        "--lockstep-timeout",
        type=float,
        default=60.0,
        metavar="S",
        help="with --lockstep: go on without a participant silent this long on one tick "
        "(logged; default %(default)s)",
    )
    add_zenoh_arguments(p)
    p.set_defaults(
        func=serving(
            "robot_sim",
            config_from_args,
            _run,
            usage_errors=(KeyError, ValueError, FileNotFoundError),  # an unknown routine or variant
        )
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m pam_robot_sim_service ARGS``: the same as ``pam serve robot_sim ARGS``."""
    return service_main("robot_sim", register, argv)

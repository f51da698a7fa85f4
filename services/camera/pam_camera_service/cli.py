"""The options of ``pam serve camera``; imported by ``pam.cli.serve_cmd`` (keep it light)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from pam.bus.service import add_zenoh_arguments, stop_on_signals, zenoh_config_from_args
from pam.cli.service import service_main, serving
from pam.datafile import DataFileError
from pam_camera_service.config import CameraConfig, Source


def _speed(text: str) -> float:
    return 0.0 if text.strip().lower() == "max" else float(text)


def config_from_args(args: argparse.Namespace) -> CameraConfig:
    """The validated config the flags describe (ValueError naming the bad value)."""
    return CameraConfig(
        source=Source.parse(args.source),
        feed_fps=args.feed_fps,
        jpeg_quality=args.jpeg_quality,
        pair_tolerance_s=args.pair_tolerance,
        record_dir=Path(args.record_dir) if args.record_dir else None,
        retention_days=args.retention_days,
        catalog=args.catalog,
        speed=_speed(args.speed),
        raw_fps=args.raw_fps,
        day=args.day,
        max_feed_frames=args.max_feed_frames,
        robot=args.robot,
        zenoh=zenoh_config_from_args(args),
    )


def _run(config: CameraConfig) -> int:
    from pam_camera_service.service import CameraService

    with stop_on_signals() as stop:
        return CameraService(config, stop).run()


def register(services: argparse._SubParsersAction) -> None:
    """Add ``camera`` to the ``pam serve`` subparsers."""
    p = services.add_parser(
        "camera",
        help="the camera service: aligned back views, the 1 fps feed, the day recorder",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Take left_back and right_back frames (from robot_sim over Zenoh, a replayed day "
            "folder or local cameras through OpenCV), pair them by nearest timestamp, publish "
            "the side-by-side JPEG feed (view back_pair) on pam/<robot>/camera/feed and record "
            "each day as a pam.day/v1 folder (frames at the feed rate + events.jsonl). Declares "
            "pam/<robot>/health/camera; stops cleanly on SIGTERM."
        ),
        epilog="examples:\n"
        "  pam serve camera --source zenoh --record-dir runs/recorded --zenoh-connect tcp/127.0.0.1:7447\n"
        "  pam serve camera --source day:runs/a/day_01 --speed 10\n"
        "  pam serve camera --source opencv:0 --record-dir runs/webcam",
    )
    p.add_argument(
        "--source",
        default="zenoh",
        metavar="SRC",
        help="zenoh | day:DIR | opencv:INDEX[,INDEX]|FILE",
    )
    p.add_argument(
        "--feed-fps", type=float, default=1.0, metavar="F", help="feed frames per second"
    )
    p.add_argument("--jpeg-quality", type=int, default=85, metavar="Q", help="1..100")
    p.add_argument(
        "--pair-tolerance", type=float, default=0.25, metavar="S", help="max stamp distance (s)"
    )
    p.add_argument("--record-dir", metavar="DIR", help="record each day here (pam.day/v1)")
    p.add_argument(
        "--retention-days", type=int, default=7, metavar="N", help="keep N days (0 = all)"
    )
    p.add_argument("--catalog", default="scenario_a", metavar="NAME|FILE", help="for meta.json")
    p.add_argument("--speed", default="1", metavar="X", help="day replay speed; 0 or 'max'")
    p.add_argument("--raw-fps", type=float, default=30.0, metavar="F", help="opencv capture rate")
    p.add_argument("--day", type=int, default=1, metavar="N", help="day index opencv frames carry")
    p.add_argument("--max-feed-frames", type=int, metavar="N", help="stop after N feed frames")
    add_zenoh_arguments(p)
    p.set_defaults(
        func=serving(
            "camera",
            config_from_args,
            _run,
            # an unknown catalogue; a catalogue file or replayed day that cannot be read
            usage_errors=(KeyError, DataFileError),
            server_errors=(OSError, RuntimeError, ValueError),
        )
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m pam_camera_service ARGS``: the same as ``pam serve camera ARGS``."""
    return service_main("camera", register, argv)

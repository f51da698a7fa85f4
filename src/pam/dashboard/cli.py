"""``pam dashboard``: the rerun dashboard of a running stack (live or saved as .rrd)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from pam.bus.service import add_zenoh_arguments, stop_on_signals, zenoh_config_from_args
from pam.cli.errors import EXIT_SERVER, EXIT_USAGE, CliError


def _run(args: argparse.Namespace) -> int:
    import rerun as rr

    from pam.dashboard import rrd
    from pam.dashboard.blueprint import blueprint
    from pam.dashboard.dashboard import Dashboard, MemorySource
    from pam.dashboard.video import video_available

    try:
        zcfg = zenoh_config_from_args(args)
    except ValueError as exc:
        raise CliError(f"dashboard: {exc}", EXIT_USAGE) from None
    if not (args.save or args.serve or args.spawn or args.connect):
        raise CliError(
            "dashboard: choose a sink: --save FILE.rrd, --serve, --spawn or --connect URL"
        )
    if bool(args.memory) != bool(args.user):
        raise CliError("dashboard: --memory and --user go together")
    if args.video not in (None, "jpeg") and not video_available():
        raise CliError(
            f"dashboard: --video {args.video} needs PyAV (pip install av), or use --video jpeg"
        )
    routine = None
    if args.routine:
        from pam.sim.routine import RoutineError, load_routine

        try:
            load_routine(args.routine)
        except (RoutineError, OSError, ValueError) as exc:
            raise CliError(f"dashboard: {exc}", EXIT_USAGE) from None
        routine = args.routine
    live = bool(args.serve or args.spawn or args.connect)
    rec = rr.RecordingStream(
        "pam_dashboard", recording_id=args.recording_id, batcher_config=rrd.batcher(live)
    )
    bp = blueprint()
    try:
        if args.save:
            rec.save(args.save, default_blueprint=bp)
        if args.serve:
            url = rec.serve_grpc(grpc_port=args.serve_port, default_blueprint=bp)
            print(f"dashboard serving {url} (open it with: rerun --connect {url})", flush=True)
        if args.spawn:
            rec.spawn(default_blueprint=bp)
        if args.connect:
            rec.connect_grpc(args.connect, default_blueprint=bp)
    except (OSError, RuntimeError) as exc:
        raise CliError(f"dashboard: {exc}", EXIT_SERVER) from None
    memory = MemorySource(args.memory, args.user, args.name, args.token) if args.memory else None
    dash = Dashboard(
        rec, zcfg, args.robot, memory, raw_views=args.raw_views, routine=routine, codec=args.video
    )
    with stop_on_signals() as stop:
        status = dash.run(stop, args.max_seconds)
    rec.flush()
    rec.disconnect()
    if args.save and not args.no_optimize:
        why = rrd.optimize(Path(args.save))
        print(f"dashboard: {args.save} {'left as recorded: ' + why if why else 'optimized'}", flush=True)  # fmt: skip
    return status


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "dashboard",
        help="the rerun dashboard: camera, memory graph, decisions, tasks, the arm",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Subscribe to the feed, scene events and state, decisions, the arm state and the "
            "day ends on the Zenoh bus, follow a memory on the memory service, and log them to "
            "rerun on one timeline, run (the days end to end): saved as .rrd (compacted when the "
            "run ends), served over gRPC for a viewer, or in a spawned native viewer. A day that "
            "ends with robot_sim's day folder (truth/ in it) is scored. Runs until "
            "SIGTERM/Ctrl-C or --max-seconds."
        ),
        epilog="examples:\n"
        "  pam dashboard --save day1.rrd --zenoh-connect tcp/127.0.0.1:7447 \\\n"
        "      --memory 127.0.0.1:50051 --user alice\n"
        "  pam dashboard --serve --zenoh-connect tcp/127.0.0.1:7447   # then: rerun --connect URL\n"
        "  pam dashboard --spawn --zenoh-connect tcp/127.0.0.1:7447",
    )
    p.add_argument("--save", metavar="FILE.rrd", help="write the recording to this file")
    p.add_argument("--serve", action="store_true", help="serve it over gRPC for rerun viewers")
    p.add_argument(
        "--serve-port", type=int, default=None, metavar="P", help="gRPC port for --serve"
    )
    p.add_argument("--spawn", action="store_true", help="start a native rerun viewer")
    p.add_argument("--connect", metavar="URL", help="send to a running viewer (rerun+http://...)")
    p.add_argument("--recording-id", default=None, help="join a recording other loggers write to")
    p.add_argument("--memory", metavar="HOST:PORT", help="memory service to follow")
    p.add_argument("--user", help="whose memory")
    p.add_argument("--name", default="fsm", help="which memory (default %(default)s)")
    p.add_argument("--token", default=None, help="memory service token (reads need none)")
    p.add_argument("--raw-views", action="store_true", help="also log the raw views (heavy)")
    p.add_argument(
        "--routine",
        metavar="NAME|FILE",
        help="the routine on the desk: objects drawn as their shapes and colours, tasks named",
    )
    p.add_argument(
        "--video",
        choices=("av1", "h264", "jpeg"),
        default=None,
        help="camera views as AV1 (default when PyAV is installed) or H.264 streams, or JPEGs",
    )
    p.add_argument(
        "--no-optimize",
        action="store_true",
        help="leave the --save file as recorded (default: compact it with rerun rrd optimize)",
    )
    p.add_argument("--max-seconds", type=float, metavar="S", help="stop after S wall seconds")
    add_zenoh_arguments(p)
    p.set_defaults(func=_run)

"""The options of ``pam serve reflector`` (imported by ``pam.cli.serve_cmd``; keep it light)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from pam.bus.service import add_zenoh_arguments, stop_on_signals, zenoh_config_from_args
from pam.cli.service import service_main, serving
from pam_reflector_service.config import ReflectorServiceConfig


def config_from_args(args: argparse.Namespace) -> list[ReflectorServiceConfig]:
    """The validated configs the flags describe, one per robot served (ValueError naming the
    bad value)."""
    served = [parse_serve(s, args.memory_user, args.routine) for s in args.serve or ()]
    robots = [robot for robot, _, _ in served]
    if dup := sorted({r for r in robots if robots.count(r) > 1}):
        raise ValueError(f"--serve names robot {dup[0]!r} twice")
    served = served or [(args.robot, args.memory_user, args.routine)]
    return [_config(args, robot, user, routine) for robot, user, routine in served]


def parse_serve(text: str, user: str, routine: str) -> tuple[str, str, str]:
    """``ROBOT[:USER[:ROUTINE]]`` (the missing parts from --memory-user and --routine)."""
    parts = text.split(":", 2)
    if not parts[0] or any(not p for p in parts[1:]):
        raise ValueError(f"--serve wants ROBOT[:USER[:ROUTINE]], got {text!r}")
    parts += [user, routine][len(parts) - 1 :]
    return parts[0], parts[1], parts[2]


def _config(
    args: argparse.Namespace, robot: str, user: str, routine: str
) -> ReflectorServiceConfig:
    return ReflectorServiceConfig(
        memory_addr=args.memory_addr,
        memory_tls_ca=args.memory_tls_ca,
        routine=routine,
        robot=robot,
        memory_user=user,
        memory_name=args.memory_name,
        kind=args.kind,
        backend=args.backend,
        vlm_url=args.vlm_url,
        vlm_model=args.vlm_model,
        vlm_api_key=args.vlm_api_key,
        memory_token=args.memory_token,
        max_days=args.max_days,
        zenoh=zenoh_config_from_args(args),
        days_from=args.days_from,
        join_wait_s=args.join_wait,
    )


def _run(configs: list[ReflectorServiceConfig]) -> int:
    from pam_reflector_service.service import serve_robots

    with stop_on_signals() as stop:
        return serve_robots(configs, stop)


def register(services: argparse._SubParsersAction) -> None:
    p = services.add_parser(
        "reflector",
        help="rewrites the memory at the end of each day",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Wait for a finished day (the camera's recording, pam/<robot>/camera/day_recorded, "
            "joined with robot_sim's pam/<robot>/day/end; or day/end alone with --days-from "
            "robot_sim); reflect on what was "
            "perceived that day (with the day's "
            "dispatched decisions and the person's feedback) and write the new memory version "
            "through the memory service, author 'reflector'."
        ),
        epilog="examples:\n  pam serve reflector --memory-addr 127.0.0.1:50051 --kind fsm\n"
        "  pam serve reflector --memory-addr 127.0.0.1:50051 --serve desk1:alice:scenario_a "
        "--serve desk2:bob:scenario_b",
    )
    p.add_argument("--memory-addr", required=True, metavar="HOST:PORT", help="memory service")
    p.add_argument(
        "--memory-token", help="bearer token for writes, if the memory service needs one"
    )
    p.add_argument(
        "--routine",
        default="scenario_a",
        metavar="NAME|FILE",
        help="routine whose catalogue rules use",
    )
    p.add_argument(
        "--memory-tls-ca",
        type=Path,
        metavar="PEM",
        help="speak TLS to the memory service, trusting this CA (the service's --tls-cert chain)",
    )
    p.add_argument("--memory-user", default="demo")
    p.add_argument("--memory-name", default="fsm")
    p.add_argument(
        "--kind", choices=("fsm", "list"), default="fsm", help="kind to build when there is none"
    )
    p.add_argument("--backend", choices=("embedded", "vlm"), default="embedded")
    p.add_argument("--vlm-url", default="http://127.0.0.1:8000/v1")
    p.add_argument("--vlm-model", default="Qwen/Qwen3.5-27B-FP8")
    p.add_argument("--vlm-api-key", default="")
    p.add_argument("--max-days", type=int, metavar="N", help="stop after reflecting N days (tests)")
    p.add_argument(
        "--days-from",
        choices=("camera", "robot_sim"),
        default="camera",
        help="which finished days to reflect on: the camera's recordings (default) or "
        "robot_sim's day folders (no frames: embedded backend only)",
    )
    p.add_argument(
        "--join-wait",
        type=float,
        default=30.0,
        metavar="S",
        help="with --days-from camera: how long to wait for a day's other end-of-day message "
        "(robot_sim's day/end or the camera's recording) before reflecting without it "
        "(default %(default)s)",
    )
    p.add_argument(
        "--serve",
        action="append",
        metavar="ROBOT[:USER[:ROUTINE]]",
        help="reflect for this robot into this person's memory (repeat for each robot: one "
        "reflector serves several; USER and ROUTINE default to --memory-user and --routine). "
        "Without it: --robot alone",
    )
    add_zenoh_arguments(p)
    p.set_defaults(
        func=serving(
            "reflector",
            config_from_args,
            _run,
            usage_errors=(KeyError, FileNotFoundError),  # an unknown routine, a missing file
        )
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m pam_reflector_service ARGS``: the same as ``pam serve reflector ARGS``."""
    return service_main("reflector", register, argv)

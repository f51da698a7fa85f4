"""The options of ``pam serve executor``; imported by ``pam.cli.serve_cmd`` (keep it light:
MuJoCo, gRPC and torch load only when the service runs)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from pam.bus.service import add_zenoh_arguments, zenoh_config_from_args
from pam.cli.service import service_main, serving
from pam_executor_service.config import ARMS, DEFAULT_ADDR, POLICIES, ExecutorServiceConfig


def config_from_args(args: argparse.Namespace) -> ExecutorServiceConfig:
    """The validated config the flags describe (ValueError naming the bad value)."""
    return ExecutorServiceConfig(
        addr=args.addr,
        scenario=args.scenario,
        policy=args.policy,
        checkpoint=Path(args.checkpoint) if args.checkpoint else None,
        device=args.device,
        seed=args.seed,
        max_task_time=args.max_task_time,
        max_workers=args.max_workers,
        grace_s=args.grace,
        world=args.world,
        robot=args.robot,
        zenoh=zenoh_config_from_args(args),
        arm=args.arm,
        record_demos=Path(args.record_demos) if args.record_demos else None,
        record_size=_size(args.record_size),
    )


def _size(text: str) -> tuple[int, int]:
    """'128x96' -> (128, 96)."""
    w, sep, h = text.lower().partition("x")
    if not sep or not w.isdigit() or not h.isdigit():
        raise ValueError(f"record size must look like WIDTHxHEIGHT (e.g. 128x96), got {text!r}")
    return int(w), int(h)


def _run(config: ExecutorServiceConfig) -> int:
    from pam_executor_service.server import run

    return run(config)


def register(services: argparse._SubParsersAction) -> None:
    """Add ``executor`` to the ``pam serve`` subparsers."""
    p = services.add_parser(
        "executor",
        help="the executor service: System 1 task dispatch over gRPC",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Serve pam.v1.ExecutorService (with grpc.health.v1 health checking and server "
            "reflection) on ADDR. Tasks of the scenario's catalogue run on the simulated FR3 "
            "at a standalone tabletop (physics in this process), with the embedded skill "
            "controller or a LeRobot checkpoint, or on robot_sim's desk over Zenoh (--world "
            "robot_sim): its scripted arm, or with --arm bus its physical FR3, driven by "
            "ArmCommand at 20 Hz from RobotState and the scene state (and the camera frames, "
            "for a LeRobot policy: robot_sim --render WxH). With --record-demos DIR the "
            "skill's successful tasks on the bus become a LeRobotDataset to train on. "
            "Prints 'executor service listening on HOST:PORT' once it accepts calls."
        ),
        epilog="examples:\n"
        f"  pam serve executor --addr {DEFAULT_ADDR}\n"
        "  pam serve executor --policy lerobot --checkpoint outputs/pretrained_model\n"
        "  pam serve executor --world robot_sim --zenoh-connect tcp/127.0.0.1:7447\n"
        "  pam serve executor --world robot_sim --arm bus --zenoh-connect tcp/127.0.0.1:7447\n"
        "  pam serve executor --world robot_sim --arm bus --record-demos demos/live "
        "--record-size 128x96\n"
        "  pam serve executor --world robot_sim --arm bus --policy lerobot --checkpoint "
        "outputs/pretrained_model",
    )
    p.add_argument("--addr", default=DEFAULT_ADDR, metavar="HOST:PORT", help="where to listen")
    p.add_argument(
        "--world",
        default="tabletop",
        choices=("tabletop", "robot_sim"),
        help="tabletop: the standalone FR3 scene in this process; robot_sim: the simulated desk over Zenoh",
    )
    p.add_argument(
        "--arm",
        default="scripted",
        choices=ARMS,
        help="with --world robot_sim: scripted = robot_sim's scripted arm does the task "
        "(sim/pick_place); bus = the policy drives robot_sim's physical FR3 (robot_sim --arm "
        "physical) with ArmCommand at 20 Hz, reading RobotState and the scene state (and, "
        "for --policy lerobot, the camera frames: robot_sim --render WxH)",
    )
    p.add_argument("--scenario", default="scenario_a", help="catalogue and tabletop objects")
    p.add_argument("--policy", default="skill", choices=POLICIES, help="which policy")
    p.add_argument("--checkpoint", metavar="DIR", help="LeRobot pretrained_model directory")
    p.add_argument("--device", default="cpu", help="torch device of a LeRobot policy")
    p.add_argument("--seed", type=int, default=None, help="jitter the objects' start poses")
    p.add_argument(
        "--record-demos",
        metavar="DIR",
        help="with --arm bus and the skill: record each successful task into a new "
        "LeRobotDataset at DIR (must not exist; needs robot_sim --render WxH), finalised on "
        "SIGTERM",
    )
    p.add_argument(
        "--record-size",
        default="128x96",
        metavar="WxH",
        help="image size of the recorded views (the frames are resized to it)",
    )
    p.add_argument("--max-task-time", type=float, default=40.0, metavar="S", help="per task")
    p.add_argument("--max-workers", type=int, default=16, metavar="N", help="worker threads")
    p.add_argument(
        "--grace", type=float, default=2.0, metavar="S", help="seconds in-flight calls get on stop"
    )
    add_zenoh_arguments(p)
    p.set_defaults(
        func=serving(
            "executor",
            config_from_args,
            _run,
            server_errors=(OSError, RuntimeError, ValueError),  # CheckpointError is a ValueError
        )
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m pam_executor_service ARGS``: the same as ``pam serve executor ARGS``."""
    return service_main("executor", register, argv)

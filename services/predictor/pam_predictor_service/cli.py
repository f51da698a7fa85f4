"""The options of ``pam serve predictor`` (imported by ``pam.cli.serve_cmd``; keep it light)."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from pam.bus.service import add_zenoh_arguments, stop_on_signals, zenoh_config_from_args
from pam.cli.service import service_main, serving
from pam_predictor_service.config import PredictorServiceConfig


def config_from_args(args: argparse.Namespace) -> PredictorServiceConfig:
    """The validated config the flags describe (ValueError naming the bad value)."""
    return PredictorServiceConfig(
        routine=args.routine,
        robot=args.robot,
        memory_addr=args.memory_addr,
        memory_tls_ca=args.memory_tls_ca,
        memory_user=args.memory_user,
        memory_name=args.memory_name,
        executor_addr=args.executor_addr,
        backend=args.backend,
        vlm_url=args.vlm_url,
        vlm_model=args.vlm_model,
        vlm_api_key=args.vlm_api_key,
        vlm_deadline_s=args.vlm_deadline,
        unhealthy_after=args.unhealthy_after,
        max_ticks=args.max_ticks,
        gate=args.gate,
        start_lead_s=args.start_lead,
        tick_delay_s=args.tick_delay,
        zenoh=zenoh_config_from_args(args),
    )


def _run(config: PredictorServiceConfig) -> int:
    from pam_predictor_service.service import PredictorService

    with stop_on_signals() as stop:
        return PredictorService(config, stop).run()


def register(services: argparse._SubParsersAction) -> None:
    p = services.add_parser(
        "predictor",
        help="System 2: 1 Hz decisions from the feed, scene events and the memory",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Tick once per simulated second of the shared clock; read the memory once and follow "
            "the memory service's watch stream; decide with the embedded or vlm backend; apply the "
            "hard safety rules; dispatch to the executor; publish every decision on "
            "pam/<robot>/predictor/decision. Withdraws its liveliness token while the backend fails."
        ),
        epilog="examples:\n"
        "  pam serve predictor --memory-addr 127.0.0.1:50051 --executor-addr 127.0.0.1:50061\n"
        "  pam serve predictor --backend vlm --vlm-url http://gpu:8000/v1 --memory-addr mem:50051",
    )
    p.add_argument(
        "--routine",
        default="scenario_a",
        metavar="NAME|FILE",
        help="routine whose catalogue to use",
    )
    p.add_argument("--memory-addr", metavar="HOST:PORT", help="memory service (absent: zero-shot)")
    p.add_argument(
        "--memory-tls-ca",
        type=Path,
        metavar="PEM",
        help="speak TLS to the memory service, trusting this CA (the service's --tls-cert chain)",
    )
    p.add_argument("--memory-user", default="demo", help="whose memory (default %(default)s)")
    p.add_argument("--memory-name", default="fsm", help="which memory (default %(default)s)")
    p.add_argument(
        "--executor-addr", metavar="HOST:PORT", help="executor service (absent: never dispatch)"
    )
    p.add_argument("--backend", choices=("embedded", "vlm"), default="embedded")
    p.add_argument("--vlm-url", default="http://127.0.0.1:8000/v1")
    p.add_argument("--vlm-model", default="Qwen/Qwen3.5-27B-FP8")
    p.add_argument("--vlm-api-key", default="")
    p.add_argument(
        "--vlm-deadline",
        type=float,
        default=10.0,
        metavar="S",
        help="give up a VLM call after S seconds, however the server answers (default %(default)s)",
    )
    p.add_argument(
        "--unhealthy-after",
        type=int,
        default=5,
        metavar="N",
        help="errors in a row before reporting unhealthy",
    )
    p.add_argument(
        "--gate",
        action="store_true",
        help="ask the backend only on ticks that bring something new (pam.predictor.gate)",
    )
    p.add_argument(
        "--start-lead",
        type=float,
        default=0.0,
        metavar="S",
        help="seconds the robot needs from dispatch to holding the object; a task the memory's "
        "evidence says the person does themselves sooner is not started (default 0: start "
        "every task)",
    )
    p.add_argument("--max-ticks", type=int, metavar="N", help="stop after N ticks (tests)")
    # Test-only (hidden): a slow backend stand-in for the lockstep tests.
    p.add_argument("--tick-delay", type=float, default=0.0, help=argparse.SUPPRESS)
    add_zenoh_arguments(p)
    p.set_defaults(
        func=serving(
            "predictor",
            config_from_args,
            _run,
            usage_errors=(KeyError, FileNotFoundError),  # an unknown routine, a missing file
        )
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m pam_predictor_service ARGS``: the same as ``pam serve predictor ARGS``."""
    return service_main("predictor", register, argv)

"""``pam serve NAME``: run one service in the foreground until SIGTERM or SIGINT.

Each service registers its options here and is imported only when it runs, so ``pam``
works (and ``pam serve --help`` lists every service) without the service packages
installed. Add a service by writing a ``_<name>(services)`` function and listing it in
``SERVICES``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import textwrap
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from pam.cli.errors import EXIT_SERVER, EXIT_USAGE, CliError

_RAW = argparse.RawDescriptionHelpFormatter


def _import(module: str, package_dir: str) -> ModuleType:
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise CliError(
            f"{module} is not installed ({exc}); install it with: "
            f".venv/bin/pip install -e {package_dir}",
            EXIT_SERVER,
        ) from None


def _serve_memory(args: argparse.Namespace) -> int:
    config_mod = _import("pam_memory_service.config", "services/memory")
    try:
        config = config_mod.MemoryServiceConfig(
            db=Path(args.db),
            addr=args.addr,
            token=args.token or None,
            tls_cert=Path(args.tls_cert) if args.tls_cert else None,
            tls_key=Path(args.tls_key) if args.tls_key else None,
            max_message_bytes=args.max_message_bytes,
            max_workers=args.max_workers,
            grace_s=args.grace,
        )
    except ValueError as exc:
        raise CliError(f"serve memory: {exc}", EXIT_USAGE) from None
    server_mod = _import("pam_memory_service.server", "services/memory")
    try:
        return server_mod.run(config)
    except (OSError, RuntimeError) as exc:
        raise CliError(f"serve memory: {exc}", EXIT_SERVER) from None


def _memory(services: argparse._SubParsersAction) -> None:
    p = services.add_parser(
        "memory",
        help="the memory service: versioned memories on SQLite over gRPC",
        formatter_class=_RAW,
        description=textwrap.fill(
            "Serve pam.v1.MemoryService (with grpc.health.v1 health checking and server "
            "reflection) on ADDR, storing every version in the SQLite file DB. Writes are durable "
            "when acknowledged. Stops cleanly on SIGTERM or Ctrl-C. Prints "
            "'memory service listening on HOST:PORT' once it accepts calls."
        ),
        epilog="examples:\n"
        "  pam serve memory --db memory.db --addr 127.0.0.1:50051\n"
        "  PAM_MEMORY_TOKEN=s3cret pam serve memory --db memory.db --addr 0.0.0.0:50051 \\\n"
        "      --tls-cert server.pem --tls-key server.key",
    )
    p.add_argument("--db", required=True, metavar="PATH", help="SQLite file (created if absent)")
    p.add_argument(
        "--addr",
        default="127.0.0.1:50051",
        metavar="HOST:PORT",
        help="where to listen (default %(default)s; port 0 picks a free one)",
    )
    p.add_argument(
        "--token",
        default=os.environ.get("PAM_MEMORY_TOKEN"),
        metavar="T",
        help="require 'authorization: Bearer T' for writes (default: $PAM_MEMORY_TOKEN; reads stay open)",
    )
    p.add_argument("--tls-cert", metavar="C", help="TLS certificate chain, PEM (needs --tls-key)")
    p.add_argument("--tls-key", metavar="K", help="TLS private key, PEM (needs --tls-cert)")
    p.add_argument(
        "--max-message-bytes",
        type=int,
        default=4 * 1024 * 1024,
        metavar="N",
        help="largest message",
    )
    p.add_argument("--max-workers", type=int, default=32, metavar="N", help="worker threads")
    p.add_argument(
        "--grace", type=float, default=2.0, metavar="S", help="seconds in-flight calls get on stop"
    )
    p.set_defaults(func=_serve_memory)


def _service_package(
    name: str, package: str, package_dir: str, summary: str
) -> Callable[[argparse._SubParsersAction], None]:
    """Register a service whose options live in its own package (``<package>.cli.register``).

    When the package is not installed, ``pam serve NAME`` still appears and says how to
    install it.
    """

    def add(services: argparse._SubParsersAction) -> None:
        try:
            cli = importlib.import_module(f"{package}.cli")
        except ModuleNotFoundError as exc:
            if exc.name != package:
                raise
            p = services.add_parser(name, help=f"{summary} (not installed)")
            p.add_argument("args", nargs=argparse.REMAINDER)

            def missing(args: argparse.Namespace) -> int:
                _import(f"{package}.cli", package_dir)
                return EXIT_SERVER

            p.set_defaults(func=missing)
            return
        cli.register(services)

    return add


# The services `pam serve NAME` knows, in the order --help lists them.
SERVICES: dict[str, Callable[[argparse._SubParsersAction], None]] = {
    "memory": _memory,
    "executor": _service_package(
        "executor", "pam_executor_service", "services/executor", "the executor service"
    ),
    "robot_sim": _service_package(
        "robot_sim", "pam_robot_sim_service", "services/robot_sim", "the simulated desk"
    ),
    "camera": _service_package(
        "camera", "pam_camera_service", "services/camera", "the camera service"
    ),
    "predictor": _service_package(
        "predictor", "pam_predictor_service", "services/predictor", "System 2, the task predictor"
    ),
    "reflector": _service_package(
        "reflector", "pam_reflector_service", "services/reflector", "the end-of-day reflector"
    ),
}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "serve",
        help="run a service in the foreground",
        formatter_class=_RAW,
        description="Run one PAM service in the foreground until SIGTERM or Ctrl-C.",
        epilog="example:\n  pam serve memory --db memory.db --addr 127.0.0.1:50051",
    )
    services = p.add_subparsers(dest="service", metavar="NAME", required=True, title="services")
    for add in SERVICES.values():
        add(services)

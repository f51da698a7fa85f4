"""The options of ``pam serve memory``; imported by ``pam.cli.serve_cmd`` (keep it light:
gRPC and SQLite load only when the service runs)."""

from __future__ import annotations

import argparse
import os
import textwrap
from pathlib import Path

from pam.cli.service import service_main, serving
from pam.memory.pg_store import is_postgres_url
from pam.memory.store import StoreError
from pam_memory_service.config import MemoryServiceConfig


def config_from_args(args: argparse.Namespace) -> MemoryServiceConfig:
    """The validated config the flags describe (ValueError naming the bad value)."""
    return MemoryServiceConfig(
        db=args.db if is_postgres_url(args.db) else Path(args.db),
        addr=args.addr,
        token=args.token or None,
        tls_cert=Path(args.tls_cert) if args.tls_cert else None,
        tls_key=Path(args.tls_key) if args.tls_key else None,
        max_message_bytes=args.max_message_bytes,
        max_workers=args.max_workers,
        grace_s=args.grace,
    )


def _run(config: MemoryServiceConfig) -> int:
    from pam_memory_service.server import run

    return run(config)


def register(services: argparse._SubParsersAction) -> None:
    """Add ``memory`` to the ``pam serve`` subparsers."""
    p = services.add_parser(
        "memory",
        help="the memory service: versioned memories on SQLite or PostgreSQL over gRPC",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Serve pam.v1.MemoryService (with grpc.health.v1 health checking and server "
            "reflection) on ADDR, storing every version in DB: a SQLite file, or a PostgreSQL "
            "database that several replicas may share. Writes are durable "
            "when acknowledged. Stops cleanly on SIGTERM or Ctrl-C. Prints "
            "'memory service listening on HOST:PORT' once it accepts calls."
        ),
        epilog="examples:\n"
        "  pam serve memory --db memory.db --addr 127.0.0.1:50051\n"
        "  pam serve memory --db postgresql://pam@db.lab:5432/pam --addr 0.0.0.0:50051 ...\n"
        "  PAM_MEMORY_TOKEN=s3cret pam serve memory --db memory.db --addr 0.0.0.0:50051 \\\n"
        "      --tls-cert server.pem --tls-key server.key",
    )
    p.add_argument(
        "--db",
        required=True,
        metavar="PATH|URL",
        help="SQLite file (created if absent), or postgresql://USER@HOST:PORT/DB"
        " (an existing database; its schema is created or migrated at start)",
    )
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
    p.set_defaults(
        func=serving(
            "memory", config_from_args, _run, server_errors=(OSError, RuntimeError, StoreError)
        )
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m pam_memory_service ARGS``: the same as ``pam serve memory ARGS``."""
    return service_main("memory", register, argv)

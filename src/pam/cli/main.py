"""``pam``: one console command with a subcommand per area.

Each area's module exposes ``register(subparsers)``, which adds its parser and sets
``func`` (called with the parsed arguments, returns an exit status). Heavy imports
(MuJoCo, torch) happen inside those functions, so ``pam --help`` stays fast.

Exit status: 0 success, 1 server or connection error, 2 usage or validation error.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Areas, in the order --help lists them.
AREAS = (
    "pam.cli.memory_cmd",
    "pam.cli.feedback_cmd",
    "pam.cli.serve_cmd",
    "pam.sim.cli",
    "pam.cli.system2_cmd",
    "pam.eval.cli",
    "pam.demo.cli",
    "pam.dashboard.cli",
)

EXIT_OK, EXIT_SERVER, EXIT_USAGE = 0, 1, 2


class CliError(Exception):
    """An error to report in one line on stderr, with an exit status."""

    def __init__(self, message: str, status: int = EXIT_USAGE) -> None:
        super().__init__(message)
        self.status = status


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pam",
        description="Procedural Assistance Memory: memory service and tools, the simulated desk, "
        "System 2 (predictor, reflector), System 1 (executor) and the evaluation.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in AREAS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f"pam: error: {exc}", file=sys.stderr)
        return exc.status
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    # Through the imported module, so the CliError the areas raise is this module's class.
    sys.exit(importlib.import_module("pam.cli.main").main())

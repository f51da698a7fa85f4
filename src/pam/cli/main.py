"""``pam``: one console command with a subcommand per area.

Each area's module exposes ``register(subparsers)``, which adds its parser and sets
``func`` (called with the parsed arguments, returns an exit status). Heavy imports
(MuJoCo, torch) happen inside those functions, so ``pam --help`` stays fast.

Exit status: 0 success, 1 server or connection error, 2 usage or validation error.
An error is one line on stderr, ``pam: error: ...``; a command run with ``--json`` writes it
as one JSON object instead, ``{"error": "...", "exit": 2}``, still on stderr (stdout holds
results only). A bad input file is refused before anything is written.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from pam.cli.errors import (  # re-exported: older callers import them from here
    EXIT_OK,
    EXIT_SERVER,
    EXIT_USAGE,
    CliError,
    check_output,
    one_line,
    report_error,
)
from pam.datafile import DataFileError
from pam.opengl import choose_platform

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
    choose_platform()  # before anything imports MuJoCo
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown and not getattr(args, "any_arguments", False):  # what parse_args does
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    as_json = bool(getattr(args, "json", False))
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        return report_error(str(exc), exc.status, as_json=as_json)
    except DataFileError as exc:  # a loader's error no command caught: still bad input
        return report_error(str(exc), EXIT_USAGE, as_json=as_json)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `pam ... | head`: the reader left; stop quietly, as cat does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


__all__ = [
    "EXIT_OK",
    "EXIT_SERVER",
    "EXIT_USAGE",
    "CliError",
    "build_parser",
    "check_output",
    "main",
    "one_line",
    "report_error",
]

if __name__ == "__main__":
    sys.exit(main())

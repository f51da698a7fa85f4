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
import json
import os
import sys
from pathlib import Path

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

EXIT_OK, EXIT_SERVER, EXIT_USAGE = 0, 1, 2


class CliError(Exception):
    """An error to report in one line on stderr, with an exit status."""

    def __init__(self, message: str, status: int = EXIT_USAGE) -> None:
        super().__init__(message)
        self.status = status


def check_output(path: Path, flag: str, *, folder: bool) -> Path:
    """``path``, once it is clear it can be written as a folder (or a file): checked before
    a command writes anything, so a bad ``--out`` fails with nothing done."""
    if path.exists() and path.is_dir() != folder:
        raise CliError(f"{flag} {path}: {'not a folder' if folder else 'is a folder, not a file'}")
    parent = path if path.is_dir() else path.parent  # where the first write happens
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise CliError(f"{flag} {path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK):
        raise CliError(f"{flag} {path}: {parent} is not writable")
    return path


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


def one_line(message: str) -> str:
    """A multi-line message (a file's list of problems) joined into one line."""
    first, *rest = [line.strip() for line in str(message).splitlines() if line.strip()] or [""]
    return " ".join([first, "; ".join(rest)]).strip()


def report_error(message: str, status: int, *, as_json: bool = False) -> int:
    """Print an error the way every command does (one line on stderr); return ``status``."""
    text = one_line(message)
    if as_json:
        print(json.dumps({"error": text, "exit": status}, ensure_ascii=False), file=sys.stderr)
    else:
        print(f"pam: error: {text}", file=sys.stderr)
    return status


def main(argv: list[str] | None = None) -> int:
    choose_platform()  # before anything imports MuJoCo
    parser = build_parser()
    args = parser.parse_args(argv)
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


if __name__ == "__main__":
    # Through the imported module, so the CliError the areas raise is this module's class.
    sys.exit(importlib.import_module("pam.cli.main").main())

"""How every ``pam`` command fails: the exit statuses, ``CliError`` and its one-line report.

Exit status: 0 success, 1 server or connection error, 2 usage or validation error. An error
is one line on stderr, ``pam: error: ...``; with ``as_json`` it is one JSON object instead,
``{"error": "...", "exit": 2}``, still on stderr (stdout holds results only).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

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

"""``pam memory``: the parser. The commands themselves are in ``pam.cli.memory_commands``.

Readable output by default, ``--json`` for scripts. Exit status: 0 success, 2 usage or
validation errors (a bad file, an invalid memory, a malformed key), 1 server or
connection errors (not found, version conflict, unreachable, unauthorized).
"""

from __future__ import annotations

import argparse
import os
import textwrap
from collections.abc import Callable
from typing import Any

from pam.cli import memory_commands as c
from pam.memory.store import AUTHORS

_RAW = argparse.RawDescriptionHelpFormatter
DEFAULT_ADDR = "127.0.0.1:50051"


_EPILOG = """\
examples:
  pam memory validate examples/memories/fsm_day1.yaml
  pam memory put alice fsm examples/memories/fsm_day1.yaml --reason "day 1"
  pam memory put alice fsm examples/memories/fsm_day5.yaml --expect-version 1 --author reflector
  pam memory get alice fsm --version 1 --format json
  pam memory list
  pam memory history alice fsm
  pam memory diff alice fsm 1 2
  pam memory rollback alice fsm 1 --reason "day 5 rules misfired"
  pam memory watch alice fsm            # Ctrl-C to stop
  pam memory --json list                # JSON for scripts

The service address comes from --addr or $PAM_MEMORY_ADDR (default 127.0.0.1:50051); the
write token from --token or $PAM_MEMORY_TOKEN. With --json, an error is one JSON object on
stderr, {"error": "...", "exit": N}; stdout holds results only."""


def _connection_options(p: argparse.ArgumentParser, *, defaults: bool) -> None:
    """The options every remote command takes, before or after the command name."""

    def d(value: Any) -> Any:
        return value if defaults else argparse.SUPPRESS

    p.add_argument(
        "--addr",
        default=d(os.environ.get("PAM_MEMORY_ADDR", DEFAULT_ADDR)),
        metavar="HOST:PORT",
        help="memory service address (default: $PAM_MEMORY_ADDR or 127.0.0.1:50051)",
    )
    p.add_argument(
        "--token",
        default=d(os.environ.get("PAM_MEMORY_TOKEN")),
        metavar="T",
        help="bearer token for writes (default: $PAM_MEMORY_TOKEN)",
    )
    p.add_argument("--tls-ca", default=d(None), metavar="PEM", help="use TLS, trusting this CA")
    p.add_argument("--timeout", type=float, default=d(10.0), metavar="S", help="seconds per call")
    p.add_argument(
        "--json",
        action="store_true",
        default=d(False),
        help="print JSON for scripts (an error too: one object on stderr)",
    )


def _who(p: argparse.ArgumentParser, default_reason: str = "") -> None:
    p.add_argument(
        "--author", choices=AUTHORS, default="person", help="who writes (default person)"
    )
    p.add_argument("--reason", default=default_reason, help="why, kept with the version")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "memory",
        help="read and write memories on a memory service; validate files",
        formatter_class=_RAW,
        epilog=_EPILOG,
        description=textwrap.fill(
            "Talk to a running memory service (pam serve memory), or validate a memory "
            "file offline. Exit status: 0 ok, 1 server or connection error, 2 usage or validation error."
        ),
    )
    _connection_options(p, defaults=True)
    cmds = p.add_subparsers(dest="memory_command", metavar="COMMAND", required=True)
    common = argparse.ArgumentParser(add_help=False)
    _connection_options(common, defaults=False)

    def add(
        name: str, help_: str, example: str, func: Callable, *, remote: bool = True
    ) -> argparse.ArgumentParser:
        sp = cmds.add_parser(
            name,
            help=help_,
            description=textwrap.fill(help_[0].upper() + help_[1:] + "."),
            epilog=f"example:\n  {example}",
            formatter_class=_RAW,
            parents=[common] if remote else [],
        )
        sp.set_defaults(func=c.remote(func) if remote else func)
        return sp

    def user_name(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("user", metavar="USER", help="whose memory (e.g. alice)")
        sp.add_argument("name", metavar="NAME", help="which memory (e.g. fsm)")

    sp = add(
        "put",
        "store a memory file (JSON or YAML by extension): creates the memory if absent, "
        "else writes a new version",
        "pam memory put alice fsm day1.yaml --reason 'day 1'",
        c.put,
    )
    user_name(sp)
    sp.add_argument("file", metavar="FILE", help="memory file: .json, .yaml or .yml")
    sp.add_argument(
        "--expect-version",
        type=int,
        metavar="N",
        help="write only if N is still the latest version (else exit 1, nothing written)",
    )
    _who(sp)

    sp = add(
        "get",
        "print a memory (the latest version, or --version N)",
        "pam memory get alice fsm --version 2 --format json > v2.json",
        c.get,
    )
    user_name(sp)
    sp.add_argument("--version", type=int, metavar="N", help="which version (default: the latest)")
    sp.add_argument(
        "--format", choices=("yaml", "json"), default="yaml", help="output format (default yaml)"
    )

    sp = add(
        "list", "list memories with their latest version", "pam memory list alice", c.list_memories
    )
    sp.add_argument("user", metavar="USER", nargs="?", help="only this user's memories")

    sp = add(
        "history",
        "list every version of a memory, oldest first",
        "pam memory history alice fsm",
        c.history,
    )
    user_name(sp)

    sp = add(
        "diff",
        "show what changed from version A to version B (states, rules, cues)",
        "pam memory diff alice fsm 1 3",
        c.diff,
    )
    user_name(sp)
    sp.add_argument("a", metavar="A", type=int, help="old version")
    sp.add_argument("b", metavar="B", type=int, help="new version")

    sp = add(
        "rollback",
        "write the content of an earlier version as a new version",
        "pam memory rollback alice fsm 1 --reason 'undo day 5'",
        c.rollback,
    )
    user_name(sp)
    sp.add_argument(
        "version", metavar="VERSION", type=int, help="the version whose content to restore"
    )
    _who(sp)

    sp = add(
        "watch",
        "print the latest version, then each new one as it is written, until Ctrl-C or deletion",
        "pam memory watch alice fsm",
        c.watch,
    )
    user_name(sp)
    sp.add_argument(
        "--after",
        type=int,
        default=0,
        metavar="N",
        help="start with the versions after N (default: the latest version)",
    )

    sp = add(
        "delete", "delete a memory and all its versions", "pam memory delete alice fsm", c.delete
    )
    user_name(sp)

    sp = add(
        "validate",
        "check a memory file offline; print its errors and warnings with their paths",
        "pam memory validate examples/memories/fsm_day1.yaml",
        c.validate_file,
        remote=False,
    )
    sp.add_argument("file", metavar="FILE", help="memory file: .json, .yaml or .yml")
    sp.add_argument(
        "--json",
        action="store_true",
        default=argparse.SUPPRESS,
        help="print JSON (an error too: one object on stderr)",
    )

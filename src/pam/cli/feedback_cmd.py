"""``pam feedback``: tell the reflector about a day, or list what was said.

The entries are kept by the memory service with the day they are about; the reflection of
day N reads day N's entries (``pam serve reflector``). Exit status as ``pam memory``: 0
success, 2 usage or validation errors (no text, a day < 1, text over 4 KiB), 1 server or
connection errors (unreachable, unauthorized).
"""

from __future__ import annotations

import argparse
import textwrap

from pam.cli import memory_commands as c
from pam.cli.errors import EXIT_OK, EXIT_USAGE, CliError
from pam.cli.memory_cmd import _connection_options
from pam.memory.store import AUTHORS, MemoryStore

_EPILOG = """\
examples:
  pam feedback --addr 127.0.0.1:50051 alice fsm --day 2 "Please don't bring me the milk."
  pam feedback --addr 127.0.0.1:50051 alice fsm --list
  pam feedback --addr 127.0.0.1:50051 alice fsm --list --day 2 --json

The reflection of day N reads the entries of day N, whichever backend runs it:
  embedded  a sentence that asks the robot not to do something (don't, do not, never, stop,
            no longer, no need, not, leave ... alone) and names a catalogue object removes
            every rule that moves that object; other sentences are reported as unused
  vlm       the text goes into the reflection prompt as the person's feedback
Adding needs the write token (--token or $PAM_MEMORY_TOKEN) when the service has one;
feedback may be given before the memory exists."""


_HELP = "add the person's feedback on a day for the next reflection, or list it"


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``pam feedback``'s own arguments (``register`` hands them over)."""
    p = argparse.ArgumentParser(
        prog="pam feedback",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=_EPILOG,
        description=textwrap.fill(
            "Add feedback on day N of a memory (author person by default), or list the "
            "feedback kept with it (--list, optionally of one --day), on a running memory "
            "service. Exit status: 0 ok, 1 server or connection error, 2 usage or "
            "validation error."
        ),
    )
    _connection_options(p, defaults=True)
    p.add_argument("user", metavar="USER", help="whose memory (e.g. alice)")
    p.add_argument("name", metavar="NAME", help="which memory (e.g. fsm)")
    p.add_argument("text", metavar="TEXT", nargs="?", help="what the person said (to add)")
    p.add_argument("--day", type=int, metavar="N", help="the 1-based day it is about")
    p.add_argument("--list", action="store_true", help="list the entries instead of adding")
    p.add_argument(
        "--author", choices=AUTHORS, default="person", help="who said it (default person)"
    )
    return p


def register(subparsers: argparse._SubParsersAction) -> None:
    # argparse binds an optional positional (TEXT) as soon as USER and NAME are seen, so
    # 'USER NAME --day N TEXT' would fail; the words go through untouched (no option
    # prefix here) to build_parser, which reads options and positionals intermixed.
    p = subparsers.add_parser("feedback", help=_HELP, add_help=False, prefix_chars="\0")
    p.add_argument("argv", nargs="*", help=argparse.SUPPRESS)
    p.set_defaults(func=_parse_and_run)


def _parse_and_run(outer: argparse.Namespace) -> int:
    return _run(build_parser().parse_intermixed_args(outer.argv))


def _run(args: argparse.Namespace) -> int:
    if args.list and args.text is not None:
        raise CliError("feedback: give TEXT to add, or --list, not both", EXIT_USAGE)
    if not args.list:
        if args.text is None:
            raise CliError("feedback: TEXT is required (or --list to list)", EXIT_USAGE)
        if args.day is None:
            raise CliError("feedback: --day N is required to add feedback", EXIT_USAGE)
    return c.remote(_list if args.list else _add)(args)


def _add(store: MemoryStore, args: argparse.Namespace) -> int:
    entry = store.add_feedback(c._key(args), args.day, args.text, author=args.author)
    c._emit(
        args,
        entry.to_dict(),
        f"added feedback {entry.id} on {entry.key} day {entry.day} (by {entry.author})",
    )
    return EXIT_OK


def _list(store: MemoryStore, args: argparse.Namespace) -> int:
    key = c._key(args)
    entries = store.list_feedback(key, args.day)
    rows = [
        (
            str(e.id),
            str(e.day),
            e.author,
            e.created_at.strftime("%Y-%m-%d %H:%M:%SZ"),
            " ".join(e.text.split()),  # one line per entry; --json keeps the text as written
        )
        for e in entries
    ]
    where = f"{key}" + (f" day {args.day}" if args.day is not None else "")
    text = (
        c._table(("ID", "DAY", "AUTHOR", "WRITTEN", "TEXT"), rows)
        if rows
        else f"(no feedback on {where})"
    )
    c._emit(args, [e.to_dict() for e in entries], text)
    return EXIT_OK

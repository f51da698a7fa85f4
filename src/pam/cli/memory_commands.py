"""The ``pam memory`` commands: each takes the parsed arguments (and a store, for the remote
ones) and returns an exit status; ``remote`` opens the store and maps errors to statuses.
The parser is in ``pam.cli.memory_cmd``.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

from pam.cli.errors import EXIT_OK, EXIT_SERVER, EXIT_USAGE, CliError
from pam.memory import codec
from pam.memory.store import (
    AlreadyExists,
    InvalidRequest,
    MemoryDeleted,
    MemoryKey,
    MemoryStore,
    StoreError,
    VersionInfo,
)
from pam.memory.validate import MemoryValidationError, validate

_RAW = argparse.RawDescriptionHelpFormatter


def _emit(args: argparse.Namespace, data: Any, text: str) -> None:
    print(json.dumps(data, ensure_ascii=False) if args.json else text, flush=True)


def _when(info: VersionInfo) -> str:
    return info.created_at.strftime("%Y-%m-%d %H:%M:%SZ")


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    widths = [max(len(str(r[i])) for r in (header, *rows)) for i in range(len(header))]
    lines = [
        "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
        for r in (header, *rows)
    ]
    return "\n".join(lines)


def _key(args: argparse.Namespace) -> MemoryKey:
    try:
        return MemoryKey(args.user, args.name)
    except InvalidRequest as exc:
        raise CliError(exc.message, EXIT_USAGE) from None


def _version_json(key: MemoryKey, info: VersionInfo, **extra: Any) -> dict[str, Any]:
    return {"user": key.user, "name": key.name, **info.to_dict(), **extra}


# --- commands that talk to the service ----------------------------------------------------


def put(store: MemoryStore, args: argparse.Namespace) -> int:
    key = _key(args)
    try:
        memory = codec.load(args.file)
    except (MemoryValidationError, codec.MemoryFormatError) as exc:
        raise CliError(str(exc), EXIT_USAGE) from None  # main prints it on one line
    who = {"author": args.author, "reason": args.reason}
    if args.expect_version is not None:
        mv, action = (
            store.update(key, memory, expected_version=args.expect_version, **who),
            "updated",
        )
    else:
        try:
            mv, action = store.create(key, memory, **who), "created"
        except AlreadyExists:
            latest = store.get(key).version
            mv, action = store.update(key, memory, expected_version=latest, **who), "updated"
    _emit(args, _version_json(key, mv.info, action=action), f"{action} {key} version {mv.version}")
    return EXIT_OK


def get(store: MemoryStore, args: argparse.Namespace) -> int:
    key = _key(args)
    mv = store.get(key, args.version)
    if args.json:
        _emit(args, _version_json(key, mv.info, memory=codec.to_dict(mv.memory)), "")
    else:
        sys.stdout.write(codec.dumps(mv.memory, args.format))
    return EXIT_OK


def list_memories(store: MemoryStore, args: argparse.Namespace) -> int:
    items = store.list(args.user)
    data = [
        {"user": s.key.user, "name": s.key.name, "kind": s.kind, "latest": s.latest.to_dict()}
        for s in items
    ]
    rows = [
        (
            s.key.user,
            s.key.name,
            s.kind,
            str(s.latest.version),
            s.latest.author,
            _when(s.latest),
            s.latest.reason,
        )
        for s in items
    ]
    header = ("USER", "NAME", "KIND", "VERSION", "AUTHOR", "WRITTEN", "REASON")
    _emit(args, data, _table(header, rows) if rows else "(no memories)")
    return EXIT_OK


def history(store: MemoryStore, args: argparse.Namespace) -> int:
    infos = store.history(_key(args))
    rows = [(str(i.version), i.author, _when(i), i.reason) for i in infos]
    _emit(
        args, [i.to_dict() for i in infos], _table(("VERSION", "AUTHOR", "WRITTEN", "REASON"), rows)
    )
    return EXIT_OK


def diff(store: MemoryStore, args: argparse.Namespace) -> int:
    key = _key(args)
    d = store.diff(key, args.a, args.b)
    _emit(args, d.to_dict(), d.format(f"{key}: version {args.a} -> {args.b}"))
    return EXIT_OK


def rollback(store: MemoryStore, args: argparse.Namespace) -> int:
    key = _key(args)
    mv = store.rollback(key, args.version, author=args.author, reason=args.reason)
    text = f"rolled back {key} to the content of version {args.version}, as version {mv.version}"
    _emit(args, _version_json(key, mv.info, rolled_back_to=args.version), text)
    return EXIT_OK


def watch(store: MemoryStore, args: argparse.Namespace) -> int:
    """Print every version until the memory is deleted or Ctrl-C. Ctrl-C sets a stop event
    that ends the stream cleanly (a KeyboardInterrupt raised inside gRPC's blocking wait
    was once lost there, and the watch never ended)."""
    key = _key(args)
    stop = threading.Event()
    on_main = threading.current_thread() is threading.main_thread()  # else no handler
    previous = signal.signal(signal.SIGINT, lambda *_: stop.set()) if on_main else None
    try:
        for event in store.watch(key, after_version=args.after, stop=stop):
            if isinstance(event, MemoryDeleted):
                _emit(
                    args,
                    {"user": key.user, "name": key.name, "deleted": True},
                    f"{key} was deleted",
                )
                break
            i = event.info
            data = _version_json(key, i, memory=codec.to_dict(event.memory))
            _emit(
                args,
                data,
                f"{key} version {i.version} by {i.author} at {_when(i)}: {i.reason or '-'}",
            )
    finally:
        if on_main:
            signal.signal(signal.SIGINT, previous)
    return EXIT_OK


def delete(store: MemoryStore, args: argparse.Namespace) -> int:
    key = _key(args)
    n = store.delete(key)
    _emit(
        args,
        {"user": key.user, "name": key.name, "versions_deleted": n},
        f"deleted {key} ({n} versions)",
    )
    return EXIT_OK


def remote(
    handler: Callable[[MemoryStore, argparse.Namespace], int],
) -> Callable[[argparse.Namespace], int]:
    """Run ``handler`` against the service named by the options; map errors to exit codes."""

    def run(args: argparse.Namespace) -> int:
        from pam.memory.client import RemoteMemoryStore  # grpc only when a command needs it

        try:
            store = RemoteMemoryStore(
                args.addr, token=args.token, tls_ca=args.tls_ca, timeout=args.timeout
            )
        except OSError as exc:
            raise CliError(f"--tls-ca {args.tls_ca}: {exc.strerror or exc}", EXIT_USAGE) from None
        try:
            return handler(store, args)
        except InvalidRequest as exc:  # includes InvalidMemory
            raise CliError(exc.message, EXIT_USAGE) from None
        except StoreError as exc:
            raise CliError(exc.message, EXIT_SERVER) from None
        finally:
            store.close()

    return run


# --- offline -----------------------------------------------------------------------------


def validate_file(args: argparse.Namespace) -> int:
    try:
        data = codec.read_data(args.file)
    except codec.MemoryFormatError as exc:
        raise CliError(str(exc)) from None
    rep = validate(data)
    issues = [("error", i) for i in rep.errors] + [("warning", i) for i in rep.warnings]
    if args.json:
        _emit(
            args,
            {
                "file": args.file,
                "ok": rep.ok,
                "kind": rep.kind,
                "errors": [{"path": i.path, "message": i.message} for i in rep.errors],
                "warnings": [{"path": i.path, "message": i.message} for i in rep.warnings],
            },
            "",
        )
    else:
        if rep.ok:
            m = codec.from_dict(data)
            shape = f"{len(m.states)} states, " if m.kind == "fsm" else ""
            head = f"{args.file}: ok ({m.kind} memory: {shape}{m.n_rules} rules)"
        else:
            head = f"{args.file}: invalid {rep.kind or ''} memory".replace("  ", " ")
        counts = f", {len(rep.errors)} error(s), {len(rep.warnings)} warning(s)" if issues else ""
        print(head + counts)
        for level, issue in issues:
            print(f"  {level}: {issue}")
    if not rep.ok:
        raise CliError(f"{args.file}: invalid memory ({len(rep.errors)} error(s))", EXIT_USAGE)
    return EXIT_OK

"""Day folders over the bus: the camera serves its recordings, the reflector fetches them.

Hosts that share no disk still reflect on the camera's recording: the camera answers the
Zenoh query ``pam/<robot>/camera/recording/<day_NN>/**`` with one reply per file of that
finished day folder, each under its own key (``.../day_03/frames/left_back/000001.jpg``),
after a manifest (``.../day_03/.manifest.json``: every file's path, size and SHA-256).
``fetch_day`` writes what arrived into ``<dest>/.day_NN.partial``, checks it against the
manifest and renames it to ``<dest>/day_NN``, so a half-fetched day is never read.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import threading
import time
from pathlib import Path

import zenoh

from pam.bus.keys import CAMERA_RECORDING

MANIFEST = ".manifest.json"
DAY_DIR = re.compile(r"day_\d{2,}")
# What a file's relative path may hold to be a key expression of its own: plain chunks.
_CHUNK = re.compile(r"[A-Za-z0-9_.\-]+")


class TransferError(RuntimeError):
    """A day folder could not be served or fetched (the message says which and why)."""


def recording_key(robot: str, day_dir: str = "") -> str:
    """``pam/<robot>/camera/recording[/<day_dir>]``."""
    base = CAMERA_RECORDING.key(robot)
    return f"{base}/{day_dir}" if day_dir else base


def _files(folder: Path) -> list[tuple[str, Path]]:
    """(relative key path, file) of every file below ``folder``, sorted."""
    out = []
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        rel = path.relative_to(folder).parts
        if not all(_CHUNK.fullmatch(part) and part not in (".", "..") for part in rel):
            raise TransferError(f"{path}: its name cannot travel as a key expression")
        out.append(("/".join(rel), path))
    return out


class RecordingServer:
    """Answers recording queries from the finished ``day_NN`` folders under ``root``."""

    def __init__(self, session: zenoh.Session, robot: str, root: Path) -> None:
        self.robot, self.root = robot, Path(root)
        self._prefix = recording_key(robot) + "/"
        self._queryable = session.declare_queryable(recording_key(robot) + "/**", self._on_query)

    def _on_query(self, query: zenoh.Query) -> None:
        """Answer in a thread of its own: a day is megabytes, and Zenoh's callback thread
        also delivers the frames."""
        threading.Thread(target=self._answer, args=(query,), daemon=True).start()

    def _answer(self, query: zenoh.Query) -> None:
        try:
            self._reply(query)
        finally:
            query.drop()  # the final reply: the asker stops waiting

    def _reply(self, query: zenoh.Query) -> None:
        day_dir = str(query.key_expr).removeprefix(self._prefix).split("/", 1)[0]
        folder = self.root / day_dir
        if not DAY_DIR.fullmatch(day_dir) or not folder.is_dir():
            query.reply_err(f"no finished recording {day_dir!r} here")
            return
        try:
            files = _files(folder)
        except TransferError as exc:
            query.reply_err(str(exc))
            return
        manifest = [
            {"path": rel, "size": p.stat().st_size, "sha256": _sha256(p.read_bytes())}
            for rel, p in files
        ]
        base = recording_key(self.robot, day_dir)
        query.reply(f"{base}/{MANIFEST}", json.dumps(manifest).encode())
        for rel, path in files:
            query.reply(f"{base}/{rel}", path.read_bytes())

    def close(self) -> None:
        self._queryable.undeclare()


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _ask(session: zenoh.Session, base: str, timeout_s: float) -> tuple[dict[str, bytes], list]:
    """One query for a day: the files that came (by relative path) and the error replies."""
    got: dict[str, bytes] = {}
    errors: list[str] = []
    replies = session.get(
        base + "/**", consolidation=zenoh.ConsolidationMode.NONE, timeout=timeout_s
    )
    for reply in replies:
        if reply.ok is not None:
            got[str(reply.ok.key_expr).removeprefix(base + "/")] = reply.ok.payload.to_bytes()
        else:
            errors.append(reply.err.payload.to_string())
    return got, errors


def fetch_day(
    session: zenoh.Session, robot: str, day_dir: str, dest: Path, timeout_s: float = 60.0
) -> Path:
    """Fetch the camera's ``day_dir`` into ``dest/day_dir`` (replacing it); return that path."""
    if not DAY_DIR.fullmatch(day_dir):
        raise TransferError(f"{day_dir!r} is not a day folder name (day_NN)")
    base = recording_key(robot, day_dir)
    deadline = time.monotonic() + timeout_s
    while True:  # a camera that has just started may not be known to the bus yet: ask again
        got, errors = _ask(session, base, max(0.1, deadline - time.monotonic()))
        if got or errors or time.monotonic() >= deadline:
            break
        time.sleep(0.2)
    if MANIFEST not in got:
        why = "; ".join(errors) or f"no reply within {timeout_s:.0f} s"
        raise TransferError(f"cannot fetch {base}: {why}")
    manifest = json.loads(got.pop(MANIFEST))
    missing = [m["path"] for m in manifest if m["path"] not in got]
    bad = [
        m["path"]
        for m in manifest
        if m["path"] in got
        and (len(got[m["path"]]) != m["size"] or _sha256(got[m["path"]]) != m["sha256"])
    ]
    if missing or bad:
        raise TransferError(
            f"{base}: {len(missing)} of {len(manifest)} files missing, {len(bad)} damaged"
            f" (first: {(missing + bad)[0]})"
        )
    dest = Path(dest)
    partial, final = dest / f".{day_dir}.partial", dest / day_dir
    shutil.rmtree(partial, ignore_errors=True)
    for m in manifest:
        path = partial / m["path"]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(got[m["path"]])
    shutil.rmtree(final, ignore_errors=True)
    partial.rename(final)
    return final

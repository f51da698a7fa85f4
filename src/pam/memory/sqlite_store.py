"""``SqliteMemoryStore``: the ``MemoryStore`` on one SQLite file.

Durability: WAL journal with ``synchronous=FULL``, so a write is on disk when ``COMMIT``
returns (it survives kill -9 and power loss), and every write is one ``BEGIN IMMEDIATE``
transaction, so it is all or nothing. Versions are immutable (a trigger refuses UPDATE on
them); the body is the canonical JSON of ``codec.to_dict``.

Each memory row has an id that is never reused (AUTOINCREMENT), so a watcher can tell
"deleted and created again" from "updated". Watchers in this process are woken by a
``threading.Condition`` after each commit; they also re-read the file a few times a
second, which picks up writes by other processes and notices a ``stop`` event.

Feedback entries live in their own table, keyed by (user, name) rather than by a memory
row: they may come before the memory exists and outlive its deletion. Like versions they
are immutable. The schema is created with ``IF NOT EXISTS`` on every open, so a database
written before the table existed gains it the next time the service starts.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path

from pam.memory.codec import from_dict
from pam.memory.diff import MemoryDiff
from pam.memory.diff import diff as memory_diff
from pam.memory.model import Memory
from pam.memory.store import (
    AlreadyExists,
    Author,
    FeedbackEntry,
    MemoryDeleted,
    MemoryKey,
    MemorySummary,
    MemoryVersion,
    NotFound,
    StoreError,
    VersionConflict,
    VersionInfo,
    WatchEvent,
    check_after_version,
    check_author,
    check_day,
    check_feedback_text,
    check_memory,
    check_reason,
    check_version,
)

SCHEMA = """
CREATE TABLE IF NOT EXISTS memories (
    id      INTEGER PRIMARY KEY AUTOINCREMENT,
    user    TEXT NOT NULL,
    name    TEXT NOT NULL,
    kind    TEXT NOT NULL CHECK (kind IN ('fsm', 'list')),
    latest  INTEGER NOT NULL CHECK (latest >= 1),
    UNIQUE (user, name)
);
CREATE TABLE IF NOT EXISTS versions (
    memory_id  INTEGER NOT NULL REFERENCES memories(id) ON DELETE CASCADE,
    version    INTEGER NOT NULL CHECK (version >= 1),
    author     TEXT NOT NULL CHECK (author IN ('reflector', 'person', 'import')),
    reason     TEXT NOT NULL,
    created_at TEXT NOT NULL,
    body       TEXT NOT NULL,
    PRIMARY KEY (memory_id, version)
);
CREATE TRIGGER IF NOT EXISTS versions_are_immutable BEFORE UPDATE ON versions
BEGIN SELECT RAISE(ABORT, 'memory versions are immutable'); END;
CREATE TABLE IF NOT EXISTS feedback (
    id         INTEGER PRIMARY KEY AUTOINCREMENT,
    user       TEXT NOT NULL,
    name       TEXT NOT NULL,
    day        INTEGER NOT NULL CHECK (day >= 1),
    author     TEXT NOT NULL CHECK (author IN ('reflector', 'person', 'import')),
    created_at TEXT NOT NULL,
    text       TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS feedback_by_day ON feedback (user, name, day);
CREATE TRIGGER IF NOT EXISTS feedback_is_immutable BEFORE UPDATE ON feedback
BEGIN SELECT RAISE(ABORT, 'feedback entries are immutable'); END;
"""

# How often a waiting watcher re-reads the file (for stop events and other processes).
WATCH_POLL_S = 0.25


def _utcnow() -> datetime:
    return datetime.now(UTC)


def _wal(db: sqlite3.Connection, tries: int = 50) -> str:
    """Switch to WAL; the journal mode the file has. Two processes opening a new file at once
    can see 'database is locked' here, which the busy timeout does not always cover, so
    this asks again for up to about 5 s."""
    for attempt in range(tries):
        try:
            return db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        except sqlite3.OperationalError as exc:
            if "locked" not in str(exc) or attempt == tries - 1:
                raise
            time.sleep(0.1)
    raise AssertionError("unreachable")


class SqliteMemoryStore:
    """A ``MemoryStore`` on the SQLite file at ``path`` (created if absent); thread-safe."""

    def __init__(self, path: str | Path, *, clock: Callable[[], datetime] = _utcnow) -> None:
        self.path = Path(path)
        self._clock = clock
        self._lock = threading.RLock()
        self._changed = threading.Condition(self._lock)
        self._closed = False
        self._db = sqlite3.connect(str(self.path), isolation_level=None, check_same_thread=False)
        self._db.execute("PRAGMA busy_timeout=5000")
        mode = _wal(self._db)
        if mode.lower() != "wal":
            raise StoreError(f"{self.path}: cannot use WAL journal mode (got {mode!r})")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("PRAGMA foreign_keys=ON")
        self._db.execute("PRAGMA busy_timeout=5000")
        self._db.executescript(SCHEMA)

    # --- transactions ------------------------------------------------------------------

    def _write(self, fn: Callable[[sqlite3.Connection], object]) -> object:
        """Run ``fn`` in one IMMEDIATE transaction; commit, or roll back on any exception."""
        with self._lock:
            self._check_open()
            try:
                self._db.execute("BEGIN IMMEDIATE")
                try:
                    result = fn(self._db)
                    self._db.execute("COMMIT")
                except BaseException:
                    if self._db.in_transaction:
                        self._db.execute("ROLLBACK")
                    raise
            except sqlite3.Error as exc:  # disk full, I/O error, locked for too long
                raise StoreError(f"{self.path}: write failed, nothing stored: {exc}") from exc
            self._changed.notify_all()
            return result

    def _check_open(self) -> None:
        if self._closed:
            raise StoreError(f"{self.path}: the store is closed")

    def _row(self, key: MemoryKey) -> tuple[int, str, int] | None:
        """(id, kind, latest) of a memory, or None."""
        return self._db.execute(
            "SELECT id, kind, latest FROM memories WHERE user = ? AND name = ?",
            (key.user, key.name),
        ).fetchone()

    def _require(self, key: MemoryKey) -> tuple[int, str, int]:
        row = self._row(key)
        if row is None:
            raise NotFound(f"no memory {key}")
        return row

    def _insert(self, mid: int, version: int, memory: Memory, author: str, why: str) -> VersionInfo:
        """Append a validated version and make it the latest (the kind may change with it)."""
        data, db = check_memory(memory), self._db
        created = self._clock().astimezone(UTC)
        body = json.dumps(data, ensure_ascii=False, separators=(",", ":"))
        db.execute(
            "INSERT INTO versions (memory_id, version, author, reason, created_at, body)"
            " VALUES (?, ?, ?, ?, ?, ?)",
            (mid, version, author, why, created.isoformat(), body),
        )
        db.execute(
            "UPDATE memories SET latest = ?, kind = ? WHERE id = ?", (version, memory.kind, mid)
        )
        return VersionInfo(version, author, why, created)  # type: ignore[arg-type]

    @staticmethod
    def _info(row: Sequence) -> VersionInfo:
        version, author, reason, created_at = row[:4]
        return VersionInfo(version, author, reason, datetime.fromisoformat(created_at))

    def _version(self, key: MemoryKey, mid: int, version: int) -> MemoryVersion:
        row = self._db.execute(
            "SELECT version, author, reason, created_at, body FROM versions"
            " WHERE memory_id = ? AND version = ?",
            (mid, version),
        ).fetchone()
        if row is None:
            raise NotFound(f"no version {version} of {key}")
        return MemoryVersion(key, self._info(row), from_dict(json.loads(row[4])))

    # --- MemoryStore -------------------------------------------------------------------

    def create(
        self, key: MemoryKey, memory: Memory, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        author, reason = check_author(author), check_reason(reason)

        def tx(db: sqlite3.Connection) -> MemoryVersion:
            if self._row(key) is not None:
                raise AlreadyExists(f"memory {key} already exists (update it instead)")
            cur = db.execute(
                "INSERT INTO memories (user, name, kind, latest) VALUES (?, ?, ?, 1)",
                (key.user, key.name, memory.kind),
            )
            return MemoryVersion(
                key, self._insert(cur.lastrowid, 1, memory, author, reason), memory
            )

        return self._write(tx)  # type: ignore[return-value]

    def get(self, key: MemoryKey, version: int | None = None) -> MemoryVersion:
        with self._lock:
            self._check_open()
            mid, _, latest = self._require(key)
            return self._version(key, mid, latest if version is None else check_version(version))

    def list(self, user: str | None = None) -> Sequence[MemorySummary]:
        sql = (
            "SELECT m.user, m.name, m.kind, v.version, v.author, v.reason, v.created_at"
            " FROM memories m JOIN versions v ON v.memory_id = m.id AND v.version = m.latest"
        )
        args: tuple = ()
        if user:
            sql, args = sql + " WHERE m.user = ?", (user,)
        with self._lock:
            self._check_open()
            rows = self._db.execute(sql + " ORDER BY m.user, m.name", args).fetchall()
        return [MemorySummary(MemoryKey(r[0], r[1]), r[2], self._info(r[3:])) for r in rows]

    def update(
        self,
        key: MemoryKey,
        memory: Memory,
        *,
        expected_version: int,
        author: Author = "person",
        reason: str = "",
    ) -> MemoryVersion:
        author, reason = check_author(author), check_reason(reason)
        check_version(expected_version, "expected_version")

        def tx(db: sqlite3.Connection) -> MemoryVersion:
            mid, _, latest = self._require(key)
            if latest != expected_version:
                raise VersionConflict(
                    f"memory {key} is at version {latest}, not {expected_version};"
                    " read it again and retry",
                    expected=expected_version,
                    actual=latest,
                )
            return MemoryVersion(key, self._insert(mid, latest + 1, memory, author, reason), memory)

        return self._write(tx)  # type: ignore[return-value]

    def delete(self, key: MemoryKey) -> int:
        def tx(db: sqlite3.Connection) -> int:
            mid, _, _ = self._require(key)
            n = db.execute("SELECT COUNT(*) FROM versions WHERE memory_id = ?", (mid,)).fetchone()
            db.execute("DELETE FROM memories WHERE id = ?", (mid,))
            return int(n[0])

        return self._write(tx)  # type: ignore[return-value]

    def history(self, key: MemoryKey) -> Sequence[VersionInfo]:
        with self._lock:
            self._check_open()
            mid, _, _ = self._require(key)
            rows = self._db.execute(
                "SELECT version, author, reason, created_at FROM versions"
                " WHERE memory_id = ? ORDER BY version",
                (mid,),
            ).fetchall()
        return [self._info(r) for r in rows]

    def diff(self, key: MemoryKey, a: int, b: int) -> MemoryDiff:
        with self._lock:
            old, new = self.get(key, a), self.get(key, b)
        return memory_diff(old.memory, new.memory)

    def rollback(
        self, key: MemoryKey, version: int, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        author, reason = check_author(author), check_reason(reason)
        check_version(version)

        def tx(db: sqlite3.Connection) -> MemoryVersion:
            mid, _, latest = self._require(key)
            old = self._version(key, mid, version).memory
            why = reason or f"rollback to version {version}"
            return MemoryVersion(key, self._insert(mid, latest + 1, old, author, why), old)

        return self._write(tx)  # type: ignore[return-value]

    def watch(
        self, key: MemoryKey, after_version: int = 0, stop: threading.Event | None = None
    ) -> Iterator[WatchEvent]:
        return self._follow(key, check_after_version(after_version), stop)

    def _follow(
        self, key: MemoryKey, after: int, stop: threading.Event | None
    ) -> Iterator[WatchEvent]:
        with self._lock:
            self._check_open()
            mid, _, latest = self._require(key)
        if after == 0:
            after = latest - 1
        while not (stop is not None and stop.is_set()):
            with self._changed:
                if self._closed:
                    return
                row = self._db.execute(
                    "SELECT latest FROM memories WHERE id = ?", (mid,)
                ).fetchone()
                if row is None:
                    deleted, pending = True, []
                else:
                    deleted = False
                    pending = [self._version(key, mid, v) for v in range(after + 1, row[0] + 1)]
                    if not pending:
                        self._changed.wait(WATCH_POLL_S)
                        continue
            if deleted:
                yield MemoryDeleted(key)
                return
            for mv in pending:
                yield mv
                after = mv.version

    def add_feedback(
        self, key: MemoryKey, day: int, text: str, *, author: Author = "person"
    ) -> FeedbackEntry:
        day, text, author = check_day(day), check_feedback_text(text), check_author(author)

        def tx(db: sqlite3.Connection) -> FeedbackEntry:
            created = self._clock().astimezone(UTC)
            cur = db.execute(
                "INSERT INTO feedback (user, name, day, author, created_at, text)"
                " VALUES (?, ?, ?, ?, ?, ?)",
                (key.user, key.name, day, author, created.isoformat(), text),
            )
            return FeedbackEntry(key, day, text, author, int(cur.lastrowid or 0), created)

        return self._write(tx)  # type: ignore[return-value]

    def list_feedback(self, key: MemoryKey, day: int | None = None) -> Sequence[FeedbackEntry]:
        sql = "SELECT day, text, author, id, created_at FROM feedback WHERE user = ? AND name = ?"
        args: tuple = (key.user, key.name)
        if day is not None:
            sql, args = sql + " AND day = ?", (*args, check_day(day))
        with self._lock:
            self._check_open()
            rows = self._db.execute(sql + " ORDER BY id", args).fetchall()
        return [
            FeedbackEntry(key, d, text, author, i, datetime.fromisoformat(created))
            for d, text, author, i, created in rows
        ]

    def close(self) -> None:
        with self._changed:
            if self._closed:
                return
            self._closed = True
            self._changed.notify_all()
            self._db.close()

    def __enter__(self) -> SqliteMemoryStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

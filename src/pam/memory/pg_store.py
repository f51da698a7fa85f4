"""``PostgresMemoryStore``: the ``MemoryStore`` on a PostgreSQL database, for many robots.

Several memory service replicas can share one database: every write is one transaction
that locks the memory's row (``SELECT ... FOR UPDATE``), so two writers on one key are
serialized and the later one gets the same ``VersionConflict`` as on SQLite. Versions are
immutable (a trigger refuses UPDATE); the body is the memory's ``codec.to_dict`` as JSONB.

Watches are driven by LISTEN/NOTIFY, never by polling the tables: a write notifies the
channel ``pam_memory`` with ``<memory row id>:<new latest version>`` (``:0`` for a
delete) inside its transaction (PostgreSQL delivers it at commit), one listener
connection per store wakes the watchers of that row, and each watcher yields the
versions it has not yet yielded, read once per store and shared (versions never change).
If the listener's connection drops, it reconnects and wakes every watcher, which then
read the latest version from the table and catch up from the last one they yielded.

The schema is the numbered SQL files in ``migrations/``; the ones a database lacks are
applied at start under an advisory lock (so replicas starting together apply each once),
and a database written by a newer program is refused with both versions named.
"""

from __future__ import annotations

import contextlib
import json
import threading
from collections.abc import Callable, Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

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

MIGRATIONS = Path(__file__).with_name("migrations")
CHANNEL = "pam_memory"
MIGRATION_LOCK = 0x70616D  # the advisory lock held while migrations are applied
# How often a waiting watcher looks at its stop event, and the listener at the store's
# closing; neither reads a table when nothing was notified.
WAKE_S = 0.25
VERSION_CACHE = 256  # versions kept for watchers (each is read once per store)


def _utcnow() -> datetime:
    return datetime.now(UTC)


def is_postgres_url(db: str) -> bool:
    """Whether ``db`` names a PostgreSQL database rather than a SQLite file."""
    return db.startswith(("postgresql://", "postgres://"))


def server_of(url: str) -> str:
    """``host:port`` of a PostgreSQL URL, for error messages (no password)."""
    from psycopg.conninfo import conninfo_to_dict

    try:
        info = conninfo_to_dict(url)
    except Exception:  # noqa: BLE001 - the URL itself is malformed
        return "an unparsable URL"
    return f"{info.get('host') or 'localhost'}:{info.get('port') or 5432}"


def migrations() -> list[tuple[int, str, str]]:
    """(number, name, sql) of every migration file, in order."""
    found = []
    for path in sorted(MIGRATIONS.glob("[0-9][0-9][0-9][0-9]_*.sql")):
        found.append((int(path.name[:4]), path.stem, path.read_text(encoding="utf-8")))
    return found


class PostgresMemoryStore:
    """A ``MemoryStore`` on the PostgreSQL database at ``url``; thread-safe.

    ``pool_size`` connections serve calls (each write holds one for its transaction);
    one more listens for notifications while anyone watches.
    """

    def __init__(
        self,
        url: str,
        *,
        pool_size: int = 8,
        connect_timeout_s: float = 5.0,
        clock: Callable[[], datetime] = _utcnow,
    ) -> None:
        import psycopg
        from psycopg_pool import ConnectionPool

        self.url, self.where = url, server_of(url)
        self._clock = clock
        self._psycopg = psycopg
        self._closed = False
        self._connect_timeout = connect_timeout_s
        try:
            with psycopg.connect(url, connect_timeout=max(1, round(connect_timeout_s))) as conn:
                self.schema_version = self._migrate(conn)
        except psycopg.Error as exc:
            raise StoreError(f"cannot use PostgreSQL at {self.where}: {_first_line(exc)}") from exc
        self._pool = ConnectionPool(
            url,
            min_size=1,
            max_size=pool_size,
            timeout=connect_timeout_s,
            kwargs={"connect_timeout": max(1, round(connect_timeout_s)), "autocommit": True},
            open=True,
            name="pam-memory",
        )
        self._wake = threading.Condition()
        # memory row id -> (notifications seen, the latest version they named; 0: deleted)
        self._notified: dict[int, tuple[int, int]] = {}
        self._versions: dict[tuple[int, int], MemoryVersion] = {}  # the watchers' cache
        self._watched: dict[int, MemoryKey] = {}  # memory row id -> key, of watched memories
        # one per open watch, by memory row id (see _follow)
        self._bells: dict[int, set[threading.Event]] = {}
        self._fetching = threading.Lock()
        self._epoch = 0  # bumped when the listener reconnects: everyone re-reads
        self._listener: threading.Thread | None = None
        self._listening = threading.Event()

    # --- schema ------------------------------------------------------------------------

    def _migrate(self, conn: Any) -> int:
        """Apply the migrations the database lacks; return its schema version."""
        known = migrations()
        newest = known[-1][0] if known else 0
        with conn.transaction():
            conn.execute("SELECT pg_advisory_xact_lock(%s)", (MIGRATION_LOCK,))
            conn.execute(
                "CREATE TABLE IF NOT EXISTS schema_migrations ("
                " version INTEGER PRIMARY KEY, name TEXT NOT NULL,"
                " applied_at TIMESTAMPTZ NOT NULL DEFAULT now())"
            )
            row = conn.execute("SELECT COALESCE(MAX(version), 0) FROM schema_migrations").fetchone()
            have = int(row[0])
            if have > newest:
                raise StoreError(
                    f"PostgreSQL at {self.where}: the database's schema is version {have},"
                    f" newer than this program's {newest}; upgrade pam to use it"
                )
            for number, name, sql in known:
                if number > have:
                    conn.execute(sql)
                    conn.execute(
                        "INSERT INTO schema_migrations (version, name) VALUES (%s, %s)",
                        (number, name),
                    )
        return newest

    # --- plumbing ----------------------------------------------------------------------

    def _run(self, fn: Callable[[Any], Any], *, write: bool) -> Any:
        """Run ``fn(conn)``, a write in one transaction; map driver errors to StoreError.

        Reads run in autocommit (no BEGIN/COMMIT round trips): a read of several rows may
        see a later write between them, which is harmless because versions never change.
        """
        if self._closed:
            raise StoreError(f"PostgreSQL at {self.where}: the store is closed")
        psycopg = self._psycopg
        try:
            with self._pool.connection() as conn:
                if not write:
                    return fn(conn)
                with conn.transaction():
                    return fn(conn)
        except StoreError:
            raise
        except psycopg.Error as exc:  # the server went away, the pool timed out, disk full
            what = "write failed, nothing stored" if write else "read failed"
            raise StoreError(f"PostgreSQL at {self.where}: {what}: {_first_line(exc)}") from exc

    @staticmethod
    def _row(conn: Any, key: MemoryKey, *, lock: bool = False) -> tuple[int, str, int] | None:
        sql = "SELECT id, kind, latest FROM memories WHERE user_name = %s AND name = %s"
        return conn.execute(sql + (" FOR UPDATE" if lock else ""), (key.user, key.name)).fetchone()

    def _require(self, conn: Any, key: MemoryKey, *, lock: bool = False) -> tuple[int, str, int]:
        row = self._row(conn, key, lock=lock)
        if row is None:
            raise NotFound(f"no memory {key}")
        return row

    def _insert(
        self, conn: Any, mid: int, version: int, memory: Memory, author: str, why: str
    ) -> VersionInfo:
        from psycopg.types.json import Jsonb

        data = check_memory(memory)
        created = self._clock().astimezone(UTC)
        conn.execute(
            "INSERT INTO versions (memory_id, version, author, reason, created_at, body)"
            " VALUES (%s, %s, %s, %s, %s, %s)",
            (mid, version, author, why, created, Jsonb(data)),
        )
        conn.execute(
            "UPDATE memories SET latest = %s, kind = %s WHERE id = %s", (version, memory.kind, mid)
        )
        conn.execute("SELECT pg_notify(%s, %s)", (CHANNEL, f"{mid}:{version}"))
        return VersionInfo(version, author, why, created)  # type: ignore[arg-type]

    @staticmethod
    def _info(row: Sequence) -> VersionInfo:
        version, author, reason, created_at = row[:4]
        return VersionInfo(version, author, reason, created_at.astimezone(UTC))

    def _version(self, conn: Any, key: MemoryKey, mid: int, version: int) -> MemoryVersion:
        row = conn.execute(
            "SELECT version, author, reason, created_at, body FROM versions"
            " WHERE memory_id = %s AND version = %s",
            (mid, version),
        ).fetchone()
        if row is None:
            raise NotFound(f"no version {version} of {key}")
        return MemoryVersion(key, self._info(row), from_dict(row[4]))

    # --- MemoryStore -------------------------------------------------------------------

    def create(
        self, key: MemoryKey, memory: Memory, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        author, reason = check_author(author), check_reason(reason)

        def tx(conn: Any) -> MemoryVersion:
            row = conn.execute(
                "INSERT INTO memories (user_name, name, kind, latest) VALUES (%s, %s, %s, 1)"
                " ON CONFLICT (user_name, name) DO NOTHING RETURNING id",
                (key.user, key.name, memory.kind),
            ).fetchone()
            if row is None:
                raise AlreadyExists(f"memory {key} already exists (update it instead)")
            return MemoryVersion(key, self._insert(conn, row[0], 1, memory, author, reason), memory)

        return self._run(tx, write=True)

    def get(self, key: MemoryKey, version: int | None = None) -> MemoryVersion:
        wanted = None if version is None else check_version(version)

        def read(conn: Any) -> MemoryVersion:
            if wanted is not None:
                mid, _, _ = self._require(conn, key)
                return self._version(conn, key, mid, wanted)
            row = conn.execute(  # the latest in one round trip; the body as text, parsed
                # only when this store has not read that version yet (versions never change)
                "SELECT v.version, v.author, v.reason, v.created_at, v.body::text, m.id"
                " FROM memories m JOIN versions v ON v.memory_id = m.id AND v.version = m.latest"
                " WHERE m.user_name = %s AND m.name = %s",
                (key.user, key.name),
            ).fetchone()
            if row is None:
                raise NotFound(f"no memory {key}")
            mid, version = int(row[5]), int(row[0])
            if (hit := self._versions.get((mid, version))) is not None:
                return hit
            mv = MemoryVersion(key, self._info(row), from_dict(json.loads(row[4])))
            self._remember(mid, mv)
            return mv

        return self._run(read, write=False)

    def list(self, user: str | None = None) -> Sequence[MemorySummary]:
        sql = (
            "SELECT m.user_name, m.name, m.kind, v.version, v.author, v.reason, v.created_at"
            " FROM memories m JOIN versions v ON v.memory_id = m.id AND v.version = m.latest"
        )
        args: tuple = ()
        if user:
            sql, args = sql + " WHERE m.user_name = %s", (user,)
        rows = self._run(
            lambda conn: conn.execute(sql + " ORDER BY m.user_name, m.name", args).fetchall(),
            write=False,
        )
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

        def tx(conn: Any) -> MemoryVersion:
            mid, _, latest = self._require(conn, key, lock=True)
            if latest != expected_version:
                raise VersionConflict(
                    f"memory {key} is at version {latest}, not {expected_version};"
                    " read it again and retry",
                    expected=expected_version,
                    actual=latest,
                )
            info = self._insert(conn, mid, latest + 1, memory, author, reason)
            return MemoryVersion(key, info, memory)

        return self._run(tx, write=True)

    def delete(self, key: MemoryKey) -> int:
        def tx(conn: Any) -> int:
            mid, _, _ = self._require(conn, key, lock=True)
            n = conn.execute("SELECT COUNT(*) FROM versions WHERE memory_id = %s", (mid,))
            count = int(n.fetchone()[0])
            conn.execute("DELETE FROM memories WHERE id = %s", (mid,))
            conn.execute("SELECT pg_notify(%s, %s)", (CHANNEL, f"{mid}:0"))
            return count

        return self._run(tx, write=True)

    def history(self, key: MemoryKey) -> Sequence[VersionInfo]:
        def tx(conn: Any) -> list:
            mid, _, _ = self._require(conn, key)
            return conn.execute(
                "SELECT version, author, reason, created_at FROM versions"
                " WHERE memory_id = %s ORDER BY version",
                (mid,),
            ).fetchall()

        return [self._info(r) for r in self._run(tx, write=False)]

    def diff(self, key: MemoryKey, a: int, b: int) -> MemoryDiff:
        a, b = check_version(a, "a"), check_version(b, "b")

        def tx(conn: Any) -> MemoryDiff:  # one snapshot for both versions
            mid, _, _ = self._require(conn, key)
            old, new = self._version(conn, key, mid, a), self._version(conn, key, mid, b)
            return memory_diff(old.memory, new.memory)

        return self._run(tx, write=False)

    def rollback(
        self, key: MemoryKey, version: int, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        author, reason = check_author(author), check_reason(reason)
        check_version(version)

        def tx(conn: Any) -> MemoryVersion:
            mid, _, latest = self._require(conn, key, lock=True)
            old = self._version(conn, key, mid, version).memory
            why = reason or f"rollback to version {version}"
            return MemoryVersion(key, self._insert(conn, mid, latest + 1, old, author, why), old)

        return self._run(tx, write=True)

    def watch(
        self, key: MemoryKey, after_version: int = 0, stop: threading.Event | None = None
    ) -> Iterator[WatchEvent]:
        return self._follow(key, check_after_version(after_version), stop)

    def _follow(
        self, key: MemoryKey, after: int, stop: threading.Event | None
    ) -> Iterator[WatchEvent]:
        self._ensure_listener()
        mid, _, latest = self._run(lambda conn: self._require(conn, key), write=False)
        self._watched[mid] = key
        if after == 0:
            after = latest - 1
        seen: tuple[int, int] = (-1, -1)  # (epoch, notifications) last acted on
        # This watcher's own wake-up, rung by the listener: many watchers of one memory
        # wake at once instead of queueing on one lock.
        bell = threading.Event()
        with self._wake:
            self._bells.setdefault(mid, set()).add(bell)
        try:
            while not (stop is not None and stop.is_set()):
                bell.clear()  # before looking: a ring from now on is not missed
                with self._wake:
                    if self._closed:
                        return
                    count, notified = self._notified.get(mid, (0, None))
                    now = (self._epoch, count)
                    # The notification names the latest version, unless the listener has
                    # just (re)connected: then read it from the table.
                    known = notified if seen[0] == self._epoch else None
                if now == seen:
                    bell.wait(WAKE_S)
                    continue
                seen = now
                try:
                    if known is None:
                        row = self._run(
                            lambda conn: conn.execute(
                                "SELECT latest FROM memories WHERE id = %s", (mid,)
                            ).fetchone(),
                            write=False,
                        )
                        known = 0 if row is None else int(row[0])
                    versions = [self._cached(key, mid, v) for v in range(after + 1, known + 1)]
                except NotFound:  # deleted between the notification and the read
                    known, versions = 0, []
                except StoreError:
                    if self._closed:
                        return
                    raise
                if known == 0:
                    yield MemoryDeleted(key)
                    return
                for mv in versions:
                    yield mv
                    after = mv.version
        finally:
            with self._wake:
                self._bells[mid].discard(bell)

    def _cached(self, key: MemoryKey, mid: int, version: int) -> MemoryVersion:
        """A version, read once per store however many watch it (versions never change)."""
        if (hit := self._versions.get((mid, version))) is not None:
            return hit  # (a dict read is atomic: no lock for the common case)
        with self._fetching:  # one read when many watchers wake for the same version
            if (hit := self._versions.get((mid, version))) is not None:
                return hit
            mv = self._run(lambda conn: self._version(conn, key, mid, version), write=False)
            self._remember(mid, mv)
            return mv

    def _remember(self, mid: int, mv: MemoryVersion) -> None:
        with self._wake:
            self._versions[(mid, mv.version)] = mv
            while len(self._versions) > VERSION_CACHE:
                self._versions.pop(next(iter(self._versions)))

    # --- notifications -----------------------------------------------------------------

    def _ensure_listener(self) -> None:
        with self._wake:
            if self._listener is None and not self._closed:
                self._listener = threading.Thread(
                    target=self._listen, name="pam-memory-listen", daemon=True
                )
                self._listener.start()
        self._listening.wait(self._connect_timeout)

    def _listen(self) -> None:
        """Keep one LISTEN connection; wake the watchers of each notified memory."""
        psycopg = self._psycopg
        while not self._closed:
            try:
                with psycopg.connect(
                    self.url, autocommit=True, connect_timeout=max(1, round(self._connect_timeout))
                ) as conn:
                    conn.execute(f"LISTEN {CHANNEL}")
                    with self._wake:  # writes missed while we were away: everyone re-reads
                        self._epoch += 1
                        self._ring()
                    self._listening.set()
                    while not self._closed:
                        for note in conn.notifies(timeout=WAKE_S):
                            mid, _, version = note.payload.partition(":")
                            self._prefetch(int(mid), int(version))
                            with self._wake:
                                count, _ = self._notified.get(int(mid), (0, 0))
                                self._notified[int(mid)] = (count + 1, int(version))
                                self._ring(int(mid))
            except (psycopg.Error, ValueError):
                if self._closed:
                    return
                threading.Event().wait(WAKE_S)  # the server is away: try again shortly

    def _ring(self, mid: int | None = None) -> None:
        """Wake the watchers of one memory, or all of them (call with ``_wake`` held)."""
        for bells in [self._bells.get(mid, ())] if mid is not None else self._bells.values():
            for bell in bells:
                bell.set()

    def _prefetch(self, mid: int, version: int) -> None:
        """Read a notified version into the cache before its watchers wake, so that none of
        them waits on the read (or on each other) on the way to sending it."""
        key = self._watched.get(mid)
        if key is None or version <= 0:
            return
        with contextlib.suppress(StoreError):  # deleted meanwhile, or the server is away:
            self._cached(key, mid, version)  # each watcher finds that out itself

    # --- feedback ----------------------------------------------------------------------

    def add_feedback(
        self, key: MemoryKey, day: int, text: str, *, author: Author = "person"
    ) -> FeedbackEntry:
        day, text, author = check_day(day), check_feedback_text(text), check_author(author)

        def tx(conn: Any) -> FeedbackEntry:
            created = self._clock().astimezone(UTC)
            row = conn.execute(
                "INSERT INTO feedback (user_name, name, day, author, created_at, text)"
                " VALUES (%s, %s, %s, %s, %s, %s) RETURNING id",
                (key.user, key.name, day, author, created, text),
            ).fetchone()
            return FeedbackEntry(key, day, text, author, int(row[0]), created)

        return self._run(tx, write=True)

    def list_feedback(self, key: MemoryKey, day: int | None = None) -> Sequence[FeedbackEntry]:
        sql = (
            "SELECT day, text, author, id, created_at FROM feedback"
            " WHERE user_name = %s AND name = %s"
        )
        args: tuple = (key.user, key.name)
        if day is not None:
            sql, args = sql + " AND day = %s", (*args, check_day(day))
        rows = self._run(
            lambda conn: conn.execute(sql + " ORDER BY id", args).fetchall(), write=False
        )
        return [
            FeedbackEntry(key, d, text, author, int(i), created.astimezone(UTC))
            for d, text, author, i, created in rows
        ]

    def close(self) -> None:
        with self._wake:
            if self._closed:
                return
            self._closed = True
            self._ring()
        if self._listener is not None:
            self._listener.join(timeout=2 * WAKE_S + 1)
        self._pool.close()

    def __enter__(self) -> PostgresMemoryStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]

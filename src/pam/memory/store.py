"""The programming contract of the memory store: records, errors and the ``MemoryStore`` Protocol.

A memory is addressed by ``MemoryKey(user, name)``. Every write (create, update, rollback)
appends a new immutable version numbered 1, 2, 3, ... per key, with the author, a reason
and the time. Updates use optimistic concurrency: the caller names the version it read,
and a stale write raises ``VersionConflict`` and changes nothing.

The store also keeps what the person said about each day (``FeedbackEntry``), addressed
by the same key, so that the reflection of day N can read day N's feedback. Feedback does
not need the memory to exist (the person may speak before the first reflection), and
deleting a memory keeps its feedback.

Two implementations are interchangeable behind the Protocol: ``SqliteMemoryStore`` (the
object the memory service wraps; also usable in-process) and ``RemoteMemoryStore`` (the
gRPC client). Callers should not care which one they hold.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any, Literal, Protocol, runtime_checkable

from pam.memory.codec import to_dict
from pam.memory.diff import MemoryDiff
from pam.memory.model import Memory
from pam.memory.validate import Issue, validate

Author = Literal["reflector", "person", "import"]
AUTHORS: tuple[str, ...] = ("reflector", "person", "import")

# Bounds on the addressing fields, so a key stays printable and fits in an index.
MAX_KEY_PART = 128
MAX_REASON = 2000
# A feedback entry is a few sentences; 4 KiB of UTF-8 keeps a pasted document out.
MAX_FEEDBACK_BYTES = 4096


# --- errors --------------------------------------------------------------------------------


class StoreError(Exception):
    """Base of every error a memory store raises; ``message`` is one readable line."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class NotFound(StoreError, LookupError):
    """No memory under that key, or no such version of it."""


class AlreadyExists(StoreError):
    """``create`` on a key that already holds a memory."""


class VersionConflict(StoreError):
    """``update`` named a version that is no longer the latest; nothing was written."""

    def __init__(self, message: str, *, expected: int, actual: int) -> None:
        super().__init__(message)
        self.expected = expected
        self.actual = actual


class InvalidRequest(StoreError, ValueError):
    """A malformed request: an empty user or name, an unknown author, a version < 1, ..."""


class InvalidMemory(InvalidRequest):
    """The memory failed validation; ``issues`` lists every error (path and message)."""

    def __init__(self, message: str, issues: Sequence[Issue]) -> None:
        super().__init__(message)
        self.issues = list(issues)


class StoreUnavailable(StoreError, ConnectionError):
    """The store cannot be reached (the service is down, or the address is wrong)."""


class Unauthorized(StoreError, PermissionError):
    """A write without the bearer token the service requires (or with a wrong one)."""


# --- records -------------------------------------------------------------------------------


@dataclass(frozen=True, order=True)
class MemoryKey:
    """The address of a memory: the person it belongs to and a name (e.g. 'alice', 'fsm')."""

    user: str
    name: str

    def __post_init__(self) -> None:
        for field_name in ("user", "name"):
            value = getattr(self, field_name)
            if not isinstance(value, str) or not value.strip():
                raise InvalidRequest(f"memory key: {field_name} must be a non-empty string")
            if len(value) > MAX_KEY_PART:
                raise InvalidRequest(
                    f"memory key: {field_name} is {len(value)} characters, at most {MAX_KEY_PART}"
                )
            if any(ord(c) < 32 or c == "\x7f" for c in value):
                raise InvalidRequest(f"memory key: {field_name} {value!r} has control characters")

    def __str__(self) -> str:
        return f"{self.user}/{self.name}"


@dataclass(frozen=True)
class VersionInfo:
    """Who wrote a version, why and when (``created_at`` is timezone-aware UTC)."""

    version: int
    author: Author
    reason: str
    created_at: datetime

    def to_dict(self) -> dict[str, Any]:
        return {
            "version": self.version,
            "author": self.author,
            "reason": self.reason,
            "created_at": self.created_at.isoformat(),
        }


@dataclass(frozen=True)
class MemoryVersion:
    """One immutable version of a memory."""

    key: MemoryKey
    info: VersionInfo
    memory: Memory

    @property
    def version(self) -> int:
        return self.info.version


@dataclass(frozen=True)
class MemorySummary:
    """What ``list`` returns per memory: its key, kind ('fsm' or 'list') and latest version."""

    key: MemoryKey
    kind: str
    latest: VersionInfo


@dataclass(frozen=True)
class MemoryDeleted:
    """The last event of a watch: the memory was deleted."""

    key: MemoryKey


WatchEvent = MemoryVersion | MemoryDeleted


@dataclass(frozen=True)
class FeedbackEntry:
    """What someone said about one day of a memory, for that day's reflection (immutable).

    ``day`` is the 1-based day it is about; ``id`` grows in the order entries were added.
    """

    key: MemoryKey
    day: int
    text: str
    author: Author
    id: int
    created_at: datetime

    def to_dict(self) -> dict[str, Any]:
        return {
            "user": self.key.user,
            "name": self.key.name,
            "day": self.day,
            "id": self.id,
            "author": self.author,
            "created_at": self.created_at.isoformat(),
            "text": self.text,
        }


# --- argument checks shared by the implementations ---------------------------------------


def check_author(author: str) -> Author:
    if author not in AUTHORS:
        raise InvalidRequest(f"author must be one of {', '.join(AUTHORS)}; got {author!r}")
    return author  # type: ignore[return-value]


def check_reason(reason: str) -> str:
    if not isinstance(reason, str):
        raise InvalidRequest(f"reason must be a string, got {type(reason).__name__}")
    if len(reason) > MAX_REASON:
        raise InvalidRequest(f"reason is {len(reason)} characters, at most {MAX_REASON}")
    return reason


def check_version(version: int, what: str = "version") -> int:
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise InvalidRequest(f"{what} must be an integer >= 1, got {version!r}")
    return version


def check_after_version(after_version: int) -> int:
    """The ``after_version`` of a watch: 0 (start from the latest) or a version to catch up from."""
    if isinstance(after_version, bool) or not isinstance(after_version, int) or after_version < 0:
        raise ValueError(f"after_version must be an integer >= 0, got {after_version!r}")
    return after_version


def check_day(day: int) -> int:
    """The day a feedback entry is about: an integer >= 1 (days are 1-based)."""
    if isinstance(day, bool) or not isinstance(day, int) or day < 1:
        raise InvalidRequest(f"feedback: day must be an integer >= 1, got {day!r}")
    return day


def check_feedback_text(text: str) -> str:
    """Feedback text: not blank, at most ``MAX_FEEDBACK_BYTES`` of UTF-8, no control
    characters but newlines and tabs. Kept as given (not stripped)."""
    if not isinstance(text, str):
        raise InvalidRequest(f"feedback: text must be a string, got {type(text).__name__}")
    if not text.strip():
        raise InvalidRequest("feedback: text is empty")
    try:
        size = len(text.encode("utf-8"))
    except UnicodeEncodeError:
        raise InvalidRequest("feedback: text is not valid Unicode (a lone surrogate)") from None
    if size > MAX_FEEDBACK_BYTES:
        raise InvalidRequest(
            f"feedback: text is {size} bytes of UTF-8, at most {MAX_FEEDBACK_BYTES}"
        )
    bad = next((c for c in text if ord(c) == 0x7F or (ord(c) < 32 and c not in "\n\r\t")), None)
    if bad is not None:
        raise InvalidRequest(f"feedback: text has the control character {bad!r}")
    return text


def check_memory(memory: Memory) -> dict[str, Any]:
    """The canonical plain data of a memory; InvalidMemory with every error if it is invalid."""
    if not hasattr(memory, "kind") or memory.kind not in ("fsm", "list"):
        raise InvalidRequest(f"expected an FsmMemory or ListMemory, got {type(memory).__name__}")
    data = to_dict(memory)
    report = validate(data)
    if not report.ok:
        lines = "; ".join(str(e) for e in report.errors)
        raise InvalidMemory(
            f"invalid memory ({len(report.errors)} error(s)): {lines}", report.errors
        )
    return data


# --- the contract --------------------------------------------------------------------------


@runtime_checkable
class MemoryStore(Protocol):
    """A versioned store of PAM memories. Every method may raise ``StoreError`` subclasses."""

    def create(
        self, key: MemoryKey, memory: Memory, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        """Store version 1 of a new memory. AlreadyExists if the key holds one; InvalidMemory."""
        ...

    def get(self, key: MemoryKey, version: int | None = None) -> MemoryVersion:
        """The latest version (``version=None``) or the given one. NotFound if absent."""
        ...

    def list(self, user: str | None = None) -> Sequence[MemorySummary]:
        """Every memory (of one user, if given), sorted by key."""
        ...

    def update(
        self,
        key: MemoryKey,
        memory: Memory,
        *,
        expected_version: int,
        author: Author = "person",
        reason: str = "",
    ) -> MemoryVersion:
        """Append a version if ``expected_version`` is still the latest, else VersionConflict
        (nothing written). NotFound if the key holds no memory; InvalidMemory."""
        ...

    def delete(self, key: MemoryKey) -> int:
        """Remove a memory and all its versions; return how many versions were removed.
        Watchers get ``MemoryDeleted``. NotFound if absent."""
        ...

    def history(self, key: MemoryKey) -> Sequence[VersionInfo]:
        """The info of every version, oldest first. NotFound if absent."""
        ...

    def diff(self, key: MemoryKey, a: int, b: int) -> MemoryDiff:
        """The structural diff from version ``a`` to version ``b``. NotFound if either is absent."""
        ...

    def rollback(
        self, key: MemoryKey, version: int, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        """Write the content of an earlier ``version`` as a new latest version."""
        ...

    def watch(
        self, key: MemoryKey, after_version: int = 0, stop: threading.Event | None = None
    ) -> Iterator[WatchEvent]:
        """Follow a memory. ``after_version=0``: yield the latest version first; N > 0: yield
        every version after N (catch-up). Then yield each new version as it is written, and
        finally ``MemoryDeleted`` if the memory is deleted, which ends the iterator. Ends
        without an event when ``stop`` is set (within a fraction of a second). NotFound (on
        the first ``next``) if the key holds no memory."""
        ...

    def add_feedback(
        self, key: MemoryKey, day: int, text: str, *, author: Author = "person"
    ) -> FeedbackEntry:
        """Keep ``text`` as feedback on ``day`` (>= 1) of the memory ``key``, which need not
        exist yet. InvalidRequest for a day < 1, blank text, text over 4 KiB of UTF-8 or
        with control characters (other than newlines and tabs), or an unknown author."""
        ...

    def list_feedback(self, key: MemoryKey, day: int | None = None) -> Sequence[FeedbackEntry]:
        """The feedback entries of ``key`` (of one ``day``, if given), oldest first; empty
        when there are none (never NotFound). InvalidRequest for a day < 1."""
        ...

    def close(self) -> None:
        """Release connections; running watches end."""
        ...


def open_store(db: str | Path) -> MemoryStore:
    """The store ``db`` names: a ``postgresql://`` URL, or the path of a SQLite file."""
    from pam.memory.pg_store import is_postgres_url

    if isinstance(db, str) and is_postgres_url(db):
        from pam.memory.pg_store import PostgresMemoryStore

        return PostgresMemoryStore(db)
    from pam.memory.sqlite_store import SqliteMemoryStore

    return SqliteMemoryStore(db)

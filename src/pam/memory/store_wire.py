"""Store records and errors to and from their gRPC form, shared by the servicer and the client.

Errors travel as a status code, a readable details string and a trailing-metadata entry
``pam-error-bin`` (JSON) that carries the fields a caller may need: the versions of a
``VersionConflict`` and every ``Issue`` of an ``InvalidMemory``. The client rebuilds the
same exception the local store would have raised.
"""

from __future__ import annotations

import json
from datetime import UTC

import grpc
from google.protobuf.timestamp_pb2 import Timestamp

from pam.memory import wire
from pam.memory.store import (
    AlreadyExists,
    Author,
    FeedbackEntry,
    InvalidMemory,
    InvalidRequest,
    MemoryKey,
    MemorySummary,
    MemoryVersion,
    NotFound,
    StoreError,
    StoreUnavailable,
    Unauthorized,
    VersionConflict,
    VersionInfo,
)
from pam.memory.validate import Issue
from pam.v1 import memory_pb2 as pb

ERROR_METADATA = "pam-error-bin"

_AUTHOR_TO_PB = {
    "reflector": pb.AUTHOR_REFLECTOR,
    "person": pb.AUTHOR_PERSON,
    "import": pb.AUTHOR_IMPORT,
}
_AUTHOR_FROM_PB = {v: k for k, v in _AUTHOR_TO_PB.items()}

# Most specific class first: InvalidMemory is an InvalidRequest.
_CODES: tuple[tuple[type[StoreError], grpc.StatusCode], ...] = (
    (NotFound, grpc.StatusCode.NOT_FOUND),
    (AlreadyExists, grpc.StatusCode.ALREADY_EXISTS),
    (VersionConflict, grpc.StatusCode.ABORTED),
    (InvalidRequest, grpc.StatusCode.INVALID_ARGUMENT),
    (Unauthorized, grpc.StatusCode.UNAUTHENTICATED),
    (StoreUnavailable, grpc.StatusCode.UNAVAILABLE),
)


def key_to_pb(key: MemoryKey) -> pb.MemoryKey:
    return pb.MemoryKey(user=key.user, name=key.name)


def key_from_pb(msg: pb.MemoryKey) -> MemoryKey:
    """The domain key; InvalidRequest for an empty or malformed user or name."""
    return MemoryKey(msg.user, msg.name)


def author_to_pb(author: str) -> int:
    return _AUTHOR_TO_PB[author]


def author_from_pb(value: int) -> Author:
    """AUTHOR_UNSPECIFIED (a request from grpcurl that omits it) counts as 'person'."""
    if value == pb.AUTHOR_UNSPECIFIED:
        return "person"
    if value not in _AUTHOR_FROM_PB:
        raise InvalidRequest(f"unknown author enum value {value}")
    return _AUTHOR_FROM_PB[value]  # type: ignore[return-value]


def info_to_pb(info: VersionInfo) -> pb.VersionInfo:
    ts = Timestamp()
    ts.FromDatetime(info.created_at)
    return pb.VersionInfo(
        version=info.version, author=author_to_pb(info.author), reason=info.reason, created_at=ts
    )


def info_from_pb(msg: pb.VersionInfo) -> VersionInfo:
    created = msg.created_at.ToDatetime(tzinfo=UTC)
    return VersionInfo(msg.version, author_from_pb(msg.author), msg.reason, created)


def version_to_pb(mv: MemoryVersion) -> pb.MemoryVersion:
    return pb.MemoryVersion(
        key=key_to_pb(mv.key), info=info_to_pb(mv.info), memory=wire.to_proto(mv.memory)
    )


def version_from_pb(msg: pb.MemoryVersion) -> MemoryVersion:
    return MemoryVersion(key_from_pb(msg.key), info_from_pb(msg.info), wire.from_proto(msg.memory))


def summary_to_pb(s: MemorySummary) -> pb.MemorySummary:
    return pb.MemorySummary(key=key_to_pb(s.key), kind=s.kind, latest=info_to_pb(s.latest))


def summary_from_pb(msg: pb.MemorySummary) -> MemorySummary:
    return MemorySummary(key_from_pb(msg.key), msg.kind, info_from_pb(msg.latest))


def feedback_to_pb(entry: FeedbackEntry) -> pb.FeedbackEntry:
    ts = Timestamp()
    ts.FromDatetime(entry.created_at)
    return pb.FeedbackEntry(
        key=key_to_pb(entry.key),
        day=entry.day,
        text=entry.text,
        author=author_to_pb(entry.author),
        id=entry.id,
        created_at=ts,
    )


def feedback_from_pb(msg: pb.FeedbackEntry) -> FeedbackEntry:
    created = msg.created_at.ToDatetime(tzinfo=UTC)
    return FeedbackEntry(
        key_from_pb(msg.key), msg.day, msg.text, author_from_pb(msg.author), msg.id, created
    )


# --- errors ---------------------------------------------------------------------------------


def status_of(error: StoreError) -> tuple[grpc.StatusCode, str, tuple[tuple[str, bytes], ...]]:
    """(code, details, trailing metadata) for a domain error."""
    code = next((c for cls, c in _CODES if isinstance(error, cls)), grpc.StatusCode.INTERNAL)
    fields: dict = {"type": type(error).__name__}
    details = error.message
    if isinstance(error, VersionConflict):
        fields.update(expected=error.expected, actual=error.actual)
    if isinstance(error, InvalidMemory):
        fields["issues"] = [[i.path, i.message] for i in error.issues]
        # Every error on its own line, so grpcurl and logs show them all.
        details = f"invalid memory ({len(error.issues)} error(s)):\n" + "\n".join(
            f"  {i}" for i in error.issues
        )
    return code, details, ((ERROR_METADATA, json.dumps(fields).encode()),)


def error_from_rpc(exc: grpc.RpcError, address: str = "") -> StoreError:
    """The domain error for a failed call (what the local store would have raised)."""
    code = exc.code() if hasattr(exc, "code") else grpc.StatusCode.UNKNOWN
    details = (exc.details() if hasattr(exc, "details") else "") or str(code)
    fields: dict = {}
    for k, v in (exc.trailing_metadata() if hasattr(exc, "trailing_metadata") else None) or ():
        if k == ERROR_METADATA:
            try:
                fields = json.loads(v)
            except ValueError:
                fields = {}
    where = f" at {address}" if address else ""
    if code == grpc.StatusCode.NOT_FOUND:
        return NotFound(details)
    if code == grpc.StatusCode.ALREADY_EXISTS:
        return AlreadyExists(details)
    if code == grpc.StatusCode.ABORTED:
        return VersionConflict(
            details, expected=int(fields.get("expected", 0)), actual=int(fields.get("actual", 0))
        )
    if code == grpc.StatusCode.INVALID_ARGUMENT:
        if "issues" in fields:
            issues = [Issue(p, m) for p, m in fields["issues"]]
            summary = "; ".join(str(i) for i in issues)
            return InvalidMemory(f"invalid memory ({len(issues)} error(s)): {summary}", issues)
        return InvalidRequest(details)
    if code == grpc.StatusCode.RESOURCE_EXHAUSTED:
        return InvalidRequest(f"message too large for the memory service{where}: {details}")
    if code == grpc.StatusCode.UNAUTHENTICATED:
        return Unauthorized(f"memory service{where}: {details}")
    if code in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED):
        return StoreUnavailable(f"memory service{where} unavailable: {details}")
    return StoreError(f"memory service{where}: {code.name}: {details}")

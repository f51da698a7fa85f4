"""``MemoryServicer``: pam.v1.MemoryService as a thin adapter over a ``MemoryStore``.

Proto in, one store call, proto out. Domain errors become status codes (NotFound ->
NOT_FOUND, AlreadyExists -> ALREADY_EXISTS, VersionConflict -> ABORTED, InvalidMemory and
InvalidRequest -> INVALID_ARGUMENT with every validation error in the details), with the
structured fields in trailing metadata for the Python client (``pam.memory.store_wire``).
"""

from __future__ import annotations

import functools
import json
import threading
from collections.abc import Callable, Iterator
from typing import Any

import grpc

from pam.memory.store import (
    InvalidMemory,
    InvalidRequest,
    MemoryDeleted,
    MemoryStore,
    MemoryVersion,
    StoreError,
    StoreUnavailable,
)
from pam.memory.store_wire import (
    author_from_pb,
    feedback_to_pb,
    info_to_pb,
    key_from_pb,
    key_to_pb,
    status_of,
    summary_to_pb,
    version_to_pb,
)
from pam.memory.validate import MemoryValidationError
from pam.memory.wire import from_proto
from pam.v1 import memory_pb2 as pb
from pam.v1 import memory_pb2_grpc as pb_grpc

SENT_CACHE = 64  # Watch messages kept for the next streams that send the same version


def _abort(context: grpc.ServicerContext, error: StoreError) -> None:
    code, details, trailers = status_of(error)
    context.set_trailing_metadata(trailers)
    context.abort(code, details)


def _domain(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the domain errors of a unary method into gRPC statuses."""

    @functools.wraps(fn)
    def wrapper(self: MemoryServicer, request: Any, context: grpc.ServicerContext) -> Any:
        try:
            return fn(self, request, context)
        except MemoryValidationError as exc:
            _abort(context, InvalidMemory(str(exc), exc.errors))
        except StoreError as exc:
            _abort(context, exc)

    return wrapper


def _memory(msg: pb.Memory) -> Any:
    """The domain memory of a request; InvalidMemory listing every error."""
    if msg.WhichOneof("kind") is None:
        raise InvalidRequest("memory is required (set either 'fsm' or 'list')")
    return from_proto(msg)


class MemoryServicer(pb_grpc.MemoryServiceServicer):
    """Serves one store. ``close()`` ends every open Watch stream with UNAVAILABLE."""

    def __init__(self, store: MemoryStore) -> None:
        self._store = store
        self._closing = threading.Event()
        self._watch_stops: set[threading.Event] = set()
        self._lock = threading.Lock()
        # The last versions sent to watchers, as messages: a new version goes to every
        # stream on its key, and building the message costs about a millisecond.
        self._sent: dict[tuple, pb.WatchEvent] = {}

    @_domain
    def CreateMemory(self, request: pb.CreateMemoryRequest, context: Any) -> pb.MemoryVersion:
        key = key_from_pb(request.key)
        memory = _memory(request.memory)
        author = author_from_pb(request.author)
        mv = self._store.create(key, memory, author=author, reason=request.reason)
        return version_to_pb(mv)

    @_domain
    def GetMemory(self, request: pb.GetMemoryRequest, context: Any) -> pb.MemoryVersion:
        if request.version < 0:
            raise InvalidRequest(f"version must be >= 0 (0 = latest), got {request.version}")
        key = key_from_pb(request.key)
        # the message built once per version (see _event), for watches and reads alike
        return self._event(self._store.get(key, request.version or None)).version

    @_domain
    def ListMemories(
        self, request: pb.ListMemoriesRequest, context: Any
    ) -> pb.ListMemoriesResponse:
        summaries = self._store.list(request.user or None)
        return pb.ListMemoriesResponse(memories=[summary_to_pb(s) for s in summaries])

    @_domain
    def UpdateMemory(self, request: pb.UpdateMemoryRequest, context: Any) -> pb.MemoryVersion:
        key = key_from_pb(request.key)
        memory = _memory(request.memory)
        mv = self._store.update(
            key,
            memory,
            expected_version=request.expected_version,
            author=author_from_pb(request.author),
            reason=request.reason,
        )
        return version_to_pb(mv)

    @_domain
    def DeleteMemory(
        self, request: pb.DeleteMemoryRequest, context: Any
    ) -> pb.DeleteMemoryResponse:
        n = self._store.delete(key_from_pb(request.key))
        return pb.DeleteMemoryResponse(versions_deleted=n)

    @_domain
    def History(self, request: pb.HistoryRequest, context: Any) -> pb.HistoryResponse:
        infos = self._store.history(key_from_pb(request.key))
        return pb.HistoryResponse(versions=[info_to_pb(i) for i in infos])

    @_domain
    def Diff(self, request: pb.DiffRequest, context: Any) -> pb.DiffResponse:
        key = key_from_pb(request.key)
        d = self._store.diff(key, request.from_version, request.to_version)
        title = f"{key}: version {request.from_version} -> {request.to_version}"
        return pb.DiffResponse(text=d.format(title), json=json.dumps(d.to_dict()))

    @_domain
    def Rollback(self, request: pb.RollbackRequest, context: Any) -> pb.MemoryVersion:
        key = key_from_pb(request.key)
        mv = self._store.rollback(
            key, request.version, author=author_from_pb(request.author), reason=request.reason
        )
        return version_to_pb(mv)

    @_domain
    def AddFeedback(self, request: pb.AddFeedbackRequest, context: Any) -> pb.FeedbackEntry:
        key = key_from_pb(request.key)
        entry = self._store.add_feedback(
            key, request.day, request.text, author=author_from_pb(request.author)
        )
        return feedback_to_pb(entry)

    @_domain
    def ListFeedback(
        self, request: pb.ListFeedbackRequest, context: Any
    ) -> pb.ListFeedbackResponse:
        if request.day < 0:
            raise InvalidRequest(f"feedback: day must be >= 0 (0 = every day), got {request.day}")
        entries = self._store.list_feedback(key_from_pb(request.key), request.day or None)
        return pb.ListFeedbackResponse(entries=[feedback_to_pb(e) for e in entries])

    def Watch(
        self, request: pb.WatchRequest, context: grpc.ServicerContext
    ) -> Iterator[pb.WatchEvent]:
        stop = threading.Event()
        context.add_callback(stop.set)  # the client cancelled or went away
        with self._lock:
            self._watch_stops.add(stop)
            if self._closing.is_set():
                stop.set()
        try:
            if request.after_version < 0:
                raise InvalidRequest(f"after_version must be >= 0, got {request.after_version}")
            key = key_from_pb(request.key)
            for event in self._store.watch(key, request.after_version, stop):
                if isinstance(event, MemoryDeleted):
                    yield pb.WatchEvent(deleted=key_to_pb(event.key))
                    return
                yield self._event(event)
            if self._closing.is_set():
                raise StoreUnavailable("the memory service is shutting down; reconnect")
        except StoreError as exc:
            _abort(context, exc)
        finally:
            with self._lock:
                self._watch_stops.discard(stop)

    def _event(self, mv: MemoryVersion) -> pb.WatchEvent:
        """The Watch message of a version, built once however many streams send it
        (versions are immutable: one (key, version, time) is always the same message)."""
        tag = (mv.key, mv.info.version, mv.info.created_at)
        event = self._sent.get(tag)  # (a dict read is atomic: no lock for the common case)
        if event is None:
            event = pb.WatchEvent(version=version_to_pb(mv))
            with self._lock:
                self._sent[tag] = event
                while len(self._sent) > SENT_CACHE:
                    self._sent.pop(next(iter(self._sent)))
        return event

    def close(self) -> None:
        """End open Watch streams (with UNAVAILABLE, so followers know to reconnect)."""
        with self._lock:
            self._closing.set()
            for stop in self._watch_stops:
                stop.set()

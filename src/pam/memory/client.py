"""``RemoteMemoryStore``: the ``MemoryStore`` Protocol over gRPC (the memory service's client).

It raises the same domain errors as the local store (NotFound, AlreadyExists,
VersionConflict, InvalidMemory with every Issue, InvalidRequest), plus
``StoreUnavailable`` (a ConnectionError) when the service cannot be reached and
``Unauthorized`` when a write lacks the right token. Callers cannot tell it from a
``SqliteMemoryStore`` except by latency.

Example::

    with RemoteMemoryStore("127.0.0.1:50051", token=os.environ.get("PAM_MEMORY_TOKEN")) as s:
        mv = s.get(MemoryKey("alice", "fsm"))
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import grpc

from pam.memory.diff import MemoryDiff
from pam.memory.diff import diff as memory_diff
from pam.memory.model import Memory
from pam.memory.store import (
    Author,
    FeedbackEntry,
    MemoryDeleted,
    MemoryKey,
    MemorySummary,
    MemoryVersion,
    VersionInfo,
    WatchEvent,
    check_after_version,
    check_author,
    check_day,
    check_feedback_text,
    check_reason,
    check_version,
)
from pam.memory.store_wire import (
    author_to_pb,
    error_from_rpc,
    feedback_from_pb,
    info_from_pb,
    key_from_pb,
    key_to_pb,
    summary_from_pb,
    version_from_pb,
)
from pam.memory.wire import to_proto
from pam.v1 import memory_pb2 as pb
from pam.v1 import memory_pb2_grpc as pb_grpc

DEFAULT_MAX_MESSAGE_BYTES = 4 * 1024 * 1024
# How often a watch checks its stop event while the stream is quiet.
_STOP_POLL_S = 0.25


class RemoteMemoryStore:
    """A memory store behind a memory service at ``address`` ('HOST:PORT').

    token: sent as ``authorization: Bearer <token>`` on every call (the service needs it
    for writes when it was started with one). tls_ca: a PEM file (or its bytes) with the
    certificate authority to trust; given, the channel uses TLS. tls_server_name: the name
    to check the certificate against when it differs from the host in ``address``.
    timeout: seconds per unary call (a watch has none).
    """

    def __init__(
        self,
        address: str,
        token: str | None = None,
        tls_ca: str | Path | bytes | None = None,
        timeout: float = 10.0,
        *,
        tls_server_name: str | None = None,
        max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES,
    ) -> None:
        self.address = address
        self.timeout = timeout
        options: list[tuple[str, Any]] = [
            ("grpc.max_receive_message_length", max_message_bytes),
            ("grpc.max_send_message_length", max_message_bytes),
        ]
        if tls_ca is not None:
            ca = tls_ca if isinstance(tls_ca, bytes) else Path(tls_ca).read_bytes()
            if tls_server_name:
                options.append(("grpc.ssl_target_name_override", tls_server_name))
            creds = grpc.ssl_channel_credentials(root_certificates=ca)
            self._channel = grpc.secure_channel(address, creds, options=options)
        else:
            self._channel = grpc.insecure_channel(address, options=options)
        self._stub = pb_grpc.MemoryServiceStub(self._channel)
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()

    def _call(self, method: Callable[..., Any], request: Any) -> Any:
        try:
            return method(request, timeout=self.timeout, metadata=self._metadata)
        except grpc.RpcError as exc:
            raise error_from_rpc(exc, self.address) from None

    # --- MemoryStore -------------------------------------------------------------------

    def create(
        self, key: MemoryKey, memory: Memory, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        req = pb.CreateMemoryRequest(
            key=key_to_pb(key),
            memory=to_proto(memory),
            author=author_to_pb(check_author(author)),
            reason=check_reason(reason),
        )
        return version_from_pb(self._call(self._stub.CreateMemory, req))

    def get(self, key: MemoryKey, version: int | None = None) -> MemoryVersion:
        v = 0 if version is None else check_version(version)
        req = pb.GetMemoryRequest(key=key_to_pb(key), version=v)
        return version_from_pb(self._call(self._stub.GetMemory, req))

    def list(self, user: str | None = None) -> Sequence[MemorySummary]:
        resp = self._call(self._stub.ListMemories, pb.ListMemoriesRequest(user=user or ""))
        return [summary_from_pb(s) for s in resp.memories]

    def update(
        self,
        key: MemoryKey,
        memory: Memory,
        *,
        expected_version: int,
        author: Author = "person",
        reason: str = "",
    ) -> MemoryVersion:
        req = pb.UpdateMemoryRequest(
            key=key_to_pb(key),
            memory=to_proto(memory),
            expected_version=check_version(expected_version, "expected_version"),
            author=author_to_pb(check_author(author)),
            reason=check_reason(reason),
        )
        return version_from_pb(self._call(self._stub.UpdateMemory, req))

    def delete(self, key: MemoryKey) -> int:
        resp = self._call(self._stub.DeleteMemory, pb.DeleteMemoryRequest(key=key_to_pb(key)))
        return resp.versions_deleted

    def history(self, key: MemoryKey) -> Sequence[VersionInfo]:
        resp = self._call(self._stub.History, pb.HistoryRequest(key=key_to_pb(key)))
        return [info_from_pb(i) for i in resp.versions]

    def diff(self, key: MemoryKey, a: int, b: int) -> MemoryDiff:
        # The Diff RPC returns text and JSON for tools like grpcurl; a Python caller gets the
        # same MemoryDiff object as from the local store, computed from the two versions.
        return memory_diff(self.get(key, a).memory, self.get(key, b).memory)

    def diff_text(self, key: MemoryKey, a: int, b: int) -> tuple[str, str]:
        """The server-side diff as (text, json), what the Diff RPC returns."""
        req = pb.DiffRequest(key=key_to_pb(key), from_version=a, to_version=b)
        resp = self._call(self._stub.Diff, req)
        return resp.text, resp.json

    def rollback(
        self, key: MemoryKey, version: int, *, author: Author = "person", reason: str = ""
    ) -> MemoryVersion:
        req = pb.RollbackRequest(
            key=key_to_pb(key),
            version=check_version(version),
            author=author_to_pb(check_author(author)),
            reason=check_reason(reason),
        )
        return version_from_pb(self._call(self._stub.Rollback, req))

    def watch(
        self, key: MemoryKey, after_version: int = 0, stop: threading.Event | None = None
    ) -> Iterator[WatchEvent]:
        return self._follow(key, check_after_version(after_version), stop)

    def _follow(
        self, key: MemoryKey, after: int, stop: threading.Event | None
    ) -> Iterator[WatchEvent]:
        req = pb.WatchRequest(key=key_to_pb(key), after_version=after)
        call = self._stub.Watch(req, metadata=self._metadata)
        finished = threading.Event()
        if stop is not None:

            def cancel_on_stop() -> None:
                while not finished.is_set():
                    if stop.wait(_STOP_POLL_S):
                        call.cancel()
                        return

            threading.Thread(target=cancel_on_stop, name="memory-watch-stop", daemon=True).start()
        try:
            for event in call:
                if event.WhichOneof("event") == "deleted":
                    yield MemoryDeleted(key_from_pb(event.deleted))
                    return
                yield version_from_pb(event.version)
        except grpc.RpcError as exc:
            if stop is not None and stop.is_set() and exc.code() == grpc.StatusCode.CANCELLED:
                return
            raise error_from_rpc(exc, self.address) from None
        finally:
            finished.set()
            call.cancel()

    def add_feedback(
        self, key: MemoryKey, day: int, text: str, *, author: Author = "person"
    ) -> FeedbackEntry:
        req = pb.AddFeedbackRequest(
            key=key_to_pb(key),
            day=check_day(day),
            text=check_feedback_text(text),
            author=author_to_pb(check_author(author)),
        )
        return feedback_from_pb(self._call(self._stub.AddFeedback, req))

    def list_feedback(self, key: MemoryKey, day: int | None = None) -> Sequence[FeedbackEntry]:
        req = pb.ListFeedbackRequest(key=key_to_pb(key), day=0 if day is None else check_day(day))
        return [feedback_from_pb(e) for e in self._call(self._stub.ListFeedback, req).entries]

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> RemoteMemoryStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

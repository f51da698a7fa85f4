"""The gRPC server of the memory service: the servicer, health checking, reflection, auth, TLS.

``MemoryServer`` builds and owns everything (usable in-process by tests); ``run`` is the
foreground loop of ``pam serve memory``: start, print the bound address, stop gracefully
on SIGTERM or SIGINT.
"""

from __future__ import annotations

import hmac
import sys
from concurrent import futures
from typing import Any, TextIO

import grpc

from pam.grpc_server import GrpcServer, run_until_stopped
from pam.memory.store import MemoryStore, open_store
from pam.v1 import memory_pb2, memory_pb2_grpc
from pam_memory_service.config import MemoryServiceConfig
from pam_memory_service.servicer import MemoryServicer

SERVICE_NAME = memory_pb2.DESCRIPTOR.services_by_name["MemoryService"].full_name
# The methods that change state; only these need the bearer token.
WRITE_METHODS = frozenset(
    f"/{SERVICE_NAME}/{m}"
    for m in ("CreateMemory", "UpdateMemory", "DeleteMemory", "Rollback", "AddFeedback")
)


class BearerTokenInterceptor(grpc.ServerInterceptor):
    """Refuses ``methods`` with UNAUTHENTICATED unless 'authorization: Bearer <token>' is sent.

    The scheme is matched case-insensitively and may be followed by several spaces (RFC
    7235: 'bearer', 'BEARER' are the same scheme); the token itself is compared exactly,
    in constant time.
    """

    def __init__(self, token: str, methods: frozenset[str] = WRITE_METHODS) -> None:
        self._expected = token.encode()
        self._methods = methods

        def deny(request: Any, context: grpc.ServicerContext) -> None:
            context.abort(
                grpc.StatusCode.UNAUTHENTICATED,
                "this write needs 'authorization: Bearer <token>' (pam memory --token)",
            )

        self._deny = grpc.unary_unary_rpc_method_handler(deny)

    def intercept_service(self, continuation: Any, details: grpc.HandlerCallDetails) -> Any:
        if details.method in self._methods:
            sent = dict(details.invocation_metadata or ()).get("authorization", "")
            if not hmac.compare_digest(_bearer_token(sent), self._expected):
                return self._deny
        return continuation(details)


def _bearer_token(header: str | bytes) -> bytes:
    """The credentials of an 'authorization' value whose scheme is Bearer, else b''."""
    if isinstance(header, bytes):
        header = header.decode("latin-1")
    scheme, _, credentials = str(header).strip().partition(" ")
    if scheme.lower() != "bearer":
        return b""
    return credentials.strip(" ").encode("utf-8", "surrogateescape")


class MemoryServer(GrpcServer):
    """A memory service on ``config.addr``; ``store`` defaults to ``config.db`` (owned)."""

    SERVICE_NAME = SERVICE_NAME

    def __init__(self, config: MemoryServiceConfig, store: MemoryStore | None = None) -> None:
        self.config = config
        self._owns_store = store is None
        self.store: MemoryStore = store or open_store(config.db)
        self.servicer = MemoryServicer(self.store)
        size = config.max_message_bytes
        interceptors = [BearerTokenInterceptor(config.token)] if config.token else []
        server = grpc.server(
            futures.ThreadPoolExecutor(max_workers=config.max_workers, thread_name_prefix="memory"),
            interceptors=interceptors,
            options=[
                ("grpc.max_receive_message_length", size),
                ("grpc.max_send_message_length", size),
            ],
        )
        memory_pb2_grpc.add_MemoryServiceServicer_to_server(self.servicer, server)
        creds = None
        if config.tls:
            creds = grpc.ssl_server_credentials(
                [(config.tls_key.read_bytes(), config.tls_cert.read_bytes())]  # type: ignore[union-attr]
            )
        self._listen(server, config.addr, config.grace_s, creds)

    def _end_streams(self) -> None:
        self.servicer.close()  # ends every WatchMemory stream

    def _release(self) -> None:
        if self._owns_store:
            self.store.close()


def run(config: MemoryServiceConfig, out: TextIO = sys.stdout, err: TextIO = sys.stderr) -> int:
    """Serve until SIGTERM or SIGINT, then stop gracefully; the exit status is 0.

    Writes open to the network (a non-loopback address without a token) are warned about
    on ``err``, in one line, before the service starts.
    """
    if (warning := config.open_writes_warning) is not None:
        print(warning, file=err, flush=True)
    return run_until_stopped(
        "memory",
        lambda: MemoryServer(config),
        lambda server: (
            f"memory service listening on {server.address}"
            f" (db {config.db_label}, tls {'on' if config.tls else 'off'},"
            f" token {'required for writes' if config.token else 'off'})"
        ),
        out,
    )

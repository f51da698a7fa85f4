"""The gRPC server of the memory service: the servicer, health checking, reflection, auth, TLS.

``MemoryServer`` builds and owns everything (usable in-process by tests); ``run`` is the
foreground loop of ``pam serve memory``: start, print the bound address, stop gracefully
on SIGTERM or SIGINT.
"""

from __future__ import annotations

import hmac
import sys
import threading
from concurrent import futures
from typing import Any, TextIO

import grpc
from grpc_health.v1 import health, health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection

from pam.bus.service import stop_on_signals
from pam.memory.sqlite_store import SqliteMemoryStore
from pam.memory.store import MemoryStore
from pam.v1 import memory_pb2, memory_pb2_grpc
from pam_memory_service.config import MemoryServiceConfig, split_addr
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


class MemoryServer:
    """A memory service on ``config.addr``; ``store`` defaults to ``config.db`` (owned)."""

    def __init__(self, config: MemoryServiceConfig, store: MemoryStore | None = None) -> None:
        self.config = config
        self._owns_store = store is None
        self.store: MemoryStore = store or SqliteMemoryStore(config.db)
        self.servicer = MemoryServicer(self.store)
        self.health = health.HealthServicer()
        size = config.max_message_bytes
        interceptors = [BearerTokenInterceptor(config.token)] if config.token else []
        self._server = grpc.server(
            futures.ThreadPoolExecutor(max_workers=config.max_workers, thread_name_prefix="memory"),
            interceptors=interceptors,
            options=[
                ("grpc.max_receive_message_length", size),
                ("grpc.max_send_message_length", size),
            ],
        )
        memory_pb2_grpc.add_MemoryServiceServicer_to_server(self.servicer, self._server)
        health_pb2_grpc.add_HealthServicer_to_server(self.health, self._server)
        reflection.enable_server_reflection(
            (SERVICE_NAME, health.SERVICE_NAME, reflection.SERVICE_NAME), self._server
        )
        if config.tls:
            creds = grpc.ssl_server_credentials(
                [(config.tls_key.read_bytes(), config.tls_cert.read_bytes())]  # type: ignore[union-attr]
            )
            self.port = self._server.add_secure_port(config.addr, creds)
        else:
            self.port = self._server.add_insecure_port(config.addr)
        if not self.port:
            raise OSError(f"cannot listen on {config.addr}")
        self.address = f"{split_addr(config.addr)[0]}:{self.port}"
        self._stopped = threading.Event()

    def start(self) -> MemoryServer:
        self._server.start()
        for name in ("", SERVICE_NAME):
            self.health.set(name, health_pb2.HealthCheckResponse.SERVING)
        return self

    def stop(self, grace: float | None = None) -> None:
        """Report NOT_SERVING, end watches, let unary calls finish for ``grace`` s, close."""
        if self._stopped.is_set():
            return
        self._stopped.set()
        self.health.enter_graceful_shutdown()
        self.servicer.close()
        self._server.stop(self.config.grace_s if grace is None else grace).wait()
        if self._owns_store:
            self.store.close()

    def __enter__(self) -> MemoryServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop(0)


def run(config: MemoryServiceConfig, out: TextIO = sys.stdout, err: TextIO = sys.stderr) -> int:
    """Serve until SIGTERM or SIGINT, then stop gracefully; the exit status is 0.

    Writes open to the network (a non-loopback address without a token) are warned about
    on ``err``, in one line, before the service starts.
    """
    if (warning := config.open_writes_warning) is not None:
        print(warning, file=err, flush=True)
    with stop_on_signals() as stop:
        server = MemoryServer(config).start()
        try:
            print(
                f"memory service listening on {server.address}"
                f" (db {config.db}, tls {'on' if config.tls else 'off'},"
                f" token {'required for writes' if config.token else 'off'})",
                file=out,
                flush=True,
            )
            stop.wait()
            print("memory service stopping", file=out, flush=True)
        finally:
            server.stop()
    return 0

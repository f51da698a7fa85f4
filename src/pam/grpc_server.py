"""What every PAM gRPC server shares: health checking and reflection, binding, the
start/stop sequence and the foreground loop of ``pam serve NAME``.

A service's server builds its ``grpc.server`` and adds its servicer, then calls
``GrpcServer._listen``; it overrides ``_end_streams`` and ``_release`` for what it owns.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from typing import ClassVar, Self, TextIO

import grpc
from grpc_health.v1 import health, health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection

from pam.address import split_addr
from pam.bus.service import stop_on_signals, wait_for_stop


class GrpcServer:
    """A gRPC service with grpc.health.v1 and reflection; a context manager (stops with no grace)."""

    SERVICE_NAME: ClassVar[str]  # the full proto name, e.g. 'pam.v1.MemoryService'

    def _listen(
        self,
        server: grpc.Server,
        addr: str,
        grace_s: float,
        credentials: grpc.ServerCredentials | None = None,
    ) -> None:
        """Add health checking and reflection to ``server`` and bind ``addr`` (OSError if it
        cannot); ``grace_s`` is what in-flight calls get on ``stop()``."""
        self._server = server
        self._grace_s = grace_s
        self.health = health.HealthServicer()
        health_pb2_grpc.add_HealthServicer_to_server(self.health, server)
        reflection.enable_server_reflection(
            (self.SERVICE_NAME, health.SERVICE_NAME, reflection.SERVICE_NAME), server
        )
        if credentials is not None:
            self.port = server.add_secure_port(addr, credentials)
        else:
            self.port = server.add_insecure_port(addr)
        if not self.port:
            raise OSError(f"cannot listen on {addr}")
        self.address = f"{split_addr(addr)[0]}:{self.port}"
        self._stopped = threading.Event()

    def start(self) -> Self:
        """Accept calls and report SERVING (for the server and for ``SERVICE_NAME``)."""
        self._server.start()
        for name in ("", self.SERVICE_NAME):
            self.health.set(name, health_pb2.HealthCheckResponse.SERVING)
        return self

    def stop(self, grace: float | None = None) -> None:
        """Report NOT_SERVING, end open streams, let unary calls finish for ``grace`` s (the
        configured grace by default), release what the server owns. Idempotent."""
        if self._stopped.is_set():
            return
        self._stopped.set()
        self.health.enter_graceful_shutdown()
        self._end_streams()
        self._server.stop(self._grace_s if grace is None else grace).wait()
        self._release()

    def _end_streams(self) -> None:
        """End the streaming calls (watches), which would otherwise outlast the grace."""

    def _release(self) -> None:
        """Close what the server owns, once no call runs."""

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop(0)


def run_until_stopped(
    name: str,
    make_server: Callable[[], GrpcServer],
    banner: Callable[[GrpcServer], str],
    out: TextIO = sys.stdout,
) -> int:
    """Start the server, print ``banner`` (it names the bound address), serve until SIGTERM
    or SIGINT, print '<name> service stopping', stop gracefully; the exit status is 0."""
    with stop_on_signals() as stop:
        server = make_server().start()
        try:
            print(banner(server), file=out, flush=True)
            wait_for_stop(stop)
            print(f"{name} service stopping", file=out, flush=True)
        finally:
            server.stop()
    return 0

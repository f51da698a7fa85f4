"""``RemoteExecutor``: the :class:`~pam.executor.executor.TaskExecutor` Protocol over gRPC.

It is the executor service's client (``pam serve executor``): the same calls and the same
status records as the local :class:`~pam.executor.executor.Executor`. Unknown task ids
raise ``KeyError`` (NOT_FOUND); an unreachable service raises ``ConnectionError``.

Example::

    with RemoteExecutor("127.0.0.1:50061", catalog=builtin_catalog("scenario_a")) as ex:
        stream = ex.watch()
        status = ex.dispatch("Pick up the milk and place it next to the person.", 1)
"""

from __future__ import annotations

import threading

import grpc

from pam.executor.status import TaskStatus
from pam.executor.watch import Subscription
from pam.executor.wire import status_from_pb
from pam.memory.catalog import TaskCatalog
from pam.v1 import executor_pb2 as pb
from pam.v1 import executor_pb2_grpc as pb_grpc


def _error(exc: grpc.RpcError, what: str) -> Exception:
    code = exc.code() if hasattr(exc, "code") else None
    if code is grpc.StatusCode.NOT_FOUND:
        return KeyError(exc.details())
    if code in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED):
        return ConnectionError(f"executor service unavailable during {what}: {exc.details()}")
    return RuntimeError(f"executor service {what} failed: {code}: {exc.details()}")


class RemoteStream(Subscription):
    """A ``WatchTasks`` stream as a :class:`~pam.executor.watch.StatusStream`.

    The constructor returns once the server has registered the stream (it sends its
    initial metadata first), so no status change after :meth:`RemoteExecutor.watch` is lost.
    """

    def __init__(self, stub: pb_grpc.ExecutorServiceStub, index_of, timeout: float) -> None:
        super().__init__()
        self._call = stub.WatchTasks(pb.WatchTasksRequest())
        self._index_of = index_of
        try:
            self._call.initial_metadata()  # blocks until the server subscribed
        except grpc.RpcError as exc:
            raise _error(exc, "WatchTasks") from None
        self._reader = threading.Thread(target=self._read, name="executor-watch", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        try:
            for msg in self._call:
                self.put(status_from_pb(msg, self._index_of(msg.action)))
        except grpc.RpcError:
            pass  # cancelled by close(), or the server went away: the stream ends
        finally:
            super().close()

    def close(self) -> None:
        """Cancel the call; the stream ends once the statuses already received are read."""
        self._call.cancel()


class RemoteExecutor:
    """The executor service at ``address`` ('HOST:PORT').

    ``catalog`` (optional) fills ``TaskStatus.task_index`` from the action string, which
    the wire status does not carry; without it the index is -1.
    """

    def __init__(
        self, address: str, catalog: TaskCatalog | None = None, timeout: float = 10.0
    ) -> None:
        self.address = address
        self._catalog = catalog
        self._timeout = timeout
        self._channel = grpc.insecure_channel(address)
        self._stub = pb_grpc.ExecutorServiceStub(self._channel)

    def _index_of(self, action: str) -> int:
        if self._catalog is None:
            return -1
        index = self._catalog.index_of(action)
        return -1 if index is None else index

    def dispatch(
        self, action: str, task_index: int = -1, request_id: str = "", reason: str = ""
    ) -> TaskStatus:
        request = pb.DispatchRequest(
            action=action, task_index=task_index, request_id=request_id, reason=reason
        )
        try:
            msg = self._stub.Dispatch(request, timeout=self._timeout)
        except grpc.RpcError as exc:
            raise _error(exc, "Dispatch") from None
        return status_from_pb(msg, self._index_of(msg.action))

    def cancel(self, task_id: str) -> TaskStatus:
        try:
            msg = self._stub.Cancel(pb.CancelRequest(task_id=task_id), timeout=self._timeout)
        except grpc.RpcError as exc:
            raise _error(exc, "Cancel") from None
        return status_from_pb(msg, self._index_of(msg.action))

    def watch(self) -> RemoteStream:
        return RemoteStream(self._stub, self._index_of, self._timeout)

    def status(self, task_id: str) -> TaskStatus:
        try:
            msg = self._stub.GetTask(pb.GetTaskRequest(task_id=task_id), timeout=self._timeout)
        except grpc.RpcError as exc:
            raise _error(exc, "GetTask") from None
        return status_from_pb(msg, self._index_of(msg.action))

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> RemoteExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

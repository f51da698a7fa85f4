"""``ExecutorServicer``: pam.v1.ExecutorService as a thin adapter over a ``TaskExecutor``.

Proto in, one executor call, proto out. An unknown task id is NOT_FOUND; refusals are not
errors but REFUSED statuses with their reason.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import grpc

from pam.executor.interface import TaskExecutor
from pam.executor.wire import status_to_pb
from pam.v1 import executor_pb2 as pb
from pam.v1 import executor_pb2_grpc as pb_grpc


class ExecutorServicer(pb_grpc.ExecutorServiceServicer):
    """Serves one executor."""

    def __init__(self, executor: TaskExecutor) -> None:
        self._executor = executor

    def Dispatch(self, request: pb.DispatchRequest, context: Any) -> pb.TaskStatus:
        status = self._executor.dispatch(
            request.action, request.task_index, request.request_id, request.reason
        )
        return status_to_pb(status)

    def Cancel(self, request: pb.CancelRequest, context: grpc.ServicerContext) -> pb.TaskStatus:
        return self._known(context, self._executor.cancel, request.task_id)

    def GetTask(self, request: pb.GetTaskRequest, context: grpc.ServicerContext) -> pb.TaskStatus:
        return self._known(context, self._executor.status, request.task_id)

    @staticmethod
    def _known(context: grpc.ServicerContext, call, task_id: str) -> pb.TaskStatus:
        """``call(task_id)`` as a proto status; NOT_FOUND for an id the executor never had."""
        try:
            return status_to_pb(call(task_id))
        except KeyError:
            context.abort(grpc.StatusCode.NOT_FOUND, f"no task {task_id!r}")
            raise  # unreachable: abort raises

    def WatchTasks(
        self, request: pb.WatchTasksRequest, context: grpc.ServicerContext
    ) -> Iterator[pb.TaskStatus]:
        stream = self._executor.watch()
        context.add_callback(stream.close)  # the client went away: end the iteration
        # Headers first: the client's watch() returns once it has them, so it knows it is
        # subscribed before it dispatches.
        context.send_initial_metadata(())
        for status in stream:
            yield status_to_pb(status)

"""Status streams: one subscriber's queue of task status changes.

:class:`StatusStream` is what ``TaskExecutor.watch`` returns, locally and over gRPC: iterate
it to get each :class:`~pam.executor.status.TaskStatus` as it happens; iteration ends after
:meth:`StatusStream.close` (from any thread) or when the executor shuts down.
"""

from __future__ import annotations

import queue
from collections.abc import Callable, Iterator
from typing import Protocol

from pam.executor.status import TaskStatus

_END = object()


class StatusStream(Protocol):
    """An iterator of status changes that the caller can close."""

    def __iter__(self) -> Iterator[TaskStatus]: ...

    def __next__(self) -> TaskStatus: ...

    def get(self, timeout: float | None = None) -> TaskStatus | None:
        """The next status, or ``None`` when ``timeout`` s pass or the stream ended."""
        ...

    def close(self) -> None: ...


class Subscription:
    """The local :class:`StatusStream`: an unbounded queue fed by the executor."""

    def __init__(self, on_close: Callable[[Subscription], None] | None = None) -> None:
        self._queue: queue.Queue[object] = queue.Queue()
        self._on_close = on_close
        self._ended = False

    def put(self, status: TaskStatus) -> None:
        """Deliver ``status`` (the executor calls this)."""
        self._queue.put(status)

    def __iter__(self) -> Iterator[TaskStatus]:
        return self

    def __next__(self) -> TaskStatus:
        if self._ended:
            raise StopIteration
        item = self._queue.get()
        if item is _END:
            self._ended = True
            raise StopIteration
        assert isinstance(item, TaskStatus)
        return item

    def get(self, timeout: float | None = None) -> TaskStatus | None:
        if self._ended:
            return None
        try:
            item = self._queue.get(timeout=timeout)
        except queue.Empty:
            return None
        if item is _END:
            self._ended = True
            return None
        assert isinstance(item, TaskStatus)
        return item

    def close(self) -> None:
        """End the stream: iteration stops once the statuses already queued are read."""
        if self._on_close is not None:
            self._on_close(self)
            self._on_close = None
        self._queue.put(_END)

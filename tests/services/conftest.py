"""Fixtures for the service tests: free ports, a bus peer for the test, service processes."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from pam.bus.session import ZenohConfig, open_session


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ep(port: int) -> str:
    return f"tcp/127.0.0.1:{port}"


class Proc:
    """A ``pam serve ...`` child with its output in a file (read it when a test fails)."""

    def __init__(self, args: list[str], log: Path, env: dict[str, str] | None = None) -> None:
        self.args = args
        self.log = log
        self._fh = log.open("w")
        full_env = {**os.environ, "PYTHONUNBUFFERED": "1", "MUJOCO_GL": "egl", **(env or {})}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "pam.cli.main", *args],
            stdout=self._fh,
            stderr=subprocess.STDOUT,
            env=full_env,
        )

    def output(self) -> str:
        self._fh.flush()
        return self.log.read_text()

    def terminate(self, timeout: float = 15.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout)

    def kill(self) -> int:
        if self.proc.poll() is None:
            self.proc.kill()
        return self.proc.wait()

    def close(self) -> None:
        self.kill()
        self._fh.close()


@pytest.fixture
def spawn(tmp_path: Path) -> Iterator[Callable[..., Proc]]:
    """Start service processes; every one still running at the end is killed."""
    procs: list[Proc] = []

    def start(name: str, *args: str, env: dict[str, str] | None = None) -> Proc:
        p = Proc(list(args), tmp_path / f"{name}-{len(procs)}.log", env)
        procs.append(p)
        return p

    yield start
    for p in procs:
        p.close()


@pytest.fixture
def hub() -> Iterator[tuple]:
    """The test's own Zenoh peer, listening on a free loopback port (multicast off)."""
    port = free_port()
    with open_session(ZenohConfig(listen=(ep(port),))) as session:
        yield session, port


class Seen:
    """Messages a callback subscriber received, with an Event per condition to wait on."""

    def __init__(self) -> None:
        self.items: list = []
        self._lock = threading.Lock()
        self._cond = threading.Condition(self._lock)

    def add(self, item: object) -> None:
        with self._cond:
            self.items.append(item)
            self._cond.notify_all()

    def wait(self, predicate: Callable[[list], bool], timeout: float) -> bool:
        """Block until ``predicate(items)`` holds (re-checked on each arrival)."""
        with self._cond:
            return self._cond.wait_for(lambda: predicate(self.items), timeout)


def watch_health(session, robot: str) -> Seen:
    """A liveliness subscriber on pam/<robot>/health/*: (key, alive) per change."""
    import zenoh

    seen = Seen()
    session.liveliness().declare_subscriber(
        f"pam/{robot}/health/*",
        lambda s: seen.add((str(s.key_expr), s.kind == zenoh.SampleKind.PUT)),
        history=True,
    )
    return seen


def alive(seen: Seen, key: str) -> Callable[[list], bool]:
    def check(items: list) -> bool:
        state = [a for k, a in items if k == key]
        return bool(state) and state[-1]

    return check


def gone(seen: Seen, key: str) -> Callable[[list], bool]:
    def check(items: list) -> bool:
        state = [a for k, a in items if k == key]
        return bool(state) and not state[-1]

    return check

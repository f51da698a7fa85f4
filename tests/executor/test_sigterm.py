"""SIGTERM stops ``pam serve executor`` promptly, even mid-task and whichever thread gets it.

A signal sent to a process is delivered to one of its threads, gRPC's and Zenoh's native
ones included; Python runs the handler only when the main thread runs bytecode. A main
thread asleep in ``Event.wait()`` without a timeout therefore ignored a SIGTERM that landed
on another thread (seen in a live run: the executor had to be killed). The test sends it
both ways, to the process and to one of its native threads (tgkill), while a task runs.
"""

from __future__ import annotations

import ctypes
import os
import platform
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pam.executor.client import RemoteExecutor
from pam.executor.status import Phase
from pam.memory.catalog import builtin_catalog
from tests.services.conftest import free_port

TGKILL = {"x86_64": 234, "aarch64": 131}.get(platform.machine())


def tgkill(pid: int, tid: int, sig: int) -> None:
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.syscall(TGKILL, pid, tid, sig) != 0:
        raise OSError(ctypes.get_errno(), "tgkill failed")


@pytest.mark.parametrize("to", ["process", "a native thread"])
def test_sigterm_mid_task_exits_at_once(to: str, tmp_path: Path) -> None:
    if to != "process" and (TGKILL is None or not Path("/proc/self/task").is_dir()):
        pytest.skip("needs Linux's tgkill")
    addr = f"127.0.0.1:{free_port()}"
    log = tmp_path / "executor.log"
    with log.open("w") as fh:
        proc = subprocess.Popen(
            [sys.executable, "-m", "pam.cli.main", "serve", "executor", "--addr", addr],
            stdout=fh,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PYTHONUNBUFFERED": "1", "MUJOCO_GL": "egl"},
        )
    try:
        deadline = time.monotonic() + 90
        while "listening on" not in log.read_text() and time.monotonic() < deadline:
            assert proc.poll() is None, log.read_text()
            time.sleep(0.1)
        catalog = builtin_catalog("scenario_a")
        with RemoteExecutor(addr, catalog, timeout=10) as executor:
            stream = executor.watch()
            status = executor.dispatch(catalog[0].action, 0, "sigterm-test")
            assert status.phase is Phase.ACCEPTED, status
            while (s := stream.get(timeout=30)) is not None and s.phase is not Phase.RUNNING:
                pass
            assert s is not None and s.phase is Phase.RUNNING  # a task is under way
            t0 = time.monotonic()
            if to == "process":
                proc.send_signal(signal.SIGTERM)
            else:
                threads = [int(t) for t in os.listdir(f"/proc/{proc.pid}/task")]
                tgkill(proc.pid, max(t for t in threads if t != proc.pid), signal.SIGTERM)
            rc = proc.wait(timeout=10)
            took = time.monotonic() - t0
            stream.close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert rc == 0, log.read_text()
    assert took < 2.5, took
    assert "executor service stopping" in log.read_text()

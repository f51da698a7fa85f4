"""``ServiceProcess``: the memory service as a child process, for tests, benchmarks and demos.

Starts ``python -m pam.cli.main serve memory --addr 127.0.0.1:0 ...`` and waits for its
'listening on HOST:PORT' line (no sleeps, no port guessing), so the caller gets the
address the server actually bound.
"""

from __future__ import annotations

import os
import re
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path

_READY = re.compile(r"listening on (\S+:\d+)")


class ServiceProcess:
    """A running ``pam serve memory`` child. Use as a context manager; it is killed on exit."""

    def __init__(
        self,
        db: str | Path,
        *extra_args: str,
        addr: str = "127.0.0.1:0",
        python: str = sys.executable,
        startup_timeout_s: float = 20.0,
    ) -> None:
        cmd = [python, "-m", "pam.cli.main", "serve", "memory", "--db", str(db), "--addr", addr]
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen(
            [*cmd, *extra_args], stdout=subprocess.PIPE, text=True, env=env
        )
        self.address = self._wait_ready(startup_timeout_s)

    def _wait_ready(self, timeout_s: float) -> str:
        assert self.proc.stdout is not None
        deadline = time.monotonic() + timeout_s
        seen: list[str] = []
        with selectors.DefaultSelector() as sel:
            sel.register(self.proc.stdout, selectors.EVENT_READ)
            while (left := deadline - time.monotonic()) > 0:
                if not sel.select(left):
                    break
                line = self.proc.stdout.readline()
                if not line:  # the process exited
                    break
                seen.append(line)
                if m := _READY.search(line):
                    return m.group(1)
        self.kill()
        raise RuntimeError(
            f"memory service did not start (exit status {self.proc.poll()}); output: {''.join(seen)!r}"
        )

    @property
    def pid(self) -> int:
        return self.proc.pid

    def terminate(self, timeout_s: float = 10.0) -> int:
        """SIGTERM and wait: the graceful path. Returns the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout_s)

    def kill(self) -> int:
        """SIGKILL and wait: the crash path."""
        if self.proc.poll() is None:
            self.proc.kill()
        return self.proc.wait()

    def __enter__(self) -> ServiceProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.kill()
        if self.proc.stdout is not None:
            self.proc.stdout.close()

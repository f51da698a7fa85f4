"""Starting and stopping the stack's processes: each a real ``pam serve NAME`` command."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Proc:
    """One service process, its log file, and how to tell it is up."""

    name: str
    argv: list[str]
    log: Path
    ready: str | None = None  # a line its log prints once it serves
    popen: subprocess.Popen | None = field(default=None, repr=False)

    def start(self, env: dict[str, str] | None = None) -> Proc:
        self.log.parent.mkdir(parents=True, exist_ok=True)
        fh = self.log.open("ab")
        self.popen = subprocess.Popen(
            self.argv,
            stdout=fh,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env={**os.environ, **(env or {})},
        )
        fh.close()
        return self

    def wait_ready(self, timeout: float = 60.0) -> None:
        if self.ready is None:
            return
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.ready in self.log.read_text(errors="replace"):
                return
            if self.popen is not None and self.popen.poll() is not None:
                raise RuntimeError(
                    f"{self.name} exited with {self.popen.returncode}; see {self.log}"
                )
            time.sleep(0.05)
        raise RuntimeError(
            f"{self.name} did not become ready within {timeout:.0f} s; see {self.log}"
        )

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGTERM, then SIGKILL if it does not stop; the exit status (None if never started)."""
        p = self.popen
        if p is None:
            return None
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        return p.returncode


def pam_cmd(*args: str) -> list[str]:
    """``pam ARGS`` with this interpreter, so the demo uses the venv it runs in."""
    return [sys.executable, "-m", "pam.cli.main", *args]

"""Fixtures for the CLI tests: a real memory service process and a runner for ``pam``."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from pam_memory_service.process import ServiceProcess

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "memories"
Pam = Callable[..., subprocess.CompletedProcess]


def run_pam(
    *args: str, env: dict[str, str] | None = None, timeout: float = 30
) -> subprocess.CompletedProcess:
    """Run ``pam ARGS`` in a fresh interpreter and capture its outputs."""
    return subprocess.run(
        [sys.executable, "-m", "pam.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServiceProcess]:
    """One service per test module; tests keep apart by using their own user names."""
    with ServiceProcess(tmp_path_factory.mktemp("cli") / "memory.db") as proc:
        yield proc


@pytest.fixture
def pam(service: ServiceProcess) -> Pam:
    """``pam memory --addr <the service> ARGS``."""

    def run(*args: str, **kw) -> subprocess.CompletedProcess:
        return run_pam("memory", "--addr", service.address, *args, **kw)

    return run


@pytest.fixture
def examples() -> Path:
    return EXAMPLES

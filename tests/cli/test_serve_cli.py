"""``pam serve``: configuration errors, a missing service package, a graceful stop."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from pam_memory_service.process import ServiceProcess

from pam.memory.client import RemoteMemoryStore
from tests.cli.conftest import run_pam


def test_bad_config_exits_2_with_the_value(tmp_path: Path) -> None:
    r = run_pam("serve", "memory", "--db", "/no/such/dir/m.db")
    assert (
        r.returncode == 2
        and r.stderr.strip() == "pam: error: serve memory: db folder does not exist: '/no/such/dir'"
    )
    r = run_pam("serve", "memory", "--db", str(tmp_path / "m.db"), "--addr", "localhost:99999")
    assert r.returncode == 2 and "got 99999" in r.stderr
    r = run_pam("serve", "memory", "--db", str(tmp_path / "m.db"), "--tls-cert", "c.pem")
    assert r.returncode == 2 and "tls_cert and tls_key go together" in r.stderr


def test_missing_service_package_is_a_clear_error(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['pam_memory_service.config'] = None\n"
        "from pam.cli.main import main\n"
        f"sys.exit(main(['serve', 'memory', '--db', {str(tmp_path / 'm.db')!r}]))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert r.returncode == 1 and "pip install -e services/memory" in r.stderr


def test_sigterm_stops_gracefully(
    tmp_path: Path,
) -> None:
    with ServiceProcess(tmp_path / "m.db") as proc:
        with RemoteMemoryStore(proc.address, timeout=5) as store:
            assert list(store.list()) == []
        assert proc.terminate() == 0
        assert proc.proc.stdout.read().strip() == "memory service stopping"


# Each service's package and an option only it has.
SERVICE_OPTIONS = {
    "memory": "--db",
    "executor": "--policy",
    "robot_sim": "--perception",
    "camera": "--source",
    "predictor": "--executor-addr",
    "reflector": "--days-from",
}


@pytest.mark.parametrize("name", sorted(SERVICE_OPTIONS))
def test_python_dash_m_runs_the_same_service(name: str) -> None:
    r = subprocess.run(
        [sys.executable, "-m", f"pam_{name}_service", "--help"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == 0 and f"usage: pam serve {name}" in r.stdout, r.stderr
    assert SERVICE_OPTIONS[name] in r.stdout and "--help" in r.stdout
    assert r.stdout == run_pam("serve", name, "--help").stdout


@pytest.mark.parametrize("name", sorted(SERVICE_OPTIONS))
def test_python_dash_m_imports_no_mujoco_before_choosing_the_gl_platform(name: str) -> None:
    # service_main calls pam.opengl.choose_platform first; that only helps if importing
    # the entry point has not loaded MuJoCo already.
    code = f"import sys, pam_{name}_service.__main__; assert 'mujoco' not in sys.modules"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr


def test_python_dash_m_reports_errors_as_pam_serve_does() -> None:
    args = ("--db", "/no/such/dir/m.db")
    r = subprocess.run(
        [sys.executable, "-m", "pam_memory_service", *args],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert (r.returncode, r.stderr) == (2, run_pam("serve", "memory", *args).stderr)


def _stderr_of_a_run(tmp_path: Path, *args: str) -> str:
    """Start ``pam serve memory ARGS``, wait until it listens, stop it; its stderr."""
    cmd = [sys.executable, "-m", "pam.cli.main", "serve", "memory", "--db", str(tmp_path / "m.db")]
    env = {k: v for k, v in os.environ.items() if k != "PAM_MEMORY_TOKEN"}
    with subprocess.Popen(
        [*cmd, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    ) as proc:
        try:
            assert "listening on" in proc.stdout.readline()  # blocks until it is up
        finally:
            proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=15)
    return err


def test_listening_beyond_loopback_without_a_token_warns_once(tmp_path: Path) -> None:
    err = _stderr_of_a_run(tmp_path, "--addr", "0.0.0.0:0")
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: memory service on 0.0.0.0:0"), err
    assert _stderr_of_a_run(tmp_path, "--addr", "0.0.0.0:0", "--token", "tok") == ""
    assert _stderr_of_a_run(tmp_path, "--addr", "127.0.0.1:0") == ""

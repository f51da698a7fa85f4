"""``LocalPostgres``: a throwaway PostgreSQL cluster in a temporary folder, on loopback.

For the tests, the benchmarks and trying the PostgreSQL store without installing a
server as a service: ``initdb`` into a fresh folder, ``postgres`` on 127.0.0.1 and a free
port, ``stop()`` removes it all. PostgreSQL refuses to run as root, so as root the
cluster belongs to the ``postgres`` user (Debian's packages create it) and its programs
run under that user.

    with LocalPostgres() as pg:
        store = PostgresMemoryStore(pg.create_database("demo"))
"""

from __future__ import annotations

import glob
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

SEARCH = ("/usr/lib/postgresql/*/bin", "/usr/local/pgsql/bin", "/opt/homebrew/opt/postgresql*/bin")


class PostgresUnavailable(RuntimeError):
    """No PostgreSQL server can be started here (the message says why)."""


def find_bindir() -> Path:
    """The folder holding ``initdb`` and ``postgres``: $PAM_PG_BINDIR, PATH, or the usual places."""
    if env := os.environ.get("PAM_PG_BINDIR"):
        return Path(env)
    if initdb := shutil.which("initdb"):
        return Path(initdb).parent
    for pattern in SEARCH:
        for found in sorted(glob.glob(pattern), reverse=True):  # the newest version first
            if (Path(found) / "initdb").is_file():
                return Path(found)
    raise PostgresUnavailable(
        "PostgreSQL's initdb was not found (install Debian's 'postgresql' package,"
        " or set PAM_PG_BINDIR to the folder holding initdb)"
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class LocalPostgres:
    """A PostgreSQL cluster of its own, started on construction, gone after ``stop()``."""

    def __init__(self, *, fsync: bool = True, start_timeout_s: float = 30.0) -> None:
        bindir = find_bindir()
        self._user: dict[str, str] = {}
        if os.geteuid() == 0:
            import pwd

            try:
                pwd.getpwnam("postgres")
            except KeyError as exc:
                raise PostgresUnavailable(
                    "running as root and there is no 'postgres' user to own the cluster"
                ) from exc
            self._user = {"user": "postgres", "group": "postgres"}
        self.root = Path(tempfile.mkdtemp(prefix="pam-pg-"))
        if self._user:
            shutil.chown(self.root, "postgres", "postgres")
        self.data, self.port = self.root / "data", _free_port()
        self.log = self.root / "server.log"
        self._run(
            bindir / "initdb",
            "-D",
            self.data,
            "-U",
            "pam",
            "--auth=trust",
            "--encoding=UTF8",
            "--no-instructions",
        )
        options = ["-h", "127.0.0.1", "-p", str(self.port), "-k", str(self.root)]
        options += ["-c", "max_connections=300"]
        if not fsync:  # throwaway data: faster tests, still a real server
            options += ["-c", "fsync=off", "-c", "synchronous_commit=off"]
        self._argv = [str(bindir / "postgres"), "-D", str(self.data), *options]
        self._start(start_timeout_s)

    @property
    def url(self) -> str:
        """The URL of the cluster's default database."""
        return self.database_url("postgres")

    def database_url(self, name: str) -> str:
        return f"postgresql://pam@127.0.0.1:{self.port}/{name}"

    def create_database(self, name: str) -> str:
        """Create an empty database; return its URL."""
        import psycopg

        with psycopg.connect(self.url, autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.database_url(name)

    def _start(self, timeout_s: float) -> None:
        with open(self.log, "ab") as log:  # the server keeps its own copy of the descriptor
            self._server = subprocess.Popen(
                self._argv, stdout=subprocess.DEVNULL, stderr=log, **self._user
            )
        self._wait_ready(timeout_s)

    def _run(self, *cmd: object) -> None:
        done = subprocess.run(
            list(map(str, cmd)), capture_output=True, text=True, check=False, **self._user
        )
        if done.returncode != 0:
            self.stop()
            tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"]
            raise PostgresUnavailable(f"{Path(str(cmd[0])).name} failed: {tail[0]}")

    def _wait_ready(self, timeout_s: float) -> None:
        import psycopg

        deadline = time.monotonic() + timeout_s
        while True:
            if self._server.poll() is not None:
                tail = self.log.read_text(errors="replace").strip().splitlines()[-1:]
                self.stop()
                raise PostgresUnavailable(f"postgres exited at start: {' '.join(tail)}")
            try:
                psycopg.connect(self.url, connect_timeout=1).close()
                return
            except psycopg.OperationalError:
                if time.monotonic() > deadline:
                    self.stop()
                    raise PostgresUnavailable(
                        f"postgres not ready after {timeout_s:.0f} s"
                    ) from None
                time.sleep(0.1)

    def kill(self) -> None:
        """Stop the server at once, as a crash would (the data stays)."""
        if getattr(self, "_server", None) is not None and self._server.poll() is None:
            self._server.kill()
            self._server.wait()

    def restart(self, timeout_s: float = 30.0) -> None:
        """Start the server again on the same data and port (after ``kill``)."""
        self.kill()
        self._start(timeout_s)

    def stop(self) -> None:
        server = getattr(self, "_server", None)
        if server is not None and server.poll() is None:
            server.send_signal(signal.SIGINT)  # fast shutdown: clients are disconnected
            try:
                server.wait(10)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> LocalPostgres:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

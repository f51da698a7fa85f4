"""Fixtures for the store, client and servicer tests: example memories and in-process servers."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from pam_memory_service.config import MemoryServiceConfig
from pam_memory_service.server import MemoryServer

from pam import memory
from pam.memory.model import Memory
from pam.memory.pg_local import LocalPostgres, PostgresUnavailable
from pam.memory.sqlite_store import SqliteMemoryStore

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "memories"


@pytest.fixture(scope="session")
def day1() -> Memory:
    return memory.load(EXAMPLES / "fsm_day1.yaml")


@pytest.fixture(scope="session")
def day5() -> Memory:
    return memory.load(EXAMPLES / "fsm_day5.yaml")


@pytest.fixture(scope="session")
def list5() -> Memory:
    return memory.load(EXAMPLES / "list_day5.yaml")


@pytest.fixture
def make_server(tmp_path: Path) -> Iterator[Callable[..., MemoryServer]]:
    """Start in-process memory servers on free loopback ports; all are stopped at teardown."""
    servers: list[MemoryServer] = []

    def make(**config: object) -> MemoryServer:
        config.setdefault("db", tmp_path / f"memory{len(servers)}.db")
        config.setdefault("addr", "127.0.0.1:0")
        server = MemoryServer(MemoryServiceConfig(**config)).start()  # type: ignore[arg-type]
        servers.append(server)
        return server

    yield make
    for s in servers:
        s.stop(0)


@pytest.fixture(scope="session")
def postgres() -> Iterator[LocalPostgres]:
    """One throwaway PostgreSQL cluster for the session (each test gets its own database)."""
    try:
        cluster = LocalPostgres(fsync=False)
    except PostgresUnavailable as exc:
        pytest.skip(f"PostgreSQL cannot start here: {exc}")
    yield cluster
    cluster.stop()


@pytest.fixture
def pg_url(postgres: LocalPostgres) -> str:
    """The URL of a fresh, empty database on the session's cluster."""
    return postgres.create_database(f"t{next(_DATABASES)}")


_DATABASES = itertools.count(1)


@pytest.fixture
def sqlite_store(tmp_path: Path) -> Iterator[SqliteMemoryStore]:
    store = SqliteMemoryStore(tmp_path / "store.db")
    yield store
    store.close()

"""Fixtures for the store, client and servicer tests: example memories and in-process servers."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from pam_memory_service.config import MemoryServiceConfig
from pam_memory_service.server import MemoryServer

from pam import memory
from pam.memory.model import Memory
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


@pytest.fixture
def sqlite_store(tmp_path: Path) -> Iterator[SqliteMemoryStore]:
    store = SqliteMemoryStore(tmp_path / "store.db")
    yield store
    store.close()

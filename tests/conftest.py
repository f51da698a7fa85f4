"""Fixtures every test folder may use: a throwaway PostgreSQL cluster, two Zenoh peers."""

from __future__ import annotations

import itertools
import socket
from collections.abc import Iterator

import pytest

from pam.bus.session import ZenohConfig, open_session
from pam.memory.pg_local import LocalPostgres, PostgresUnavailable


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Files with a slow test first (those of tests/services/, which start whole stacks,
    before the others), each in its usual order, then the rest.

    ``make test`` runs two pytest-xdist workers with ``--dist loadfile``, which hands out
    whole files in collection order. The slowest files came last alphabetically, so at the
    end one worker ran a live stack alone while the other sat idle; started first, they
    leave the short files to fill the end on both workers."""
    slow = {item.path for item in items if item.get_closest_marker("slow")}

    def rank(item: pytest.Item) -> int:
        if item.path not in slow:
            return 2
        return 0 if item.path.parent.name == "services" else 1

    items.sort(key=rank)  # stable: the order within each rank is kept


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


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def zenoh_pair():
    """Two peers on loopback: A listens, B connects; multicast scouting off."""
    port = free_port()
    a_cfg = ZenohConfig(listen=(f"tcp/127.0.0.1:{port}",))
    b_cfg = ZenohConfig(
        connect=(f"tcp/127.0.0.1:{port}",), listen=(f"tcp/127.0.0.1:{free_port()}",)
    )
    with open_session(a_cfg) as a, open_session(b_cfg) as b:
        yield a, b, port

"""Fixtures every test folder may use: a throwaway PostgreSQL cluster."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import pytest

from pam.memory.pg_local import LocalPostgres, PostgresUnavailable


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

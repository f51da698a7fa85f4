"""What the PostgreSQL store adds to the contract: the schema's migrations, replicas on one
database, watches woken by NOTIFY across connections and across a server restart, and the
errors a person sees when the database cannot be used. All against a real server."""

from __future__ import annotations

import subprocess
import sys
import threading

import psycopg
import pytest

from pam.memory.model import ListMemory, Rule
from pam.memory.pg_local import LocalPostgres
from pam.memory.pg_store import PostgresMemoryStore, migrations
from pam.memory.store import MemoryKey, MemoryVersion, StoreError, VersionConflict

KEY = MemoryKey("alice", "list")


def _memory(i: int) -> ListMemory:
    return ListMemory(
        rules=(
            Rule(f"Person waves {i} times", f"Pick up cup {i} and place it next to the person."),
        )
    )


def test_migrations_are_recorded_once_and_reopening_applies_none(pg_url: str) -> None:
    PostgresMemoryStore(pg_url).close()
    store = PostgresMemoryStore(pg_url)  # a second replica starting on the same database
    store.close()
    with psycopg.connect(pg_url) as conn:
        rows = conn.execute("SELECT version, name FROM schema_migrations ORDER BY 1").fetchall()
    assert rows == [(n, name) for n, name, _ in migrations()]
    assert store.schema_version == rows[-1][0]


def test_a_schema_from_a_newer_program_is_refused_naming_both_versions(pg_url: str) -> None:
    PostgresMemoryStore(pg_url).close()
    newest = migrations()[-1][0]
    with psycopg.connect(pg_url) as conn:
        conn.execute(
            "INSERT INTO schema_migrations (version, name) VALUES (%s, 'from_the_future')",
            (newest + 1,),
        )
    with pytest.raises(StoreError) as err:
        PostgresMemoryStore(pg_url)
    assert f"version {newest + 1}" in str(err.value) and f"program's {newest}" in str(err.value)


def test_versions_are_immutable_in_the_database(pg_url: str) -> None:
    with PostgresMemoryStore(pg_url) as store:
        store.create(KEY, _memory(1))
    with psycopg.connect(pg_url) as conn, pytest.raises(psycopg.errors.RaiseException):
        conn.execute("UPDATE versions SET reason = 'rewritten'")


def test_a_watch_on_one_replica_sees_writes_made_through_another(pg_url: str) -> None:
    a, b = PostgresMemoryStore(pg_url), PostgresMemoryStore(pg_url)
    try:
        a.create(KEY, _memory(1))
        stop, seen = threading.Event(), []
        events = a.watch(KEY, stop=stop)
        assert next(events).version == 1
        for i in range(2, 6):
            b.update(KEY, _memory(i), expected_version=i - 1)
            got = next(events)
            assert isinstance(got, MemoryVersion)
            seen.append((got.version, got.memory))
        assert seen == [(i, _memory(i)) for i in range(2, 6)]
        stop.set()
    finally:
        a.close()
        b.close()


def test_writers_on_two_replicas_lose_and_duplicate_nothing(pg_url: str) -> None:
    stores = [PostgresMemoryStore(pg_url, pool_size=4) for _ in range(2)]
    stores[0].create(KEY, _memory(0))
    written: list[int] = []
    lock = threading.Lock()

    def writer(store: PostgresMemoryStore, n: int) -> None:
        done = 0
        while done < n:
            latest = store.get(KEY).version
            try:
                v = store.update(KEY, _memory(latest), expected_version=latest)
            except VersionConflict:
                continue
            with lock:
                written.append(v.version)
            done += 1

    threads = [threading.Thread(target=writer, args=(stores[i % 2], 15)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    history = [info.version for info in stores[1].history(KEY)]
    for s in stores:
        s.close()
    assert sorted(written) == list(range(2, 92))  # every acknowledged version, once
    assert history == list(range(1, 92))


def test_a_watch_catches_up_after_the_server_restarts() -> None:
    with LocalPostgres(fsync=True) as pg:
        url = pg.create_database("restart")
        store = PostgresMemoryStore(url)
        store.create(KEY, _memory(1))
        stop = threading.Event()
        events = store.watch(KEY, stop=stop)
        assert next(events).version == 1
        pg.kill()  # as a crash: the listener's connection and the pool's go with it
        pg.restart()
        for attempt in range(50):  # the pool notices its dead connections and replaces them
            try:
                store.update(KEY, _memory(2), expected_version=1)
                break
            except StoreError:
                if attempt == 49:
                    raise
                threading.Event().wait(0.1)
        got = next(events)
        assert (got.version, got.memory) == (2, _memory(2))
        stop.set()
        store.close()


def test_an_unreachable_database_is_one_line_naming_host_and_port() -> None:
    with pytest.raises(StoreError, match=r"PostgreSQL at 127\.0\.0\.1:1\b"):
        PostgresMemoryStore("postgresql://pam@127.0.0.1:1/pam", connect_timeout_s=1)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pam.cli",
            "serve",
            "memory",
            "--db",
            "postgresql://pam@127.0.0.1:1/x",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "127.0.0.1:1" in lines[0], done.stderr

"""What only the SQLite store promises: durability settings, immutable versions, atomic writes."""

from __future__ import annotations

import sqlite3
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from pam.memory.sqlite_store import SCHEMA, SqliteMemoryStore
from pam.memory.store import MemoryKey, StoreError

ALICE = MemoryKey("alice", "fsm")


def test_wal_and_synchronous_full(sqlite_store: SqliteMemoryStore) -> None:
    db = sqlite_store._db
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert db.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL


def test_versions_survive_reopening(tmp_path: Path, day1, day5) -> None:
    with SqliteMemoryStore(tmp_path / "m.db") as s:
        s.create(ALICE, day1)
        s.update(ALICE, day5, expected_version=1)
    with SqliteMemoryStore(tmp_path / "m.db") as s:
        assert [i.version for i in s.history(ALICE)] == [1, 2]
        assert s.get(ALICE, 1).memory == day1 and s.get(ALICE).memory == day5


def test_versions_are_immutable_in_the_file(sqlite_store: SqliteMemoryStore, day1) -> None:
    sqlite_store.create(ALICE, day1)
    with pytest.raises(sqlite3.IntegrityError, match="immutable"):
        sqlite_store._db.execute("UPDATE versions SET reason = 'rewritten'")
    assert sqlite_store.get(ALICE).info.reason == ""


def test_body_is_canonical_json(sqlite_store: SqliteMemoryStore, day1) -> None:
    sqlite_store.create(ALICE, day1)
    (body,) = sqlite_store._db.execute("SELECT body FROM versions").fetchone()
    assert body.startswith('{"initial_state":"meal_preparation","states":[{"id":"meal_preparation"')


def test_a_failing_write_leaves_nothing(tmp_path: Path, day1, day5) -> None:
    calls = iter([datetime(2026, 1, 1, tzinfo=UTC)])

    def clock() -> datetime:
        return next(calls)  # the second write fails inside its transaction

    with SqliteMemoryStore(tmp_path / "m.db", clock=clock) as s:
        s.create(ALICE, day1)
        with pytest.raises(StopIteration):
            s.update(ALICE, day5, expected_version=1)
        assert [i.version for i in s.history(ALICE)] == [1]
        assert s.list()[0].latest.version == 1
        with pytest.raises(StopIteration):
            s.create(MemoryKey("bob", "fsm"), day1)
        assert [str(m.key) for m in s.list()] == ["alice/fsm"]


def test_the_clock_is_injected(tmp_path: Path, day1) -> None:
    t0 = datetime(2026, 3, 1, 8, 30, tzinfo=UTC)
    with SqliteMemoryStore(tmp_path / "m.db", clock=lambda: t0 + timedelta(hours=1)) as s:
        assert s.create(ALICE, day1).info.created_at == t0 + timedelta(hours=1)
        assert s.get(ALICE).info.created_at == t0 + timedelta(hours=1)


def test_closed_store_refuses_calls(tmp_path: Path) -> None:
    s = SqliteMemoryStore(tmp_path / "m.db")
    s.close()
    with pytest.raises(StoreError, match="closed"):
        s.list()


def test_a_storage_failure_is_a_store_error_and_stores_nothing(
    sqlite_store: SqliteMemoryStore, day1
) -> None:
    sqlite_store._db.execute("PRAGMA query_only = ON")  # every write now fails inside SQLite
    with pytest.raises(StoreError, match="write failed, nothing stored"):
        sqlite_store.create(ALICE, day1)
    sqlite_store._db.execute("PRAGMA query_only = OFF")
    assert list(sqlite_store.list()) == []
    assert sqlite_store.create(ALICE, day1).version == 1


def test_feedback_survives_reopening_and_is_immutable(tmp_path: Path) -> None:
    with SqliteMemoryStore(tmp_path / "m.db") as s:
        entry = s.add_feedback(ALICE, 3, "Never clear the bowl.")
    with SqliteMemoryStore(tmp_path / "m.db") as s:
        assert list(s.list_feedback(ALICE, 3)) == [entry]
        with pytest.raises(sqlite3.IntegrityError, match="immutable"):
            s._db.execute("UPDATE feedback SET text = 'rewritten'")
        assert s.list_feedback(ALICE)[0].text == "Never clear the bowl."


def test_a_database_from_before_feedback_gains_the_table(tmp_path: Path, day1) -> None:
    old_schema = SCHEMA.split("CREATE TABLE IF NOT EXISTS feedback")[0]
    db = sqlite3.connect(tmp_path / "old.db")
    db.executescript(old_schema)
    db.close()
    with SqliteMemoryStore(tmp_path / "old.db") as s:
        s.create(ALICE, day1)
        s.add_feedback(ALICE, 1, "Don't bring me the milk.")
    with SqliteMemoryStore(tmp_path / "old.db") as s:
        assert s.get(ALICE).memory == day1
        assert [e.text for e in s.list_feedback(ALICE)] == ["Don't bring me the milk."]

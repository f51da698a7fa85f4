"""Kill -9 the real service during a stream of writes: every acknowledged version is there after
a restart on the same store (the SQLite file, or the PostgreSQL database a replica serves),
versions are contiguous, and no partial version exists."""

from __future__ import annotations

import sqlite3
import threading
from pathlib import Path

import psycopg
import pytest
from pam_memory_service.process import ServiceProcess

from pam import memory
from pam.memory.client import RemoteMemoryStore
from pam.memory.model import ListMemory, Rule
from pam.memory.store import MemoryKey, StoreError

KEYS = [MemoryKey("alice", "list"), MemoryKey("bob", "list"), MemoryKey("carol", "list")]
ACKS_BEFORE_KILL = 150


def _memory(i: int) -> ListMemory:
    """A distinct, valid memory per write (its size varies too)."""
    rules = tuple(
        Rule(
            f"Person taps the desk {i} times or Person waves {j} times",
            f"Pick up cup {j} and place it next to the person.",
        )
        for j in range(1 + i % 7)
    )
    return ListMemory(rules=rules)


ORPHANS = (
    "SELECT COUNT(*) FROM versions v LEFT JOIN memories m ON m.id = v.memory_id"
    " WHERE m.id IS NULL OR v.version > m.latest"
)


@pytest.mark.parametrize("backend", ["sqlite", "postgres"])
def test_acknowledged_versions_survive_sigkill(
    backend: str, tmp_path: Path, request: pytest.FixtureRequest
) -> None:
    db: Path | str = tmp_path / "memory.db"
    if backend == "postgres":
        db = request.getfixturevalue("pg_url")
    acked: dict[MemoryKey, dict[int, dict]] = {k: {} for k in KEYS}
    in_flight: dict[MemoryKey, dict[int, dict]] = {k: {} for k in KEYS}
    lock = threading.Lock()
    enough = threading.Event()

    def writer(store: RemoteMemoryStore, key: MemoryKey) -> None:
        version = 1
        while True:
            m = _memory(version + 1)
            in_flight[key][version + 1] = memory.to_dict(m)
            try:
                mv = store.update(key, m, expected_version=version)
            except StoreError:  # the server is gone
                return
            with lock:
                acked[key][mv.version] = memory.to_dict(m)
                if sum(map(len, acked.values())) >= ACKS_BEFORE_KILL:
                    enough.set()
            version = mv.version

    with ServiceProcess(db) as server:
        store = RemoteMemoryStore(server.address, timeout=5)
        for key in KEYS:
            store.create(key, _memory(1), author="import")
            acked[key][1] = memory.to_dict(_memory(1))
        threads = [threading.Thread(target=writer, args=(store, k)) for k in KEYS]
        for t in threads:
            t.start()
        assert enough.wait(60), "the writers did not get enough acknowledgements"
        server.kill()  # SIGKILL while the writers are mid-stream
        for t in threads:
            t.join(30)
        store.close()

    with ServiceProcess(db) as server, RemoteMemoryStore(server.address, timeout=5) as store:
        for key in KEYS:
            versions = [i.version for i in store.history(key)]
            assert versions == list(range(1, len(versions) + 1)), "versions are not contiguous"
            last_acked = max(acked[key])
            # At most the one write in flight at the kill may have committed without its ack.
            assert last_acked <= versions[-1] <= last_acked + 1
            for v, data in acked[key].items():
                assert memory.to_dict(store.get(key, v).memory) == data
            if versions[-1] > last_acked:
                assert memory.to_dict(store.get(key).memory) == in_flight[key][versions[-1]]
        server.terminate()

    if isinstance(db, Path):
        with sqlite3.connect(db) as con:
            assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
            assert con.execute(ORPHANS).fetchone()[0] == 0
    else:
        with psycopg.connect(db) as conn:
            assert conn.execute(ORPHANS).fetchone()[0] == 0

"""The MemoryStore contract: one suite, run against the SQLite store, the PostgreSQL store
and the gRPC client (in front of either).

The remote store talks to a real in-process server on a free loopback port, and PostgreSQL
is a real server (a throwaway cluster), so passing here means a caller cannot tell them apart.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from pam import memory
from pam.memory.client import RemoteMemoryStore
from pam.memory.model import FsmMemory, State, Transition
from pam.memory.pg_store import PostgresMemoryStore
from pam.memory.sqlite_store import SqliteMemoryStore
from pam.memory.store import (
    MAX_FEEDBACK_BYTES,
    AlreadyExists,
    InvalidMemory,
    InvalidRequest,
    MemoryDeleted,
    MemoryKey,
    MemoryStore,
    NotFound,
    VersionConflict,
)

ALICE = MemoryKey("alice", "fsm")
_END = object()


@pytest.fixture(params=["sqlite", "postgres", "remote", "remote-postgres"])
def store(request: pytest.FixtureRequest, tmp_path: Path, make_server) -> Iterator[MemoryStore]:
    if request.param == "sqlite":
        s: MemoryStore = SqliteMemoryStore(tmp_path / "contract.db")
    elif request.param == "postgres":
        s = PostgresMemoryStore(request.getfixturevalue("pg_url"))
    elif request.param == "remote":
        s = RemoteMemoryStore(make_server().address, timeout=5)
    else:
        server = make_server(db=request.getfixturevalue("pg_url"))
        s = RemoteMemoryStore(server.address, timeout=5)
    yield s
    s.close()


class Follower:
    """Runs a watch in a thread and hands its events (then _END or the exception) to a queue."""

    def __init__(self, store: MemoryStore, key: MemoryKey, after: int = 0) -> None:
        self.events: queue.Queue = queue.Queue()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, args=(store, key, after), daemon=True)
        self.thread.start()

    def _run(self, store: MemoryStore, key: MemoryKey, after: int) -> None:
        try:
            for event in store.watch(key, after_version=after, stop=self.stop):
                self.events.put(event)
            self.events.put(_END)
        except Exception as exc:  # handed to the test thread
            self.events.put(exc)

    def next(self, timeout: float = 5.0) -> object:
        return self.events.get(timeout=timeout)

    def versions(self, n: int) -> list[int]:
        return [self.next().version for _ in range(n)]  # type: ignore[attr-defined]


def test_implements_the_protocol(store: MemoryStore) -> None:
    assert isinstance(store, MemoryStore)


def test_create_then_get_latest_and_by_version(store: MemoryStore, day1) -> None:
    created = store.create(ALICE, day1, author="import", reason="day 1")
    assert (created.key, created.version, created.info.author, created.info.reason) == (
        ALICE,
        1,
        "import",
        "day 1",
    )
    assert created.info.created_at.tzinfo is not None
    latest = store.get(ALICE)
    assert latest == created
    assert store.get(ALICE, 1) == created
    assert memory.to_dict(latest.memory) == memory.to_dict(day1)


def test_create_twice_is_already_exists_and_changes_nothing(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    with pytest.raises(AlreadyExists):
        store.create(ALICE, day5)
    assert [i.version for i in store.history(ALICE)] == [1]
    assert store.get(ALICE).memory == day1


def test_missing_memory_or_version_is_not_found(store: MemoryStore, day1) -> None:
    with pytest.raises(NotFound):
        store.get(ALICE)
    for call in (store.history, store.delete):
        with pytest.raises(NotFound):
            call(ALICE)
    store.create(ALICE, day1)
    with pytest.raises(NotFound):
        store.get(ALICE, 7)
    with pytest.raises(NotFound):
        store.update(MemoryKey("bob", "fsm"), day1, expected_version=1)


def test_list_all_and_by_user(store: MemoryStore, day1, day5, list5) -> None:
    assert list(store.list()) == []
    store.create(MemoryKey("bob", "fsm"), day1)
    store.create(MemoryKey("alice", "list"), list5)
    store.create(ALICE, day1)
    store.update(ALICE, day5, expected_version=1, author="reflector", reason="day 5")
    summaries = store.list()
    assert [(str(s.key), s.kind, s.latest.version) for s in summaries] == [
        ("alice/fsm", "fsm", 2),
        ("alice/list", "list", 1),
        ("bob/fsm", "fsm", 1),
    ]
    assert summaries[0].latest == store.get(ALICE).info
    assert [str(s.key) for s in store.list("bob")] == ["bob/fsm"]
    assert list(store.list("carol")) == []


def test_update_appends_a_version(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    v2 = store.update(ALICE, day5, expected_version=1, author="reflector", reason="day 5")
    assert (v2.version, v2.info.author, v2.info.reason) == (2, "reflector", "day 5")
    assert store.get(ALICE).memory == day5
    assert store.get(ALICE, 1).memory == day1  # versions are immutable


def test_stale_update_is_a_conflict_and_changes_nothing(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    store.update(ALICE, day5, expected_version=1)
    with pytest.raises(VersionConflict) as info:
        store.update(ALICE, day1, expected_version=1)
    assert (info.value.expected, info.value.actual) == (1, 2)
    assert [i.version for i in store.history(ALICE)] == [1, 2]
    assert store.get(ALICE).memory == day5


def test_invalid_memory_lists_every_error_and_stores_nothing(store: MemoryStore, day1) -> None:
    bad = FsmMemory(
        initial_state="start",
        states=(
            State(id="eating", next=(Transition(to="eatting", on="spoon"),)),
            State(id="Meal Prep"),
        ),
    )
    with pytest.raises(InvalidMemory) as info:
        store.create(ALICE, bad)
    paths = {i.path for i in info.value.issues}
    assert paths == {"states[1].id", "states[0].next[0].to", "initial_state"}
    assert list(store.list()) == []
    store.create(ALICE, day1)
    with pytest.raises(InvalidMemory):
        store.update(ALICE, bad, expected_version=1)
    assert [i.version for i in store.history(ALICE)] == [1]


def test_malformed_arguments_are_invalid_requests(store: MemoryStore, day1) -> None:
    with pytest.raises(InvalidRequest):
        MemoryKey("", "fsm")
    with pytest.raises(InvalidRequest):
        store.create(ALICE, day1, author="robot")  # type: ignore[arg-type]
    store.create(ALICE, day1)
    with pytest.raises(InvalidRequest):
        store.update(ALICE, day1, expected_version=0)
    with pytest.raises(InvalidRequest):
        store.get(ALICE, 0)
    with pytest.raises(InvalidRequest):
        store.rollback(ALICE, -1)


def test_delete_removes_every_version_and_frees_the_key(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    store.update(ALICE, day5, expected_version=1)
    assert store.delete(ALICE) == 2
    with pytest.raises(NotFound):
        store.get(ALICE)
    assert store.create(ALICE, day5).version == 1


def test_a_key_created_again_reads_its_new_content(store: MemoryStore, day1, day5) -> None:
    # version 1 of the old memory was read (and may be cached); the new version 1 differs
    store.create(ALICE, day1)
    assert store.get(ALICE).memory == day1
    store.delete(ALICE)
    store.create(ALICE, day5, reason="again")
    got = store.get(ALICE)
    assert (got.version, got.info.reason, got.memory) == (1, "again", day5)
    assert store.get(ALICE, 1).memory == day5


def test_history_is_oldest_first(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1, author="import", reason="a")
    store.update(ALICE, day5, expected_version=1, author="reflector", reason="b")
    store.update(ALICE, day1, expected_version=2, author="person", reason="c")
    hist = store.history(ALICE)
    assert [(i.version, i.author, i.reason) for i in hist] == [
        (1, "import", "a"),
        (2, "reflector", "b"),
        (3, "person", "c"),
    ]
    assert hist[0].created_at <= hist[1].created_at <= hist[2].created_at


def test_diff_between_versions(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    store.update(ALICE, day5, expected_version=1)
    d = store.diff(ALICE, 1, 2)
    assert d.to_dict() == memory.diff(day1, day5).to_dict()
    assert d.counts()["clauses_added"] > 0
    assert store.diff(ALICE, 2, 2).empty
    with pytest.raises(NotFound):
        store.diff(ALICE, 1, 9)


def test_rollback_writes_an_old_content_as_a_new_version(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    store.update(ALICE, day5, expected_version=1)
    v3 = store.rollback(ALICE, 1, author="person", reason="day 5 misfired")
    assert (v3.version, v3.info.reason) == (3, "day 5 misfired")
    assert store.get(ALICE).memory == day1
    assert store.rollback(ALICE, 2).info.reason == "rollback to version 2"
    with pytest.raises(NotFound):
        store.rollback(ALICE, 9)
    assert [i.version for i in store.history(ALICE)] == [1, 2, 3, 4]


def test_rule_metadata_round_trips(store: MemoryStore) -> None:
    data = {
        "rules": [
            {
                "trigger": "Person sits at the desk",
                "action": "Pick up the bowl and place it next to the person.",
                "meta": {
                    "provenance": [
                        {"day": 2, "t_start_s": 1.5, "t_end_s": 4.0, "reflection": "d2"}
                    ],
                    "times_fired": 3,
                    "times_undone": 1,
                },
            }
        ]
    }
    m = memory.from_dict(data)
    store.create(ALICE, m)
    assert memory.to_dict(store.get(ALICE).memory) == memory.to_dict(m)


def test_watch_yields_latest_then_each_new_version(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    f = Follower(store, ALICE)
    first = f.next()
    assert first.version == 1 and first.memory == day1  # type: ignore[attr-defined]
    store.update(ALICE, day5, expected_version=1, reason="live")
    live = f.next()
    assert (live.version, live.info.reason, live.memory) == (2, "live", day5)  # type: ignore[attr-defined]
    store.rollback(ALICE, 1)
    assert f.versions(1) == [3]
    f.stop.set()
    assert f.next() is _END
    f.thread.join(5)


def test_watch_catches_up_after_a_version(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    store.update(ALICE, day5, expected_version=1)
    store.update(ALICE, day1, expected_version=2)
    f = Follower(store, ALICE, after=1)
    assert f.versions(2) == [2, 3]
    store.update(ALICE, day5, expected_version=3)
    assert f.versions(1) == [4]
    f.stop.set()
    assert f.next() is _END


def test_watch_ends_with_the_deletion(store: MemoryStore, day1) -> None:
    store.create(ALICE, day1)
    f = Follower(store, ALICE)
    assert f.versions(1) == [1]
    store.delete(ALICE)
    assert f.next() == MemoryDeleted(ALICE)
    assert f.next() is _END


def test_watch_of_a_missing_memory_is_not_found(store: MemoryStore) -> None:
    f = Follower(store, ALICE)
    assert isinstance(f.next(), NotFound)


def test_concurrent_updates_one_winner_per_version(store: MemoryStore, day1, day5) -> None:
    store.create(ALICE, day1)
    outcomes: queue.Queue = queue.Queue()

    def writer(m) -> None:
        try:
            outcomes.put(store.update(ALICE, m, expected_version=1).version)
        except VersionConflict:
            outcomes.put("conflict")

    threads = [threading.Thread(target=writer, args=(m,)) for m in (day1, day5, day1, day5)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    results = sorted(str(outcomes.get_nowait()) for _ in threads)
    assert results == ["2", "conflict", "conflict", "conflict"]
    assert [i.version for i in store.history(ALICE)] == [1, 2]


def test_update_may_change_the_kind(store: MemoryStore, day1, list5) -> None:
    store.create(ALICE, day1)
    store.update(ALICE, list5, expected_version=1)
    assert store.list()[0].kind == "list"
    assert store.get(ALICE).memory == replace(list5)


# --- feedback --------------------------------------------------------------------------------


def test_feedback_before_the_first_memory_then_by_day(store: MemoryStore, day1) -> None:
    first = store.add_feedback(ALICE, 1, "Please don't bring me the milk.")
    assert (first.key, first.day, first.author, first.text) == (
        ALICE,
        1,
        "person",
        "Please don't bring me the milk.",
    )
    assert first.created_at.tzinfo is not None
    with pytest.raises(NotFound):  # feedback does not make a memory
        store.get(ALICE)
    store.create(ALICE, day1)
    second = store.add_feedback(ALICE, 2, "Thanks for the cereal.", author="import")
    third = store.add_feedback(ALICE, 1, "Never clear the bowl.")
    store.add_feedback(MemoryKey("alice", "list"), 1, "another memory")
    assert first.id < second.id < third.id
    assert list(store.list_feedback(ALICE)) == [first, second, third]  # oldest first
    assert list(store.list_feedback(ALICE, 1)) == [first, third]
    assert list(store.list_feedback(ALICE, 2)) == [second]
    assert list(store.list_feedback(ALICE, 3)) == []
    assert list(store.list_feedback(MemoryKey("bob", "fsm"))) == []  # unknown key: nothing


def test_feedback_outlives_the_memory(store: MemoryStore, day1) -> None:
    store.create(ALICE, day1)
    entry = store.add_feedback(ALICE, 1, "Stop putting the milk away.")
    store.delete(ALICE)
    assert list(store.list_feedback(ALICE)) == [entry]


def test_feedback_text_is_kept_as_written(store: MemoryStore) -> None:
    text = "Don\u2019t bring the milk.\n\tNo longer clear the bowl — thanks! 🥣"
    assert store.add_feedback(ALICE, 4, text).text == text
    assert store.list_feedback(ALICE, 4)[0].text == text
    at_cap = "é" * (MAX_FEEDBACK_BYTES // 2)  # two bytes each: exactly the cap
    assert store.add_feedback(ALICE, 4, at_cap).text == at_cap


@pytest.mark.parametrize(
    ("day", "text", "author", "needle"),
    [
        (0, "ok", "person", "day must be an integer >= 1, got 0"),
        (-1, "ok", "person", "day must be an integer >= 1, got -1"),
        (1, "", "person", "text is empty"),
        (1, " \n\t ", "person", "text is empty"),
        (1, "x" * (MAX_FEEDBACK_BYTES + 1), "person", "text is 4097 bytes of UTF-8, at most 4096"),
        (1, "é" * 2049, "person", "text is 4098 bytes of UTF-8, at most 4096"),
        (1, "bad\x00byte", "person", "text has the control character"),
        (1, "ok", "robot", "author must be one of"),
    ],
)
def test_bad_feedback_is_invalid_and_stores_nothing(
    store: MemoryStore, day, text, author, needle
) -> None:
    with pytest.raises(InvalidRequest) as info:
        store.add_feedback(ALICE, day, text, author=author)
    assert needle in info.value.message
    assert list(store.list_feedback(ALICE)) == []


def test_listing_feedback_of_a_bad_day_is_invalid(store: MemoryStore) -> None:
    for day in (0, -3):
        with pytest.raises(InvalidRequest, match="day must be an integer >= 1"):
            store.list_feedback(ALICE, day)

"""Property test: random sequences of writes on the SQLite store agree with a plain-dict model."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, rule

from pam.memory.model import ListMemory, Rule
from pam.memory.sqlite_store import SqliteMemoryStore
from pam.memory.store import AlreadyExists, MemoryKey, NotFound, VersionConflict

KEYS = st.sampled_from(
    [MemoryKey("alice", "fsm"), MemoryKey("alice", "list"), MemoryKey("bob", "fsm")]
)
MEMORIES = st.integers(0, 5).map(
    lambda i: ListMemory(
        rules=(Rule(f"Person waves {i} times", "Pick up the bowl and place it in the trash can."),)
    )
)


@settings(max_examples=40, stateful_step_count=25, deadline=None)
class StoreAgreesWithModel(RuleBasedStateMachine):
    def __init__(self) -> None:
        super().__init__()
        self.tmp = tempfile.TemporaryDirectory()
        self.store = SqliteMemoryStore(Path(self.tmp.name) / "m.db")
        self.model: dict[MemoryKey, list[ListMemory]] = {}

    def teardown(self) -> None:
        self.store.close()
        self.tmp.cleanup()

    @rule(key=KEYS, m=MEMORIES)
    def create(self, key: MemoryKey, m: ListMemory) -> None:
        try:
            self.store.create(key, m)
            assert key not in self.model
            self.model[key] = [m]
        except AlreadyExists:
            assert key in self.model

    @rule(key=KEYS, m=MEMORIES, lag=st.integers(0, 2))
    def update(self, key: MemoryKey, m: ListMemory, lag: int) -> None:
        expected = max(1, len(self.model.get(key, [])) - lag)
        try:
            mv = self.store.update(key, m, expected_version=expected)
            assert mv.version == expected + 1
            self.model[key].append(m)
        except NotFound:
            assert key not in self.model
        except VersionConflict as exc:
            assert exc.actual == len(self.model[key]) != expected

    @rule(key=KEYS, back=st.integers(1, 4))
    def rollback(self, key: MemoryKey, back: int) -> None:
        try:
            self.store.rollback(key, back)
            self.model[key].append(self.model[key][back - 1])
        except NotFound:
            assert key not in self.model or back > len(self.model[key])

    @rule(key=KEYS)
    def delete(self, key: MemoryKey) -> None:
        try:
            assert self.store.delete(key) == len(self.model.pop(key))
        except NotFound:
            assert key not in self.model

    @invariant()
    def same_contents(self) -> None:
        assert sorted(s.key for s in self.store.list()) == sorted(self.model)
        for key, versions in self.model.items():
            assert [i.version for i in self.store.history(key)] == list(range(1, len(versions) + 1))
            assert self.store.get(key).memory == versions[-1]


TestStoreAgreesWithModel = StoreAgreesWithModel.TestCase

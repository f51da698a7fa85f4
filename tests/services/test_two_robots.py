"""Two robots on one bus (`pam demo --robots 2`): two desks, two people, one of everything else.

Real processes: one router, two memory service replicas on one PostgreSQL database, one
reflector serving both robots; per robot its robot_sim, camera, predictor, executor and
dashboard under pam/<robot>/.... Each person's day must reach only their own memory.
"""

import json
from pathlib import Path

import pytest

from pam.demo.stack import DemoConfig, Stack, _wait_version
from pam.memory.client import RemoteMemoryStore
from pam.memory.pg_store import PostgresMemoryStore
from pam.memory.store import MemoryKey

pytestmark = pytest.mark.slow


def test_two_desks_two_people_one_memory_service_on_postgres(tmp_path: Path, pg_url: str):
    cfg = DemoConfig(out=tmp_path, days=1, robots=2, routine="scenario_a,scenario_b",
                     db=pg_url, max_steps=300, render=None, dashboard=True)  # fmt: skip
    stack = Stack(cfg)
    assert [(d.robot, d.user, d.routine) for d in stack.desks] == [
        ("demo1", "demo1", "scenario_a"),
        ("demo2", "demo2", "scenario_b"),
    ]
    try:
        stack.start()
        stack.run_day(1)
        # Two replicas on one database: each person's reflection reaches it once, and both
        # replicas answer with it.
        for i in range(2):
            with RemoteMemoryStore(stack.maddr(i)) as replica:
                for user in ("demo1", "demo2"):
                    key = MemoryKey(user, "fsm")
                    assert _wait_version(replica, key, "reflection after day 1", 120), user
                    assert [v.version for v in replica.history(key)] == [1]
        # Each predictor follows its own person's memory, robot 2's through the second replica.
        assert stack.maddr(1) in stack.proc("predictor-demo2").argv
        for d in stack.desks:
            assert stack.wait_memory(1, desk=d), d.robot
    finally:
        codes = stack.stop()
    assert all(c == 0 for c in codes.values()), codes

    # One database behind both replicas, each memory built for its own routine.
    store = PostgresMemoryStore(pg_url)
    try:
        memories = [store.get(MemoryKey(u, "fsm")).memory for u in ("demo1", "demo2")]
    finally:
        store.close()
    assert memories[0] != memories[1]

    # No cross-talk on the bus: each camera recorded exactly its own person's events, and
    # each robot's dashboard wrote its recording.
    for robot, routine in (("demo1", "scenario_a"), ("demo2", "scenario_b")):
        truth = tmp_path / f"days-{robot}" / "day_01"
        recorded = tmp_path / f"recordings-{robot}" / "day_01"
        assert json.loads((recorded / "meta.json").read_text())["routine"] == routine
        assert _events(recorded) == _events(truth) != []
        assert (tmp_path / f"demo-{robot}.rrd").stat().st_size > 0
    assert _events(tmp_path / "days-demo1/day_01") != _events(tmp_path / "days-demo2/day_01")


def _events(day: Path) -> list[dict]:
    return [json.loads(line) for line in (day / "events.jsonl").read_text().splitlines() if line]

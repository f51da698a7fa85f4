"""The whole stack in separate processes through a short simulated day (issue 7's flows).

Real processes (`pam serve NAME`), real Zenoh through one router on loopback, a real SQLite
memory service. Waits on events and files, never on fixed sleeps.
"""

import time
from pathlib import Path

import pytest

from pam.bus import keys
from pam.bus.session import ZenohConfig, open_session, subscribe
from pam.day import load_day
from pam.demo.stack import DecisionLog, DemoConfig, Stack
from pam.memory import load
from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey
from pam.v1 import decision_pb2

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "memories" / "fsm_day5.yaml"
pytestmark = pytest.mark.slow


def wait_until(pred, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.1)
    return False


@pytest.fixture
def stack(tmp_path, request):
    rate, steps = getattr(request, "param", (25.0, 700))
    cfg = DemoConfig(out=tmp_path, days=1, rate=rate, render=None, dashboard=False, max_steps=steps)
    s = Stack(cfg)
    s.start()
    yield s
    codes = s.stop()
    assert all(c == 0 for n, c in codes.items() if n != "router"), codes


def start_day(stack: Stack) -> tuple[RemoteMemoryStore, MemoryKey]:
    store = RemoteMemoryStore(f"127.0.0.1:{stack.mport}")
    key = MemoryKey(stack.cfg.user, stack.cfg.name)
    store.create(key, load(EXAMPLE), author="import", reason="initial memory")
    return store, key


def test_frames_decisions_tasks_and_a_new_memory(stack):
    store, key = start_day(stack)
    log = DecisionLog()
    with open_session(ZenohConfig(connect=(stack.router_ep,))) as session:
        sub = subscribe(session, keys.DECISION.key("demo"), decision_pb2.Decision, log.add)
        day_dir = stack.run_day(1)
        assert wait_until(
            lambda: any(v.reason == "reflection after day 1" for v in store.history(key)), 60
        )
        sub.undeclare()
    decisions = log.day(1)
    assert len(decisions) >= 40  # one per simulated second of a 70 s day, give or take startup
    assert any(
        d.memory_version.endswith("@1") for d in decisions.values()
    )  # it followed the memory
    assert any(d.dispatched for d in decisions.values())
    day = load_day(day_dir, check_frames=False)
    robot = [a for a in day.truth.actions if a.actor == "robot"]
    assert any(a.result == "done" for a in robot), robot  # the executor's task happened in the sim
    versions = [v.version for v in store.history(key)]
    assert versions == list(range(1, len(versions) + 1)) and len(versions) >= 2
    rec = stack.cfg.out / "recordings" / "day_01"
    assert wait_until(rec.exists, 30)
    assert load_day(rec, check_frames=False).meta["source"] == "recording"
    store.close()


@pytest.mark.parametrize("stack", [(4.0, 2400)], indirect=True)  # a 60 s (wall) day
def test_services_killed_mid_day_come_back(stack):
    store, key = start_day(stack)
    log = DecisionLog()
    with open_session(ZenohConfig(connect=(stack.router_ep,))) as session:
        sub = subscribe(session, keys.DECISION.key("demo"), decision_pb2.Decision, log.add)
        import threading

        day = threading.Thread(target=stack.run_day, args=(1,))
        day.start()
        assert wait_until(lambda: len(log.day(1)) >= 5, 60)
        stack.restart("predictor")  # SIGKILL, then the same command again
        n = len(log.day(1))
        assert wait_until(lambda: len(log.day(1)) >= n + 5, 60), "decisions resumed"
        stack.restart("memory")  # the predictor and the reflector reconnect
        day.join(300)
        assert wait_until(
            lambda: any(v.reason == "reflection after day 1" for v in store.history(key)), 90
        )
        sub.undeclare()
    history = store.history(key)
    assert [v.version for v in history] == list(range(1, len(history) + 1))  # no version lost
    assert history[0].reason == "initial memory"
    store.close()

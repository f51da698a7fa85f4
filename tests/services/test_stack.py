"""The whole stack in separate processes through a short simulated day (issue 7's flows).

Real processes (`pam serve NAME`), real Zenoh through one router on loopback, a real SQLite
memory service. Waits on events and files, never on fixed sleeps.
"""

import re
import time
from functools import partial
from pathlib import Path

import pytest

from pam.bus import keys
from pam.bus.session import ZenohConfig, open_session, subscribe
from pam.day import load_day
from pam.demo.stack import DecisionLog, DemoConfig, Stack
from pam.memory import load, to_dict
from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey, NotFound
from pam.v1 import decision_pb2
from tests.fakes.openai_stub import Reply
from tests.fakes.vllm_fake import VllmFake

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


@pytest.mark.parametrize("stack", [(4.0, 1500)], indirect=True)  # a 37 s (wall) day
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


def _vlm_server(request) -> Reply:
    """The model behind both System 2 services: a prediction for the predictor's ticks, and
    for the reflector's thinking calls a valid memory (day 1's, then day 5's)."""
    if (request.body.get("chat_template_kwargs") or {}).get("enable_thinking"):
        text = request.user_text
        day = int(text.split(".", 1)[0].removeprefix("Day ")) if text.startswith("Day ") else 0
        memory = load(EXAMPLE.with_name("fsm_day1.yaml" if day == 1 else "fsm_day5.yaml"))
        return Reply.json(to_dict(memory), reasoning=f"day {day}")
    return Reply.json({"observation": "o", "reasoning": "r", "task_index": -1})


def test_the_vlm_backend_reflects_on_each_days_camera_recording(tmp_path):
    """Predictor and reflector on the vlm backend against the vLLM fake with the README's
    serving limits: each short day the camera records frames, the reflector writes a new
    version from that recording, and no request is refused for its size."""
    with VllmFake(default=_vlm_server) as stub:
        cfg = DemoConfig(out=tmp_path, days=2, rate=10.0, render="64x48", dashboard=False,
                         max_steps=200, backend="vlm", vlm_url=stub.url,
                         vlm_model=stub.command.model)  # fmt: skip
        s = Stack(cfg)
        s.start()
        try:
            store = RemoteMemoryStore(f"127.0.0.1:{s.mport}")
            key = MemoryKey(cfg.user, cfg.name)
            for d in (1, 2):
                s.run_day(d)
                reflected = partial(_has_version, store, key, f"reflection after day {d}")
                assert wait_until(reflected, 60), (s.logs / "reflector.log").read_text()
            history = store.history(key)
            store.close()
        finally:
            codes = s.stop()
        assert all(c == 0 for n, c in codes.items() if n != "router"), codes
        assert stub.problems == [] and stub.refusals == []
        reflections = [
            r for r in stub.requests if r.body["chat_template_kwargs"]["enable_thinking"]
        ]
        ticks = [r for r in stub.requests if not r.body["chat_template_kwargs"]["enable_thinking"]]
    assert [(v.version, v.reason) for v in history] == [
        (1, "reflection after day 1"),
        (2, "reflection after day 2"),
    ]
    assert [r.user_text.split(".", 1)[0] for r in reflections] == ["Day 1", "Day 2"]
    assert all(len(r.images) >= 10 for r in reflections)  # the camera's frames, not none
    assert ticks and all(len(r.images) >= 1 for r in ticks)
    for d in (1, 2):  # the recording the reflector read
        rec = load_day(tmp_path / "recordings" / f"day_{d:02d}", check_frames=True)
        assert rec.meta["source"] == "recording" and rec.frame_paths()
    log = (tmp_path / "logs" / "reflector.log").read_text()
    assert "no_frames" not in log and "not reflected" not in log
    # Every cost counted: the reflector's calls and tokens, the predictor's per day.
    spent = [int(m) for m in re.findall(r"reflected in 1 model call\(s\), (\d+) prompt", log)]
    assert len(spent) == 2 and all(n > 1000 for n in spent), log  # 200-frame-class requests
    plog = (tmp_path / "logs" / "predictor.log").read_text()
    days = re.findall(
        r"predictor day (\d): (\d+) decisions, .*?(\d+) model calls, (\d+) prompt", plog
    )
    assert [d for d, *_ in days] == ["1", "2"], plog
    assert all(int(calls) == int(n) and int(tokens) > 0 for _, n, calls, tokens in days)
    assert sum(int(tokens) for *_, tokens in days) == sum(r.prompt_tokens for r in ticks)


def _has_version(store: RemoteMemoryStore, key: MemoryKey, reason: str) -> bool:
    try:
        return any(v.reason == reason for v in store.history(key))
    except NotFound:
        return False


def test_a_vlm_stack_without_frames_is_refused(tmp_path):
    with pytest.raises(ValueError, match="backend 'vlm' sees frames: robot_sim must render"):
        DemoConfig(out=tmp_path, render=None, backend="vlm")

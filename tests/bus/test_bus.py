import subprocess
import sys
import threading
import time

import pytest

from pam.bus import keys
from pam.bus.clock import ManualClock, RemoteClock, WallClock
from pam.bus.session import ZenohConfig, publish, subscribe
from pam.v1 import common_pb2, decision_pb2, perception_pb2


def wait_for(predicate, timeout=10.0, interval=0.02):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return False


def test_config_validation_names_the_bad_value():
    with pytest.raises(ValueError, match="got 'mesh'"):
        ZenohConfig(mode="mesh")
    with pytest.raises(ValueError, match="lease_ms"):
        ZenohConfig(lease_ms=5)
    with pytest.raises(ValueError, match="'localhost:7447'"):
        ZenohConfig(connect=("localhost:7447",))
    with pytest.raises(ValueError, match="client mode needs"):
        ZenohConfig(mode="client")


def test_every_topic_is_documented_and_unique():
    patterns = [t.pattern for t in keys.ALL_TOPICS]
    assert len(patterns) == len(set(patterns))
    for t in keys.ALL_TOPICS:
        assert t.pattern.startswith("pam/{robot}/")
        assert t.publisher and t.subscribers and t.rate
    assert keys.CAMERA_RAW.key("desk1", view="left_back") == "pam/desk1/camera/left_back/raw"
    assert keys.encoding_of(perception_pb2.Frame) == "application/protobuf;pam.v1.Frame"


def test_typed_pub_sub_between_two_peers(zenoh_pair):
    a, b, _ = zenoh_pair
    got: list[decision_pb2.Decision] = []
    errors: list[str] = []
    done = threading.Event()

    def on_decision(msg):
        got.append(msg)
        done.set()

    key = keys.DECISION.key("desk1")
    sub = subscribe(a, key, decision_pb2.Decision, on_decision, on_error=errors.append)
    msg = decision_pb2.Decision(task_index=2, reasoning="the person finished pouring")
    # Keep publishing until the subscription has propagated to B (no fixed sleeps).
    assert wait_for(lambda: (publish(b, key, msg), done.is_set())[1])
    assert got[0].task_index == 2 and got[0].reasoning == "the person finished pouring"
    # A message of the wrong type is reported, not delivered.
    publish(b, key, perception_pb2.Frame(view="left_back"))
    assert wait_for(lambda: errors)
    assert "expected pam.v1.Decision" in errors[0]
    sub.undeclare()


def test_liveliness_token_disappears_when_a_peer_dies(zenoh_pair, tmp_path):
    a, _, port = zenoh_pair
    events: list[tuple[str, str]] = []
    sub = a.liveliness().declare_subscriber(
        keys.health_pattern("desk1"),
        lambda s: events.append((str(s.key_expr), str(s.kind))),
        history=True,
    )
    script = (
        "import sys, time\n"
        "from pam.bus.session import ZenohConfig, open_session\n"
        "from pam.bus.keys import health_key\n"
        f"cfg = ZenohConfig(connect=('tcp/127.0.0.1:{port}',), lease_ms=1000)\n"
        "with open_session(cfg) as s:\n"
        "    tok = s.liveliness().declare_token(health_key('desk1', 'camera'))\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        assert wait_for(lambda: any(k.endswith("/camera") and "PUT" in kind for k, kind in events))
        proc.kill()  # no clean shutdown: the lease must notice
        t0 = time.monotonic()
        assert wait_for(lambda: any("DELETE" in kind for _, kind in events), timeout=10)
        assert time.monotonic() - t0 < 5.0
    finally:
        proc.kill()
        proc.wait()
        sub.undeclare()


def test_clocks():
    m = ManualClock()
    m.advance(2.5)
    assert m.now() == 2.5
    with pytest.raises(ValueError):
        m.advance(-1)
    m.new_day()
    assert (m.day, m.now()) == (2, 0.0)
    with pytest.raises(ValueError):
        WallClock(rate=0)
    r = RemoteClock()
    assert not r.wait_synced(0.01)
    r.on_tick(
        common_pb2.ClockTick(now=common_pb2.SimTime(day=3, t_s=100.0), rate=10.0, day_running=False)
    )
    assert r.wait_synced(0.01)
    assert (r.day, r.now()) == (3, 100.0)  # day not running: time stands still
    r.on_tick(
        common_pb2.ClockTick(now=common_pb2.SimTime(day=3, t_s=100.0), rate=10.0, day_running=True)
    )
    time.sleep(0.05)
    assert r.now() > 100.2  # 10x rate interpolation

"""The lockstep clock over real Zenoh peers on loopback: coordinator and participants."""

import threading
import time

import pytest

from pam.bus import keys
from pam.bus.clock import RemoteClock
from pam.bus.lockstep import Coordinator, Participant
from pam.bus.session import ZenohConfig, open_session, publish
from pam.v1 import common_pb2
from tests.conftest import free_port


def _until(pred, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.01)
    return False


def test_a_lockstep_tick_is_held_and_free_running_interpolates():
    clock = RemoteClock()
    tick = common_pb2.ClockTick(now=common_pb2.SimTime(day=1, t_s=5.0), rate=1000.0)
    clock.on_tick(common_pb2.ClockTick(lockstep=True, day_running=True, **_fields(tick)))
    time.sleep(0.02)
    assert clock.now() == 5.0 and clock.lockstep  # held, whatever the rate
    clock.on_tick(common_pb2.ClockTick(day_running=True, **_fields(tick)))
    time.sleep(0.02)
    assert clock.now() > 5.0 and not clock.lockstep


def _fields(tick):
    return {"now": tick.now, "rate": tick.rate}


def _lock_tick(t: float, running: bool = True, day: int = 1) -> common_pb2.ClockTick:
    return common_pb2.ClockTick(
        now=common_pb2.SimTime(day=day, t_s=t), lockstep=True, day_running=running, rate=1.0
    )


def test_wait_until_waits_for_the_tick_and_says_who_is_waiting():
    clock = RemoteClock()
    clock.on_tick(_lock_tick(1.0))
    result = []
    worker = threading.Thread(target=lambda: result.append(clock.wait_until(1.05)))
    worker.start()
    assert _until(lambda: clock.waiting_past(1.0))
    assert not clock.waiting_past(1.1)  # it waits for 1.05, not for later
    clock.on_tick(_lock_tick(1.1))
    worker.join(2)
    assert result == [True] and not clock.waiting_past(1.0)
    worker = threading.Thread(target=lambda: result.append(clock.wait_until(9.0)))
    worker.start()
    assert _until(lambda: clock.waiting_past(1.1))
    clock.on_tick(_lock_tick(1.2, running=False))  # the day ended first
    worker.join(2)
    assert result == [True, False]


@pytest.fixture
def bus():
    """A coordinator's peer listening and two participants' peers connecting to it."""
    port = free_port()
    listen = ZenohConfig(listen=(f"tcp/127.0.0.1:{port}",))
    join = ZenohConfig(connect=(f"tcp/127.0.0.1:{port}",))
    with open_session(listen) as hub, open_session(join) as a, open_session(join) as b:
        yield hub, a, b


def test_ticks_wait_for_every_participant_in_order(bus):
    hub, a, b = bus
    order: list[str] = []
    first = Participant(a, "r", "first", on_release=lambda t: order.append(f"first {t.seq}"))
    gate = threading.Event()

    def second_ready(tick) -> bool:
        return gate.is_set() or tick.seq != 3  # holds tick 3 until the test opens the gate

    second = Participant(
        b,
        "r",
        "second",
        after=("first",),
        on_release=lambda t: order.append(f"second {t.seq}"),
        ready=second_ready,
    )
    coord = Coordinator(hub, "r", expect=("first", "second"), timeout_s=30)
    assert coord.join(threading.Event(), 10) == []

    def acker():  # the first participant's service loop
        while len(order) < 12:
            tick = first.wait_pending(0.1)
            if tick is not None:
                time.sleep(0.02)  # slow: the second must still come after it
                first.ack(tick)

    threading.Thread(target=acker, daemon=True).start()
    ticks = []
    for seq in range(6):
        if seq == 3:
            threading.Timer(0.3, gate.set).start()
        t0 = time.monotonic()
        coord.tick(1, seq * 0.1)
        ticks.append(time.monotonic() - t0)
    assert order == [f"{n} {i}" for i in range(6) for n in ("first", "second")]
    assert ticks[3] >= 0.25  # the held tick waited for the second participant
    assert first.clock.now() == pytest.approx(0.5) and second.clock.now() == pytest.approx(0.5)
    first.close()
    second.close()
    coord.close()


def test_a_participant_that_leaves_or_goes_silent_is_not_waited_for(bus):
    hub, a, b = bus
    quiet = Participant(a, "r", "quiet")  # never acks
    lines: list[str] = []
    coord = Coordinator(hub, "r", expect=("quiet",), timeout_s=0.3, echo=lines.append)
    assert coord.join(threading.Event(), 10) == []
    t0 = time.monotonic()
    coord.tick(1, 0.0)
    assert time.monotonic() - t0 >= 0.3
    assert any("no ack from quiet within 0.3 s" in line for line in lines), lines
    t0 = time.monotonic()
    coord.tick(1, 0.1)  # skipped now: no wait at all
    assert time.monotonic() - t0 < 0.2
    # It acks again: waited for again. Then it leaves mid-tick: the tick goes on.
    publish(
        b,
        keys.lockstep_key("r", "quiet"),
        common_pb2.LockstepAck(participant="quiet", seq=1, time=common_pb2.SimTime(day=1)),
    )
    time.sleep(0.2)  # the ack on its way
    coord.timeout_s = 10.0
    threading.Timer(0.3, quiet.close).start()
    t0 = time.monotonic()
    coord.tick(1, 0.2)
    assert 0.25 <= time.monotonic() - t0 < 5.0  # waited for it again, until it left
    assert any("quiet acks again" in line for line in lines), lines
    assert "lockstep: quiet left (at day 1 tick 2); no longer waited for" in lines, lines
    coord.close()

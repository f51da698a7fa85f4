"""Latest window first: the tick schedule, and the loop against a server slower than the clock.

``LatestTick`` is checked on literal times; then ``PredictorLoop`` with the vlm backend runs
on a wall clock at rate 4 against the OpenAI stub answering each request after 0.5 s (2
simulated seconds): it must decide the newest window each time, skip and count the stale
ticks, and never run out of frames, as the service's tick loop does.
"""

from __future__ import annotations

import threading
import time

import pytest

from pam.bus.clock import WallClock
from pam.memory import builtin_catalog
from pam.predictor.loop import LatestTick, PredictorLoop
from pam.predictor.vlm import VlmPredictor
from pam.predictor.window import TickInputs
from pam.vlm.chat import VlmConfig
from pam.vlm.images import side_by_side
from tests.fakes.openai_stub import Expectations, OpenAIStub, Reply
from tests.predictor.conftest import jpeg


def test_the_schedule_runs_each_tick_once_when_on_time() -> None:
    s = LatestTick()
    s.start(3.4)
    assert s.due(3.4) == (3.0, 0)
    assert s.due(3.9) is None
    assert s.due(4.0) == (4.0, 0)
    assert s.due(5.2) == (5.0, 0)
    assert s.dropped == 0


def test_a_late_caller_gets_the_newest_tick_and_the_count_of_skipped_ones() -> None:
    s = LatestTick()
    s.start(40.0)
    assert s.due(40.1) == (40.0, 0)
    assert s.due(42.6) == (42.0, 1)  # 41 is stale
    assert s.due(55.0) == (55.0, 12)  # 43..54
    assert s.due(55.5) is None
    assert s.dropped == 13
    s.start(0.2)  # a new day
    assert (s.due(0.3), s.dropped) == ((0.0, 0), 0)


def test_the_schedule_refuses_a_bad_period() -> None:
    with pytest.raises(ValueError, match="period_s must be positive, got 0"):
        LatestTick(0)


def test_a_slow_server_never_puts_the_loop_behind() -> None:
    rate, answer_s, run_s = 4.0, 0.5, 4.0  # each answer takes 2 simulated seconds
    default = Reply.slow(
        answer_s, Reply.json({"observation": "o", "reasoning": "r", "task_index": -1})
    )
    with OpenAIStub(model="m", default=default) as stub:
        stub.expect = Expectations(model="m", n_images=5)
        clock = WallClock(rate=rate)
        inputs = TickInputs()
        stop = threading.Event()

        def camera() -> None:  # the 1 fps feed, on the simulated clock
            sent = -1
            while not stop.is_set():
                t = int(clock.now())
                if t > sent:
                    sent = t
                    inputs.add_frame(float(t), side_by_side(jpeg(t % 200), jpeg(t % 200 + 5)))
                time.sleep(0.01)

        feed = threading.Thread(target=camera, daemon=True)
        feed.start()
        cfg = VlmConfig(base_url=stub.url, model="m", deadline_s=2.0)
        predictor = VlmPredictor(builtin_catalog("scenario_a"), None, cfg)
        records = []  # (tick t, decided at, skipped)
        loop = PredictorLoop(predictor.catalog, predictor, inputs)
        schedule = LatestTick()
        while clock.now() < 8.0:  # the first window with five frames: t = 8
            time.sleep(0.01)
        schedule.start(clock.now())
        wall_end = time.monotonic() + run_s
        while time.monotonic() < wall_end:
            due = schedule.due(clock.now())
            if due is None:
                time.sleep(0.005)
                continue
            record = loop.tick(due[0], dropped_ticks=due[1])
            records.append((record.t, clock.now(), record.dropped_ticks, record.error))
        stop.set()
        predictor.close()
        assert stub.problems == []
    assert len(records) >= 5
    assert all(err is None for *_, err in records), records  # no no_frames, no timeouts
    lags = [at - t for t, at, _, _ in records]
    # Decided within one tick plus one answer of its window, to the last: never drifting.
    assert max(lags) < 1.0 + answer_s * rate + 0.6, lags
    skipped = [k for *_, k, _ in records]
    assert sum(skipped) == schedule.dropped and schedule.dropped >= len(records) - 2
    ticks = [t for t, *_ in records]
    span = ticks[-1] - ticks[0] + 1
    assert len(ticks) + sum(skipped[1:]) == span  # every tick decided or counted, none twice

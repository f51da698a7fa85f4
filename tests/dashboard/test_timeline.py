"""RunClock: days end to end on one timeline, whatever order the messages come in."""

from __future__ import annotations

import pytest

from pam.dashboard.timeline import DAY_GAP_S, RunClock
from pam.v1 import common_pb2


def _t(day: int, t: float) -> common_pb2.SimTime:
    return common_pb2.SimTime(day=day, t_s=t)


def test_a_day_starts_where_the_last_one_ended() -> None:
    c = RunClock()
    assert c.run_s(_t(1, 0.0)) == 0.0
    assert c.run_s(_t(1, 12.5)) == 12.5
    assert c.day_ended(_t(1, 20.0)) == 20.0
    assert c.run_s(_t(2, 3.0)) == pytest.approx(20.0 + DAY_GAP_S + 3.0)
    assert c.now == pytest.approx(24.0)


def test_without_a_day_end_the_last_time_seen_closes_the_day() -> None:
    c = RunClock()
    c.run_s(_t(1, 7.0))
    assert c.run_s(_t(2, 0.0)) == pytest.approx(7.0 + DAY_GAP_S)


def test_a_late_message_of_yesterday_keeps_its_place_and_now_does_not_go_back() -> None:
    c = RunClock()
    c.run_s(_t(1, 10.0))
    c.run_s(_t(2, 5.0))
    now = c.now
    assert c.run_s(_t(1, 9.0)) == 9.0
    assert c.now == now and c.day == 2
    assert c.run_s(_t(2, 6.0)) == pytest.approx(10.0 + DAY_GAP_S + 6.0)


def test_a_run_that_starts_on_day_three_starts_at_zero() -> None:
    c = RunClock()
    assert c.run_s(_t(3, 4.0)) == 4.0
    c.day_ended(_t(3, 50.0))
    assert c.run_s(_t(4, 0.0)) == pytest.approx(50.0 + DAY_GAP_S)

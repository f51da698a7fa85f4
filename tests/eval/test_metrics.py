import pytest

from pam.eval.metrics import NO_ACT, Occurrence, first_fires, frame_metrics, mean_delay, per_class


def test_hand_computed_scores():
    # 2 tasks. truth: T0 T0 T1 N N N ; pred: T0 N T0 N N T1
    truth = [0, 0, 1, NO_ACT, NO_ACT, NO_ACT]
    pred = [0, NO_ACT, 0, NO_ACT, NO_ACT, 1]
    s = per_class(truth, pred, 2)
    assert (s[0].precision, s[0].recall) == (0.5, 0.5)  # 1 tp of 2 predicted, of 2 true
    assert s[0].f1 == pytest.approx(0.5)
    assert (s[1].precision, s[1].recall, s[1].f1) == (0.0, 0.0, 0.0)
    assert s[NO_ACT].precision == pytest.approx(2 / 3)
    assert s[NO_ACT].recall == pytest.approx(2 / 3)
    assert (s[0].support, s[1].support, s[NO_ACT].support) == (2, 1, 3)
    m = frame_metrics(truth, pred, 2)
    assert m.precision == pytest.approx(0.25)
    assert m.recall == pytest.approx(0.25)
    assert m.f1 == pytest.approx(0.25)
    assert m.no_act.f1 == pytest.approx(2 / 3)
    assert m.accuracy == pytest.approx(3 / 6)


def test_silent_predictor_scores_zero_on_tasks_and_perfect_no_act_precision():
    truth = [0, 1, NO_ACT, NO_ACT]
    m = frame_metrics(truth, [NO_ACT] * 4, 2)
    assert (m.precision, m.recall, m.f1) == (0.0, 0.0, 0.0)
    assert m.no_act.recall == 1.0
    assert m.no_act.precision == 0.5


def test_out_of_range_prediction_is_just_wrong():
    s = per_class([0, NO_ACT], [7, NO_ACT], 1)
    assert s[0].recall == 0.0 and s[NO_ACT].precision == 1.0


def test_length_mismatch_is_an_error():
    with pytest.raises(ValueError, match="3 frames but pred has 2"):
        per_class([0, 0, 0], [0, 0], 1)


def test_first_fire_delay_with_miss_and_repeated_task():
    occ = [
        Occurrence(task=0, start_s=10, end_s=20),
        Occurrence(task=1, start_s=30, end_s=45),  # missed -> 15 s
        Occurrence(task=0, start_s=100, end_s=110),  # the same task again later that day
    ]
    ticks = [(t, NO_ACT) for t in range(0, 120)]
    ticks[5] = (5, 0)  # before the window: does not count
    ticks[13] = (13, 0)  # first fire of occurrence 1: delay 3
    ticks[15] = (15, 0)
    ticks[50] = (50, 1)  # after the window of task 1: a miss
    ticks[101] = (101, 0)  # second occurrence: delay 1
    fires = first_fires(occ, ticks)
    assert [f.delay_s for f in fires] == [3, 15, 1]
    assert [f.missed for f in fires] == [False, True, False]
    assert mean_delay(fires) == pytest.approx(19 / 3)
    assert mean_delay([]) is None


def test_fire_at_the_window_edges_counts():
    occ = [Occurrence(task=2, start_s=4, end_s=8)]
    assert first_fires(occ, [(4, 2)])[0].delay_s == 0
    assert first_fires(occ, [(8, 2)])[0].delay_s == 4
    with pytest.raises(ValueError, match="ends"):
        first_fires([Occurrence(task=0, start_s=5, end_s=1)], [])

"""The event-driven baseline acts only on ticks where optical flow sees a scene change."""

from __future__ import annotations

import json
import math
import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from pam.day import Day, load_day  # noqa: E402
from pam.memory import NO_ACT, builtin_catalog  # noqa: E402
from pam.perception import Observation  # noqa: E402
from pam.predictor.event_driven import (  # noqa: E402
    EventDrivenPredictor,
    FlowChangeDetector,
    FlowConfig,
    calibrate_threshold,
)
from pam.predictor.prediction import Prediction, error_kind  # noqa: E402
from pam.predictor.replay import DayFeed  # noqa: E402


def windows(day: Day):
    """The day's windows, with frames, as the predictor service would have seen them."""
    feed = DayFeed(day, frames=True)
    for t in feed:
        yield feed.inputs.window(t)


CAT = builtin_catalog("scenario_a")


class CountingInner:
    """A zero-shot stand-in that always proposes T1 and records what it was given."""

    def __init__(self) -> None:
        self.windows: list[Observation] = []
        self.resets = 0

    def predict(self, window: Observation) -> Prediction:
        self.windows.append(window)
        return Prediction(observation="seen", reasoning="inner says T1", task_index=0)

    def set_memory(self, memory) -> None:
        raise AssertionError("the baseline must not pass a memory on")

    def reset(self) -> None:
        self.resets += 1


@pytest.fixture(scope="module")
def day(tmp_path_factory) -> Day:
    """Scenario A, day 1, rendered small (96x72 per view)."""
    from pam.sim.generate import RenderConfig, generate_day
    from pam.sim.routine import load_routine

    out = tmp_path_factory.mktemp("event_driven")
    try:
        summary = generate_day(
            load_routine("scenario_a"), 1, 7, out, render=RenderConfig(width=96, height=72)
        )
    except Exception as exc:  # no OpenGL on this machine (MUJOCO_GL=egl needs EGL)
        pytest.skip(f"cannot render frames here: {type(exc).__name__}: {exc}")
    return load_day(summary.path)


def frame(day: Day, i: int) -> bytes:
    return day.frame_path(i, "pair").read_bytes()


def test_flow_tells_a_static_pair_from_a_moving_one(day):
    states = list(day.truth.states())  # the test knows the truth; the baseline never does
    seated = next(s["time"]["t_s"] for s in states if s["person"]["posture"] == "seated")
    i = math.ceil(seated)
    det = FlowChangeDetector()
    moving = det.score(frame(day, i - 2), frame(day, i))  # the person sits down in between
    # A few seconds later the person sits still, looking at the bowl.
    still = [s for s in states if i + 3 <= s["time"]["t_s"] <= i + 5]
    assert len({json.dumps(s["person"]) for s in still}) == 1
    static = det.score(frame(day, i + 3), frame(day, i + 5))
    threshold = calibrate_threshold([static] * 20)
    assert static < threshold < moving
    assert det.score(frame(day, i), frame(day, i)) < threshold


def test_fires_only_on_ticks_with_a_detected_change(day):
    inner = CountingInner()
    p = EventDrivenPredictor(CAT, inner)
    fired = 0
    for window in windows(day):
        out = p.predict(window)
        if out.is_no_act:
            assert out.reasoning == "no scene change" or out.error is not None
            if len(window.frames) >= 2 and out.error is None:
                assert p.last_score is not None and p.last_score <= p.threshold
        else:
            fired += 1
            assert p.last_score is not None and p.last_score > p.threshold
            assert out.reasoning.startswith("scene change (flow")
            # The inner predictor compares the pre- and post-change frames.
            assert inner.windows[-1].frames == window.frames[-2:]
    assert p.ticks == day.n_frames
    assert fired == p.changes == p.delegated == len(inner.windows)
    # The desk is static most of the day: changes are the exception.
    assert 0 < p.changes < p.ticks / 3
    # The calibrated threshold sits above the measured static floor (0.0026 px).
    assert 0.005 <= p.threshold < 0.05


def test_a_pair_seen_before_is_scored_once_with_the_same_score(day):
    """A still scene sends the same frames again: their flow is computed once, and every
    tick decides as it would with the flow computed afresh."""
    calls: list[int] = []

    class Counting(FlowChangeDetector):
        def score(self, pre: bytes, post: bytes) -> float:
            calls.append(1)
            return super().score(pre, post)

    fresh = FlowChangeDetector()
    p = EventDrivenPredictor(CAT, CountingInner())
    p.detector = Counting()
    for window in windows(day):
        p.predict(window)
        if len(window.frames) >= 2:
            assert p.last_score == fresh.score(window.frames[-2], window.frames[-1])
    assert 0 < len(calls) < day.n_frames / 3  # most pairs of a desk day repeat


def test_no_frames_is_no_act_and_never_delegates():
    inner = CountingInner()
    p = EventDrivenPredictor(CAT, inner)
    out = p.predict(Observation(t=5.0))
    assert out.task_index == NO_ACT
    assert out.error == "no_frames: event-driven baseline needs frames"
    assert error_kind(out) == "no_frames"
    assert inner.windows == [] and p.ticks == 1 and p.delegated == 0


def test_one_frame_or_a_broken_frame_never_raises(frames):
    inner = CountingInner()
    p = EventDrivenPredictor(CAT, inner)
    assert p.predict(Observation(t=0.0, frames=frames[:1])).reasoning == "no scene change"
    out = p.predict(Observation(t=2.0, frames=(frames[0], b"not a jpeg")))
    assert out.task_index == NO_ACT and error_kind(out) == "internal"
    assert inner.windows == []


def test_real_zero_shot_inner_gives_valid_indices(day):
    from pam.predictor.embedded import EmbeddedPredictor

    p = EventDrivenPredictor(CAT, EmbeddedPredictor(CAT, None))
    for window in windows(day):
        out = p.predict(window)
        assert out.task_index == NO_ACT or 0 <= out.task_index < len(CAT)
        if p.last_score is not None and p.last_score <= p.threshold:
            assert out.is_no_act


def test_reset_forgets_the_day_and_resets_inner(frames):
    inner = CountingInner()
    p = EventDrivenPredictor(CAT, inner, FlowConfig(min_samples=2))
    p.predict(Observation(t=8.0, frames=frames))
    assert p.threshold != FlowConfig().warmup_threshold
    p.set_memory(None)  # ignored
    p.reset()
    assert inner.resets == 1 and p.threshold == FlowConfig().warmup_threshold


def test_calibration_rule():
    cfg = FlowConfig()
    assert calibrate_threshold([0.003] * 3, cfg) == cfg.warmup_threshold  # too few
    assert calibrate_threshold([0.0026] * 50, cfg) == pytest.approx(4 * 0.0026)
    noisy = [0.05 + 0.03 * (i % 3 - 1) for i in range(60)]  # camera noise around 0.05 px
    assert calibrate_threshold(noisy, cfg) == pytest.approx(0.05 + 6 * 1.4826 * 0.03)
    assert calibrate_threshold([0.0] * 50, cfg) == cfg.min_threshold
    fixed = EventDrivenPredictor(CAT, CountingInner(), FlowConfig(threshold=0.5))
    assert fixed.threshold == 0.5


@pytest.mark.parametrize(
    "kwargs",
    [{"width": 4}, {"threshold": 0.0}, {"k_mad": -1}, {"min_samples": 0}, {"history": 2}],
)
def test_config_rejects_bad_values(kwargs):
    with pytest.raises(ValueError):
        FlowConfig(**kwargs)


def test_is_a_task_predictor():
    from pam.predictor.prediction import TaskPredictor

    assert isinstance(EventDrivenPredictor(CAT, CountingInner()), TaskPredictor)

"""The gate: the model is asked on news only, the last decision repeated otherwise."""

import pytest

from pam.memory import NO_ACT, ListMemory, builtin_catalog
from pam.perception import ObjectSeen, Observation, RobotOutcome, SceneEvent, SceneState
from pam.predictor.factory import make_predictor
from pam.predictor.gate import GateConfig, GatedPredictor, model_calls, settled_scene
from pam.predictor.loop import PredictorLoop
from pam.predictor.prediction import Prediction, TaskPredictor
from pam.predictor.window import TickInputs
from tests.predictor.test_loop import FakeExecutor

CAT = builtin_catalog("scenario_a")
MILK = CAT.index_of("Pick up the milk and place it next to the person.")


class CountingModel:
    """A full TaskPredictor standing in for a model: answers MILK while any event is in
    the window, else NO_ACT; counts its calls; has a phase a test can move."""

    def __init__(self, error: str | None = None) -> None:
        self.calls: list[float] = []
        self.state: str | None = "start"
        self.memory = None
        self.resets = 0
        self.error = error

    def predict(self, window: Observation) -> Prediction:
        self.calls.append(window.t)
        if self.error is not None:
            return Prediction.no_act(self.error)
        if window.events:
            return Prediction("milk wanted", "a cue", MILK)
        return Prediction.no_act(observation="nothing", reasoning="no event")

    def set_memory(self, memory) -> None:
        self.memory = memory

    def reset(self) -> None:
        self.resets += 1


def scene(t: float, place: str = "storage", posture: str = "seated") -> SceneState:
    return SceneState(t=t, posture=posture, objects=(ObjectSeen("milk", place),))


def obs(t, events=(), place="storage", robot=(), states=None, posture="seated") -> Observation:
    """A window at ``t`` whose tracker has said the same since t-2 (settled)."""
    if states is None:
        states = (scene(t - 2, place, posture), scene(t, place, posture))
    return Observation(
        t=t,
        events=tuple(events),
        state=states[-1] if states else None,
        states=tuple(states),
        robot=tuple(robot),
    )


POUR = SceneEvent(10.0, "Person pours cereal")


@pytest.fixture
def model():
    return CountingModel()


@pytest.fixture
def gate(model):
    return GatedPredictor(model)


def test_the_gated_predictor_is_a_task_predictor(gate) -> None:
    assert isinstance(gate, TaskPredictor)
    assert model_calls(gate) == 0
    assert model_calls(CountingModel()) is None  # asks on every tick: ticks are its calls


def test_the_same_observation_twice_is_asked_once(gate, model) -> None:
    window = obs(11.0, [POUR])
    first, second = gate.predict(window), gate.predict(window)
    assert model.calls == [11.0]
    assert second == first and second.task_index == MILK
    assert (gate.ticks, gate.model_calls, gate.skipped) == (2, 1, 1)


def test_skips_an_unchanged_window_and_repeats_the_last_decision(gate, model) -> None:
    gate.predict(obs(11.0, [POUR]))
    for t in (12.0, 13.0, 14.0):  # the same event, the same scene: nothing new
        assert gate.predict(obs(t, [POUR])).task_index == MILK
        assert gate.last_reason is None
    assert model.calls == [11.0]
    assert (gate.ticks, gate.model_calls, gate.skipped) == (4, 1, 3)
    assert gate.reasons == {"first": 1}
    assert gate.call_fraction == pytest.approx(0.25)


def test_calls_on_a_new_event(gate, model) -> None:
    gate.predict(obs(9.0))
    gate.predict(obs(10.0))
    assert model.calls == [9.0]
    gate.predict(obs(11.0, [POUR]))
    assert gate.last_reason == "event" and model.calls == [9.0, 11.0]
    later = SceneEvent(11.5, "Person sits back")
    gate.predict(obs(12.0, [POUR, later]))
    assert gate.last_reason == "event" and len(model.calls) == 3
    gate.predict(obs(13.0, [POUR, later]))
    assert gate.last_reason is None and len(model.calls) == 3


def test_calls_on_a_phase_change(gate, model) -> None:
    gate.predict(obs(11.0, [POUR]))
    gate.predict(obs(12.0, [POUR]))
    assert len(model.calls) == 1
    model.state = "eating"  # the wrapped predictor's tracked phase moved between calls
    gate.predict(obs(13.0, [POUR]))
    assert gate.last_reason == "phase" and len(model.calls) == 2
    assert gate.state == "eating"  # the decision's log shows the wrapped phase
    gate.predict(obs(14.0, [POUR]))
    assert gate.last_reason is None and len(model.calls) == 2


@pytest.mark.parametrize("outcome", ["refused", "succeeded", "failed"])
def test_calls_on_a_robot_outcome(gate, model, outcome) -> None:
    gate.predict(obs(11.0, [POUR]))
    done = RobotOutcome(11.5, MILK, CAT[MILK].action, outcome)
    gate.predict(obs(12.0, [POUR], robot=[done]))
    assert gate.last_reason == "outcome" and len(model.calls) == 2
    gate.predict(obs(13.0, [POUR], robot=[done]))  # seen already
    assert gate.last_reason is None and len(model.calls) == 2


@pytest.mark.parametrize("outcome", ["dispatched", "accepted"])
def test_the_robots_own_dispatch_coming_back_is_not_news(gate, model, outcome) -> None:
    gate.predict(obs(11.0, [POUR]))
    echo = RobotOutcome(11.0, MILK, CAT[MILK].action, outcome)
    gate.predict(obs(12.0, [POUR], robot=[echo]))
    assert gate.last_reason is None and len(model.calls) == 1


def test_calls_on_a_settled_change_of_the_scene_not_on_a_glitch(gate, model) -> None:
    gate.predict(obs(11.0))
    # The tracker sees the milk in the hand for 0.3 s, then in storage again: a glitch.
    glitch = (scene(10.0), scene(11.4, "hand"), scene(11.7), scene(12.0))
    gate.predict(obs(12.0, states=glitch))
    assert gate.last_reason is None
    # The person takes it: reported from 12.5, believed once it has held a second.
    taking = (scene(11.0), scene(12.5, "hand"), scene(13.0, "hand"))
    gate.predict(obs(13.0, states=taking))
    assert gate.last_reason is None  # 0.5 s: still settling
    held = (*taking, scene(13.5, "hand"))
    gate.predict(obs(13.5, states=held))
    assert gate.last_reason == "scene" and len(model.calls) == 2
    # Positions and timestamps are not news.
    moved = SceneState(
        t=15.0, posture="seated", objects=(ObjectSeen("milk", "hand", position=(0.1, 0.2, 0.0)),)
    )
    gate.predict(obs(15.0, states=(scene(13.5, "hand"), moved)))
    assert gate.last_reason is None and len(model.calls) == 2


def test_settled_scene() -> None:
    assert settled_scene(Observation(t=1.0)) is None
    one = Observation(t=3.0, state=scene(1.0), states=(scene(1.0),))
    assert settled_scene(one) is not None  # a single report that has held two seconds


def test_an_act_decision_is_asked_again_when_its_event_leaves_the_window(gate, model) -> None:
    assert gate.predict(obs(11.0, [POUR])).task_index == MILK
    gate.predict(obs(20.0))  # the event has left the window: the evidence is gone
    assert gate.last_reason == "evidence" and len(model.calls) == 2
    assert gate.predict(obs(21.0)).task_index == NO_ACT
    assert gate.last_reason is None and len(model.calls) == 2


def test_a_no_act_decision_stands_when_events_leave_the_window() -> None:
    class Quiet(CountingModel):
        def predict(self, window):
            self.calls.append(window.t)
            return Prediction.no_act(reasoning="nothing to do")

    quiet = Quiet()
    gate = GatedPredictor(quiet)
    gate.predict(obs(11.0, [POUR]))
    gate.predict(obs(20.0))
    assert gate.last_reason is None and quiet.calls == [11.0]


def test_every_tick_is_asked_without_a_tracker(gate, model) -> None:
    for t in (1.0, 2.0, 3.0):
        gate.predict(Observation(t=t, events=(POUR,)))
    assert len(model.calls) == 3 and gate.reasons == {"first": 1, "blind": 2}


def test_a_failed_call_is_asked_again() -> None:
    failing = CountingModel(error="timeout: no answer in 10 s")
    gate = GatedPredictor(failing)
    gate.predict(obs(11.0))
    gate.predict(obs(12.0))
    assert failing.calls == [11.0, 12.0] and gate.last_reason == "retry"


def test_a_new_memory_and_a_new_day_are_asked_again(gate, model) -> None:
    gate.predict(obs(11.0))
    gate.set_memory(ListMemory())
    assert model.memory == ListMemory()
    gate.predict(obs(12.0))
    assert gate.last_reason == "memory"
    gate.reset()
    assert model.resets == 1
    gate.predict(obs(1.0))
    assert gate.last_reason == "first"
    assert (gate.ticks, gate.model_calls, gate.skipped) == (3, 3, 0)  # kept across reset


def test_a_heartbeat_bounds_the_time_between_calls(model) -> None:
    gate = GatedPredictor(model, GateConfig(max_skip_s=5.0))
    for t in range(10, 21):
        gate.predict(obs(float(t)))
    assert model.calls == [10.0, 15.0, 20.0]
    with pytest.raises(ValueError, match="max_skip_s"):
        GateConfig(max_skip_s=0)


def test_the_factory_gates_any_backend() -> None:
    made = make_predictor(CAT, None, baseline="lit", gate=GateConfig())
    assert isinstance(made, GatedPredictor) and type(made.inner).__name__ == "LitPredictor"


def test_a_repeated_dispatch_is_not_dispatched_again(model) -> None:
    inputs = TickInputs()
    executor = FakeExecutor()
    gate = GatedPredictor(model)
    loop = PredictorLoop(CAT, gate, inputs, executor=executor)
    inputs.add_event(POUR)
    for t in (8.0, 9.0, 10.0, 11.0):
        inputs.set_state(scene(t))
    records = [loop.tick(t) for t in (11.0, 12.0, 13.0)]
    assert [r.dispatched for r in records] == [True, False, False]
    assert records[1].veto == records[2].veto and "already running" in records[1].veto
    assert executor.calls == [(CAT[MILK].action, MILK)]  # the repeat never reached System 1
    assert len(model.calls) == 1  # the 'accepted' echo is not news
    loop.task_finished(executor.finish(), "succeeded")
    loop.tick(14.0)
    assert gate.last_reason == "outcome" and len(model.calls) == 2

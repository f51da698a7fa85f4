"""The run-time loop: windows from buffered bus inputs, safety, dispatch, no pile-up."""

import logging
from dataclasses import dataclass

from pam.memory import NO_ACT, ListMemory, Rule, builtin_catalog
from pam.perception import ObjectSeen, RobotOutcome, SceneEvent, SceneState, wire
from pam.predictor.embedded import EmbeddedPredictor
from pam.predictor.loop import PredictorLoop
from pam.predictor.prediction import Prediction
from pam.predictor.window import TickInputs
from pam.v1 import perception_pb2

CAT = builtin_catalog("scenario_a")
MILK = "Pick up the milk and place it next to the person."


@dataclass
class Status:
    task_id: str
    phase: str
    reason: str = ""


class FakeExecutor:
    """A full stand-in for System 1: accepts one task at a time, can refuse or be down."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, int]] = []
        self.down = False
        self.running: str | None = None

    def dispatch(self, action, task_index=-1, request_id="", reason=""):
        if self.down:
            raise ConnectionError("executor unavailable")
        self.calls.append((action, task_index))
        if self.running is not None:
            return Status(request_id, "refused", "busy: another task is running")
        if CAT.index_of(action) != task_index:
            return Status(request_id, "refused", "index mismatch")
        self.running = request_id
        return Status(request_id, "accepted")

    def finish(self):
        done, self.running = self.running, None
        return done


def state(milk_place="storage", holding=(), t=0.0):
    return SceneState(
        t=t,
        posture="seated",
        holding=tuple(holding),
        objects=(ObjectSeen("milk", milk_place, "milk" in holding),),
    )


def make_loop(executor):
    memory = ListMemory(rules=(Rule("Person starts pouring cereal into the bowl", MILK),))
    inputs = TickInputs()
    decisions = []
    loop = PredictorLoop(
        CAT,
        EmbeddedPredictor(CAT, memory),
        inputs,
        executor=executor,
        on_decision=decisions.append,
        backoff_ticks=3,
    )
    return loop, inputs, decisions


def test_dispatches_once_and_not_again_while_running():
    ex = FakeExecutor()
    loop, inputs, decisions = make_loop(ex)
    inputs.set_state(state())
    inputs.add_event(
        SceneEvent(t=10.0, caption="Person begins to pour the cereal into the bowl", actor="person")
    )
    for t in range(10, 15):
        loop.tick(float(t))
    assert [d.task_index for d in decisions] == [1] * 5
    assert [d.dispatched for d in decisions] == [True, False, False, False, False]
    assert "already running" in decisions[1].veto
    assert len(ex.calls) == 1
    loop.task_finished(ex.finish(), "succeeded")
    assert loop.tick(15.0).dispatched
    # The robot's own dispatches and outcomes reach the next windows.
    outcomes = [(r.t, r.task_index, r.outcome) for r in inputs.window(15.0).robot]
    assert outcomes == [(10.0, 1, "accepted"), (14.0, 1, "succeeded"), (15.0, 1, "accepted")]


def test_a_task_the_person_usually_does_before_the_robot_gets_there_is_not_started():
    """The rule's evidence: the person fetched the milk 5 s after the cue. A robot that
    needs 6 s to hold the milk would race them: the task is decided (and scored) but not
    started; a robot that needs 3 s starts it, and so does a loop with no lead set."""
    from pam.memory.model import Provenance, RuleMeta

    prov = Provenance(day=1, t_start_s=20.0, t_end_s=25.0, cue="Person starts pouring cereal")
    memory = ListMemory(rules=(Rule("Person starts pouring cereal", MILK, RuleMeta((prov,))),))
    cue = SceneEvent(
        t=10.0, caption="Person begins to pour the cereal into the bowl", actor="person"
    )

    def first_tick(lead):
        ex, inputs = FakeExecutor(), TickInputs()
        loop = PredictorLoop(
            CAT, EmbeddedPredictor(CAT, memory), inputs, executor=ex, start_lead_s=lead
        )
        inputs.set_state(state())
        inputs.add_event(cue)
        return loop.tick(11.0), ex

    d, ex = first_tick(6.0)
    assert d.task_index == 1 and not d.dispatched and ex.calls == []
    assert "too late to start" in d.veto and "by 15 s" in d.veto
    for lead in (3.0, 0.0):
        d, ex = first_tick(lead)
        assert d.dispatched and ex.calls == [(MILK, 1)]
    # Another task due on the same cue, that the person did 30 s after it, goes instead.
    later = Provenance(day=1, t_start_s=20.0, t_end_s=50.0, cue="Person starts pouring cereal")
    memory = ListMemory(
        rules=(
            *memory.rules,
            Rule("Person starts pouring cereal", CAT[2].action, RuleMeta((later,))),
        )
    )
    d, ex = first_tick(6.0)
    assert d.task_index == 2 and d.dispatched and ex.calls == [(CAT[2].action, 2)]
    assert "too late to start" in d.veto


def test_safety_blocks_held_and_satisfied_objects():
    ex = FakeExecutor()
    loop, inputs, _ = make_loop(ex)
    inputs.add_event(
        SceneEvent(t=10.0, caption="Person starts pouring cereal into the bowl", actor="person")
    )
    inputs.set_state(state(milk_place="hand", holding=("milk",)))
    d = loop.tick(11.0)
    assert not d.dispatched and "holding" in d.veto
    inputs.set_state(state(milk_place="near_person"))
    d = loop.tick(12.0)
    assert not d.dispatched and "already next to the person" in d.veto
    assert ex.calls == []


def test_a_dead_executor_is_visible_and_does_not_pile_up():
    ex = FakeExecutor()
    ex.down = True
    loop, inputs, _ = make_loop(ex)
    inputs.set_state(state())
    inputs.add_event(
        SceneEvent(t=10.0, caption="Person starts pouring cereal into the bowl", actor="person")
    )
    out = [loop.tick(float(t)) for t in range(10, 16)]
    assert out[0].error.startswith("dispatch_failed") and not out[0].dispatched
    assert all("backing off" in (d.veto or "") for d in out[1:4])  # no calls during the backoff
    assert loop.dispatch_failures == 2  # tick 10 and, after three quiet ticks, tick 14
    ex.down = False
    assert not out[-1].dispatched


class FlakyPredictor:
    """A backend that breaks its contract: it raises, or answers something else, on some ticks."""

    def __init__(self, broken: dict[float, object]) -> None:
        self.broken = broken

    def predict(self, window):
        what = self.broken.get(window.t)
        if isinstance(what, Exception):
            raise what
        if what is not None:
            return what
        return Prediction(observation="", reasoning="milk next", task_index=1)

    def set_memory(self, memory):
        pass

    def reset(self):
        pass


def test_a_backend_that_raises_costs_one_tick_not_the_loop(caplog):
    ex = FakeExecutor()
    backend = FlakyPredictor(
        {
            10.0: RuntimeError("CUDA out of memory"),
            11.0: "1",  # not a Prediction
            12.0: ValueError("Exceeds the limit (4300 digits)"),
        }
    )
    decisions = []
    loop = PredictorLoop(CAT, backend, TickInputs(), executor=ex, on_decision=decisions.append)
    with caplog.at_level(logging.ERROR, logger="pam.predictor.step"):
        out = [loop.tick(float(t)) for t in range(10, 14)]
    assert [d.task_index for d in out] == [NO_ACT, NO_ACT, NO_ACT, 1]
    assert [d.dispatched for d in out] == [False, False, False, True]
    assert out[0].error == "internal: RuntimeError: CUDA out of memory"
    assert out[1].error == "internal: the backend answered a str, not a Prediction"
    assert out[2].error.startswith("internal: ValueError")
    assert out[3].error is None and ex.calls == [(MILK, 1)]
    assert loop.consecutive_errors == 0 and len(decisions) == 4
    logged = [r for r in caplog.records if r.name == "pam.predictor.step"]
    assert len(logged) == 3 and "FlakyPredictor raised at t=10.0" in logged[0].getMessage()
    assert logged[0].exc_info is not None  # the traceback goes to the log, not the loop


def test_window_has_only_what_was_perceived():
    inputs = TickInputs()
    for t in range(0, 12):
        inputs.add_frame(float(t), bytes([t]))
    inputs.add_event(SceneEvent(t=1.0, caption="old", actor="person"))
    inputs.add_event(SceneEvent(t=8.0, caption="recent", actor="person"))
    inputs.add_outcome(RobotOutcome(9.0, 1, MILK, "refused", "busy"))
    seen = state(holding=("milk",), t=10.9)
    inputs.set_state(seen)
    w = inputs.window(11.0)
    # The events of the last nine seconds, nothing made up from the state.
    assert [e.caption for e in w.events] == ["recent"]
    assert w.state is seen and w.state.held == {"milk"}
    assert [r.outcome for r in w.robot] == ["refused"]
    assert w.frames == (bytes([3]), bytes([5]), bytes([7]), bytes([9]), bytes([11]))


def test_scene_state_round_trips_through_the_wire():
    msg = perception_pb2.SceneState()
    msg.person.posture = "seated"
    msg.person.holding.append("bowl")
    o = msg.objects.add(
        name="milk", place=perception_pb2.OBJECT_PLACE_NEAR_PERSON, touched_by_person=False
    )
    o.pose.position.x = 0.3
    s = wire.state_from_pb(msg)
    assert s.object("milk").place == "near_person" and s.holding == ("bowl",)
    assert s.object("milk").position == (0.3, 0.0, 0.0)
    assert wire.state_from_pb(wire.state_to_pb(s, 1)) == s
    assert NO_ACT == -1

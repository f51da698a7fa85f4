"""The LIT baseline tracks object progress through generic stages and rarely fires."""

from __future__ import annotations

import pytest

from pam.day import load_day
from pam.memory import NO_ACT, builtin_catalog
from pam.perception import ObjectSeen, Observation, SceneState
from pam.predictor.lit import STAGES, LitConfig, LitPredictor
from pam.predictor.prediction import TaskPredictor
from pam.predictor.replay import DayFeed

CAT = builtin_catalog("scenario_a")
T1, T2, T3, T4, T5, T6 = range(6)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Scenario A day 1 (not rendered, perfect perception), replayed through LIT:
    (windows, predictions, stages)."""
    from pam.sim.generate import generate_day
    from pam.sim.routine import load_routine

    out = tmp_path_factory.mktemp("lit")
    day = load_day(generate_day(load_routine("scenario_a"), 1, 7, out).path)
    p = LitPredictor(CAT)
    ticks, preds, stages = [], [], []
    feed = DayFeed(day)
    for t in feed:
        window = feed.inputs.window(t)
        preds.append(p.predict(window))
        ticks.append(window)
        stages.append({k: n.stage for k, n in p.progress.items()})
    return ticks, preds, stages, p


def obj(state, name):
    return state.object(name)


def test_graph_holds_only_objects_that_catalogue_tasks_move(run):
    _, _, stages, _ = run
    assert set(stages[0]) == {"bowl", "cereal", "milk", "wet wipe"}  # no laptop, no medicine
    assert all(s in STAGES for st in stages for s in st.values())


def test_stages_follow_the_days_state(run):
    ticks, _, stages, _ = run
    seen = {"bowl": [], "cereal": [], "milk": [], "wet wipe": []}
    settle = LitConfig().settle_s
    for i, (tick, st) in enumerate(zip(ticks, stages, strict=True)):
        # The graph believes a report once it has held for settle_s: compare with then.
        before = ticks[max(0, i - int(settle + 0.5))].state
        state = tick.state
        for name, key in (("bowl", "bowl"), ("milk", "milk"), ("wet_wipe", "wet wipe")):
            o, b = obj(state, name), obj(before, name)
            if o.place == "storage" and b.place == "storage":
                assert st[key] == "storage"
            if st[key] == "in_use":
                assert o.touched or b.touched or "hand" in (o.place, b.place)
            if st[key] in ("released", "idle"):
                assert o.place in ("desk", "near_person") or b.place in ("desk", "near_person")
        for key in seen:
            if not seen[key] or seen[key][-1] != st[key]:
                seen[key].append(st[key])
    # The bowl is carried in, put down (not yet used), used for the meal, set aside, idles
    # on the desk, and is put away.
    bowl = seen["bowl"]
    assert bowl[:2] == ["carried", "brought_out"]
    assert bowl.index("in_use") < bowl.index("idle") < len(bowl) - 1 and bowl[-1] == "storage"
    # The wipe lies on the desk unused until taken; after wiping it is left and idles.
    assert seen["wet wipe"][0] == "brought_out" and seen["wet wipe"][-1] == "idle"
    # Milk: fetched from storage, used, released next to the person, put back.
    assert seen["milk"][0] == "storage" and "in_use" in seen["milk"]
    assert seen["milk"][-1] == "storage"


def test_proposes_putting_the_bowl_away_while_it_idles_on_the_desk(run):
    ticks, preds, stages, _ = run
    t5 = [i for i, p in enumerate(preds) if p.task_index == T5]
    assert t5, "LIT never proposed T5"
    lag = int(LitConfig().settle_s + 0.5)  # a pick-up is believed this much later
    for i in t5:
        bowl = obj(ticks[i - lag].state, "bowl")
        assert bowl.place == "desk" and not bowl.touched
        assert stages[i]["bowl"] == "idle"
        assert "bowl released after use" in preds[i].reasoning
    # ... and only after the stall time, never right when it is set aside.
    aside = next(i for i, tk in enumerate(ticks) if obj(tk.state, "bowl").place == "desk")
    assert t5[0] - aside >= LitConfig().stall_s - 1


def test_conservative_valid_and_never_brings_without_evidence(run):
    ticks, preds, _, p = run
    assert all(pr.task_index == NO_ACT or 0 <= pr.task_index < len(CAT) for pr in preds)
    assert all(pr.error is None for pr in preds)
    fired = {pr.task_index for pr in preds} - {NO_ACT}
    assert fired <= {T3, T4, T5, T6}  # put-away and discard only on a day without a robot
    assert p.fired == sum(not pr.is_no_act for pr in preds) < len(preds) / 4
    # The bowl was only carried in at the start: nothing to put away then.
    assert all(pr.is_no_act for pr in preds[:30])


def _state(t, *, holding=(), **objects):
    return SceneState(
        t=t,
        posture="seated",
        holding=tuple(holding),
        objects=tuple(ObjectSeen(n, place, n in holding, st) for n, (place, st) in objects.items()),
    )


NO_SETTLE = LitConfig(settle_s=0.0, jump_settle_s=0.0)


def test_bring_task_only_after_a_premature_put_away():
    p = LitPredictor(CAT, NO_SETTLE)

    def at(t, **kw):
        return p.predict(Observation(t=t, state=_state(t, **kw)))

    at(0, milk=("storage", ""))
    at(1, milk=("hand", ""), holding=["milk"])
    assert p.progress["milk"].stage == "carried"  # taken out of storage: a transport
    at(2, milk=("near_person", ""))
    assert p.progress["milk"].stage == "brought_out"
    at(3, milk=("hand", ""), holding=["milk"])  # picked up on the desk: a use
    assert p.progress["milk"].stage == "in_use"
    assert at(4, milk=("near_person", "")).is_no_act
    at(5, milk=("gripper", ""))  # the robot takes it before the person is done with it
    assert p.progress["milk"].stage == "robot"
    out = at(8, milk=("storage", ""))
    assert out.task_index == T2 and "stored before the person was done" in out.reasoning
    # Once it is back on the desk, the evidence is used up.
    assert at(11, milk=("near_person", "")).is_no_act
    at(30, milk=("storage", ""))
    assert at(31, milk=("storage", "")).is_no_act


def test_a_momentary_glitch_does_not_move_the_graph():
    p = LitPredictor(CAT)  # settle_s = 1.0
    p.predict(Observation(t=0, state=_state(0, bowl=("near_person", ""))))
    p.predict(Observation(t=0.1, state=_state(0.1, bowl=("near_person", ""))))
    p.predict(Observation(t=0.2, state=_state(0.2, bowl=("storage", ""))))  # a wrong place
    assert p.progress["bowl"].stage == "brought_out"
    p.predict(Observation(t=0.3, state=_state(0.3, bowl=("near_person", ""))))
    assert p.progress["bowl"].stage == "brought_out"
    # A two-second jump to storage that nothing carried is not believed either.
    for k in range(4, 24):
        p.predict(Observation(t=k / 10, state=_state(k / 10, bowl=("storage", ""))))
    assert p.progress["bowl"].stage == "brought_out"


def test_spent_state_shortens_the_stall_and_prefers_the_trash():
    p = LitPredictor(CAT, LitConfig(stall_s=5, stall_near_s=50, settle_s=0.0, jump_settle_s=0.0))
    p.predict(Observation(t=0, state=_state(0, wet_wipe=("desk", "fresh"))))
    p.predict(
        Observation(t=0.5, state=_state(0.5, wet_wipe=("hand", "fresh"), holding=["wet_wipe"]))
    )
    p.predict(Observation(t=1, state=_state(1, wet_wipe=("hand", "used"), holding=["wet_wipe"])))
    p.predict(Observation(t=2, state=_state(2, wet_wipe=("near_person", "used"))))
    assert p.progress["wet wipe"].stage == "released"
    out = p.predict(Observation(t=8, state=_state(8, wet_wipe=("near_person", "used"))))
    assert out.task_index == T6


def test_no_state_or_a_broken_state_is_no_act():
    p = LitPredictor(CAT)
    assert p.predict(Observation(t=0)).reasoning.startswith("no scene state")
    out = p.predict(Observation(t=1, state="not a scene state"))  # type: ignore[arg-type]
    assert out.task_index == NO_ACT and out.error.startswith("internal:")
    p.reset()
    assert p.progress == {}
    assert isinstance(p, TaskPredictor)


def test_config_rejects_bad_stall_times():
    with pytest.raises(ValueError, match="stall_s"):
        LitConfig(stall_s=30, stall_near_s=10)

"""The LIT baseline tracks object progress through generic stages and rarely fires."""

from __future__ import annotations

import pytest

from pam.eval.replay import DayReplay
from pam.memory import NO_ACT, builtin_catalog
from pam.predictor.lit import STAGES, LitConfig, LitPredictor
from pam.predictor.prediction import TaskPredictor, Window
from pam.sim.dataset import load_day

CAT = builtin_catalog("scenario_a")
T1, T2, T3, T4, T5, T6 = range(6)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Scenario A day 1 (not rendered), replayed through LIT: (ticks, predictions, stages)."""
    from pam.sim.generate import generate_day
    from pam.sim.routine import load_routine

    out = tmp_path_factory.mktemp("lit")
    day = load_day(generate_day(load_routine("scenario_a"), 1, 7, out).path)
    p = LitPredictor(CAT)
    ticks, preds, stages = [], [], []
    for tick in DayReplay(day):
        preds.append(p.predict(tick.window))
        ticks.append(tick)
        stages.append({k: n.stage for k, n in p.progress.items()})
    return ticks, preds, stages, p


def obj(state, name):
    return next(o for o in state["objects"] if o["name"] == name)


def test_graph_holds_only_objects_that_catalogue_tasks_move(run):
    _, _, stages, _ = run
    assert set(stages[0]) == {"bowl", "cereal", "milk", "wet wipe"}  # no laptop, no medicine
    assert all(s in STAGES for st in stages for s in st.values())


def test_stages_follow_the_days_state(run):
    ticks, _, stages, _ = run
    seen = {"bowl": [], "cereal": [], "milk": [], "wet wipe": []}
    for tick, st in zip(ticks, stages, strict=True):
        state = tick.window.state
        for name, key in (("bowl", "bowl"), ("milk", "milk"), ("wet_wipe", "wet wipe")):
            o = obj(state, name)
            if o["place"] == "storage":
                assert st[key] == "storage"
            if st[key] == "in_use":
                assert o["touched_by_person"] or o["place"] == "hand"
            if st[key] in ("released", "idle"):
                assert o["place"] in ("desk", "near_person") and not o["touched_by_person"]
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
    for i in t5:
        bowl = obj(ticks[i].window.state, "bowl")
        assert bowl["place"] == "desk" and not bowl["touched_by_person"]
        assert stages[i]["bowl"] == "idle"
        assert "bowl released after use" in preds[i].reasoning
    # ... and only after the stall time, never right when it is set aside.
    aside = next(i for i, tk in enumerate(ticks) if obj(tk.window.state, "bowl")["place"] == "desk")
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


def _state(t, *, holding=(), activity="idle", **objects):
    return {
        "time": {"day": 1, "t_s": t},
        "person": {"posture": "seated", "activity": activity, "holding": list(holding)},
        "objects": [
            {
                "name": n,
                "place": place,
                "state": st,
                "touched_by_person": n in holding,
            }
            for n, (place, st) in objects.items()
        ],
    }


def test_bring_task_only_after_a_premature_put_away():
    p = LitPredictor(CAT)

    def at(t, **kw):
        return p.predict(Window(t=t, state=_state(t, **kw)))

    at(0, milk=("storage", ""))
    at(1, milk=("hand", ""), holding=["milk"], activity="pouring")
    assert p.progress["milk"].stage == "in_use"
    assert at(2, milk=("near_person", "")).is_no_act
    at(3, milk=("gripper", ""))  # the robot takes it before the person is done with it
    assert p.progress["milk"].stage == "robot"
    out = at(6, milk=("storage", ""))
    assert out.task_index == T2 and "stored before the person was done" in out.reasoning
    # Once it is back on the desk, the evidence is used up.
    assert at(9, milk=("near_person", "")).is_no_act
    at(30, milk=("storage", ""), activity="putting back")
    assert at(31, milk=("storage", "")).is_no_act


def test_spent_state_shortens_the_stall_and_prefers_the_trash():
    p = LitPredictor(CAT, LitConfig(stall_s=5, stall_near_s=50))
    p.predict(Window(t=0, state=_state(0, wet_wipe=("hand", "fresh"), holding=["wet_wipe"])))
    p.predict(
        Window(
            t=1,
            state=_state(1, wet_wipe=("hand", "used"), holding=["wet_wipe"], activity="wiping"),
        )
    )
    p.predict(Window(t=2, state=_state(2, wet_wipe=("near_person", "used"))))
    assert p.progress["wet wipe"].stage == "released"
    out = p.predict(Window(t=8, state=_state(8, wet_wipe=("near_person", "used"))))
    assert out.task_index == T6


def test_no_state_or_a_broken_state_is_no_act():
    p = LitPredictor(CAT)
    assert p.predict(Window(t=0)).reasoning.startswith("no scene state")
    out = p.predict(Window(t=1, state={"objects": [{"place": "desk"}]}))
    assert out.task_index == NO_ACT and out.error.startswith("internal:")
    p.reset()
    assert p.progress == {}
    assert isinstance(p, TaskPredictor)


def test_config_rejects_bad_stall_times():
    with pytest.raises(ValueError, match="stall_s"):
        LitConfig(stall_s=30, stall_near_s=10)

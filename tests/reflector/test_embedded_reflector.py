"""The embedded reflector applies appendix F's rules to days the test generates."""

from pathlib import Path

import pytest

from pam.memory import FsmMemory, ListMemory, Rule, State, Transition, to_dict, validate
from pam.reflector.embedded import IN_MOTION, PREEMPTABLE, TAKEOVER, EmbeddedReflector, segment
from pam.reflector.reflection import DayMaterial
from pam.sim.dataset import load_day
from pam.sim.desk import DeskSim
from pam.sim.events import PerceptionNoise
from pam.sim.generate import generate_day, write_logs
from pam.sim.routine import load_routine


@pytest.fixture(scope="module")
def routine():
    return load_routine("scenario_a")


@pytest.fixture(scope="module")
def day1(routine, tmp_path_factory):
    out = tmp_path_factory.mktemp("days")
    generate_day(routine, 1, 7, out)
    return load_day(out / "day_01", check_frames=False)


@pytest.fixture(scope="module")
def fsm_reflector(routine):
    return EmbeddedReflector("fsm", routine.catalog)


def performed_tasks(day) -> set[int]:
    """Catalogue tasks the person performed, straight from the action log."""
    out = set()
    for a in day.actions:
        if a.actor == "person" and a.kind in TAKEOVER and a.objects:
            idx = day.catalog.index_of(
                f"Pick up the {a.objects[0].replace('_', ' ')} and place it {TAKEOVER[a.kind]}."
            )
            if idx is not None:
                out.add(idx)
    return out


def test_build_mirrors_only_what_the_person_did(day1, fsm_reflector):
    r = fsm_reflector.reflect(DayMaterial(day=1, day_dir=day1.path), None)
    assert r.ok, r.error
    m = r.memory
    assert isinstance(m, FsmMemory)
    assert validate(to_dict(m)).ok
    tasks = {day1.catalog.index_of(rule.action) for _, rule in m.iter_rules()}
    assert None not in tasks
    performed = performed_tasks(day1)
    leftovers = tasks - performed
    # Besides what the person did, only a used-up object left on the desk (the wet wipe).
    assert all(day1.catalog[i].location == "in the trash can" for i in leftovers)
    assert performed <= tasks


def test_cues_are_valid_triggers(day1, fsm_reflector):
    m = fsm_reflector.reflect(DayMaterial(day=1, day_dir=day1.path), None).memory
    by_caption = {e.caption: e for e in day1.events}
    for _, rule in m.iter_rules():
        obj = day1.catalog[day1.catalog.index_of(rule.action)].object
        for clause in rule.clauses:
            e = by_caption[clause]  # every cue is something perception reported
            assert e.actor == "person"
            assert e.kind not in PREEMPTABLE  # the robot could not pre-empt it
            names = {o.replace("_", " ") for o in e.objects}
            assert not (obj in names and e.kind in IN_MOTION), (clause, rule.action)


def test_phases_follow_the_activities(day1, fsm_reflector):
    segs = segment([e for e in day1.events if e.actor == "person"])
    phases = [s.phase for s in segs]
    assert phases[0] == "arriving" and phases[-1] == "leaving"
    assert {"preparing_food", "eating", "working"} <= set(phases)
    m = fsm_reflector.reflect(DayMaterial(day=1, day_dir=day1.path), None).memory
    assert m.initial_state == "arriving"
    for a, b in zip(segs, segs[1:], strict=False):
        assert b.phase in {t.to for t in m.state(a.phase).next}


def test_update_broadens_and_keeps_old_cues(routine, day1, fsm_reflector, tmp_path):
    generate_day(routine, 2, 8, tmp_path)
    day2 = load_day(tmp_path / "day_02", check_frames=False)
    prior = fsm_reflector.reflect(DayMaterial(day=1, day_dir=day1.path), None).memory
    new = fsm_reflector.reflect(DayMaterial(day=2, day_dir=day2.path), prior).memory
    old_rules = {(s, r.action): r for s, r in prior.iter_rules()}
    for (s, action), r in old_rules.items():
        after = next(x for st, x in new.iter_rules() if st == s and x.action == action)
        assert set(r.clauses) <= set(after.clauses)  # nothing dropped
    assert new.n_rules >= prior.n_rules
    # A rule that fired in time on every occurrence is left alone.
    fired = [(t, k) for k in range(6) for t in range(0, 400)]
    same = fsm_reflector.reflect(
        DayMaterial(day=2, day_dir=day2.path, decisions=fired), prior
    ).memory
    assert sum(len(r.clauses) for _, r in same.iter_rules()) <= sum(
        len(r.clauses) for _, r in new.iter_rules()
    )


def test_feedback_is_authoritative(day1, routine):
    lst = EmbeddedReflector("list", routine.catalog)
    m = lst.reflect(
        DayMaterial(day=1, day_dir=day1.path, feedback="Please don't bring me the milk."), None
    ).memory
    assert isinstance(m, ListMemory)
    assert all("milk" not in r.action for r in m.rules)


def test_a_rule_the_person_undid_is_removed(routine, tmp_path):
    """Closed loop: the robot brings the cereal while the person works; they put it back."""
    sim = DeskSim(routine, "day1", 3, day=1, noise=PerceptionNoise())
    done = False
    while not sim.done:
        sim.step()
        if (
            not done
            and sim.world.person.activity == "typing"
            and sim.world.place_of("cereal") == "storage"
        ):
            done = sim.perform("T1").accepted
    assert done
    folder = tmp_path / "day_01"
    folder.mkdir()
    write_logs(folder, routine, sim, sim.result(), 3, PerceptionNoise())
    day = load_day(folder, check_frames=False)
    undo = [a for a in day.actions if a.actor == "person" and a.reaction and a.kind == "put_back"]
    assert undo and undo[0].objects == ("cereal",)  # visible in the log
    t1 = "Pick up the cereal and place it next to the person."
    prior = FsmMemory(
        initial_state="arriving",
        states=(
            State(
                id="arriving",
                rules=(Rule("Person sits down at the desk", t1),),
                next=(Transition("working", "x"),),
            ),
            State(id="working", rules=(Rule("Person starts typing on the laptop", t1),)),
        ),
    )
    new = (
        EmbeddedReflector("fsm", routine.catalog)
        .reflect(DayMaterial(day=1, day_dir=day.path), prior)
        .memory
    )
    assert all(r.action != t1 for r in new.state("working").rules)  # it fired there and was undone
    assert any(r.action == t1 for r in new.state("arriving").rules)  # the good one stays


def test_bad_day_folder_keeps_the_prior(routine):
    prior = ListMemory()
    r = EmbeddedReflector("list", routine.catalog).reflect(
        DayMaterial(day=1, day_dir=Path("/nonexistent")), prior
    )
    assert r.memory is prior and r.error.startswith("bad_input")

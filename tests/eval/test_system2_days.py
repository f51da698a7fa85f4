"""Issue 4's acceptance on generated days: a memory built by the embedded reflector makes the
embedded predictor fire the right tasks inside their windows; with no memory it stays mostly
silent. Expectations come from the day's own occurrences (its logs), not from constants."""

import json

import pytest

from pam.cli.main import main
from pam.day import load_day
from pam.memory import NO_ACT
from pam.predictor.embedded import EmbeddedPredictor
from pam.predictor.replay import replay
from pam.reflector.embedded import EmbeddedReflector
from pam.sim.generate import generate_day
from pam.sim.routine import load_routine


@pytest.fixture(scope="module")
def days(tmp_path_factory):
    routine = load_routine("scenario_a")
    out = tmp_path_factory.mktemp("s2days")
    generate_day(routine, 1, 11, out)
    generate_day(routine, 2, 12, out)
    return (
        routine,
        load_day(out / "day_01", check_frames=False),
        load_day(out / "day_02", check_frames=False),
    )


def outputs(predictor, day):
    return [(d.t, d.task_index) for d in replay(predictor, day)]


def test_memory_from_day1_fires_the_right_tasks_in_time_on_day2(days):
    routine, day1, day2 = days
    memory = EmbeddedReflector("fsm", routine.catalog).reflect(day1.observation(), None).memory
    ticks = outputs(EmbeddedPredictor(routine.catalog, memory), day2)
    fired_in_window = 0
    occurrences = day2.truth.occurrences
    for occ in occurrences:
        if any(k == occ.task_index and occ.appropriate_from <= t <= occ.deadline for t, k in ticks):
            fired_in_window += 1
    assert fired_in_window >= len(occurrences) - 1, (fired_in_window, len(occurrences))
    wrong = sum(
        1
        for (t, k), lab in zip(ticks, day2.truth.labels, strict=True)
        if k != NO_ACT and lab.label not in (day2.catalog[k].id,)
    )
    fired = sum(1 for _, k in ticks if k != NO_ACT)
    assert fired and wrong / fired < 0.5  # most firings are on frames labelled with that task


def test_no_memory_stays_mostly_silent(days):
    routine, _, day2 = days
    silent = outputs(EmbeddedPredictor(routine.catalog, None), day2)
    assert sum(k != NO_ACT for _, k in silent) / len(silent) < 0.15
    bring = {i for i, t in enumerate(routine.catalog) if t.location == "next to the person"}
    assert not any(k in bring for _, k in silent)  # nothing says what this person wants next


def test_pam_reflect_and_predict_commands(days, tmp_path, capsys):
    _, day1, day2 = days
    mem = tmp_path / "m.yaml"
    assert main(["reflect", "--day", str(day1.path), "--kind", "fsm", "--out", str(mem)]) == 0
    assert "+ state arriving" in capsys.readouterr().out
    ticks = tmp_path / "t.jsonl"
    assert (
        main(["predict", "--day", str(day2.path), "--memory", str(mem), "--out", str(ticks)]) == 0
    )
    rows = [json.loads(x) for x in ticks.read_text().splitlines()]
    assert len(rows) == day2.n_frames
    assert set(rows[0]) == {
        "t",
        "task_index",
        "task",
        "observation",
        "reasoning",
        "error",
        "dispatched",
        "veto",
        "fsm_state",
    }
    assert any(r["task"] for r in rows)
    assert (
        main(
            ["predict", "--day", str(day2.path), "--baseline", "event_driven", "--out", str(ticks)]
        )
        == 2
    )
    assert "has no frames" in capsys.readouterr().err
    assert (
        main(
            ["reflect", "--day", str(day1.path), "--kind", "fsm", "--out", str(tmp_path / "m.txt")]
        )
        == 2
    )

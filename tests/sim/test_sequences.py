"""Sequences of tasks at one desk: each task starts where the last one left the arm."""

from __future__ import annotations

import json

import pytest

from pam.cli.main import main
from pam.sim.routine import Routine
from pam.sim.sequences import run_sequence, sequence_state


def test_a_sequence_starts_with_every_task_object_free(routine_a: Routine) -> None:
    found = sequence_state(routine_a, seed=0, day=1)
    assert found is not None
    world, t = found
    assert t > 0.0
    for task in routine_a.catalog:
        assert not world.is_touched(routine_a.task_object(task))


@pytest.mark.slow
def test_trash_then_shelf_in_one_desk(routine_a: Routine) -> None:
    # The wipe into the bin (right of the base), then the cereal from the shelf (left of
    # it): the straight line between them passes behind the base. Then the milk, back.
    result = run_sequence(routine_a, seed=0, order=["T6", "T1", "T2", "T4"])
    assert result.faults == [] and result.person_contacts == []
    outcomes = {s.task: s.outcome for s in result.steps}
    assert outcomes == {"T6": "success", "T1": "success", "T2": "success", "T4": "success"}, [
        (s.task, s.reasons) for s in result.steps
    ]
    assert result.ok


@pytest.mark.slow
def test_cli_runs_sequences(routine_b: Routine, tmp_path, capsys) -> None:
    out = tmp_path / "seq"
    args = ["sim", "trials", "--routine", "scenario_b", "--trials", "0", "--no-held"]
    assert main([*args, "--sequences", "1", "--seed", "1", "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "trials.json").read_text())
    (seq,) = doc["sequences"]
    assert sorted(seq["order"]) == sorted(t.id for t in routine_b.catalog)
    assert len(seq["steps"]) == len(seq["order"])
    assert seq["ok"], seq
    assert "sequence seed 1000: ok" in capsys.readouterr().out


def test_cli_refuses_negative_sequences(tmp_path) -> None:
    code = main(
        ["sim", "trials", "--routine", "scenario_a", "--sequences", "-1", "--out", str(tmp_path)]
    )
    assert code == 2

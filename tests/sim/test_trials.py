"""Seeded trials with the FR3 at the desk: success judged from MuJoCo, the held-object
refusal, and the ``pam sim trials`` command."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from pam.cli.main import main
from pam.robot.controller import ArmController, ControllerConfig
from pam.sim.arm_scene import AREAS, build_arm_desk
from pam.sim.arm_world import DeskArmWorld
from pam.sim.desk import DeskSim
from pam.sim.routine import Routine
from pam.sim.trials import (
    HELD,
    MonitoredLoop,
    TrialConfig,
    TrialResult,
    judge_end_state,
    run_trial,
)

pytestmark = pytest.mark.slow


def _task(routine: Routine, task_id: str):
    return routine.catalog[routine.catalog.by_id(task_id)]


def _assert_success(result: TrialResult, goal: str) -> None:
    assert result.outcome == "success", result.reasons
    end = np.array(result.end_position)
    assert AREAS[goal].contains_xy(end)  # the object's MuJoCo position at the end
    assert all(d < 0.02 for d in result.moved.values()), result.moved
    assert 5.0 < result.duration < 60.0


def test_bring_trial_succeeds(routine_b: Routine) -> None:
    result = run_trial(routine_b, _task(routine_b, "T1"), 0, TrialConfig())  # medicine
    _assert_success(result, "near_person")


def test_put_away_trial_succeeds(routine_a: Routine) -> None:
    result = run_trial(routine_a, _task(routine_a, "T4"), 1, TrialConfig())  # milk
    _assert_success(result, "storage")


def test_held_object_is_refused(routine_a: Routine) -> None:
    result = run_trial(routine_a, _task(routine_a, "T2"), -1, TrialConfig())
    assert result.outcome == "refused"
    assert result.reasons == [HELD]


def test_knocked_object_fails_the_trial(routine_a: Routine) -> None:
    sim = DeskSim(routine_a, seed=0, record_states=False)
    while sim.time < 12.0:
        sim.step()
    desk = build_arm_desk(sim.world)
    start = {n: desk.body_position(n) for n in desk.present}
    # The cereal is still on the shelf (not at 'near_person'), and the milk is pushed 5 cm.
    joint = desk.model.joint("milk")
    desk.data.qpos[joint.qposadr[0]] += 0.05
    mujoco.mj_forward(desk.model, desk.data)
    result = TrialResult("T1", 0, 0, 1, 12.0, "")
    reasons = judge_end_state(desk, "cereal", "near_person", start, result)
    assert any(r.startswith("not in the near_person area") for r in reasons)
    assert any(r.startswith("knocked the milk (5.0 cm)") for r in reasons)


def test_arm_contact_with_the_person_is_recorded(routine_a: Routine) -> None:
    sim = DeskSim(routine_a, seed=0, record_states=False)
    while sim.time < 12.0:  # seated at the desk
        sim.step()
    desk = build_arm_desk(sim.world)
    world = DeskArmWorld(desk, sim.world)
    controller = ArmController(
        desk.model, desk.data, desk.arm, ControllerConfig(workspace=desk.workspace)
    )
    loop = MonitoredLoop(
        desk.model, desk.data, controller, world.poses, person_geoms=desk.person_geoms
    )
    loop.physics(5)
    assert loop.person_contacts == set()
    # Put the person's right forearm through the hand.
    mocap = desk.model.body("person_forearm_r").mocapid[0]
    desk.data.mocap_pos[mocap] = desk.data.body(desk.arm.hand_body).xpos
    loop.physics(5)
    assert any("person_forearm_r" in pair for pair in loop.person_contacts)


def test_cli_writes_trials_json(tmp_path, capsys) -> None:
    out = tmp_path / "trials"
    code = main(
        [
            "sim",
            "trials",
            "--routine",
            "scenario_a",
            "--tasks",
            "T6",
            "--trials",
            "1",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert code == 0
    doc = json.loads((out / "trials.json").read_text())
    (task,) = doc["tasks"]
    assert task["task"] == "T6" and task["trials"] == 1
    assert task["successes"] == 1 and task["failures"] == []
    assert task["refusals"] == [HELD] and task["false_alarms"] == 0
    assert "T6" in capsys.readouterr().out


def test_cli_lerobot_needs_a_checkpoint(tmp_path) -> None:
    code = main(
        ["sim", "trials", "--routine", "scenario_a", "--policy", "lerobot", "--out", str(tmp_path)]
    )
    assert code == 2

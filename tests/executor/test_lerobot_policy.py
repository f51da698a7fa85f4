"""The LeRobot path: demonstrations -> tiny ACT checkpoint -> a policy running in the executor."""

from __future__ import annotations

import json
import math
import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.lerobot_policy import CheckpointError, LeRobotPolicy, check_features
from pam.executor.status import Phase
from pam.executor.tabletop import build_tabletop
from pam.memory.catalog import builtin_catalog

from .conftest import T2


def _features(cams=("left_back", "right_back", "wrist"), state=8, action=8):
    from lerobot.configs.types import FeatureType, PolicyFeature

    inputs = {
        f"observation.images.{c}": PolicyFeature(FeatureType.VISUAL, (3, 96, 128)) for c in cams
    }
    inputs["observation.state"] = PolicyFeature(FeatureType.STATE, (state,))
    outputs = {"action": PolicyFeature(FeatureType.ACTION, (action,))}
    return SimpleNamespace(input_features=inputs, output_features=outputs)


def test_matching_features_pass_and_mismatches_are_named():
    check_features(_features())
    check_features(_features(cams=("left_back", "right_back", "wrist", "empty_camera_0")))
    with pytest.raises(
        CheckpointError, match=r"cameras this robot lacks: \['observation.images.top'\]"
    ):
        check_features(_features(cams=("top", "right_back", "wrist")))
    with pytest.raises(
        CheckpointError, match=r"'observation.state' has shape \(14,\), ours is \(8,\)"
    ):
        check_features(_features(state=14))
    with pytest.raises(CheckpointError, match=r"'action' has shape \(7,\)"):
        check_features(_features(action=7))


def test_a_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="checkpoint directory not found"):
        LeRobotPolicy.load(tmp_path / "nothing")
    (tmp_path / "config.json").write_text("{}")
    with pytest.raises(CheckpointError, match="lacks model.safetensors, policy_preprocessor.json"):
        LeRobotPolicy.load(tmp_path)


@pytest.mark.slow
def test_a_checkpoint_with_other_features_is_refused(tiny_checkpoint, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(tiny_checkpoint.checkpoint, bad)
    config = json.loads((bad / "config.json").read_text())
    feats = config["input_features"]
    feats["observation.images.top"] = feats.pop("observation.images.left_back")
    (bad / "config.json").write_text(json.dumps(config))
    with pytest.raises(CheckpointError, match="observation.images.top"):
        LeRobotPolicy.load(bad)


@pytest.mark.slow
def test_a_tiny_act_runs_in_the_executor_with_finite_bounded_targets(tiny_checkpoint):
    report = tiny_checkpoint
    assert len(report.losses) == 3 and all(math.isfinite(x) for x in report.losses)
    scene = build_tabletop(seed=1)
    policy = LeRobotPolicy.load(report.checkpoint, workspace=scene.workspace)
    assert policy.n_action_steps == 10 and policy.views == ("left_back", "right_back", "wrist")
    actions = []
    scene.loop.on_step = lambda obs, act: actions.append((obs, act))
    config = ExecutorConfig(max_task_time=1.0, withdraw=False)  # 20 ticks, success not expected
    with Executor(
        builtin_catalog("scenario_a"), scene.world, scene.loop, policy.for_task, config
    ) as ex:
        status = ex.dispatch(T2)
        final = ex.wait(status.task_id, timeout=120)
    scene.close()
    assert final.phase is Phase.FAILED and final.reason.startswith("timeout"), final
    assert policy.task == T2
    assert len(actions) >= 20
    # The whole chunk runs before the next is asked for: one prediction per 10 ticks.
    assert len(policy.chunk_seconds) == math.ceil(len(actions) / 10)
    lower, upper = np.array(scene.workspace.lower), np.array(scene.workspace.upper)
    for obs, act in actions:
        assert set(obs["images"]) == {"left_back", "right_back", "wrist"}
        p = act.ee_pose.position
        assert np.all(np.isfinite(p)) and np.all(p >= lower) and np.all(p <= upper)
        assert np.all(np.isfinite(act.ee_pose.quat)) and 0.0 <= act.gripper_width <= 0.08
    assert scene.controller.fault == ""


@pytest.mark.slow
def test_the_service_serves_a_lerobot_checkpoint(tiny_checkpoint):
    from pam_executor_service.config import ExecutorServiceConfig
    from pam_executor_service.server import ExecutorServer

    from pam.executor.client import RemoteExecutor

    config = ExecutorServiceConfig(
        addr="127.0.0.1:0",
        policy="lerobot",
        checkpoint=tiny_checkpoint.checkpoint,
        max_task_time=0.5,
    )
    with ExecutorServer(config) as server, RemoteExecutor(server.address) as client:
        stream = client.watch()
        status = client.dispatch(T2)
        assert status.phase is Phase.ACCEPTED
        seen = []
        while (s := stream.get(60)) is not None:
            seen.append(s)
            if s.phase.terminal:
                break
        stream.close()
    assert [s.phase for s in seen][:2] == [Phase.ACCEPTED, Phase.RUNNING]
    assert seen[-1].phase is Phase.FAILED and seen[-1].reason == "timeout after 0.5 s"


@pytest.mark.slow
def test_the_training_command_writes_a_checkpoint_the_executor_loads(
    demo_dataset, tmp_path, capsys
):
    from pam.executor.training import main

    with pytest.raises(SystemExit) as info:
        main(["--dataset", str(tmp_path / "none"), "--out", str(tmp_path / "x")])
    assert info.value.code == 2 and "no LeRobotDataset at" in capsys.readouterr().err
    out = tmp_path / "ckpt"
    args = ["--dataset", str(demo_dataset.root), "--out", str(out), "--steps", "1"]
    assert main([*args, "--batch-size", "2"]) == 0
    assert "trained 1 steps in" in capsys.readouterr().out
    assert LeRobotPolicy.load(out).n_action_steps == 10

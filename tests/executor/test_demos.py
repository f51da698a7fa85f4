"""Skill demonstrations recorded as a LeRobotDataset v3 read back with LeRobot."""

from __future__ import annotations

import numpy as np
import pytest

from pam.executor.demos import (
    ACTION_NAMES,
    STATE_NAMES,
    VIEWS,
    action_from_vector,
    action_vector,
    create_demos,
    image_key,
    open_demos,
)
from pam.robot.pose import Pose, top_down

from .conftest import T2, T6


def test_actions_round_trip_with_one_quaternion_sign():
    pose = top_down(np.array([0.5, -0.1, 0.9]), 0.7)
    flipped = Pose(pose.position, -pose.quat)
    from pam.robot.policy import Action

    vec = action_vector(Action(flipped, 0.04))
    assert vec.dtype == np.float32 and vec.shape == (8,) and vec[3] >= 0
    back = action_from_vector(vec)
    assert np.allclose(back.ee_pose.rotation, pose.rotation, atol=1e-6)
    assert np.allclose(
        back.ee_pose.position, pose.position
    ) and back.gripper_width == pytest.approx(0.04)


@pytest.mark.slow
def test_creating_and_opening_a_dataset_prints_no_torchcodec_traceback(tmp_path, capfd, caplog):
    # LeRobot's default decoder, torchcodec, cannot load its FFmpeg libraries on some
    # machines and then logs the whole loading traceback on every load; we name pyav.
    capfd.readouterr()
    ds = create_demos(tmp_path / "demos", image_size=(8, 8))
    for i in range(2):
        frame = {image_key(v): np.zeros((8, 8, 3), np.uint8) for v in VIEWS}
        frame["observation.state"] = np.full(8, i, np.float32)
        frame["action"] = np.full(8, i, np.float32)
        ds.add_frame({**frame, "task": T2})
    ds.save_episode()
    ds.finalize()
    back = open_demos(tmp_path / "demos")
    assert len(back) == 2 and float(back[1]["observation.state"][0]) == 1.0
    out = capfd.readouterr()
    logged = "\n".join(r.getMessage() for r in caplog.records)
    for text in (out.out, out.err, logged):
        assert "torchcodec" not in text and "Traceback" not in text, text[-2000:]


@pytest.mark.slow
def test_recorded_demos_read_back_with_lerobot(demo_dataset):
    assert demo_dataset.failures == [] and demo_dataset.episodes == 2
    ds = open_demos(demo_dataset.root, demo_dataset.repo_id)
    assert ds.meta.total_episodes == 2 and len(ds) == demo_dataset.frames > 200
    assert ds.meta.fps == 20 and ds.meta.robot_type == "franka_fr3"
    assert set(ds.meta.tasks.index) == {T2, T6}
    assert ds.meta.features["observation.state"]["names"] == STATE_NAMES
    assert ds.meta.features["action"]["names"] == ACTION_NAMES
    frame = ds[0]
    for view in ("left_back", "right_back", "wrist"):
        image = frame[f"observation.images.{view}"]
        assert (
            tuple(image.shape) == (3, 96, 128)
            and 0.0 <= float(image.min()) <= float(image.max()) <= 1.0
        )
    assert frame["task"] == T2
    state, action = frame["observation.state"].numpy(), frame["action"].numpy()
    assert state.shape == (8,) and action.shape == (8,)
    assert abs(np.linalg.norm(action[3:7]) - 1.0) < 1e-5 and 0.0 <= action[7] <= 0.08
    last = ds[len(ds) - 1]
    assert last["task"] == T6 and int(last["episode_index"]) == 1

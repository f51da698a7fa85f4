"""``DemoRecorder`` on the in-process tabletop: a cancelled task is discarded, a successful
one becomes an episode whose frames are the actions the arm was sent; the dataset has the
features of ``pam.executor.demos`` and reads back with LeRobot."""

from __future__ import annotations

import numpy as np
import pytest

from pam.executor.demo_recorder import DemoRecorder
from pam.executor.demos import features, open_demos
from pam.executor.executor import Executor
from pam.executor.interface import skill_factory
from pam.executor.status import Phase
from pam.executor.tabletop import build_tabletop
from pam.memory.catalog import builtin_catalog
from tests.executor.conftest import T2, T6

pytestmark = pytest.mark.slow
SIZE = (24, 32)  # (height, width) of the recorded images; the cameras render 48 x 64


def test_only_successful_tasks_are_kept_as_episodes(tmp_path) -> None:
    scene = build_tabletop("scenario_a", seed=3, image_size=(48, 64))
    sent: list[np.ndarray] = []
    set_target = scene.loop.controller.set_target

    def spy(pose, width):  # what the arm was commanded, tick by tick
        sent.append(np.concatenate([pose.position, [width]]))
        return set_target(pose, width)

    scene.loop.controller.set_target = spy
    lines: list[str] = []
    recorder = DemoRecorder(tmp_path / "demos", SIZE, say=lines.append)
    factory = recorder.factory(skill_factory(scene.skill_config()))
    ex = Executor(builtin_catalog("scenario_a"), scene.world, scene.loop, factory)
    recorder.follow(ex)
    try:
        first = ex.dispatch(T6)
        assert ex.cancel(first.task_id).phase is Phase.CANCELLED
        n_cancelled = len(sent)
        second = ex.dispatch(T2, task_index=1)
        assert ex.wait(second.task_id, timeout=300).phase is Phase.SUCCEEDED
    finally:
        ex.close()
        report = recorder.close()
        scene.close()
    assert report.episodes == 1 and report.failures == [(T6, "cancelled")], report
    assert lines[0].startswith(f"demo discarded: {T6!r} cancelled")
    assert lines[1].startswith(f"demo episode 0 recorded: {T2!r}, {report.frames} frames")

    ds = open_demos(tmp_path / "demos")
    assert ds.meta.total_episodes == 1 and len(ds) == report.frames
    assert set(ds.meta.tasks.index) == {T2}
    expected = features(SIZE)
    assert {k: tuple(v["shape"]) for k, v in ds.meta.features.items() if k in expected} == {
        k: tuple(v["shape"]) for k, v in expected.items()
    }
    # One frame per command the skill sent during T2, in order (xyz and the gripper).
    commanded = np.array(sent[n_cancelled:])
    table = ds.hf_dataset.select_columns(["action"]).with_format("numpy")
    actions = np.stack(table["action"])
    assert len(commanded) == len(actions)
    assert np.allclose(actions[:, [0, 1, 2, 7]], commanded, atol=1e-6)
    image = ds[0]["observation.images.wrist"]
    assert tuple(image.shape) == (3, *SIZE) and float(image.max()) > float(image.min())

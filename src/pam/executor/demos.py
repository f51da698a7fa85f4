"""Demonstrations from the skill controller, recorded as a LeRobotDataset (v3).

Each episode runs one catalogue task through the :class:`~pam.executor.executor.Executor`
on a seeded tabletop and records every 20 Hz control tick: the three views (``left_back``,
``right_back``, ``wrist``) as ``observation.images.<view>``, ``observation.state`` (the
seven joints in rad and the gripper opening in m) and ``action``, the commanded target the
OSC tracks: the TCP pose in the world frame (x, y, z in m, quaternion qw, qx, qy, qz with
qw >= 0) and the gripper opening in m (8 numbers), which is what Deoxys' OSC takes and what
the paper's teleoperator streamed (absolute end-effector targets). The task string is the
canonical action. Only episodes the executor judges successful are kept, so a user can
fine-tune pi0.5 on them with LeRobot's own tools (``lerobot-train --dataset.root=DIR``).

Run ``python -m pam.executor.demos --out DIR --episodes 10`` for the paper's 10 per task.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pam.executor.camera import DEFAULT_VIEWS
from pam.executor.executor import Executor
from pam.executor.interface import skill_factory
from pam.executor.status import Phase
from pam.executor.tabletop import build_tabletop
from pam.memory.catalog import builtin_catalog
from pam.robot.policy import Action, Observation
from pam.robot.pose import Pose

FPS = 20  # the paper's control and recording rate
STATE_NAMES = [f"joint_{i}" for i in range(1, 8)] + ["gripper_width"]
ACTION_NAMES = ["x", "y", "z", "qw", "qx", "qy", "qz", "gripper_width"]
VIEWS = tuple(DEFAULT_VIEWS)  # left_back, right_back, wrist
REPO_ID = "local/pam_fr3_demos"
# How LeRobot decodes videos, named on every dataset we create or open. Left to itself it
# tries torchcodec first, and where torchcodec's FFmpeg libraries are missing (say
# libavutil.so.56) every load prints the whole library-loading traceback before falling
# back to pyav. PyAV's wheels bundle FFmpeg, so pyav works everywhere; and the frames are
# PNG unless --videos, so the decoder's speed rarely matters.
VIDEO_BACKEND = "pyav"


def open_demos(root: str | Path, repo_id: str = REPO_ID, **kwargs: Any) -> Any:
    """The LeRobotDataset at ``root``, decoding videos with ``VIDEO_BACKEND``.

    ``kwargs`` go to ``LeRobotDataset`` (``delta_timestamps``, ``episodes``, ...).
    """
    from lerobot.datasets import LeRobotDataset  # heavy: only when reading

    kwargs.setdefault("video_backend", VIDEO_BACKEND)
    return LeRobotDataset(repo_id, root=Path(root), **kwargs)


def create_demos(
    root: str | Path,
    repo_id: str = REPO_ID,
    image_size: tuple[int, int] = (96, 128),
    use_videos: bool = False,
) -> Any:
    """A new, empty LeRobotDataset at ``root`` (which must not exist) with ``features``."""
    from lerobot.datasets import LeRobotDataset  # heavy: only when recording

    return LeRobotDataset.create(
        repo_id=repo_id,
        fps=FPS,
        features=features(image_size, use_videos),
        root=Path(root),
        robot_type="franka_fr3",
        use_videos=use_videos,
        image_writer_threads=4,
        video_backend=VIDEO_BACKEND,
    )


def image_key(view: str) -> str:
    return f"observation.images.{view}"


def features(image_size: tuple[int, int] = (96, 128), use_videos: bool = False) -> dict[str, Any]:
    """The dataset's feature spec (LeRobotDataset.create ``features``)."""
    kind = "video" if use_videos else "image"
    out: dict[str, Any] = {
        image_key(v): {
            "dtype": kind,
            "shape": (*image_size, 3),
            "names": ["height", "width", "channels"],
        }
        for v in VIEWS
    }
    out["observation.state"] = {"dtype": "float32", "shape": (8,), "names": STATE_NAMES}
    out["action"] = {"dtype": "float32", "shape": (8,), "names": ACTION_NAMES}
    return out


def state_vector(obs: Observation) -> np.ndarray:
    """``observation.state``: joints 1..7 (rad) and the gripper opening (m)."""
    return np.concatenate([obs["q"], [obs["gripper_width"]]]).astype(np.float32)


def action_vector(action: Action) -> np.ndarray:
    """``action``: TCP target position (m), quaternion with qw >= 0, gripper opening (m)."""
    quat = np.asarray(action.ee_pose.quat, dtype=float)
    quat = quat / np.linalg.norm(quat)
    if quat[0] < 0:  # q and -q are one rotation: keep one sign so the data is continuous
        quat = -quat
    return np.concatenate([action.ee_pose.position, quat, [action.gripper_width]]).astype(
        np.float32
    )


def action_from_vector(vec: np.ndarray) -> Action:
    """The inverse of :func:`action_vector` (the quaternion renormalised)."""
    v = np.asarray(vec, dtype=float)
    quat = v[3:7] / max(float(np.linalg.norm(v[3:7])), 1e-9)
    return Action(Pose(v[:3].copy(), quat), float(v[7]))


@dataclass
class DemoReport:
    """What was recorded: kept episodes and frames, and the failed runs (task, reason)."""

    root: Path
    repo_id: str
    episodes: int = 0
    frames: int = 0
    failures: list[tuple[str, str]] = field(default_factory=list)


def record_demos(
    root: str | Path,
    actions: Sequence[str] | None = None,
    episodes_per_task: int = 10,
    scenario: str = "scenario_a",
    repo_id: str = REPO_ID,
    image_size: tuple[int, int] = (96, 128),
    use_videos: bool = False,
    first_seed: int = 0,
    max_task_time: float = 30.0,
) -> DemoReport:
    """Record ``episodes_per_task`` successful-or-skipped episodes of each action into a new
    dataset at ``root`` (which must not exist). ``actions`` defaults to the whole catalogue.

    Seeds run ``first_seed, first_seed + 1, ...`` across all episodes, so every episode
    starts from a different jittered layout. Returns the counts; failed runs are skipped.
    """
    from pam.executor.executor import ExecutorConfig

    catalog = builtin_catalog(scenario)
    actions = list(catalog.actions if actions is None else actions)
    root = Path(root)
    dataset = create_demos(root, repo_id, image_size, use_videos)
    report = DemoReport(root, repo_id)
    seed = first_seed
    try:
        for action in actions:
            for _ in range(episodes_per_task):
                scene = build_tabletop(scenario, seed=seed, image_size=image_size)
                seed += 1
                frames: list[dict[str, Any]] = []

                def keep(obs: Observation, act: Action, scene=scene, frames=frames) -> None:
                    images = scene.cameras.render(VIEWS)
                    frame = {image_key(v): images[v] for v in VIEWS}
                    frame["observation.state"] = state_vector(obs)
                    frame["action"] = action_vector(act)
                    frames.append(frame)

                scene.loop.on_step = keep
                config = ExecutorConfig(max_task_time=max_task_time)
                with Executor(
                    catalog, scene.world, scene.loop, skill_factory(scene.skill_config()), config
                ) as ex:
                    status = ex.dispatch(action)
                    final = ex.wait(status.task_id) if status.phase is Phase.ACCEPTED else status
                scene.close()
                if final.phase is not Phase.SUCCEEDED:
                    report.failures.append((action, final.reason))
                    continue
                task = final.action
                for frame in frames:
                    dataset.add_frame({**frame, "task": task})
                dataset.save_episode()
                report.episodes += 1
                report.frames += len(frames)
    finally:
        dataset.finalize()
    return report


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m pam.executor.demos``: record skill demonstrations of a catalogue."""
    p = argparse.ArgumentParser(prog="python -m pam.executor.demos", description=main.__doc__)
    p.add_argument("--out", required=True, type=Path, help="dataset root (must not exist)")
    p.add_argument("--scenario", default="scenario_a")
    p.add_argument("--tasks", default="", help="comma-separated task ids (default: all)")
    p.add_argument("--episodes", type=int, default=10, help="per task (the paper: 10)")
    p.add_argument("--repo-id", default=REPO_ID)
    p.add_argument("--seed", type=int, default=0, help="first layout seed")
    p.add_argument("--videos", action="store_true", help="encode videos instead of PNG frames")
    args = p.parse_args(argv)
    catalog = builtin_catalog(args.scenario)
    ids = [t for t in args.tasks.split(",") if t]
    actions = [catalog[catalog.by_id(t)].action for t in ids] if ids else None
    report = record_demos(
        args.out,
        actions,
        args.episodes,
        args.scenario,
        args.repo_id,
        use_videos=args.videos,
        first_seed=args.seed,
    )
    print(
        f"recorded {report.episodes} episodes, {report.frames} frames at {FPS} Hz into {report.root}"
    )
    for action, reason in report.failures:
        print(f"  skipped a failed run of {action!r}: {reason}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Any LeRobot policy from a local checkpoint, as a :class:`pam.robot.policy.Policy`.

The checkpoint is a ``pretrained_model`` directory as ``lerobot-train`` or
``save_pretrained`` writes it: ``config.json`` (its ``type`` picks the policy class through
LeRobot's factory), ``model.safetensors`` and the processors saved with it
(``policy_preprocessor.json``, ``policy_postprocessor.json`` and their stats). The
observation is the paper's: the three views as ``observation.images.{left_back,right_back,
wrist}`` (float in [0, 1], CHW, resized to the checkpoint's image size), the state (joints
and gripper, :func:`pam.executor.demos.state_vector`) and the task string. The policy
predicts a chunk of actions; the whole chunk (``n_action_steps`` of it) is executed, one per
20 Hz tick, before the next is asked for, as in the paper. Actions are
:func:`pam.executor.demos.action_vector` targets, clipped to the workspace and gripper range.

pi0.5 as in the paper: fine-tune ``lerobot/pi05_base`` on the recorded demos
(``PI05Config``: ``chunk_size=50``, ``n_action_steps=50``, ``num_inference_steps=10``, and
MEAN_STD or recomputed q01/q99 stats for QUANTILES normalisation), then load its
``pretrained_model`` directory here with ``device='cuda'``. Its preprocessor needs the
PaliGemma tokenizer in the local HF cache.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pam.executor.demos import VIEWS, action_from_vector, action_vector, image_key, state_vector
from pam.robot import description as desc
from pam.robot.policy import Action, Observation, Outcome
from pam.robot.pose import Pose
from pam.robot.safety import Workspace
from pam.robot.skill import PickPlaceTask

REQUIRED_FILES = (
    "config.json",
    "model.safetensors",
    "policy_preprocessor.json",
    "policy_postprocessor.json",
)
STATE_KEY, ACTION_KEY = "observation.state", "action"


class CheckpointError(ValueError):
    """The checkpoint cannot drive this robot; the message names what is missing or wrong."""


def check_features(
    config: Any, views: Sequence[str] = VIEWS, state_dim: int = 8, action_dim: int = 8
) -> None:
    """Raise :class:`CheckpointError` unless ``config``'s features fit our cameras and state."""
    inputs, outputs = dict(config.input_features or {}), dict(config.output_features or {})
    problems = []
    ours = {image_key(v) for v in views}
    # pi0/pi0.5 pad missing views with "empty_camera_<i>" inputs they fill themselves.
    cams = {k for k in inputs if k.startswith("observation.images.") and ".empty_camera_" not in k}
    if missing := sorted(cams - ours):
        problems.append(f"it expects cameras this robot lacks: {missing} (we have {sorted(ours)})")
    if unused := sorted(ours - cams):
        problems.append(f"it has no input for our cameras {unused}")
    for key, dim, where in ((STATE_KEY, state_dim, inputs), (ACTION_KEY, action_dim, outputs)):
        if key not in where:
            problems.append(f"it has no {key!r} feature")
        elif tuple(where[key].shape) != (dim,):
            problems.append(f"{key!r} has shape {tuple(where[key].shape)}, ours is ({dim},)")
    padded = {k for k in inputs if ".empty_camera_" in k}
    if extra := sorted(set(inputs) - cams - padded - {STATE_KEY}):
        problems.append(f"it expects inputs we do not provide: {extra}")
    if problems:
        raise CheckpointError(f"checkpoint features do not match the FR3: {'; '.join(problems)}")


@dataclass
class LeRobotPolicy:
    """A loaded LeRobot policy. Build with :meth:`load`; ``for_task`` is a policy factory."""

    policy: Any  # a lerobot PreTrainedPolicy, in eval mode
    preprocessor: Any
    postprocessor: Any
    device: str = "cpu"
    workspace: Workspace | None = None  # targets are clipped into it
    task: str = ""
    outcome: Outcome | None = field(default=None, init=False)
    views: tuple[str, ...] = VIEWS  # what the runtime renders for us
    stops_itself: bool = field(default=False, init=False)  # the executor judges success
    chunk_seconds: list[float] = field(default_factory=list)  # wall s per predicted chunk
    _queue: deque[np.ndarray] = field(default_factory=deque, init=False)

    @classmethod
    def load(
        cls,
        path: str | Path,
        device: str = "cpu",
        workspace: Workspace | None = None,
        n_action_steps: int | None = None,
        num_inference_steps: int | None = None,
    ) -> LeRobotPolicy:
        """Load a ``pretrained_model`` directory; :class:`CheckpointError` when it is unfit.

        ``n_action_steps`` (how much of each chunk to execute) and ``num_inference_steps``
        (flow-matching steps, pi0/pi0.5) override the saved config when given.
        """
        path = Path(path)
        if not path.is_dir():
            raise CheckpointError(f"checkpoint directory not found: {str(path)!r}")
        if missing := [f for f in REQUIRED_FILES if not (path / f).is_file()]:
            raise CheckpointError(f"checkpoint {str(path)!r} lacks {', '.join(missing)}")
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        try:
            config = PreTrainedConfig.from_pretrained(path)
        except Exception as exc:  # draccus raises many kinds for a malformed config.json
            raise CheckpointError(
                f"checkpoint {str(path)!r}: unreadable config.json: {exc}"
            ) from None
        check_features(config)
        config.device = device
        if n_action_steps is not None:
            config.n_action_steps = n_action_steps
        if num_inference_steps is not None and hasattr(config, "num_inference_steps"):
            config.num_inference_steps = num_inference_steps
        policy = get_policy_class(config.type).from_pretrained(path, config=config)
        policy.to(device).eval()
        overrides = {"device_processor": {"device": device}}
        pre, post = make_pre_post_processors(
            config,
            pretrained_path=str(path),
            preprocessor_overrides=overrides,
            postprocessor_overrides=overrides,
        )
        return cls(policy, pre, post, device, workspace)

    @property
    def n_action_steps(self) -> int:
        return int(self.policy.config.n_action_steps)

    def for_task(self, task: PickPlaceTask) -> LeRobotPolicy:
        """The executor's policy factory: this policy, conditioned on the task string."""
        self.task = task.text
        return self

    # --- Policy ---------------------------------------------------------------------------
    def reset(self) -> None:
        self.outcome = None
        self._queue.clear()
        self.policy.reset()

    def act(self, observation: Observation) -> Action:
        """The next action of the current chunk; a new chunk when it is used up."""
        if not self._queue:
            self._queue.extend(self.predict_chunk(observation))
        vec = self._queue.popleft()
        if not np.all(np.isfinite(vec)):
            self.outcome = Outcome(False, "policy produced a non-finite action", 0.0)
            return Action(Pose.from_vector(observation["ee_pose"]), observation["gripper_width"])
        return self._bounded(action_from_vector(vec))

    def predict_chunk(self, observation: Observation) -> list[np.ndarray]:
        """Run the policy once: ``n_action_steps`` unnormalised action vectors."""
        import torch

        images = observation.get("images") or {}
        if missing := [v for v in self.views if v not in images]:
            raise ValueError(f"the observation lacks the views {missing}")
        frame: dict[str, Any] = {
            STATE_KEY: torch.from_numpy(state_vector(observation)),
            "task": self.task,
        }
        shapes = self.policy.config.input_features
        for view in self.views:
            img = torch.from_numpy(images[view]).permute(2, 0, 1).float().div_(255.0)
            _, h, w = shapes[image_key(view)].shape
            if img.shape[1:] != (h, w):
                img = torch.nn.functional.interpolate(img[None], (h, w), mode="bilinear")[0]
            frame[image_key(view)] = img
        start = time.perf_counter()
        with torch.inference_mode():
            batch = self.preprocessor(frame)
            chunk = self.policy.predict_action_chunk(batch)  # (1, chunk_size, action_dim)
            steps = min(self.n_action_steps, chunk.shape[1])
            # The postprocessor unnormalises one (B, action_dim) action at a time.
            out = [self.postprocessor(chunk[:, i]).squeeze(0).cpu().numpy() for i in range(steps)]
        self.chunk_seconds.append(time.perf_counter() - start)
        return out

    def _bounded(self, action: Action) -> Action:
        position = np.asarray(action.ee_pose.position, dtype=float)
        if self.workspace is not None:
            position = np.clip(position, self.workspace.lower, self.workspace.upper)
        width = float(np.clip(action.gripper_width, 0.0, desc.GRIPPER_MAX_WIDTH))
        return Action(Pose(position, action.ee_pose.quat), width)


__all__ = ["CheckpointError", "LeRobotPolicy", "action_vector", "check_features"]

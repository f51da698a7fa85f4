"""``DemoRecorder``: the executor's successful episodes, recorded live as a LeRobotDataset (v3).

The live counterpart of :func:`pam.executor.demos.record_demos` (the in-process tabletop):
the same features (``observation.images.{left_back,right_back,wrist}``,
``observation.state``, ``action``), rate (20 Hz) and task strings (the canonical action),
from whatever arm the executor drives: robot_sim's physical FR3 over the bus with
``pam serve executor --world robot_sim --arm bus --record-demos DIR``.

Each policy the executor makes is wrapped (:meth:`DemoRecorder.factory`). The wrapper reads
the three views, so the runtime puts their latest frames in the observation, and keeps one
frame per control tick whose action the runtime sends to the arm (the policy still running
after ``act``): the images resized to the dataset's size, the state of that tick's
RobotState (joints and gripper opening) and the action, which is the ArmCommand's target.
Ticks where the runtime holds the arm (waiting for the first frames, or for the world to
confirm a place) send no action of the policy and are not recorded. The executor's status
stream (:meth:`DemoRecorder.follow`) decides: a SUCCEEDED task's frames become an episode,
any other end discards them. :meth:`DemoRecorder.close` finalises the dataset (the service
calls it on SIGTERM, after the executor has stopped).
"""

from __future__ import annotations

import collections
import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from pam.executor.demos import (
    REPO_ID,
    VIEWS,
    DemoReport,
    action_vector,
    create_demos,
    image_key,
    state_vector,
)
from pam.executor.executor import Executor
from pam.executor.interface import PolicyFactory
from pam.executor.runtime import wanted_views
from pam.executor.status import Phase
from pam.robot.policy import Action, Observation, Outcome, Policy
from pam.robot.skill import PickPlaceTask

log = logging.getLogger(__name__)


class _Recording:
    """A policy that keeps a dataset frame for every tick whose action is sent.

    Attributes the executor reads when present (``phase``, ``task``, ``stops_itself``) are
    the wrapped policy's.
    """

    def __init__(self, policy: Policy, image_size: tuple[int, int]) -> None:
        self.policy = policy
        self.image_size = image_size  # (height, width)
        self.views = tuple(dict.fromkeys((*wanted_views(policy), *VIEWS)))
        self.frames: list[dict[str, np.ndarray]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.__dict__["policy"], name)

    @property
    def outcome(self) -> Outcome | None:
        return self.policy.outcome

    def reset(self) -> None:
        self.frames.clear()
        self.policy.reset()

    def act(self, observation: Observation) -> Action:
        action = self.policy.act(observation)
        if self.policy.outcome is None:  # the runtime sends this action to the arm
            self.frames.append(self._frame(observation, action))
        return action

    def _frame(self, observation: Observation, action: Action) -> dict[str, np.ndarray]:
        h, w = self.image_size
        images = observation["images"]
        frame = {
            image_key(v): cv2.resize(images[v], (w, h), interpolation=cv2.INTER_AREA)
            if images[v].shape[:2] != (h, w)
            else images[v].copy()
            for v in VIEWS
        }
        frame["observation.state"] = state_vector(observation)
        frame["action"] = action_vector(action)
        return frame


class DemoRecorder:
    """Records the successful tasks of one executor into a new dataset at ``root``.

    Use: ``factory = recorder.factory(factory)`` before building the executor, then
    ``recorder.follow(executor)`` before the first dispatch, and ``recorder.close()`` after
    ``executor.close()``. ``say`` gets one line per kept or discarded episode.
    """

    def __init__(
        self,
        root: str | Path,
        image_size: tuple[int, int] = (96, 128),
        repo_id: str = REPO_ID,
        use_videos: bool = False,
        say: Callable[[str], None] = lambda line: None,
    ) -> None:
        from datasets.utils.logging import disable_progress_bar

        disable_progress_bar()  # one per saved episode in a service's log, otherwise
        self.root, self.image_size, self.say = Path(root), image_size, say
        self.dataset = create_demos(self.root, repo_id, image_size, use_videos)
        self.report = DemoReport(self.root, repo_id)
        # Policies in the order the executor made them. It makes one per accepted task,
        # under its lock, just before it publishes that task's ACCEPTED status; so the
        # n-th ACCEPTED status in the stream is the n-th policy's task.
        self._made: collections.deque[_Recording] = collections.deque()
        self._thread: threading.Thread | None = None
        self._closed = False

    def factory(self, inner: PolicyFactory) -> PolicyFactory:
        """``inner``'s policies, each recording its episode."""

        def make(task: PickPlaceTask) -> Policy:
            policy = _Recording(inner(task), self.image_size)
            self._made.append(policy)
            return policy

        return make

    def follow(self, executor: Executor) -> None:
        """Keep or discard each episode by its task's end (a thread reading its statuses)."""
        stream = executor.watch()
        self._thread = threading.Thread(
            target=self._follow, args=(stream,), name="demo-recorder", daemon=True
        )
        self._thread.start()

    def _follow(self, stream: Any) -> None:
        running: dict[str, _Recording] = {}
        for status in stream:
            if status.phase is Phase.ACCEPTED and self._made:
                running[status.task_id] = self._made.popleft()
            elif status.phase.terminal and status.task_id in running:
                policy = running.pop(status.task_id)
                if status.phase is Phase.SUCCEEDED and policy.frames:
                    self._save(status.action, policy.frames)
                else:
                    why = status.reason or status.phase.value
                    self.report.failures.append((status.action, why))
                    self.say(f"demo discarded: {status.action!r} {status.phase.value} ({why})")
                policy.frames = []

    def _save(self, task: str, frames: list[dict[str, np.ndarray]]) -> None:
        try:
            for frame in frames:
                self.dataset.add_frame({**frame, "task": task})
            self.dataset.save_episode()
        except Exception as exc:  # a full disk must not end the recording of later tasks
            log.exception("saving an episode failed")
            self.dataset.clear_episode_buffer()
            self.report.failures.append((task, f"not saved: {exc}"))
            self.say(f"demo not saved: {task!r}: {type(exc).__name__}: {exc}")
            return
        self.report.episodes += 1
        self.report.frames += len(frames)
        self.say(
            f"demo episode {self.report.episodes - 1} recorded: {task!r}, {len(frames)} frames"
            f" into {self.root}"
        )

    def close(self, timeout: float = 60.0) -> DemoReport:
        """Wait for the last episode (the executor closed: its stream ended), finalise."""
        if not self._closed:
            self._closed = True
            if self._thread is not None:
                self._thread.join(timeout)
            self.dataset.finalize()
        return self.report

"""System 1's executor: dispatch catalogue tasks to the simulated FR3 and report their status.

Modules, by what they hold:

* ``interface`` - ``TaskExecutor`` (dispatch / cancel / watch) and ``PolicyFactory``.
* ``executor``  - ``Executor``, the local implementation: refusals, one task at a time.
* ``status``    - ``TaskStatus``, ``Phase``, ``Refusal``; ``watch`` - status streams.
* ``world``     - the ``World`` protocol the executor reads; catalogue names -> objects.
* ``runtime``   - ``ArmRuntime`` and ``SceneLoop`` (OSC + MuJoCo in-process, camera views).
* ``tabletop``, ``tabletop_world`` - the standalone scene and its ``World``.
* ``camera``    - headless rendering of the three views.
* ``client``, ``wire`` - ``RemoteExecutor`` over gRPC and the proto conversions.
* ``demos``     - skill demonstrations recorded as a LeRobotDataset v3.
* ``training``  - a tiny ACT trained on them (the test path to a checkpoint).
* ``lerobot_policy`` - ``LeRobotPolicy``: any LeRobot checkpoint as a policy.

Importing this package is cheap; the names below load their module (and MuJoCo, or torch
for the LeRobot parts) on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from pam.executor.status import Phase, Refusal, TaskStatus

_LAZY = {
    "Executor": "executor",
    "ExecutorConfig": "executor",
    "TaskExecutor": "interface",
    "PolicyFactory": "interface",
    "skill_factory": "interface",
    "World": "world",
    "ArmRuntime": "runtime",
    "SceneLoop": "runtime",
    "Tabletop": "tabletop",
    "build_tabletop": "tabletop",
    "TabletopWorld": "tabletop_world",
    "RemoteExecutor": "client",
    "record_demos": "demos",
    "train_tiny_act": "training",
    "LeRobotPolicy": "lerobot_policy",
    "CheckpointError": "lerobot_policy",
}

__all__ = ["Phase", "Refusal", "TaskStatus", *sorted(_LAZY)]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"pam.executor.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'pam.executor' has no attribute {name!r}")

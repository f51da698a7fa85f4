"""Shared fixtures for the simulated desk tests."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import pytest
import yaml

os.environ.setdefault("MUJOCO_GL", "egl")

from pam.sim.routine import ROUTINES_DIR, Routine, load_routine  # noqa: E402


@pytest.fixture(scope="session")
def routine_a() -> Routine:
    return load_routine("scenario_a")


@pytest.fixture(scope="session")
def routine_b() -> Routine:
    return load_routine("scenario_b")


@pytest.fixture(scope="session")
def routine_c() -> Routine:
    return load_routine("scenario_c")


@pytest.fixture
def raw_a() -> dict[str, Any]:
    """Scenario A as a mutable document."""
    return copy.deepcopy(yaml.safe_load((ROUTINES_DIR / "scenario_a.yaml").read_text()))


def _write_routine(tmp_path: Path, doc: dict[str, Any], name: str = "routine.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.fixture
def write_routine():
    """write_routine(tmp_path, doc) -> the path of the YAML file written."""
    return _write_routine


TINY_ROUTINE: dict[str, Any] = {
    "format": "pam.routine/v1",
    "name": "tiny",
    "catalog": {
        "name": "tiny",
        "tasks": [
            {"id": "T1", "action": "Pick up the cup and place it next to the person."},
            {"id": "T2", "action": "Pick up the cup and place it in the designated storage area."},
        ],
    },
    "objects": [
        {
            "name": "cup",
            "start": "storage",
            "shape": "cylinder",
            "size": [0.04, 0.05],
            "color": [0.9, 0.1, 0.1],
            "at": [0.0, 0.15],
        },
    ],
    "phases": [
        {
            "name": "all",
            "steps": [
                {"id": "enter", "do": "enter", "duration": 2},
                {"id": "sit", "do": "sit_down", "duration": 1},
                {"id": "wait", "do": "idle", "duration": 3},
                {"id": "fetch", "do": "fetch_from_storage", "object": "cup", "duration": 2},
                {"id": "drink", "do": "drink", "object": "cup", "duration": 2},
                {"id": "rest", "do": "idle", "duration": 3},
                {"id": "back", "do": "put_back", "object": "cup", "duration": 2},
                {"id": "leave", "do": "leave", "duration": 1},
            ],
        }
    ],
    "annotations": {
        "T1": {"from": {"kind": "sit_down"}},
        "T2": {"from": {"kind": "drink", "object": "cup"}},
    },
    "variants": {"base": {}},
    "days": ["base"],
}


@pytest.fixture
def tiny_doc() -> dict[str, Any]:
    return copy.deepcopy(TINY_ROUTINE)

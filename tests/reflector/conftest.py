"""Fixtures of the reflector tests: the stub server, a day of frames, memories."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from PIL import Image

from pam.memory import builtin_catalog, load
from tests.fakes.openai_stub import OpenAIStub

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "memories"


def jpeg(shade: int) -> bytes:
    out = io.BytesIO()
    Image.new("RGB", (16, 8), (shade % 256, 0, 0)).save(out, format="JPEG")
    return out.getvalue()


@pytest.fixture(scope="session")
def catalog():
    return builtin_catalog("scenario_a")


@pytest.fixture(scope="session")
def fsm_day1():
    return load(EXAMPLES / "fsm_day1.yaml")


@pytest.fixture(scope="session")
def fsm_day5():
    return load(EXAMPLES / "fsm_day5.yaml")


@pytest.fixture(scope="session")
def list_day5():
    return load(EXAMPLES / "list_day5.yaml")


@pytest.fixture(scope="session")
def day_frames() -> list[bytes]:
    """A 10-minute day at 1 fps."""
    return [jpeg(i) for i in range(600)]


@pytest.fixture
def stub():
    with OpenAIStub(model="qwen-reflect") as server:
        yield server

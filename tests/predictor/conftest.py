"""Fixtures of the predictor tests: the stub server, frames, the catalogue, memories."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from PIL import Image

from pam.memory import builtin_catalog, load
from pam.vlm.images import side_by_side
from tests.fakes.openai_stub import OpenAIStub

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "memories"


def jpeg(shade: int, size: tuple[int, int] = (32, 24)) -> bytes:
    out = io.BytesIO()
    Image.new("RGB", size, (shade, 255 - shade, 128)).save(out, format="JPEG")
    return out.getvalue()


@pytest.fixture(scope="session")
def catalog():
    return builtin_catalog("scenario_a")


@pytest.fixture(scope="session")
def fsm_memory():
    return load(EXAMPLES / "fsm_day5.yaml")


@pytest.fixture(scope="session")
def list_memory():
    return load(EXAMPLES / "list_day5.yaml")


@pytest.fixture(scope="session")
def frames() -> tuple[bytes, ...]:
    """Five side-by-side back-camera frames, oldest first."""
    return tuple(side_by_side(jpeg(10 * i), jpeg(10 * i + 5)) for i in range(5))


@pytest.fixture
def stub():
    with OpenAIStub(model="qwen-test", api_key="secret") as server:
        yield server

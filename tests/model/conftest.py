from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "memories"


@pytest.fixture
def examples() -> Path:
    return EXAMPLES

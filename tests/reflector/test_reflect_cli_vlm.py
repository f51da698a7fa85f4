"""`pam reflect --backend vlm` against the vLLM fake built from the README's serving command:
a whole day's request fits it; lower limits refuse it, and the command says so in one line,
writes nothing and exits 1."""

from __future__ import annotations

from dataclasses import replace

import pytest

from pam.cli.main import main
from pam.day import load_day
from pam.memory import load, to_dict
from pam.opengl import choose_platform
from pam.reflector.frames import REFLECTOR_FRAMES
from pam.sim.generate import RenderConfig, generate_day
from pam.sim.routine import load_routine
from tests.fakes.openai_stub import Reply
from tests.fakes.vllm_fake import ServeCommand, VllmFake
from tests.reflector.conftest import EXAMPLES

README_CMD = ServeCommand.from_readme()


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    """A whole scenario-A day (284 frames) rendered as `pam eval --vlm-url` renders it."""
    choose_platform()
    out = tmp_path_factory.mktemp("vlmday")
    generate_day(load_routine("scenario_a"), 1, 3, out, render=RenderConfig(320, 240))
    return load_day(out / "day_01")


def reflect(day, fake, out, capsys) -> tuple[int, str]:
    argv = ["reflect", "--day", str(day.path), "--kind", "fsm", "--memory",
            str(EXAMPLES / "fsm_day5.yaml"), "--feedback", "Bring the milk sooner.",
            "--backend", "vlm", "--vlm-url", fake.url, "--out", str(out)]  # fmt: skip
    rc = main(argv)
    return rc, capsys.readouterr().err


def test_a_whole_days_update_fits_the_documented_server(day, tmp_path, capsys):
    answer = to_dict(load(EXAMPLES / "fsm_day1.yaml"))
    with VllmFake(README_CMD) as fake:
        fake.script(Reply.json(answer, reasoning="The person sat down, then poured..."))
        rc, err = reflect(day, fake, tmp_path / "m.yaml", capsys)
    assert rc == 0, err
    assert fake.refusals == [] and fake.problems == []
    (req,) = fake.requests
    assert len(req.images) == REFLECTOR_FRAMES < day.n_frames
    used = req.prompt_tokens + req.body["max_tokens"]
    assert used <= README_CMD.max_model_len
    assert req.body["max_tokens"] >= 16384  # room for a thinking answer
    assert load(tmp_path / "m.yaml").n_rules > 0


@pytest.mark.parametrize(
    ("lower", "said"),
    [
        ({"limit_mm": {"image": 100}}, "At most 100 image(s) may be provided in one prompt"),
        ({"max_model_len": 40000}, "maximum context length is 40000 tokens"),
    ],
)
def test_a_size_refusal_is_one_line_and_nothing_is_written(day, tmp_path, capsys, lower, said):
    out = tmp_path / "m.yaml"
    with VllmFake(replace(README_CMD, **lower)) as fake:
        rc, err = reflect(day, fake, out, capsys)
    assert rc == 1 and not out.exists()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "refused the reflection as too large" in lines[0]
    assert said in lines[0]
    assert len(fake.requests) == 1  # a size refusal is not retried

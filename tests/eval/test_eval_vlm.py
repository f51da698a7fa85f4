"""`pam eval --backend vlm` end to end against the vLLM fake built from the README's command:
the FSM condition's day 1 is built from the training day's frames, it reflects every night,
every call's tokens are counted (the reflector's too), and a failed reflection is in the
records and in report.md. Short days (scenario A at a quarter of its durations) keep it fast."""

from __future__ import annotations

import json
import threading

import pytest
import yaml

from pam.cli.main import main
from pam.day import load_day
from pam.memory import load, to_dict
from pam.sim.routine import ROUTINES_DIR
from tests.fakes.openai_stub import RecordedRequest, Reply
from tests.fakes.vllm_fake import ServeCommand, VllmFake
from tests.reflector.conftest import EXAMPLES

MEMORY = to_dict(load(EXAMPLES / "fsm_day1.yaml"))
NO_ACT = {
    "observation": "The person sits at the desk.",
    "reasoning": "Nothing due.",
    "task_index": -1,
}


@pytest.fixture(scope="module")
def routine(tmp_path_factory):
    """Scenario A with every duration divided by 4: days of about 75 frames."""
    doc = yaml.safe_load((ROUTINES_DIR / "scenario_a.yaml").read_text())
    for phase in doc["phases"]:
        for step in phase["steps"]:
            step["duration"] = max(1, round(step["duration"] / 4))
    for variant in doc["variants"].values():
        variant["durations"] = {
            k: max(1, round(v / 4)) for k, v in variant.get("durations", {}).items()
        }
    doc["name"] = "short_a"
    path = tmp_path_factory.mktemp("routine") / "short_a.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


class Model:
    """The answers: NO_ACT to the predictor, a valid FSM memory to the reflector (thinking on),
    except the first ``fail`` reflector calls, which get prose with no JSON."""

    def __init__(self, fail: int = 0) -> None:
        self.fail = fail
        self.reflector: list[RecordedRequest] = []
        self._lock = threading.Lock()

    def __call__(self, rec: RecordedRequest) -> Reply:
        if not rec.body.get("chat_template_kwargs", {}).get("enable_thinking"):
            return Reply.json(NO_ACT)
        with self._lock:
            self.reflector.append(rec)
            if len(self.reflector) <= self.fail:
                return Reply(content="I cannot tell from these frames.", reasoning="hmm")
        return Reply.json(MEMORY, reasoning="The person sat down, poured cereal, then milk...")


def evaluate(routine, out, model: Model, conditions: str, days: int) -> dict:
    with VllmFake(ServeCommand.from_readme(), default=model) as fake:
        argv = ["eval", "--routine", str(routine), "--days", str(days), "--seeds", "1",
                "--conditions", conditions, "--backend", "vlm", "--vlm-url", fake.url,
                "--render", "64x48", "--out", str(out), "--quiet"]  # fmt: skip
        assert main(argv) == 0
    assert fake.refusals == [] and fake.problems == []
    doc = json.loads((out / "metrics.json").read_text())
    doc["requests"] = fake.requests
    return doc


@pytest.fixture(scope="module")
def run(routine, tmp_path_factory):
    model = Model()
    out = tmp_path_factory.mktemp("eval_vlm")
    return evaluate(routine, out, model, "zero_shot,fsm", 2), model, out


def _records(doc, condition):
    return sorted(
        (r for r in doc["records"] if r["condition"] == condition), key=lambda r: r["day"]
    )


def test_fsm_day1_is_built_from_the_training_days_frames(run):
    doc, model, out = run
    day1 = _records(doc, "fsm")[0]
    assert day1["memory"] is not None and day1["memory_rules"] > 0
    assert day1["build_error"] is None
    build = model.reflector[0]
    assert "BUILD" in build.system and "UPDATE" not in build.system
    (training,) = out.glob("days/short_a/*/seed_0/training/day_*")
    frames = load_day(training).frame_paths()
    assert len(frames) > 0 and build.images == [f.read_bytes() for f in frames]
    (day1_folder,) = out.glob("days/short_a/*/seed_0/days/day_01")
    assert build.images != [f.read_bytes() for f in load_day(day1_folder).frame_paths()]


def test_the_fsm_memory_is_reflected_on_every_night(run):
    doc, model, _ = run
    fsm = _records(doc, "fsm")
    assert [r["reflection_error"] for r in fsm] == [None, None]
    assert [r["reflection_failures"] for r in fsm] == [0, 0]
    updates = model.reflector[1:]
    assert len(updates) == 2 and all("UPDATE" in r.system for r in updates)
    assert [r.user_text.split(".", 1)[0] for r in updates] == ["Day 1", "Day 2"]


def test_every_calls_tokens_are_counted(run):
    doc, model, _ = run
    sent = sum(r.prompt_tokens for r in doc["requests"])
    assert sum(r["prompt_tokens"] for r in doc["records"]) == sent
    fsm1, fsm2 = _records(doc, "fsm")
    build, night1, night2 = (r.prompt_tokens for r in model.reflector)
    assert fsm1["reflect_prompt_tokens"] == build + night1
    assert fsm2["reflect_prompt_tokens"] == night2
    assert fsm1["prompt_tokens"] > fsm1["reflect_prompt_tokens"] > 0  # the predictor's too
    assert fsm1["reflect_completion_tokens"] > 0
    assert fsm1["model_calls"] == fsm1["n_frames"] + 2  # every tick, the build, the night
    zs = _records(doc, "zero_shot")[0]
    assert zs["reflect_prompt_tokens"] == 0 and zs["model_calls"] == zs["n_frames"]


def test_report_shows_the_cost_next_to_f1(run):
    _, _, out = run
    report = (out / "report.md").read_text()
    cost = report.split("### Cost per day", 1)[1].split("###", 1)[0]
    assert (
        "| condition | day | F1 | ticks | model calls | prompt tokens | completion tokens |" in cost
    )
    rows = [line for line in cost.splitlines() if line.startswith("| fsm") or "FSM" in line]
    assert len(rows) == 2 and "n/a" not in rows[0]
    assert "### Failed reflections\n\nNone." in report


def test_a_failed_build_is_recorded_and_reported(routine, tmp_path, capsys):
    model = Model(fail=2)  # the build and its repair: no memory for day 1
    doc = evaluate(routine, tmp_path, model, "fsm", 2)
    err = capsys.readouterr().err
    assert "pam eval: 1 reflection(s) failed" in err and "fsm seed 0 day 1: invalid_memory" in err
    day1, day2 = _records(doc, "fsm")
    assert day1["memory"] is None
    assert day2["memory"] is not None and day2["build_error"] is None  # built on night 1
    assert day1["build_error"].startswith("invalid_memory") and "no_json" in day1["build_error"]
    assert day1["reflection_error"] is None and day1["reflection_failures"] == 1
    build, repair, night1, _ = model.reflector
    assert [len(r.body["messages"]) for r in (build, repair, night1)] == [2, 4, 2]
    assert day1["reflect_prompt_tokens"] == sum(r.prompt_tokens for r in (build, repair, night1))
    report = (tmp_path / "report.md").read_text()
    failures = report.split("### Failed reflections", 1)[1].split("##", 1)[0]
    assert "day 1: the build from the training day failed" in failures
    assert "invalid_memory" in failures
    assert "**Day 1**: no memory (the build failed: `invalid_memory" in report

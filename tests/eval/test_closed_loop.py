"""Closed-loop evaluation: real DeskSim, real embedded predictor and reflector, 2 days."""

import json
from pathlib import Path

import pytest

from pam.cli.main import main
from pam.day import load_day
from pam.eval.closed_loop import ClosedDays, closed_specs, live_day
from pam.eval.conditions import MAIN
from pam.eval.datasets import EVAL_PERCEPTION, chain_specs, ensure_day
from pam.eval.plan import CLOSED_MAIN, EvalPlan, _day_keys
from pam.eval.report import loop_comparison
from pam.eval.runner import Evaluation, default_predictor
from pam.memory.sqlite_store import SqliteMemoryStore
from pam.predictor.matcher import Embedder
from pam.reflector.embedded import EmbeddedReflector
from pam.sim.routine import load_routine

ROUTINE = load_routine("scenario_a")
TIMING = {"wall_s", "reflect_s"}


@pytest.fixture(scope="module")
def embedder():
    return Embedder()


class SeenReflector:
    """The real embedded reflector, keeping every day observation it was given."""

    def __init__(self, kind, catalog, embedder, seen):
        self.inner = EmbeddedReflector(kind, catalog, embedder=embedder)
        self.seen = seen

    def reflect(self, observation, memory):
        self.seen.append(observation)
        return self.inner.reflect(observation, memory)


def closed_eval(out: Path, embedder, seen: list | None = None) -> Evaluation:
    out.mkdir(parents=True)
    if seen is None:
        reflector = lambda k, c: EmbeddedReflector(k, c, embedder=embedder)  # noqa: E731
    else:
        reflector = lambda k, c: SeenReflector(k, c, embedder, seen)  # noqa: E731
    return Evaluation(
        out,
        SqliteMemoryStore(out / "m.db"),
        default_predictor(embedder),
        reflector,
        experiment=CLOSED_MAIN,
    )


@pytest.fixture(scope="module")
def closed(tmp_path_factory, embedder):
    """zero_shot and fsm, 2 days of seed 0, lived closed loop."""
    tmp = tmp_path_factory.mktemp("closed")
    training, specs = chain_specs(ROUTINE, 2, 0, tmp / "open")
    training_day = ensure_day(ROUTINE, training, perception=EVAL_PERCEPTION)
    seen: list = []
    ev = closed_eval(tmp / "out", embedder, seen)
    records = {}
    for name in ("zero_shot", "fsm"):  # fsm last: ``seen`` holds its nights only
        days = ClosedDays(ROUTINE, closed_specs(tmp / name, specs), perception=EVAL_PERCEPTION)
        records[name] = ev.run_chain(MAIN[name], 0, training_day, days).records
    return tmp, records, seen, (training_day, specs)


def test_every_condition_writes_closed_records_and_days(closed):
    tmp, records, _, _ = closed
    for name, rs in records.items():
        assert [r["day"] for r in rs] == [1, 2]
        assert {(r["experiment"], r["loop"]) for r in rs} == {(CLOSED_MAIN, "closed")}
        assert all(0.0 <= r["f1"] <= 1.0 for r in rs)
        for d in (1, 2):  # each condition lived its own days, with their truth
            assert load_day(tmp / name / f"day_{d:02d}").has_truth
    assert len((tmp / "out" / "records.jsonl").read_text().splitlines()) == 4
    # Different decisions, different days: the robot's help changed what happened.
    zero, fsm = (load_day(tmp / n / "day_01").truth.labels for n in ("zero_shot", "fsm"))
    assert zero != fsm


def test_what_the_robot_did_is_in_the_truth_and_reaches_the_reflector(closed):
    tmp, _, seen, _ = closed
    day = load_day(tmp / "fsm" / "day_01")
    done = [a for a in day.truth.actions if a.actor == "robot" and a.result == "done"]
    assert done, "the FSM condition's robot never completed a task on day 1"
    by_robot = [o for o in day.truth.occurrences if o.done_by == "robot"]
    assert by_robot
    succeeded = {day.catalog[r.task_index].id for r in day.robot if r.outcome == "succeeded"}
    assert succeeded >= {o.task_id for o in by_robot}
    # The nights: the training day (the memory is built from it), then closed days 1 and 2.
    assert [o.day for o in seen] == [1, 1, 2] and seen[0].robot == ()
    night1 = seen[1]
    assert not night1.replayed and set(night1.robot) == set(day.robot)
    assert any(r.outcome == "succeeded" for r in night1.robot)
    assert not any(r.outcome == "dispatched" for r in night1.robot)


def test_a_second_run_gives_the_same_record_and_day(closed, tmp_path, embedder):
    tmp, records, _, (training_day, specs) = closed
    days = ClosedDays(
        ROUTINE, closed_specs(tmp_path / "fsm", specs[:1]), perception=EVAL_PERCEPTION
    )
    (again,) = (
        closed_eval(tmp_path / "out", embedder)
        .run_chain(MAIN["fsm"], 0, training_day, days)
        .records
    )
    strip = lambda r: {k: v for k, v in r.items() if k not in TIMING}  # noqa: E731
    assert strip(again) == strip(records["fsm"][0])
    a, b = tmp / "fsm" / "day_01", tmp_path / "fsm" / "day_01"
    for name in ("robot.jsonl", "events.jsonl", "truth/labels.csv", "truth/actions.jsonl"):
        assert (a / name).read_text() == (b / name).read_text(), name


def test_a_lived_day_has_one_decision_per_frame(tmp_path, embedder):
    _, specs = chain_specs(ROUTINE, 1, 0, tmp_path / "open")
    predictor = default_predictor(embedder)(MAIN["zero_shot"], ROUTINE.catalog, None)
    spec = closed_specs(tmp_path / "closed", specs)[0]
    lived = live_day(predictor, ROUTINE, spec, perception=EVAL_PERCEPTION)
    assert len(lived.run.pred) == lived.day.n_frames == len(lived.day.truth.labels)
    assert lived.run.times == [i / lived.day.fps for i in range(lived.day.n_frames)]
    assert lived.run.closed and lived.day.path == spec.path


def test_cli_closed_loop_records_and_report(tmp_path):
    out = tmp_path / "run"
    argv = ["eval", "--routine", "scenario_a", "--days", "2", "--seeds", "1",
            "--conditions", "zero_shot", "--closed-loop", "--out", str(out), "--quiet", "--jobs", "1",
            "--no-report"]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["config"]["closed_loop"] is True
    runs = {(r["experiment"], r["loop"], r["condition"], r["day"]) for r in doc["records"]}
    assert runs == {
        (exp, loop, cond, day)
        for exp, loop in (("main", "open"), (CLOSED_MAIN, "closed"))
        for cond in ("zero_shot",)
        for day in (1, 2)
    }
    for cond in ("zero_shot",):
        lived = out / "days" / "scenario_a" / "closed" / "default" / cond / "seed_0"
        assert sorted(p.name for p in lived.iterdir()) == ["day_01", "day_02"]
    table = loop_comparison(
        doc["aggregates"]
    )  # report.md's section (the plots are not needed here)
    assert table[0] == "## Open and closed loop"
    row = next(line for line in table if line.startswith("| zero_shot | "))
    assert row.count("|") == 6 and "n/a" not in row
    # A second run resumes: every record is already there, nothing changes.
    first = (out / "records.jsonl").read_text()
    assert main(argv) == 0
    assert (out / "records.jsonl").read_text() == first


def test_closed_loop_on_recorded_days_is_a_usage_error(tmp_path, capsys):
    code = main(
        ["eval", "--days-dir", str(tmp_path), "--closed-loop", "--out", str(tmp_path / "o")]
    )
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--closed-loop" in err
    assert not (tmp_path / "o").exists()


def test_closed_chains_need_no_days_of_their_own_in_phase_one(tmp_path):
    base = dict(out=Path(tmp_path), days=2, seeds=2, backend="embedded",
                conditions=("zero_shot", "fsm"), variants=(("main", EVAL_PERCEPTION),),
                routine=ROUTINE)  # fmt: skip
    plan = EvalPlan(**base, closed_loop=True)
    jobs = [j for s in range(2) for j in plan.chain_jobs(s)]
    closed_jobs = [j for j in jobs if j.closed]
    assert [(j.experiment, j.condition) for j in closed_jobs[:2]] == [
        (CLOSED_MAIN, "zero_shot"),
        (CLOSED_MAIN, "fsm"),
    ]
    assert _day_keys(plan) == _day_keys(EvalPlan(**base))
    assert plan.total_days() == 2 * EvalPlan(**base).total_days()

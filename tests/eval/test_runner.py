"""The multi-day protocol on generated days: records, the memory chain in the store, resume."""

import json
from pathlib import Path

import pytest

from pam.cli.main import main
from pam.day import load_day
from pam.eval.conditions import MAIN, parse_conditions
from pam.eval.datasets import generated_chain
from pam.eval.runner import Evaluation, default_predictor
from pam.memory.sqlite_store import SqliteMemoryStore
from pam.memory.store import MemoryKey
from pam.predictor.matcher import Embedder
from pam.reflector.embedded import EmbeddedReflector

STABLE = {
    "condition", "day", "seed", "precision", "recall", "f1", "no_act_precision", "no_act_recall",
    "no_act_f1", "first_fire_delay_s", "per_class", "model_calls", "wall_s",
}  # fmt: skip


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    return generated_chain("scenario_a", 2, 0, tmp_path_factory.mktemp("days"))


def make_eval(out, store):
    emb = Embedder()
    return Evaluation(
        out, store, default_predictor(emb), lambda k, c: EmbeddedReflector(k, c, embedder=emb)
    )


@pytest.fixture(scope="module")
def fsm_run(chain, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    store = SqliteMemoryStore(out / "m.db")
    res = make_eval(out, store).run_chain(MAIN["fsm"], 0, chain.training, chain.days)
    return out, store, res


def test_chain_records_and_memory_versions(fsm_run):
    _, store, res = fsm_run
    assert [r["day"] for r in res.records] == [1, 2]
    for r in res.records:
        assert r.keys() >= STABLE
        assert 0 <= r["f1"] <= 1 and r["n_frames"] == sum(
            c["support"] for c in r["per_class"].values()
        )
        assert set(r["per_class"]) == {"T1", "T2", "T3", "T4", "T5", "T6", "NO_ACT"}
    key = MemoryKey("eval-seed0", "main-scenario_a-fsm")
    reasons = [v.reason for v in store.history(key)]
    assert reasons == ["memory for day 1", "memory for day 2", "memory for day 3"]
    assert res.final_memory == store.get(key).memory
    assert res.records[0]["memory_rules"] > 0


def test_resume_skips_finished_days(chain, fsm_run):
    out, store, res = fsm_run
    first = res.records
    path = out / "records.jsonl"
    lines = path.read_text().splitlines()
    again = make_eval(out, store).run_chain(MAIN["fsm"], 0, chain.training, chain.days).records
    assert path.read_text().splitlines() == lines  # nothing recomputed
    assert [r["f1"] for r in again] == [r["f1"] for r in first]
    path.write_text(lines[0] + "\n")  # as if interrupted during day 2
    redo = make_eval(out, store).run_chain(MAIN["fsm"], 0, chain.training, chain.days).records
    assert redo[1]["f1"] == first[1]["f1"]  # day 2 recomputed from the stored day-2 memory
    assert len(path.read_text().splitlines()) == 2


def test_parse_conditions():
    assert parse_conditions(None)[0] == "zero_shot"
    assert parse_conditions("fsm, list") == ("fsm", "list")
    with pytest.raises(ValueError, match="unknown condition"):
        parse_conditions("fsm,graph")


def test_cli_writes_metrics(tmp_path, capsys):
    rc = main(["eval", "--routine", "scenario_a", "--days", "1", "--seeds", "1",
               "--conditions", "zero_shot,fsm", "--out", str(tmp_path), "--quiet", "--no-report"])  # fmt: skip
    assert rc == 0
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert doc["schema"] == "pam.metrics/v1"
    assert {r["condition"] for r in doc["records"]} == {"zero_shot", "fsm"}
    assert {a["condition"] for a in doc["aggregates"]} == {"zero_shot", "fsm"}
    assert "f1_mean" in doc["aggregates"][0]
    zs = [r for r in doc["records"] if r["condition"] == "zero_shot"]
    assert all(r["memory_rules"] == 0 and r["memory"] is None for r in zs)
    assert "main" in capsys.readouterr().out


def test_cli_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: pam.routine/v1\nname: x\n")
    assert main(["eval", "--routine", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert str(bad) in capsys.readouterr().err
    assert (
        main(
            [
                "eval",
                "--routine",
                "scenario_a",
                "--conditions",
                "fsm,graph",
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 2
    )
    assert "unknown condition" in capsys.readouterr().err


def test_cli_compares_caption_banks_and_captions_alone(tmp_path, capsys):
    heldout = next((Path(__file__).parents[1] / "data" / "heldout").glob("captions_*.yaml"))
    argv = ["eval", "--routine", "scenario_b", "--days", "2", "--seeds", "1",
            "--conditions", "fsm", "--captions", f"default,{heldout}",
            "--compare-caption-only", "--out", str(tmp_path), "--quiet"]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads((tmp_path / "metrics.json").read_text())
    exps = {r["experiment"] for r in doc["records"]}
    name = next(e for e in exps if e.startswith("wording:")).split(":", 1)[1]
    assert exps == {"main", f"wording:{name}", "caption_only:default", f"caption_only:{name}"}
    perception = doc["config"]["perception"]
    assert perception[f"caption_only:{name}"] == {
        **perception[f"wording:{name}"],
        "structured": False,
    }
    # Each way of perceiving has its own days: the captions differ, the truth does not.
    root = tmp_path / "days" / "scenario_b"
    shipped, other = (load_day(root / v / "seed_0" / "days" / "day_01") for v in ("default", name))
    assert {e.caption for e in shipped.events} != {e.caption for e in other.events}
    assert shipped.truth.labels == other.truth.labels
    report = (tmp_path / "report.md").read_text()
    assert "## Perception" in report and "captions alone" in report
    assert f"worded by `{name}`" in report and "fsm learns" in report
    # Several banks need generated days.
    capsys.readouterr()
    bad = ["eval", "--days-dir", str(tmp_path), "--captions", f"default,{heldout}",
           "--out", str(tmp_path / "x")]  # fmt: skip
    assert main(bad) == 2 and "need --routine" in capsys.readouterr().err


def test_cli_routine_change(tmp_path, capsys):
    argv = ["eval", "--routine", "scenario_a", "--days", "3", "--seeds", "1",
            "--conditions", "fsm,fsm_frozen", "--change-on", "2", "--variant",
            "pill_before_eating", "--out", str(tmp_path), "--quiet"]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads((tmp_path / "metrics.json").read_text())
    exp = "change:pill_before_eating@2"
    assert {r["experiment"] for r in doc["records"]} == {"main", exp}
    variants = {r["day"]: r["variant"] for r in doc["records"] if r["experiment"] == exp}
    assert variants == {1: "day1", 2: "pill_before_eating", 3: "pill_before_eating"}
    assert {r["variant"] for r in doc["records"] if r["experiment"] == "main"} == {
        "day1", "day2", "day3"
    }  # fmt: skip
    report = (tmp_path / "report.md").read_text()
    assert "change_evolving_recovers" in report and "The routine changes on day 2" in report
    # The changed days are the variant's: the medicine is taken in them, never in main's.
    changed = load_day(tmp_path / "days" / "scenario_a" / "default" /
                       "change-pill_before_eating-day2" / "seed_0" / "days" / "day_02")  # fmt: skip
    assert changed.truth.annotation["variant"] == "pill_before_eating"


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--change-on", "3"], "go together"),
        (["--change-on", "1", "--variant", "pill_before_eating"], "expected a day in 2..5"),
        (["--change-on", "3", "--variant", "pill_befor_eating"], "did you mean"),
        (["--change-on", "3", "--variant", "pill_before_eating", "--conditions", "lit"],
         "has none of them"),
    ],
)  # fmt: skip
def test_cli_routine_change_errors(tmp_path, capsys, extra, message):
    out = tmp_path / "o"
    assert main(["eval", "--routine", "scenario_a", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_jobs_do_not_change_the_result(tmp_path):
    """Two worker processes give the records one process gives (timings aside)."""
    docs = []
    for jobs in (1, 2):
        out = tmp_path / f"jobs{jobs}"
        argv = ["eval", "--routine", "scenario_b", "--days", "2", "--seeds", "2", "--conditions",
                "zero_shot,fsm", "--jobs", str(jobs), "--out", str(out), "--quiet", "--no-report"]  # fmt: skip
        assert main(argv) == 0
        docs.append(json.loads((out / "metrics.json").read_text()))
    volatile = {"wall_s", "reflect_s"}
    one, two = (
        [{k: v for k, v in r.items() if k not in volatile} for r in d["records"]] for d in docs
    )
    assert len(one) == 8 and one == two
    for doc, jobs in zip(docs, (1, 2), strict=True):  # what the run and each phase cost
        timing = doc["config"]
        assert timing["jobs"] == jobs and timing["cpu_s"] > 0 and timing["wall_s"] > 0
        assert timing["phases"]["replay"]["jobs"] == 4 and timing["phases"]["replay"]["cpu_s"] > 0
        assert timing["phases"]["generate"]["jobs"] == 6  # 2 seeds x (training + 2 days)
    # Each chain wrote its own memory versions, the same in both runs.
    for jobs in (1, 2):
        store = SqliteMemoryStore(tmp_path / f"jobs{jobs}" / "memory.db")
        for seed in (0, 1):
            key = MemoryKey(user=f"eval-seed{seed}", name="main-scenario_b-fsm")
            assert [i.reason for i in store.history(key)] == [
                "memory for day 1", "memory for day 2", "memory for day 3"
            ]  # fmt: skip
        store.close()


def test_records_of_an_interrupted_run_resume_without_the_line_cut_short(tmp_path) -> None:
    from pam.datafile import DataFileError
    from pam.eval.runner import load_records

    path = tmp_path / "records.jsonl"
    whole = '{"experiment": "main", "condition": "fsm", "seed": 0, "day": 1}\n'
    path.write_text(whole + '{"experiment": "main", "cond')
    assert list(load_records(path)) == [("main", "fsm", 0, 1)]
    assert path.read_text() != whole  # only reading: the file is left as it is
    assert list(load_records(path, repair=True)) == [("main", "fsm", 0, 1)]
    assert path.read_text() == whole  # cut back, so the next record starts on its own line
    path.write_text(whole + "{not json}\n" + whole)
    with pytest.raises(DataFileError, match=r"records\.jsonl:2: not valid JSON"):
        load_records(path)

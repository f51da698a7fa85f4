"""report.md, the PNG figures and the findings, from a small hand-written metrics document."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from PIL import Image

from pam.eval.aggregate import metrics_document
from pam.eval.findings import FLAT_DELTA, NEAR_ZERO_RECALL, check_findings
from pam.eval.report import diff_from_dict, write_report
from pam.memory import codec
from pam.memory.diff import diff
from pam.memory.model import FsmMemory, Rule, State, Transition

CLASSES = ("T1", "T2", "T3", "T4", "T5", "T6", "NO_ACT")
LABELS = {"zero_shot": "Zero-shot", "fsm": "Ours (FSM memory)", "list": "Ours (list memory)"}

CEREAL = "Pick up the cereal and place it next to the person."
MILK = "Pick up the milk and place it next to the person."


def _memories() -> list[FsmMemory]:
    """Day 1: a skeleton; day 2: adds the bring-milk rule; day 3: broadens its trigger."""
    eating = State("eating", "The person eats.", next=(Transition("leaving", "Person stands up"),))
    leaving = State("leaving", "The person leaves.")
    day1 = FsmMemory(
        "preparing",
        (
            State(
                "preparing",
                "The person prepares food.",
                rules=(Rule("Person sits down", CEREAL),),
                next=(Transition("eating", "Person starts eating"),),
            ),
            eating,
            leaving,
        ),
    )
    prep2 = day1.states[0]
    prep2 = State(
        prep2.id, prep2.description, (*prep2.rules, Rule("Person pours cereal", MILK)), prep2.next
    )
    day2 = FsmMemory("preparing", (prep2, eating, leaving))
    prep3 = State(
        prep2.id,
        prep2.description,
        (prep2.rules[0], Rule("Person pours cereal or Person opens the bowl", MILK)),
        prep2.next,
    )
    day3 = FsmMemory("preparing", (prep3, eating, leaving))
    return [day1, day2, day3]


def _record(
    condition: str,
    day: int,
    seed: int,
    *,
    f1: float,
    recall: float,
    delay: float,
    experiment: str = "main",
    scenario: str = "scenario_a",
    memory: FsmMemory | None = None,
    previous: FsmMemory | None = None,
) -> dict[str, Any]:
    per_class = {
        c: {
            "precision": f1,
            "recall": recall,
            "f1": f1,
            "support": 10 + i,
            "predicted": 10,
        }
        for i, c in enumerate(CLASSES)
    }
    per_class["NO_ACT"] = {
        "precision": 0.8,
        "recall": 0.9,
        "f1": 0.85,
        "support": 100,
        "predicted": 110,
    }
    n_rules = memory.n_rules if memory is not None else 0
    return {
        "experiment": experiment,
        "scenario": scenario,
        "condition": condition,
        "label": LABELS.get(condition, condition),
        "day": day,
        "seed": seed,
        "precision": f1,
        "recall": recall,
        "f1": f1,
        "no_act_precision": 0.8,
        "no_act_recall": 0.9,
        "no_act_f1": 0.85,
        "accuracy": 0.7,
        "first_fire_delay_s": delay,
        "fires": [],
        "per_class": per_class,
        "model_calls": 100 + 2 * seed,
        "prompt_tokens": None,
        "completion_tokens": None,
        "wall_s": 0.5,
        "reflect_s": 0.0,
        "errors": 0,
        "memory_states": len(memory.states) if memory is not None else 0,
        "memory_rules": n_rules,
        "memory_clauses": sum(len(r.clauses) for _, r in memory.iter_rules()) if memory else 0,
        "memory_transitions": sum(len(s.next) for s in memory.states) if memory else 0,
        "memory": codec.to_dict(memory, include_meta=False) if memory is not None else None,
        "memory_diff": diff(previous, memory).to_dict() if memory is not None else None,
    }


def _main_records(fsm_rising: bool = True) -> list[dict[str, Any]]:
    """zero_shot near zero and flat; fsm rising (or flat and slower) over 3 days x 2 seeds."""
    mems = _memories()
    records = []
    for seed in (0, 1):
        for day in (1, 2, 3):
            # zero_shot: recall 0.04/0.06 every day, F1 0.05/0.07.
            records.append(
                _record(
                    "zero_shot",
                    day,
                    seed,
                    f1=0.05 + 0.02 * seed,
                    recall=0.04 + 0.02 * seed,
                    delay=9.0,
                )
            )
            if fsm_rising:
                f1 = 0.3 + 0.2 * (day - 1) + 0.2 * seed  # means 0.4, 0.6, 0.8; std 0.1
                delay = 6.0 - 2.0 * (day - 1)
            else:
                f1 = 0.5 - 0.1 * (day - 1) + 0.2 * seed  # means 0.6, 0.5, 0.4
                delay = 2.0 + 2.0 * (day - 1)
            records.append(
                _record(
                    "fsm",
                    day,
                    seed,
                    f1=f1,
                    recall=f1,
                    delay=delay,
                    memory=mems[day - 1],
                    previous=mems[day - 2] if day > 1 else None,
                )
            )
    return records


def _by_name(findings, experiment="main"):
    return {f.name: f for f in findings if f.experiment == experiment}


def test_write_report_files_tables_and_memory(tmp_path: Path) -> None:
    doc = metrics_document(_main_records(), {"days": 3, "seeds": 2, "backend": "embedded"})
    paths = write_report(doc, tmp_path)
    report = tmp_path / "report.md"
    assert report in paths
    pngs = [p for p in paths if p.suffix == ".png"]
    assert len(pngs) == 3  # per day, per task, memory evolution
    for p in paths:
        assert p.exists() and p.parent == tmp_path
    for p in pngs:
        with Image.open(p) as im:
            im.verify()
            assert im.format == "PNG"
    text = report.read_text()
    # Every PNG is embedded with a relative link.
    for p in pngs:
        assert f"]({p.name})" in text
    # The config and the findings.
    assert '"backend": "embedded"' in text
    assert "**HOLDS** - FSM memory improves day over day" in text
    assert "not measured" in text  # no list memory, no frozen memory
    # The per-day table: fsm day 2 F1 mean 0.6 +- 0.1 over 2 seeds; zero_shot recall 0.05.
    fsm_day2 = next(
        line for line in text.splitlines() if line.startswith("| Ours (FSM memory) | 2 |")
    )
    cells = [c.strip() for c in fsm_day2.strip("|").split("|")]
    assert cells[2] == "2"  # seeds
    assert cells[3:6] == ["0.600 ± 0.100"] * 3  # P, R, F1
    assert cells[6:9] == ["0.800 ± 0.000", "0.900 ± 0.000", "0.850 ± 0.000"]  # NO_ACT
    assert cells[9] == "4.00 ± 0.00"  # first-fire delay
    assert cells[10] == "101 ± 1"  # model calls: 100 and 102
    assert cells[12] == "2.0 ± 0.0"  # memory rules on day 2
    zs_day1 = next(line for line in text.splitlines() if line.startswith("| Zero-shot | 1 |"))
    assert "0.050 ± 0.010" in zs_day1  # recall
    # The per-task table for the last day.
    assert "### Per task, day 3" in text
    assert "| T1 | Ours (FSM memory) | 0.800 ± 0.100 | 0.800 ± 0.100 | 0.800 ± 0.100 |" in text
    assert "| NO_ACT | Zero-shot | 0.800 ± 0.000 | 0.900 ± 0.000 | 0.850 ± 0.000 |" in text
    # The memory evolution as diffs, and the last memory as YAML.
    assert "### Memory evolution: Ours (FSM memory), seed 0" in text
    assert f"+ rule: 'Person pours cereal' -> {MILK}" in text
    assert "+ or 'Person opens the bowl'" in text
    assert "```yaml" in text and "initial_state: preparing" in text


def test_diff_round_trips_through_its_dict() -> None:
    a, b, c = _memories()
    for old, new in ((None, a), (a, b), (b, c)):
        d = diff(old, new)
        assert diff_from_dict(d.to_dict()).format() == d.format()


def test_findings_hold_for_a_rising_fsm_and_flat_baseline() -> None:
    doc = metrics_document(_main_records(fsm_rising=True), {})
    f = _by_name(check_findings(doc["aggregates"]))
    assert f["baselines_near_zero_recall"].holds is True
    assert str(NEAR_ZERO_RECALL) in f["baselines_near_zero_recall"].detail
    assert "zero_shot 0.050" in f["baselines_near_zero_recall"].detail
    assert f["baselines_flat"].holds is True
    assert str(FLAT_DELTA) in f["baselines_flat"].detail
    assert f["fsm_improves"].holds is True
    assert "0.400 -> day 3 0.800" in f["fsm_improves"].detail
    assert f["fsm_leads_f1"].holds is True
    assert f["fsm_delay_falls"].holds is True
    # Absent conditions: not measured.
    assert f["list_saturates_lower"].holds is None
    assert f["frozen_plateaus"].holds is None
    assert f["fsm_improves"].scenario == "scenario_a"


def test_fsm_leads_only_when_strictly_ahead() -> None:
    records = _main_records(fsm_rising=True)
    tied = [{**r, "condition": "list", "label": "List"} for r in records if r["condition"] == "fsm"]
    f = _by_name(check_findings(metrics_document(records + tied, {})["aggregates"]))
    assert f["fsm_leads_f1"].holds is False
    assert "a tie does not hold" in f["fsm_leads_f1"].detail


def test_findings_fail_for_a_falling_fsm_and_noisy_baseline() -> None:
    records = _main_records(fsm_rising=False)
    for r in records:  # the baseline fires a lot and climbs: neither near zero nor flat
        if r["condition"] == "zero_shot":
            r["recall"] = r["f1"] = 0.3 + 0.2 * r["day"]
    f = _by_name(check_findings(metrics_document(records, {})["aggregates"]))
    assert f["baselines_near_zero_recall"].holds is False
    assert f["baselines_flat"].holds is False
    assert f["fsm_improves"].holds is False
    assert f["fsm_delay_falls"].holds is False
    assert f["fsm_leads_f1"].holds is False  # zero_shot mean 0.7 > fsm 0.5
    assert "zero_shot 0.700" in f["fsm_leads_f1"].detail


def test_list_and_frozen_findings() -> None:
    records = _main_records()
    for r in list(records):
        if r["condition"] == "fsm":
            # list: lower and saturating; frozen: flat after day 1.
            records.append({**r, "condition": "list", "f1": r["f1"] - 0.2, "label": "List"})
            records.append(
                {**r, "condition": "fsm_frozen", "f1": 0.4 + 0.2 * r["seed"] - 0.1, "label": "Fz"}
            )
    f = _by_name(check_findings(metrics_document(records, {})["aggregates"]))
    assert f["list_saturates_lower"].holds is True
    assert f["frozen_plateaus"].holds is True
    assert "fsm_frozen +0.000 vs fsm +0.200" in f["frozen_plateaus"].detail
    # Swap the roles: list above FSM, frozen rising faster.
    for r in records:
        if r["condition"] == "list":
            r["f1"] += 0.5
        if r["condition"] == "fsm_frozen":
            r["f1"] = 0.5 * r["day"]
    f = _by_name(check_findings(metrics_document(records, {})["aggregates"]))
    assert f["list_saturates_lower"].holds is False
    assert f["frozen_plateaus"].holds is False


def _transfer_records(stale_hurts: bool, recovers: bool) -> list[dict[str, Any]]:
    exp = "transfer:scenario_a->scenario_b"
    records = []
    for seed in (0, 1):
        for day in (1, 2, 3):
            scratch = 0.3 + 0.2 * (day - 1)
            evolving = scratch - (0.1 if day == 1 else (0.02 if recovers else 0.3))
            frozen = 0.1 if stale_hurts else 0.5
            for cond, f1 in (
                ("zero_shot", 0.25),
                ("scratch_evolving", scratch),
                ("source_frozen", frozen),
                ("source_evolving", evolving),
            ):
                records.append(
                    _record(
                        cond,
                        day,
                        seed,
                        f1=f1,
                        recall=f1,
                        delay=3.0,
                        experiment=exp,
                        scenario="scenario_b",
                    )
                )
    return records


@pytest.mark.parametrize("expected", [True, False])
def test_transfer_findings(expected: bool) -> None:
    doc = metrics_document(_transfer_records(expected, expected), {})
    f = _by_name(check_findings(doc["aggregates"]), "transfer:scenario_a->scenario_b")
    assert f["stale_frozen_hurts"].holds is expected
    assert f["evolving_recovers"].holds is expected
    assert "day 1 gap -0.100" in f["evolving_recovers"].detail


def _change_records(recovers: bool) -> list[dict[str, Any]]:
    """A routine change on day 3 of 5: F1 drops on day 3, then recovers (or not)."""
    exp = "change:pill_before_eating@3"
    records = []
    for seed in (0, 1):
        for day in range(1, 6):
            fsm = {1: 0.4, 2: 0.6, 3: 0.3, 4: 0.45, 5: 0.58 if recovers else 0.45}[day]
            frozen = 0.4 if day < 3 else 0.2
            for cond, f1 in (("fsm", fsm), ("fsm_frozen", frozen)):
                records.append(
                    _record(cond, day, seed, f1=f1, recall=f1, delay=3.0, experiment=exp)
                )
    return records


@pytest.mark.parametrize("recovers", [True, False])
def test_routine_change_findings(recovers: bool, tmp_path: Path) -> None:
    doc = metrics_document(_change_records(recovers), {})
    f = _by_name(check_findings(doc["aggregates"]), "change:pill_before_eating@3")
    assert set(f) == {"change_evolving_recovers", "change_frozen_below"}
    assert f["change_evolving_recovers"].holds is recovers
    assert "day 2 (before the change) 0.600" in f["change_evolving_recovers"].detail
    assert f["change_frozen_below"].holds is True
    write_report(doc, tmp_path)
    report = (tmp_path / "report.md").read_text()
    assert "The routine changes on day 3" in report and "`pill_before_eating`" in report


def test_report_with_transfer_and_missing_pieces(tmp_path: Path) -> None:
    doc = metrics_document(_transfer_records(True, True), {})
    paths = write_report(doc, tmp_path)
    names = {p.name for p in paths}
    assert "transfer.png" in names
    assert not any(n.startswith("memory_") for n in names)  # these records carry no memory
    text = (tmp_path / "report.md").read_text()
    assert "## Transfer (appendix D.2)" in text
    assert "## transfer:scenario_a->scenario_b / scenario_b" in text
    assert "**HOLDS** - A stale frozen source memory falls below zero-shot" in text
    for p in paths:
        if p.suffix == ".png":
            with Image.open(p) as im:
                assert im.format == "PNG"

"""The perception boundary: System 2 sees only what perception reported.

The same generated days, once as written and once with every truth file removed (as a
user's recording has none), must give identical predictions and identical memories for
every System 2 part: the embedded predictor with an FSM and a list memory, the zero-shot
and LIT baselines, and the reflector of both memory kinds. Reading the truth while the
truth-less copy runs is an error, so a part that reached for it would fail loudly.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pam.cli.main import main
from pam.day import load_day
from pam.day import reader as day_reader
from pam.perception import RobotOutcome
from pam.predictor.factory import make_predictor
from pam.predictor.matcher import Embedder
from pam.predictor.replay import replay
from pam.reflector.factory import make_reflector
from pam.sim.generate import generate
from pam.sim.perception import REALISTIC_NOISE, Perception

EMBEDDER = Embedder()


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> tuple[Path, Path]:
    """Three noisy days of Scenario B as written, and a copy without their truth/."""
    out = tmp_path_factory.mktemp("boundary")
    generate("scenario_b", 3, 5, out / "full", perception=Perception(REALISTIC_NOISE))
    shutil.copytree(out / "full", out / "perceived")
    for day in (out / "perceived").iterdir():
        shutil.rmtree(day / "truth")
    return out / "full", out / "perceived"


def system2_outputs(root: Path) -> dict:
    """Everything System 2 produces over the days of ``root``: memories and decisions."""
    days = [load_day(p, check_frames=False) for p in sorted(root.iterdir())]
    catalog = days[0].catalog
    out: dict = {}
    for kind in ("fsm", "list"):
        reflector = make_reflector(kind, catalog, embedder=EMBEDDER)
        memory = reflector.reflect(days[0].observation(), None).memory
        chain = [memory]
        decisions = []
        for day in days[1:]:
            predictor = make_predictor(catalog, memory, embedder=EMBEDDER)
            ds = replay(predictor, day)
            decisions.append([(d.t, d.prediction, d.chosen, d.veto, d.fsm_state) for d in ds])
            robot = tuple(  # what the robot would have done (nothing moved: a replay)
                RobotOutcome(d.t, d.task_index, catalog[d.task_index].action, "dispatched")
                for d in ds
                if d.task_index >= 0
            )
            memory = reflector.reflect(day.observation(robot=robot, replayed=True), memory).memory
            chain.append(memory)
        out[kind] = (chain, decisions)
    for baseline in ("zero_shot", "lit"):
        p = make_predictor(catalog, None, baseline=baseline, embedder=EMBEDDER)
        out[baseline] = [[(d.t, d.prediction, d.chosen) for d in replay(p, day)] for day in days]
    return out


def test_removing_the_truth_changes_nothing(folders, monkeypatch):
    full, perceived = folders
    expected = system2_outputs(full)

    def no_truth(*args, **kwargs):
        raise AssertionError("System 2 read the ground truth")

    monkeypatch.setattr(day_reader, "load_truth", no_truth)
    assert system2_outputs(perceived) == expected
    # The memories are not empty: the comparison is about something.
    chain, decisions = expected["fsm"]
    assert chain[-1].n_rules >= 3
    assert any(chosen >= 0 for day in decisions for _, _, chosen, _, _ in day)


def test_predict_and_reflect_run_on_a_day_without_truth(folders, tmp_path, capsys):
    _, perceived = folders
    day1, day2 = sorted(perceived.iterdir())[:2]
    mem = tmp_path / "m.yaml"
    assert main(["reflect", "--day", str(day1), "--kind", "fsm", "--out", str(mem)]) == 0
    ticks = tmp_path / "t.jsonl"
    assert main(["predict", "--day", str(day2), "--memory", str(mem), "--out", str(ticks)]) == 0
    assert len(ticks.read_text().splitlines()) == load_day(day2).n_frames
    # Scoring needs labels: the evaluation says which file is missing, in one line.
    root = tmp_path / "days"
    shutil.copytree(perceived, root)
    capsys.readouterr()
    argv = ["eval", "--days-dir", str(root), "--seeds", "1", "--out", str(tmp_path / "ev")]
    assert main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "truth" in err and "no ground truth" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "ev").exists()  # nothing written


@pytest.mark.parametrize(
    ("file", "damage", "message"),
    [
        ("events.jsonl", lambda b: b[: len(b) // 2], r"events\.jsonl:\d+: not valid JSON"),
        ("scene.jsonl", lambda b: b"\xff\xfe\x00garbage\n" + b, r"scene\.jsonl:1: not UTF-8"),
        ("events.jsonl", None, r"events\.jsonl: missing"),
    ],
)
def test_a_broken_perceived_file_is_one_line_and_writes_nothing(
    folders, tmp_path, capsys, file, damage, message
):
    import re

    _, perceived = folders
    day = tmp_path / "day"
    shutil.copytree(sorted(perceived.iterdir())[0], day)
    path = day / file
    if damage is None:
        path.unlink()
    else:
        path.write_bytes(damage(path.read_bytes()))
    out = tmp_path / "out" / "ticks.jsonl"
    for argv in (
        ["predict", "--day", str(day), "--out", str(out)],
        ["reflect", "--day", str(day), "--kind", "fsm", "--out", str(tmp_path / "out" / "m.yaml")],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and re.search(message, err), err
        assert "Traceback" not in err
    assert not (tmp_path / "out").exists()

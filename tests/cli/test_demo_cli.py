"""`pam demo`'s flags reach the stack and the evaluation; bad ones are refused up front."""

from __future__ import annotations

import pytest

import pam.demo.stack as stack
from pam.cli.main import main
from pam.demo import cli as demo_cli


def _capture(monkeypatch):
    seen: dict = {"configs": [], "evals": []}
    monkeypatch.setattr(stack, "run", lambda cfg, echo=print: seen["configs"].append(cfg))
    monkeypatch.setattr(demo_cli.subprocess, "call", lambda cmd: seen["evals"].append(cmd) or 0)
    return seen


def test_vlm_url_and_gate_reach_the_stack_and_every_evaluation(tmp_path, monkeypatch):
    seen = _capture(monkeypatch)
    url = "http://gpu:8000/v1"
    rc = main(["demo", "--out", str(tmp_path), "--vlm-url", url, "--vlm-model", "m", "--gate"])
    assert rc == 0
    (cfg,) = seen["configs"]
    assert (cfg.backend, cfg.vlm_url, cfg.vlm_model, cfg.gate) == ("vlm", url, "m", True)
    assert len(seen["evals"]) == 3
    for cmd in seen["evals"]:
        assert cmd[cmd.index("--vlm-url") + 1] == url and cmd[cmd.index("--vlm-model") + 1] == "m"
        assert "--gate" in cmd


def test_without_them_the_demo_stays_embedded_and_ungated(tmp_path, monkeypatch):
    seen = _capture(monkeypatch)
    assert main(["demo", "--out", str(tmp_path)]) == 0
    (cfg,) = seen["configs"]
    assert (cfg.backend, cfg.gate) == ("embedded", False)
    assert all("--vlm-url" not in c and "--gate" not in c for c in seen["evals"])


def test_the_stack_passes_the_gate_to_the_predictor_only(tmp_path):
    s = stack.Stack(stack.DemoConfig(out=tmp_path, gate=True, dashboard=False))
    assert s.gate_args() == ["--gate"]
    assert stack.Stack(stack.DemoConfig(out=tmp_path)).gate_args() == []


def test_robots_routines_and_db_reach_the_stack(tmp_path, monkeypatch):
    seen = _capture(monkeypatch)
    argv = ["demo", "--out", str(tmp_path), "--skip-eval", "--robots", "3"]
    assert main([*argv, "--routine", "scenario_a,scenario_b", "--db", "sqlite"]) == 0
    (cfg,) = seen["configs"]
    assert [(d.robot, d.user, d.routine, d.seed) for d in stack.desks(cfg)] == [
        ("demo1", "demo1", "scenario_a", 0),
        ("demo2", "demo2", "scenario_b", 1),
        ("demo3", "demo3", "scenario_a", 2),
    ]
    assert cfg.db == "sqlite"
    one = stack.desks(stack.DemoConfig(out=tmp_path))
    assert [(d.robot, d.user, d.suffix) for d in one] == [("demo", "demo", "")]


@pytest.mark.parametrize(
    ("flags", "says"),
    [
        (["--robots", "0"], "robots must be >= 1, got 0"),
        (["--robots", "2", "--routine", "scenario_a,no_such"], "no routine file 'no_such'"),
        (["--db", "mysql://h/db"], "db must be auto, sqlite, postgres or a postgresql:// URL"),
    ],
)
def test_bad_flags_exit_2_naming_them_and_write_nothing(tmp_path, monkeypatch, capsys, flags, says):
    seen = _capture(monkeypatch)
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), *flags]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists() and seen == {"configs": [], "evals": []}

"""`pam demo --vlm-url URL --gate`: both parts of the demo get the server and the gate."""

from __future__ import annotations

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

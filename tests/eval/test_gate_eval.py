"""`pam eval --gate`: the same evaluation, fewer model calls, counted in the records."""

import json
import shutil

from pam.cli.main import main


def _records(out) -> dict[tuple[str, int], dict]:
    doc = json.loads((out / "metrics.json").read_text())
    return {(r["condition"], r["day"]): r for r in doc["records"]}


def test_gate_records_fewer_model_calls_than_ungated(tmp_path) -> None:
    argv = ["eval", "--routine", "scenario_a", "--days", "1", "--seeds", "1", "--jobs", "1",
            "--conditions", "zero_shot,fsm,lit", "--quiet", "--no-report"]  # fmt: skip
    plain, gated = tmp_path / "plain", tmp_path / "gated"
    assert main([*argv, "--out", str(plain)]) == 0
    shutil.copytree(plain / "days", gated / "days")  # the very same day
    assert main([*argv, "--gate", "--out", str(gated)]) == 0
    u, g = _records(plain), _records(gated)
    assert json.loads((gated / "metrics.json").read_text())["config"]["gate"] is True
    for cond in ("zero_shot", "fsm"):
        ticks = u[cond, 1]["n_frames"]
        assert u[cond, 1]["model_calls"] == ticks  # ungated: one call per tick
        assert 0 < g[cond, 1]["model_calls"] < 0.5 * ticks
        assert abs(g[cond, 1]["f1"] - u[cond, 1]["f1"]) <= 0.05
    assert g["lit", 1]["model_calls"] == u["lit", 1]["model_calls"]  # no model to gate

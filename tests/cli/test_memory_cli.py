"""``pam memory``: the commands against a real service process, their outputs and exit codes."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from pam import memory
from tests.cli.conftest import run_pam


def _one_line_error(result: subprocess.CompletedProcess) -> str:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("pam: error: ")
    return lines[0]


def test_put_get_list_history_diff_rollback_delete(pam, examples: Path) -> None:
    day1, day5 = examples / "fsm_day1.yaml", examples / "fsm_day5.yaml"
    r = pam("put", "ann", "fsm", str(day1), "--reason", "day 1", "--author", "import")
    assert (r.returncode, r.stdout) == (0, "created ann/fsm version 1\n")
    r = pam("put", "ann", "fsm", str(day5), "--author", "reflector")
    assert (r.returncode, r.stdout) == (0, "updated ann/fsm version 2\n")

    r = pam("get", "ann", "fsm", "--version", "1")
    assert r.returncode == 0 and memory.loads(r.stdout, "yaml") == memory.load(day1)
    r = pam("get", "ann", "fsm", "--format", "json")
    assert memory.loads(r.stdout, "json") == memory.load(day5)
    r = pam("--json", "get", "ann", "fsm")
    assert json.loads(r.stdout)["version"] == 2

    r = pam("list", "ann")
    assert r.returncode == 0
    assert r.stdout.splitlines()[0].split() == [
        "USER",
        "NAME",
        "KIND",
        "VERSION",
        "AUTHOR",
        "WRITTEN",
        "REASON",
    ]
    assert r.stdout.splitlines()[1].split()[:5] == ["ann", "fsm", "fsm", "2", "reflector"]
    listed = json.loads(pam("list", "ann", "--json").stdout)
    assert [(m["name"], m["latest"]["version"]) for m in listed] == [("fsm", 2)]

    r = pam("history", "ann", "fsm", "--json")
    assert [(v["version"], v["author"], v["reason"]) for v in json.loads(r.stdout)] == [
        (1, "import", "day 1"),
        (2, "reflector", ""),
    ]
    r = pam("diff", "ann", "fsm", "1", "2")
    assert r.returncode == 0 and r.stdout.startswith(
        "ann/fsm: version 1 -> 2\n~ state meal_preparation"
    )
    r = pam("diff", "ann", "fsm", "1", "2", "--json")
    assert json.loads(r.stdout) == memory.diff(memory.load(day1), memory.load(day5)).to_dict()

    r = pam("rollback", "ann", "fsm", "1", "--reason", "undo day 5")
    assert r.stdout == "rolled back ann/fsm to the content of version 1, as version 3\n"
    assert memory.loads(pam("get", "ann", "fsm").stdout, "yaml") == memory.load(day1)

    r = pam("delete", "ann", "fsm")
    assert (r.returncode, r.stdout) == (0, "deleted ann/fsm (3 versions)\n")
    r = pam("get", "ann", "fsm")
    assert r.returncode == 1 and "no memory ann/fsm" in _one_line_error(r)


def test_put_json_and_expect_version(pam, examples: Path, tmp_path: Path) -> None:
    as_json = tmp_path / "day1.json"
    memory.save(memory.load(examples / "fsm_day1.yaml"), as_json)
    assert pam("put", "ben", "fsm", str(as_json)).returncode == 0
    r = pam("put", "ben", "fsm", str(as_json), "--expect-version", "1", "--json")
    assert (json.loads(r.stdout)["version"], json.loads(r.stdout)["action"]) == (2, "updated")
    r = pam("put", "ben", "fsm", str(as_json), "--expect-version", "1")
    assert r.returncode == 1 and "at version 2, not 1" in _one_line_error(r)
    assert len(json.loads(pam("history", "ben", "fsm", "--json").stdout)) == 2


def test_put_refuses_an_invalid_file_with_status_2(pam, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("initial_state: a\nstates:\n- id: a\n  next: [{to: b, on: x}]\n")
    r = pam("put", "cat", "fsm", str(bad))
    assert r.returncode == 2 and "states[0].next[0].to: unknown state 'b'" in _one_line_error(r)
    r = pam("put", "cat", "fsm", str(tmp_path / "missing.yaml"))
    assert r.returncode == 2 and "missing.yaml" in _one_line_error(r)
    assert pam("list", "cat", "--json").stdout.strip() == "[]"


def test_usage_errors_exit_2(pam) -> None:
    for args in (("get", "dan"), ("frobnicate",), ("get", "dan", "fsm", "--version", "x")):
        assert pam(*args).returncode == 2
    r = pam("get", "", "fsm")
    assert r.returncode == 2 and "user must be a non-empty string" in _one_line_error(r)
    assert run_pam("serve", "nosuch").returncode == 2


def test_connection_error_exits_1() -> None:
    r = run_pam("memory", "--addr", "127.0.0.1:1", "--timeout", "2", "list")
    assert r.returncode == 1 and "unavailable" in _one_line_error(r)


def test_help_everywhere_has_an_example() -> None:
    cmds = ("put", "get", "list", "history", "diff", "rollback", "watch", "delete", "validate")
    argvs = [("--help",), ("serve", "memory", "--help")] + [("memory", c, "--help") for c in cmds]
    procs = [  # in parallel: each is a fresh interpreter
        subprocess.Popen(
            [sys.executable, "-m", "pam.cli.main", *a], stdout=subprocess.PIPE, text=True
        )
        for a in argvs
    ]
    outs = [p.communicate(timeout=30)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert "example" in outs[1]
    for cmd, out in zip(cmds, outs[2:], strict=True):
        assert "example:\n  pam memory " + cmd in out, cmd


def test_validate_offline(examples: Path, tmp_path: Path) -> None:
    r = run_pam("memory", "validate", str(examples / "fsm_day1.yaml"))
    assert (r.returncode, r.stdout.strip()) == (
        0,
        f"{examples / 'fsm_day1.yaml'}: ok (fsm memory: 4 states, 2 rules)",
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "initial_state: eating\nstates:\n- id: eating\n  next: [{to: eatting, on: x}]\n- id: lost\n"
    )
    r = run_pam("memory", "validate", str(bad))
    assert r.returncode == 2
    assert (
        "  error: states[0].next[0].to: unknown state 'eatting' (did you mean 'eating'?)"
        in r.stdout
    )
    assert "  warning: states[1]: state 'lost' is unreachable from 'eating'" in r.stdout
    assert "invalid memory (1 error(s))" in _one_line_error(r)
    report = json.loads(run_pam("memory", "validate", str(bad), "--json").stdout)
    assert report["errors"] == [
        {
            "path": "states[0].next[0].to",
            "message": "unknown state 'eatting' (did you mean 'eating'?)",
        }
    ]
    broken = tmp_path / "broken.json"
    broken.write_text('{"rules": [')
    r = run_pam("memory", "validate", str(broken))
    assert r.returncode == 2 and "broken.json:1: not valid JSON" in _one_line_error(r)
    r = run_pam("memory", "validate", str(tmp_path / "memory.txt"))
    assert r.returncode == 2 and "use .json, .yaml or .yml" in _one_line_error(r)


def test_watch_prints_each_version_until_ctrl_c(pam, service, examples: Path) -> None:
    day1, day5 = examples / "fsm_day1.yaml", examples / "fsm_day5.yaml"
    assert pam("put", "eve", "fsm", str(day1)).returncode == 0
    cmd = [
        sys.executable,
        "-m",
        "pam.cli.main",
        "memory",
        "--addr",
        service.address,
        "--json",
        "watch",
        "eve",
        "fsm",
    ]
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as watch:
        assert json.loads(watch.stdout.readline())["version"] == 1
        assert pam("put", "eve", "fsm", str(day5), "--reason", "day 5").returncode == 0
        event = json.loads(watch.stdout.readline())
        assert (event["version"], event["reason"]) == (2, "day 5")
        assert memory.from_dict(event["memory"]) == memory.load(day5)
        watch.send_signal(signal.SIGINT)
        try:  # Ctrl-C ends the stream (it once hung inside gRPC's wait: never again)
            assert watch.wait(10) == 0
        finally:
            watch.kill()


def test_watch_ends_on_deletion(pam, service, examples: Path) -> None:
    assert pam("put", "fay", "fsm", str(examples / "fsm_day1.yaml")).returncode == 0
    cmd = [
        sys.executable,
        "-m",
        "pam.cli.main",
        "memory",
        "--addr",
        service.address,
        "watch",
        "fay",
        "fsm",
    ]
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) as watch:
        assert watch.stdout.readline().startswith("fay/fsm version 1 by person at ")
        assert pam("delete", "fay", "fsm").returncode == 0
        assert watch.stdout.readline() == "fay/fsm was deleted\n"
        assert watch.wait(10) == 0


@pytest.mark.parametrize("env_token", [False, True])
def test_token_for_writes(tmp_path: Path, examples: Path, env_token: bool) -> None:
    from pam_memory_service.process import ServiceProcess

    with ServiceProcess(tmp_path / "m.db", "--token", "tok") as proc:
        base = ("memory", "--addr", proc.address)
        r = run_pam(*base, "put", "gus", "fsm", str(examples / "fsm_day1.yaml"))
        assert r.returncode == 1 and "Bearer" in _one_line_error(r)
        assert run_pam(*base, "list").returncode == 0
        args = () if env_token else ("--token", "tok")
        env = {"PAM_MEMORY_TOKEN": "tok"} if env_token else None
        r = run_pam(*base, *args, "put", "gus", "fsm", str(examples / "fsm_day1.yaml"), env=env)
        assert r.returncode == 0, r.stderr

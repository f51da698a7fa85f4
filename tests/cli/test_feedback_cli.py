"""``pam feedback``: adding and listing a day's feedback against a real service process."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from pam_memory_service.process import ServiceProcess

from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey
from tests.cli.conftest import run_pam


def _one_line_error(result: subprocess.CompletedProcess) -> str:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("pam: error: ")
    return lines[0]


@pytest.fixture
def feedback(service: ServiceProcess):
    def run(*args: str, **kw) -> subprocess.CompletedProcess:
        return run_pam("feedback", "--addr", service.address, *args, **kw)

    return run


def test_add_then_list_all_and_one_day(feedback, service: ServiceProcess) -> None:
    r = feedback("hal", "fsm", "--day", "2", "Please don't bring me the milk.")
    assert (r.returncode, r.stderr) == (0, "")
    assert r.stdout.startswith("added feedback ") and r.stdout.endswith(
        " on hal/fsm day 2 (by person)\n"
    )
    r = feedback("hal", "fsm", "--day", "3", "Thanks!\nAll good.", "--json")
    added = json.loads(r.stdout)
    assert (added["day"], added["author"], added["text"]) == (3, "person", "Thanks!\nAll good.")

    with RemoteMemoryStore(service.address, timeout=5) as store:  # stored by the service
        stored = store.list_feedback(MemoryKey("hal", "fsm"))
    assert [(e.day, e.text) for e in stored] == [
        (2, "Please don't bring me the milk."),
        (3, "Thanks!\nAll good."),
    ]

    r = feedback("hal", "fsm", "--list")
    lines = r.stdout.splitlines()
    assert r.returncode == 0 and lines[0].split() == ["ID", "DAY", "AUTHOR", "WRITTEN", "TEXT"]
    assert lines[1].split()[1:3] == ["2", "person"] and lines[1].endswith("bring me the milk.")
    assert lines[2].endswith("Thanks! All good.")  # one line per entry
    r = feedback("hal", "fsm", "--list", "--day", "3", "--json")
    assert [(e["day"], e["text"]) for e in json.loads(r.stdout)] == [(3, "Thanks!\nAll good.")]
    r = feedback("hal", "fsm", "--list", "--day", "9")
    assert (r.returncode, r.stdout) == (0, "(no feedback on hal/fsm day 9)\n")
    assert json.loads(feedback("ivy", "fsm", "--list", "--json").stdout) == []


def test_bad_input_exits_2_and_names_the_problem(feedback) -> None:
    cases = [
        (("jo", "fsm", "--day", "1"), "TEXT is required"),
        (("jo", "fsm", "Don't."), "--day N is required"),
        (("jo", "fsm", "--list", "Don't."), "not both"),
        (("jo", "fsm", "--day", "0", "Don't."), "day must be an integer >= 1, got 0"),
        (("jo", "fsm", "--day", "1", "   "), "text is empty"),
        (("jo", "fsm", "--day", "1", "x" * 5000), "text is 5000 bytes of UTF-8, at most 4096"),
        (("jo", "fsm", "--list", "--day", "-1"), "day must be an integer >= 1, got -1"),
        (("", "fsm", "--list"), "user must be a non-empty string"),
    ]
    for args, needle in cases:
        r = feedback(*args)
        assert r.returncode == 2 and needle in _one_line_error(r), (args, r.stderr)
    assert feedback("jo", "fsm", "--day", "x", "Don't.").returncode == 2  # argparse
    assert json.loads(feedback("jo", "fsm", "--list", "--json").stdout) == []


def test_connection_error_exits_1() -> None:
    r = run_pam("feedback", "--addr", "127.0.0.1:1", "--timeout", "2", "kim", "fsm", "--list")
    assert r.returncode == 1 and "unavailable" in _one_line_error(r)


@pytest.mark.parametrize("env_token", [False, True])
def test_adding_needs_the_write_token(tmp_path: Path, env_token: bool) -> None:
    with ServiceProcess(tmp_path / "m.db", "--token", "tok") as proc:
        base = ("feedback", "--addr", proc.address, "lee", "fsm")
        r = run_pam(*base, "--day", "1", "Don't bring the milk.")
        assert r.returncode == 1 and "Bearer" in _one_line_error(r)
        assert run_pam(*base, "--list", "--json").stdout.strip() == "[]"  # a read: open
        args = () if env_token else ("--token", "tok")
        env = {"PAM_MEMORY_TOKEN": "tok"} if env_token else None
        r = run_pam(*base, *args, "--day", "1", "Don't bring the milk.", env=env)
        assert r.returncode == 0, r.stderr
        listed = json.loads(run_pam(*base, "--list", "--json").stdout)
        assert [e["text"] for e in listed] == ["Don't bring the milk."]


def test_help_has_an_example() -> None:
    r = run_pam("feedback", "--help")
    assert r.returncode == 0
    assert "examples:\n  pam feedback --addr " in r.stdout

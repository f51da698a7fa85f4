"""The feedback path through the real services: ``pam feedback`` and the client store a day's
feedback in the memory service (a real process on loopback, a real SQLite file, a write
token); the reflector service's step for that day reads it, and the version it writes lacks
the rules the feedback asked to remove. Sentences that changed nothing are logged as unused.

The reflector's entry point is ``ReflectorService.reflect_day``, what its loop calls for each
finished day, so no bus is needed; the days are generated day folders (no frames).
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import pytest
from pam_memory_service.process import ServiceProcess
from pam_reflector_service.config import ReflectorServiceConfig
from pam_reflector_service.service import ReflectorService

from pam.day import load_day
from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey
from pam.reflector.embedded import EmbeddedReflector
from pam.sim.generate import generate_day
from pam.sim.routine import load_routine
from pam.v1 import common_pb2, decision_pb2
from tests.cli.conftest import run_pam

TOKEN = "tok"
KEY = MemoryKey("ann", "fsm")


@pytest.fixture(scope="module")
def days(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("days")
    routine = load_routine("scenario_a")
    for d in (1, 2):
        generate_day(routine, d, 7, out)
    return out


def _end(days: Path, d: int) -> decision_pb2.DayEnd:
    return decision_pb2.DayEnd(
        time=common_pb2.SimTime(day=d, t_s=0.0), recording_dir=str(days / f"day_{d:02d}")
    )


def _tasks(memory, catalog) -> set[str]:
    return {catalog[catalog.index_of(r.action)].id for _, r in memory.iter_rules()}


def test_the_reflection_of_a_day_applies_that_days_feedback(
    days: Path, tmp_path: Path, capsys, caplog
) -> None:
    caplog.set_level(logging.WARNING, logger="pam.reflector")
    catalog = load_routine("scenario_a").catalog
    # Without feedback, day 1 teaches every task (T6 included): the control for step 1.
    plain = EmbeddedReflector("fsm", catalog).reflect(
        load_day(days / "day_01", check_frames=False).observation(), None
    )
    assert _tasks(plain.memory, catalog) == {"T1", "T2", "T3", "T4", "T5", "T6"}

    with ServiceProcess(tmp_path / "memory.db", "--token", TOKEN) as proc:
        config = ReflectorServiceConfig(
            memory_addr=proc.address,
            memory_user=KEY.user,
            memory_name=KEY.name,
            memory_token=TOKEN,
            days_from="robot_sim",
        )
        service = ReflectorService(config, threading.Event())
        with RemoteMemoryStore(proc.address, token=TOKEN, timeout=5) as store:
            # 1. Feedback before the first reflection: the memory does not exist yet.
            early = store.add_feedback(KEY, 1, "Leave the wet wipe alone.")
            assert service.reflect_day(_end(days, 1))
            v1 = store.get(KEY)
            assert (v1.version, v1.info.author) == (1, "reflector")
            assert _tasks(v1.memory, catalog) == {"T1", "T2", "T3", "T4", "T5"}
            assert f"day 1: reflecting with feedback entries {early.id} (person)" in (
                capsys.readouterr().out
            )

            # 2. Day 2's feedback through the CLI (a write: it needs the token), and an entry
            # for day 3 that the reflection of day 2 must not read.
            base = ("feedback", "--addr", proc.address, KEY.user, KEY.name, "--day", "2")
            text = "Please don't bring me the milk.\nThe weather is lovely today."
            assert run_pam(*base, text).returncode == 1  # no token: refused
            r = run_pam(*base, "--token", TOKEN, "--json", text)
            assert r.returncode == 0, r.stderr
            later = store.add_feedback(KEY, 3, "Never put the bowl away.")
            (day2,) = store.list_feedback(KEY, 2)

            assert service.reflect_day(_end(days, 2))
            v2 = store.get(KEY)
            assert (v2.version, v2.info.reason) == (2, "reflection after day 2")
            tasks = _tasks(v2.memory, catalog)
            assert not tasks & {"T2", "T4"}  # the milk rules are gone
            assert "T5" in tasks  # day 3's entry was not applied to day 2
            out = capsys.readouterr().out
            assert f"day 2: reflecting with feedback entries {day2.id} (person)\n" in out
            assert f"{later.id} (person)" not in out
            removed = [ln for ln in out.splitlines() if ln.lstrip().startswith("- rule:")]
            assert [ln.split(" -> ")[1] for ln in removed] == [  # the printed diff
                "Pick up the milk and place it next to the person.",
                "Pick up the milk and place it in the designated storage area.",
            ]

    unused = [r.getMessage() for r in caplog.records if "feedback unused" in r.getMessage()]
    assert unused == ["day 2: feedback unused: The weather is lovely today"]


def test_an_unreachable_memory_service_keeps_the_day_for_a_retry(days: Path) -> None:
    config = ReflectorServiceConfig(memory_addr="127.0.0.1:1", days_from="robot_sim")
    service = ReflectorService(config, threading.Event())
    assert service.reflect_day(_end(days, 1)) is False
    assert service.reflected == 0


def test_a_day_end_without_a_day_number_is_reflected_without_entries(
    days: Path, tmp_path: Path, caplog
) -> None:
    with ServiceProcess(tmp_path / "memory.db") as proc:
        config = ReflectorServiceConfig(memory_addr=proc.address, days_from="robot_sim")
        with RemoteMemoryStore(proc.address, timeout=5) as store:
            store.add_feedback(MemoryKey("demo", "fsm"), 1, "Leave the wet wipe alone.")
            end = decision_pb2.DayEnd(recording_dir=str(days / "day_01"))  # time.day 0
            assert ReflectorService(config, threading.Event()).reflect_day(end)
            assert store.get(MemoryKey("demo", "fsm")).version == 1  # not stuck retrying
    assert "day 0 is not a day number; no feedback entries read" in caplog.text

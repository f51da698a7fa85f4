"""Which folder the reflector service reflects on: day/end and the camera's recording joined.

``DayJoin`` on literal messages and a manual clock (either order, one missing, feedback
once, a late message); then ``ReflectorService.folder_for`` and ``reflect_day`` choose,
per backend, the camera's folder, robot_sim's, or none (a vlm reflector is never given a
folder without frames). The bus path is in ``test_stack.py``.
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import pytest
from pam_reflector_service.config import ReflectorServiceConfig
from pam_reflector_service.days import DayJoin
from pam_reflector_service.service import ReflectorService

from pam.bus.session import ZenohConfig, open_session
from pam.day import load_day
from pam.day.transfer import RecordingServer
from pam.sim.generate import generate_day
from pam.sim.routine import load_routine
from pam.v1 import common_pb2, decision_pb2
from tests.conftest import free_port


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def msg(day: int, folder: str, feedback: str = "") -> decision_pb2.DayEnd:
    return decision_pb2.DayEnd(
        time=common_pb2.SimTime(day=day, t_s=70.0), recording_dir=folder, feedback=feedback
    )


@pytest.mark.parametrize("camera_first", [False, True])
def test_both_messages_make_one_day_in_either_order(camera_first: bool) -> None:
    join = DayJoin(30.0, Clock())
    end, rec = msg(2, "/sim/day_02", "Leave the milk."), msg(2, "/rec/day_02", "Leave the milk.")
    first, second = (join.recorded, join.end) if camera_first else (join.end, join.recorded)
    first(rec if camera_first else end)
    assert join.ready() == []  # waiting for the other one
    second(end if camera_first else rec)
    (day,) = join.ready()
    assert (day.day, day.recording_dir, day.sim_dir, day.missing) == (
        2,
        "/rec/day_02",
        "/sim/day_02",
        None,
    )
    assert day.feedback == "Leave the milk."  # the camera's copy is not repeated
    assert join.ready() == []  # handed out once


def test_a_missing_message_is_waited_for_then_reported() -> None:
    clock = Clock()
    join = DayJoin(30.0, clock)
    join.end(msg(1, "/sim/day_01", "No cereal."))
    join.recorded(msg(3, "/rec/day_03"))
    clock.t += 29.0
    assert join.ready() == []
    clock.t += 1.0
    one, three = join.ready()
    assert (one.day, one.recording_dir, one.sim_dir, one.missing) == (
        1,
        "",
        "/sim/day_01",
        "camera recording",
    )
    assert one.feedback == "No cereal."
    assert (three.day, three.recording_dir, three.missing) == (3, "/rec/day_03", "day/end")
    join.recorded(msg(1, "/rec/day_01"))  # too late: day 1 is gone
    assert join.ready() == [] and join.take_late() == [(1, "camera recording")]
    assert join.take_late() == []


def test_different_feedback_from_the_two_is_all_kept() -> None:
    join = DayJoin(5.0, Clock())
    join.end(msg(1, "/sim", "A."))
    join.recorded(msg(1, "/rec", "B."))
    (day,) = join.ready()
    assert day.feedback == "A.\nB."
    with pytest.raises(ValueError, match="wait_s must be >= 0, got -1"):
        DayJoin(-1)


@pytest.fixture(scope="module")
def sim_day(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """robot_sim's kind of folder: perceived events, no frames."""
    out = tmp_path_factory.mktemp("days")
    generate_day(load_routine("scenario_a"), 1, 7, out)
    return out / "day_01"


def service(backend: str, **kw) -> ReflectorService:
    config = ReflectorServiceConfig(memory_addr="127.0.0.1:1", backend=backend, **kw)
    return ReflectorService(config, threading.Event())


def finished(join: DayJoin, *msgs_by_slot) -> object:
    for slot, m in msgs_by_slot:
        (join.end if slot == "end" else join.recorded)(m)
    (day,) = join.ready()
    return day


def test_the_camera_recording_is_used_when_it_came(caplog) -> None:
    for backend in ("embedded", "vlm"):
        s = service(backend, join_wait_s=0.0)
        day = finished(s.days, ("end", msg(1, "/sim/day_01", "x")), ("rec", msg(1, "/rec/d1")))
        end = s.folder_for(day)
        assert (end.recording_dir, end.time.day, end.feedback) == ("/rec/d1", 1, "x")
    s = service("vlm", join_wait_s=0.0)
    end = s.folder_for(finished(s.days, ("rec", msg(4, "/rec/d4", "fb"))))
    assert (end.recording_dir, end.feedback) == ("/rec/d4", "fb")
    assert "day 4: no day/end within 0 s of the camera's recording" in caplog.text


def test_without_a_recording_vlm_reflects_nothing_and_embedded_uses_the_sim_folder(
    caplog,
) -> None:
    caplog.set_level(logging.WARNING, logger="pam.reflector")
    vlm = service("vlm", join_wait_s=0.0)
    assert vlm.folder_for(finished(vlm.days, ("end", msg(2, "/sim/day_02")))) is None
    assert "day 2: no camera recording within 0 s of day/end, and the vlm backend" in caplog.text
    emb = service("embedded", join_wait_s=0.0)
    end = emb.folder_for(finished(emb.days, ("end", msg(2, "/sim/day_02"))))
    assert end.recording_dir == "/sim/day_02"
    assert "reflecting on robot_sim's folder /sim/day_02" in caplog.text
    legacy = service("embedded", days_from="robot_sim")
    assert legacy.days.wait_s == 0.0
    end = legacy.folder_for(finished(legacy.days, ("end", msg(3, "/sim/day_03"))))
    assert end.recording_dir == "/sim/day_03"


def test_a_vlm_reflector_is_never_run_on_a_folder_without_frames(sim_day: Path, caplog) -> None:
    s = service("vlm")  # memory_addr leads nowhere: reaching the store would return False
    assert s.reflect_day(msg(1, str(sim_day))) is True  # handled: not retried
    assert s.reflected == 0
    assert f"day 1: {sim_day} has no frames, and the vlm backend reflects on frames" in caplog.text


def test_a_recording_on_another_host_is_fetched_over_the_bus(sim_day: Path, tmp_path, caplog):
    """The camera's folder path means nothing on the reflector's host: the day comes over
    Zenoh, whole, and reads the same as the camera's copy; a day nobody serves is logged."""
    port = free_port()
    camera_cfg = ZenohConfig(listen=(f"tcp/127.0.0.1:{port}",))
    reflector_cfg = ZenohConfig(connect=(f"tcp/127.0.0.1:{port}",))
    with open_session(camera_cfg) as camera, open_session(reflector_cfg) as bus:
        server = RecordingServer(camera, "desk", sim_day.parent)
        s = service("embedded", fetch_timeout_s=20.0)
        s.session = bus
        elsewhere = msg(1, f"/camera-host/recordings/{sim_day.name}", "fb")
        end = s.fetched(elsewhere, tmp_path)
        server.close()
        assert end is not None and end.feedback == "fb"
        assert Path(end.recording_dir) == tmp_path / sim_day.name
        here = load_day(Path(end.recording_dir), check_frames=False).observation()
        assert here == load_day(sim_day, check_frames=False).observation()
        s = service("embedded", fetch_timeout_s=1.5)  # nobody serves day 2: no need to wait long
        s.session = bus
        assert s.fetched(msg(2, "/camera-host/recordings/day_02"), tmp_path) is None
    assert "day 2: /camera-host/recordings/day_02 is not on this host" in caplog.text


def test_a_task_decided_but_not_started_in_time_counts_as_asked() -> None:
    """The predictor decided a task and held it back (the person usually does it before the
    arm could get there): the reflection reads it as asked, once per run of such ticks, so
    the arm's speed does not make the memory broaden a rule that fired in time."""
    from pam.predictor.step import TOO_LATE

    svc = service("embedded")

    def decide(t, task, *, dispatched=False, veto=""):
        time = common_pb2.SimTime(day=2, t_s=t)
        svc._on_decision(
            decision_pb2.Decision(time=time, task_index=task, dispatched=dispatched, veto=veto)
        )

    late = f"{TOO_LATE}: the person usually does it by 30 s"
    for t in (20.0, 21.0, 22.0):
        decide(t, 2, veto=late)
    decide(23.0, 2, veto="the person is holding or touching the cereal")  # not an ask
    decide(40.0, 2, veto=late)  # a later run: another ask
    decide(50.0, 4, dispatched=True)
    assert svc._decisions[2] == [
        (20.0, 2, "dispatched"),
        (40.0, 2, "dispatched"),
        (50.0, 4, "accepted"),
    ]

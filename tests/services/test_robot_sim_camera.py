"""robot_sim and camera as separate processes on loopback Zenoh peers (multicast off).

Checks that scene events, state and feed frames arrive, that pick-and-place requests are
answered, that the camera writes a day folder ``load_day`` accepts, and that a camera killed
mid-day and restarted resumes the day (frame gaps filled and listed, missed events fetched
from robot_sim's history). Waits on messages, never on
fixed sleeps.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pam.bus import keys
from pam.bus.keys import CAMERA_DAY_RECORDED, SIM_PICK_PLACE, health_key
from pam.bus.session import subscribe
from pam.day import load_day
from pam.v1 import common_pb2, decision_pb2, perception_pb2
from tests.services.conftest import Seen, alive, ep, free_port, gone, watch_health

pytestmark = pytest.mark.slow
ROBOT = "t1"


def _sim_args(port: int, hub_port: int, *, rate: str, steps: int) -> list[str]:
    return [
        "serve", "robot_sim", "--routine", "scenario_a", "--day", "1", "--seed", "3",
        "--rate", rate, "--max-steps", str(steps), "--render", "96x72", "--render-fps", "2",
        "--robot", ROBOT, "--zenoh-listen", ep(port), "--zenoh-connect", ep(hub_port),
    ]  # fmt: skip


def _camera_args(sim_port: int, hub_port: int, record: Path) -> list[str]:
    return [
        "serve", "camera", "--source", "zenoh", "--record-dir", str(record), "--robot", ROBOT,
        "--zenoh-connect", ep(sim_port), "--zenoh-connect", ep(hub_port),
        "--zenoh-listen", ep(free_port()),
    ]  # fmt: skip


def _subscribe_all(session) -> dict[str, Seen]:
    seen = {k: Seen() for k in ("events", "state", "feed", "clock", "day_end", "recorded", "wrist")}
    for name, key, msg in (
        ("wrist", keys.CAMERA_RAW.key(ROBOT, view="wrist"), perception_pb2.Frame),
        ("events", keys.SCENE_EVENTS.key(ROBOT), perception_pb2.SceneEvent),
        ("state", keys.SCENE_STATE.key(ROBOT), perception_pb2.SceneState),
        ("feed", keys.CAMERA_FEED.key(ROBOT), perception_pb2.Frame),
        ("clock", keys.CLOCK.key(ROBOT), common_pb2.ClockTick),
        ("day_end", keys.DAY_END.key(ROBOT), decision_pb2.DayEnd),
        ("recorded", CAMERA_DAY_RECORDED.key(ROBOT), decision_pb2.DayEnd),
    ):
        subscribe(session, key, msg, seen[name].add)
    return seen


def _ask(session, body: dict) -> dict:
    replies = list(session.get(SIM_PICK_PLACE.key(ROBOT), payload=json.dumps(body), timeout=5.0))
    assert len(replies) == 1 and replies[0].ok is not None
    return json.loads(replies[0].ok.payload.to_bytes())


def test_sim_and_camera_flow(hub, spawn, tmp_path: Path) -> None:
    session, hub_port = hub
    health = watch_health(session, ROBOT)
    seen = _subscribe_all(session)
    sim_port = free_port()
    record = tmp_path / "recorded"
    camera = spawn("camera", *_camera_args(sim_port, hub_port, record))
    assert health.wait(alive(health, health_key(ROBOT, "camera")), 30), camera.output()
    sim = spawn("robot_sim", *_sim_args(sim_port, hub_port, rate="20", steps=400))
    assert health.wait(alive(health, health_key(ROBOT, "robot_sim")), 30), sim.output()

    # Pick-and-place requests are answered by the simulation loop.
    reply = _ask(session, {"object": "cereal", "destination": "near_person"})
    assert set(reply) == {"accepted", "reason", "day", "t_s"} and reply["day"] == 1
    bad = _ask(session, {"task": "T99"})
    assert bad["accepted"] is False and bad["reason"].startswith("bad request")

    assert seen["state"].wait(lambda xs: len(xs) >= 5, 30)
    assert seen["clock"].wait(lambda xs: len(xs) >= 2, 30)
    assert seen["feed"].wait(lambda xs: len(xs) >= 3, 30), camera.output()
    first = seen["feed"].items[0]
    assert first.view == "back_pair" and first.width == 2 * 96 and first.height == 72
    assert first.encoding == perception_pb2.IMAGE_ENCODING_JPEG and first.data[:2] == b"\xff\xd8"

    assert seen["day_end"].wait(lambda xs: len(xs) == 1, 60), sim.output()
    assert seen["recorded"].wait(lambda xs: len(xs) == 1, 30), camera.output()
    end = seen["day_end"].items[0].time
    assert end.day == 1 and 39 <= end.t_s <= 40  # 400 ticks at 10 Hz
    assert seen["events"].items, "robot_sim published no scene events"
    assert seen["clock"].items[-1].day_running is False

    day = load_day(seen["recorded"].items[0].recording_dir)
    assert day.meta["source"] == "recording" and day.n_frames == int(end.t_s) + 1
    assert day.meta["gaps"] == [] and day.meta["width"] == 96
    # robot_sim's wrist view was on the bus all along: the feed and the recording above are
    # the back pair alone, one frame a second, none missing.
    assert len(seen["wrist"].items) >= 2 * (day.n_frames - 1)
    assert {f.view for f in seen["wrist"].items} == {"wrist"}
    assert {e.kind for e in day.events} == {e.kind for e in seen["events"].items}
    assert day.frame_path(day.n_frames - 1, "pair").stat().st_size > 0

    assert sim.proc.wait(30) == 0  # it ends at the step limit
    assert health.wait(gone(health, health_key(ROBOT, "robot_sim")), 10)
    assert camera.terminate() == 0, camera.output()
    assert health.wait(gone(health, health_key(ROBOT, "camera")), 10)


def test_camera_restart_catches_up(hub, spawn, tmp_path: Path) -> None:
    session, hub_port = hub
    health = watch_health(session, ROBOT)
    seen = _subscribe_all(session)
    sim_port, record = free_port(), tmp_path / "recorded"
    cam_args = _camera_args(sim_port, hub_port, record)
    camera = spawn("camera", *cam_args)
    assert health.wait(alive(health, health_key(ROBOT, "camera")), 30), camera.output()
    sim = spawn("robot_sim", *_sim_args(sim_port, hub_port, rate="10", steps=700))
    assert seen["feed"].wait(lambda xs: len(xs) >= 5, 30), camera.output()

    camera.kill()  # the crash path: no chance to finish anything
    assert health.wait(gone(health, health_key(ROBOT, "camera")), 15)
    killed_at = seen["feed"].items[-1].seq
    # Let the day move on by 5 simulated seconds with no camera running.
    assert seen["state"].wait(lambda xs: xs[-1].time.t_s >= killed_at + 6, 30)

    camera = spawn("camera", *cam_args)
    assert seen["feed"].wait(lambda xs: xs[-1].seq >= killed_at + 8, 30), camera.output()
    assert seen["recorded"].wait(lambda xs: len(xs) == 1, 60), camera.output() + sim.output()
    day = load_day(seen["recorded"].items[0].recording_dir)
    assert day.meta["resumed"] is True
    assert day.meta["gaps"], "frames missed while the camera was down are listed"
    assert day.n_frames == int(seen["day_end"].items[0].time.t_s) + 1
    # The events published while it was down came back from robot_sim's event history.
    published = sorted((round(e.time.t_s, 3), e.kind) for e in seen["events"].items)
    assert sorted((e.t, e.kind) for e in day.events) == published
    # The tracker's reports were recorded too (all but those of the minutes it was down).
    assert day.states and all(a.t < b.t for a, b in zip(day.states, day.states[1:], strict=False))
    assert sim.proc.wait(30) == 0
    assert camera.terminate() == 0

"""In-process runs of the two services: the camera replaying a day folder (and recording
what it replays), and robot_sim writing its ground-truth day folder."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from pam_camera_service.config import CameraConfig, Source
from pam_camera_service.recorder import DayRecorder
from pam_camera_service.service import CameraService
from pam_robot_sim_service.config import RobotSimConfig, parse_rate, parse_size
from pam_robot_sim_service.service import RobotSimService

from pam.bus.session import ZenohConfig
from pam.day import load_day
from pam.memory.catalog import builtin_catalog
from pam.v1 import common_pb2, perception_pb2
from tests.services.conftest import ep, free_port


def _jpeg(value: int) -> bytes:
    ok, buf = cv2.imencode(".jpg", np.full((24, 32, 3), value, np.uint8))
    assert ok
    return buf.tobytes()


def test_camera_replays_a_day_folder_and_records_it_again(tmp_path: Path) -> None:
    rec = DayRecorder(tmp_path / "src", builtin_catalog("scenario_a"), fps=1.0)
    for i in range(5):
        rec.frame(1, i, {v: _jpeg(40 * i) for v in ("pair", "left_back", "right_back")}, (32, 24))
    rec.event(
        perception_pb2.SceneEvent(
            time=common_pb2.SimTime(day=1, t_s=2.0), caption="Person sits down", kind="sit_down"
        )
    )
    source = rec.finish(1)
    config = CameraConfig(
        source=Source.parse(f"day:{source}"),
        speed=0.0,
        record_dir=tmp_path / "again",
        zenoh=ZenohConfig(listen=(ep(free_port()),)),
    )
    service = CameraService(config)
    assert service.run() == 0  # ends with the replay
    assert service.feed_frames == 5
    day = load_day(tmp_path / "again" / "day_01")
    assert (
        day.n_frames == 5
        and day.meta["gaps"] == []
        and [e.kind for e in day.events] == ["sit_down"]
    )
    left = cv2.imdecode(np.frombuffer(day.frame_path(4, "left_back").read_bytes(), np.uint8), 1)
    assert abs(float(left.mean()) - 160) < 10


def test_robot_sim_writes_its_ground_truth(tmp_path: Path) -> None:
    config = RobotSimConfig(
        rate=0.0, max_steps=120, out=tmp_path, zenoh=ZenohConfig(listen=(ep(free_port()),))
    )
    assert RobotSimService(config).run() == 0
    day = load_day(tmp_path / "day_01")
    assert day.meta["source"] == "sim" and day.n_frames == 12
    assert sum(1 for _ in day.truth.states()) == 120
    # What went on the bus is what the perception module reported, with its noise.
    assert day.meta["perception"]["noise"]["miss"] > 0 and len(day.states) == 120


def test_robot_sim_config_names_the_bad_value() -> None:
    assert parse_rate("max") == 0.0 and parse_size("320x240") == (320, 240)
    with pytest.raises(ValueError, match="WIDTHxHEIGHT"):
        parse_size("320")
    with pytest.raises(ValueError, match="rate must be between"):
        RobotSimConfig(rate=-1)
    with pytest.raises(ValueError, match="robot must be a plain name"):
        RobotSimConfig(robot="a/b")
    with pytest.raises(ValueError, match="arm must be one of scripted, physical, got 'fr3'"):
        RobotSimConfig(arm="fr3")


def test_camera_reads_a_video_through_opencv(tmp_path: Path) -> None:
    video = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30, (64, 48))
    assert writer.isOpened()
    for i in range(45):
        writer.write(np.full((48, 64, 3), (i * 5) % 255, np.uint8))
    writer.release()
    config = CameraConfig(
        source=Source.parse(f"opencv:{video}"),
        raw_fps=30.0,
        feed_fps=2.0,
        record_dir=tmp_path / "rec",
        zenoh=ZenohConfig(listen=(ep(free_port()),)),
    )
    service = CameraService(config)
    assert service.run() == 0  # ends with the video (1.5 s of wall time)
    assert service.feed_frames >= 2  # t = 0 s, 0.5 s, 1 s, ...
    # No DayEnd for a live camera: the day stays partial, to resume.
    assert (tmp_path / "rec" / ".day_01.partial" / "frames" / "pair" / "000000.jpg").exists()

"""The camera's pieces in-process: pairing by nearest stamp, the day recorder, the config."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from pam_camera_service.aligner import PairAligner
from pam_camera_service.config import CameraConfig, Source
from pam_camera_service.feed import side_by_side
from pam_camera_service.recorder import DayRecorder

from pam.day import load_day
from pam.memory.catalog import builtin_catalog
from pam.v1 import common_pb2, perception_pb2


def _jpeg(value: int, w: int = 32, h: int = 24) -> bytes:
    ok, buf = cv2.imencode(".jpg", np.full((h, w, 3), value, np.uint8))
    assert ok
    return buf.tobytes()


def _frame(view: str, t: float, day: int = 1, value: int = 0) -> perception_pb2.Frame:
    return perception_pb2.Frame(
        time=common_pb2.SimTime(day=day, t_s=t),
        view=view,
        width=32,
        height=24,
        encoding=perception_pb2.IMAGE_ENCODING_JPEG,
        data=_jpeg(value),
    )


def test_pairs_by_nearest_stamp() -> None:
    a = PairAligner(fps=1.0, tolerance_s=0.25)
    pairs = []
    for t in (0.0, 0.1, 0.9, 1.02, 1.3):
        pairs += a.push(_frame("left_back", t))
    for t in (0.05, 0.95, 1.1):
        pairs += a.push(_frame("right_back", t))
    assert [(p.index, p.left.time.t_s, p.right.time.t_s) for p in pairs] == [
        (0, 0.0, 0.05),
        (1, 1.02, 0.95),
    ]


def test_skips_instants_with_no_close_frame_and_restarts_each_day() -> None:
    a = PairAligner(fps=1.0, tolerance_s=0.25)
    out = []
    for t in (0.0, 1.0, 5.0, 6.0):  # a pause between 1 s and 5 s
        out += a.push(_frame("left_back", t)) + a.push(_frame("right_back", t))
    assert [p.index for p in out] == [0, 1, 5, 6] and a.skipped == 3
    out = a.push(_frame("left_back", 0.0, day=2)) + a.push(_frame("right_back", 0.0, day=2))
    assert [(p.day, p.index) for p in out] == [(2, 0)]
    assert a.push(_frame("left_back", 9.0, day=1)) == []  # late frames of a past day


def test_wrist_frames_leave_the_pairs_as_they_are() -> None:
    """robot_sim publishes a wrist view beside the back views: the feed pairs only those two,
    and a wrist frame (of a later day or out of order, too) changes nothing."""

    def pairs(with_wrist: bool) -> tuple[list[tuple], int, int]:
        a, out = PairAligner(fps=1.0, tolerance_s=0.25), []
        for k in range(8):
            t = k * 0.5
            for view in ("left_back", "wrist", "right_back") if with_wrist else BACK:
                out += a.push(_frame(view, t, value=80 if view == "wrist" else 0))
            if with_wrist:
                out += a.push(_frame("wrist", t + 7.0, day=2)) + a.push(_frame("wrist", 0.0))
        key = [(p.day, p.index, p.left.view, p.left.time.t_s, p.right.time.t_s) for p in out]
        return key, a.day, a.skipped

    plain = pairs(False)
    assert plain == pairs(True) and [k[1] for k in plain[0]] == [0, 1, 2, 3]
    assert plain[1] == 1


BACK = ("left_back", "right_back")


def test_side_by_side_is_one_jpeg_twice_as_wide() -> None:
    data, w, h = side_by_side(
        _frame("left_back", 0, value=10), _frame("right_back", 0, value=200), 90
    )
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert (w, h) == (64, 24) and img.shape == (24, 64, 3)
    assert img[:, :32].mean() < 40 and img[:, 32:].mean() > 170


def _record(rec: DayRecorder, day: int, indices: list[int]) -> None:
    for i in indices:
        rec.frame(day, i, {v: _jpeg(i) for v in ("pair", "left_back", "right_back")}, (32, 24))


def test_recorder_writes_a_loadable_day_fills_gaps_and_resumes(tmp_path: Path) -> None:
    cat = builtin_catalog("scenario_a")
    rec = DayRecorder(tmp_path, cat, fps=1.0)
    _record(rec, 1, [0, 1])
    rec.event(
        perception_pb2.SceneEvent(
            time=common_pb2.SimTime(day=1, t_s=1.5),
            caption="Person sits down",
            kind="sit_down",
            actor="person",
        )
    )
    rec.close()  # killed mid-day: the partial folder stays
    assert (tmp_path / ".day_01.partial").is_dir() and not (tmp_path / "day_01").exists()
    rec = DayRecorder(tmp_path, cat, fps=1.0)  # restarted
    _record(rec, 1, [4])
    late = perception_pb2.SceneEvent(
        time=common_pb2.SimTime(day=1, t_s=0.5), caption="Person enters", kind="enter"
    )
    assert rec.event(late) is True and rec.event(late) is False  # caught up once, not twice
    assert (
        rec.event(
            perception_pb2.SceneEvent(
                time=common_pb2.SimTime(day=1, t_s=1.5),
                caption="Person sits down",
                kind="sit_down",
                actor="person",
            )
        )
        is False
    )  # recorded before the restart
    folder = rec.finish(1, end_t=5.0)
    assert folder == (tmp_path / "day_01").resolve()
    day = load_day(folder)
    assert day.n_frames == 6 and day.meta["gaps"] == [2, 3, 5] and day.meta["resumed"] is True
    assert [e.kind for e in day.events] == ["enter", "sit_down"]  # in time order
    assert not day.has_truth  # a recording is what was perceived: no labels, no truth
    assert day.frame_path(3, "pair").read_bytes() == _jpeg(1)  # filled from frame 1


def test_retention_keeps_the_newest_days(tmp_path: Path) -> None:
    rec = DayRecorder(tmp_path, builtin_catalog("scenario_a"), fps=1.0, retention_days=2)
    for day in (1, 2, 3):
        _record(rec, day, [0])
        rec.finish(day)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["day_02", "day_03"]


def test_config_names_the_bad_value(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="zenoh, day:DIR or opencv:INDEX"):
        Source.parse("rtsp://x")
    with pytest.raises(ValueError, match="day folder not found"):
        Source.parse(f"day:{tmp_path / 'nope'}")
    with pytest.raises(ValueError, match="feed_fps must be in"):
        CameraConfig(feed_fps=0)

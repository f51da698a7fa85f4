"""``BusFrames``: the latest frame per view from two real Zenoh peers on loopback, decoded
to RGB on read; views age by an injected wall clock."""

from __future__ import annotations

import threading
import time

import cv2
import numpy as np

from pam.bus import keys
from pam.bus.session import publish
from pam.executor.bus_arm import missing_views_reason
from pam.executor.bus_frames import BusFrames, FrameError
from pam.v1 import perception_pb2

ROBOT = "desk7"


def _jpeg(view: str, rgb: tuple[int, int, int], seq: int) -> perception_pb2.Frame:
    image = np.full((12, 16, 3), rgb, np.uint8)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    assert ok
    return perception_pb2.Frame(
        view=view, width=16, height=12, seq=seq, data=buf.tobytes(),
        encoding=perception_pb2.IMAGE_ENCODING_JPEG,
    )  # fmt: skip


def _send_until(source, frames: BusFrames, frame: perception_pb2.Frame, done) -> None:
    """Publish ``frame`` until ``done()`` (the subscription propagates; no fixed sleep)."""
    deadline = time.monotonic() + 10.0
    while not done():
        assert time.monotonic() < deadline, "the frame never arrived"
        publish(source, keys.CAMERA_RAW.key(ROBOT, view=frame.view), frame)
        threading.Event().wait(0.02)


def test_latest_frames_decode_to_rgb_and_age_by_the_wall_clock(zenoh_pair) -> None:
    source, executor, _ = zenoh_pair  # the source and the executor
    now = [100.0]
    frames = BusFrames(executor, ROBOT, ("left_back",), clock=lambda: now[0])
    frames.watch(("left_back", "wrist"))  # one subscriber per view, however often asked
    assert frames.waiting(("left_back", "wrist")) == ["left_back", "wrist"]
    red = _jpeg("left_back", (250, 10, 10), seq=1)
    _send_until(source, frames, red, lambda: not frames.waiting(("left_back",)))
    image = frames.images(("left_back", "wrist"))
    assert list(image) == ["left_back"] and image["left_back"].shape == (12, 16, 3)
    assert np.abs(image["left_back"][6, 8].astype(int) - (250, 10, 10)).max() < 12  # RGB
    assert frames.images(("left_back",))["left_back"] is image["left_back"]  # decoded once

    assert frames.stale(("left_back", "wrist"), 2.0) == []  # watched 0 s ago
    now[0] = 101.5
    assert frames.stale(("left_back", "wrist"), 2.0) == []
    now[0] = 102.5
    assert frames.stale(("left_back", "wrist"), 2.0) == ["left_back", "wrist"]
    blue = _jpeg("left_back", (10, 10, 250), seq=2)
    _send_until(source, frames, blue, lambda: frames.stale(("left_back",), 2.0) == [])
    assert frames.stale(("left_back", "wrist"), 2.0) == ["wrist"]
    assert frames.images(("left_back",))["left_back"][0, 0, 2] > 200

    raw = np.arange(12 * 16 * 3, dtype=np.uint8).reshape(12, 16, 3)
    rgb8 = perception_pb2.Frame(
        view="wrist", width=16, height=12, seq=1, data=raw.tobytes(),
        encoding=perception_pb2.IMAGE_ENCODING_RGB8,
    )  # fmt: skip
    _send_until(source, frames, rgb8, lambda: not frames.waiting(("wrist",)))
    assert np.array_equal(frames.images(("wrist",))["wrist"], raw)

    junk = perception_pb2.Frame(view="wrist", seq=2, data=b"not a jpeg")
    publish(source, keys.CAMERA_RAW.key(ROBOT, view="wrist"), junk)
    deadline = time.monotonic() + 10.0
    while True:
        try:
            frames.images(("wrist",))
        except FrameError as exc:
            assert "view 'wrist'" in str(exc)
            break
        assert time.monotonic() < deadline, "the junk frame never arrived"
        threading.Event().wait(0.02)
    frames.close()


def test_the_missing_views_reason_names_the_views_and_the_flag() -> None:
    views = ("left_back", "right_back", "wrist")
    assert missing_views_reason(["wrist"], views, 2.0) == (
        "no camera frame of view 'wrist' for 2 s (the policy reads left_back, right_back, "
        "wrist): start robot_sim with --render WxH (and without --no-wrist)"
    )
    assert missing_views_reason(["left_back"], views, 2.0).endswith("--render WxH")

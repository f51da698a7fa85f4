"""robot_sim's wrist view on the bus, with real processes on loopback Zenoh peers.

With ``--render`` robot_sim publishes the wrist camera as view ``wrist`` beside the two
back views, at ``--render-fps``, with the scripted and with the physical arm; with
``--no-wrist`` only the back views. With the physical arm the renders follow its joints: a
turn of joint 7 alone (the TCP stays where it is, so the kinematic arm would not move)
turns the wrist view. Waits on messages, never on sleeps.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pam.bus import keys
from pam.bus.keys import health_key
from pam.bus.session import publish, subscribe
from pam.robot import description as desc
from pam.v1 import decision_pb2, perception_pb2, robot_pb2
from tests.services.conftest import Seen, alive, ep, free_port, watch_health

pytestmark = pytest.mark.slow
ROBOT = "w1"
FPS = 2.0
W, H = 96, 72
VIEWS = ("left_back", "right_back", "wrist")


def _sim(spawn, hub_port: int, *extra: str, rate: str = "20", steps: int = 100):
    return spawn(
        "robot_sim",
        "serve", "robot_sim", "--routine", "scenario_a", "--day", "1", "--seed", "0",
        "--rate", rate, "--max-steps", str(steps), "--render", f"{W}x{H}", "--render-fps", str(FPS),
        "--robot", ROBOT, "--zenoh-listen", ep(free_port()), "--zenoh-connect", ep(hub_port),
        *extra,
    )  # fmt: skip


def _watch(session) -> tuple[dict[str, Seen], Seen]:
    frames = {v: Seen() for v in VIEWS}
    for view in VIEWS:
        key = keys.CAMERA_RAW.key(ROBOT, view=view)
        subscribe(session, key, perception_pb2.Frame, frames[view].add)
    day_end = Seen()
    subscribe(session, keys.DAY_END.key(ROBOT), decision_pb2.DayEnd, day_end.add)
    return frames, day_end


def _rgb(frame: perception_pb2.Frame) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(frame.data, np.uint8), cv2.IMREAD_COLOR)


@pytest.mark.parametrize("arm", ["scripted", "physical"])
def test_the_wrist_view_streams_beside_the_back_views(hub, spawn, arm: str) -> None:
    session, hub_port = hub
    health = watch_health(session, ROBOT)
    frames, day_end = _watch(session)
    sim = _sim(spawn, hub_port, "--arm", arm)
    assert health.wait(alive(health, health_key(ROBOT, "robot_sim")), 30), sim.output()
    assert day_end.wait(lambda xs: len(xs) == 1, 60), sim.output()
    assert sim.proc.wait(30) == 0, sim.output()

    wrist = frames["wrist"].items
    assert len(wrist) >= 15, sim.output()  # 10 s of day at 2 fps: 20 frames (minus a join)
    for f in wrist:
        assert (f.view, f.width, f.height, f.time.day) == ("wrist", W, H, 1)
        assert f.encoding == perception_pb2.IMAGE_ENCODING_JPEG and f.data[:2] == b"\xff\xd8"
        assert f.time.t_s == pytest.approx(f.seq / FPS)
        assert _rgb(f).shape == (H, W, 3)
    seqs = [f.seq for f in wrist]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # in order, none missing
    # The same instants as the back views, and another picture.
    back = frames["left_back"].items
    assert [f.seq for f in back] == seqs
    assert all(
        np.abs(_rgb(w).astype(int) - _rgb(b)).mean() > 10 for w, b in zip(wrist, back, strict=True)
    )


def test_no_wrist_publishes_only_the_back_views(hub, spawn) -> None:
    session, hub_port = hub
    health = watch_health(session, ROBOT)
    frames, day_end = _watch(session)
    sim = _sim(spawn, hub_port, "--no-wrist")
    assert health.wait(alive(health, health_key(ROBOT, "robot_sim")), 30), sim.output()
    assert day_end.wait(lambda xs: len(xs) == 1, 60), sim.output()
    assert sim.proc.wait(30) == 0, sim.output()
    assert len(frames["left_back"].items) >= 15 and len(frames["right_back"].items) >= 15
    assert frames["wrist"].items == []


def _mean_diff(a: perception_pb2.Frame, b: perception_pb2.Frame) -> float:
    return float(np.abs(_rgb(a).astype(int) - _rgb(b)).mean())


def test_the_renders_follow_the_physical_arms_joints(hub, spawn) -> None:
    session, hub_port = hub
    frames, _ = _watch(session)
    states = Seen()
    subscribe(session, keys.ARM_STATE.key(ROBOT), robot_pb2.RobotState, states.add)
    sim = _sim(spawn, hub_port, "--arm", "physical", rate="4", steps=400)
    try:
        wrist = frames["wrist"]
        assert states.wait(lambda xs: len(xs) > 0 and len(xs[-1].q) == 7, 60), sim.output()
        assert wrist.wait(lambda xs: len(xs) >= 3, 30), sim.output()
        still = wrist.items[-3:]  # the arm at home: the wrist view holds still
        assert _mean_diff(still[0], still[-1]) < 3.0
        # Joint 7 alone, then the end of the stream: the arm holds that target.
        q = np.array(desc.Q_HOME) + [0, 0, 0, 0, 0, 0, 0.8]
        key = keys.ARM_COMMAND.key(ROBOT)
        publish(session, key, robot_pb2.ArmCommand(seq=1, joints=robot_pb2.JointTarget(q=q), gripper_width=0.08))  # fmt: skip
        publish(session, key, robot_pb2.ArmCommand(seq=2))
        turned = lambda xs: abs(xs[-1].q[6] - q[6]) < 0.01 and abs(xs[-1].dq[6]) < 0.01  # noqa: E731
        assert states.wait(turned, 60), states.items[-1]
        t_turned = states.items[-1].time.t_s
        assert np.abs(np.array(states.items[-1].q[:6]) - desc.Q_HOME[:6]).max() < 0.01
        assert wrist.wait(lambda xs: xs[-1].time.t_s > t_turned + 0.5, 30), sim.output()
        after = next(f for f in wrist.items if f.time.t_s > t_turned + 0.5)
        assert _mean_diff(still[-1], after) > 10.0  # the desk turned in the wrist's image
    finally:
        assert sim.terminate() == 0, sim.output()

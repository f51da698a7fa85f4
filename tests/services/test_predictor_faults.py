"""The predictor service when its VLM server is down: NO_ACT with the error, unhealthy, no crash.

robot_sim renders, the camera publishes the feed, and the predictor (vlm backend) points at a
port where nothing listens. Real processes, Zenoh peers on loopback, multicast off.
"""

from __future__ import annotations

import pytest

from pam.bus import keys
from pam.bus.keys import health_key
from pam.bus.session import subscribe
from pam.v1 import decision_pb2
from tests.fakes.openai_stub import refused_url
from tests.services.conftest import Seen, alive, ep, free_port, gone, watch_health

pytestmark = pytest.mark.slow
ROBOT = "pf"


def test_vlm_down_means_no_act_and_unhealthy(spawn, hub):
    session, hub_port = hub
    health = watch_health(session, ROBOT)
    decisions = Seen()
    subscribe(session, keys.DECISION.key(ROBOT), decision_pb2.Decision, decisions.add)
    sim_port = free_port()
    sim = spawn(
        "robot_sim", "serve", "robot_sim", "--rate", "4", "--max-steps", "3000", "--render", "64x48",
        "--render-fps", "2", "--robot", ROBOT, "--zenoh-listen", ep(sim_port), "--zenoh-connect", ep(hub_port),
    )  # fmt: skip
    spawn(
        "camera", "serve", "camera", "--source", "zenoh", "--robot", ROBOT,
        "--zenoh-connect", ep(sim_port), "--zenoh-connect", ep(hub_port),
    )  # fmt: skip
    pred = spawn(
        "predictor", "serve", "predictor", "--backend", "vlm", "--vlm-url", refused_url(),
        "--unhealthy-after", "3", "--robot", ROBOT, "--zenoh-connect", ep(sim_port), "--zenoh-connect", ep(hub_port),
    )  # fmt: skip
    key = health_key(ROBOT, "predictor")
    assert health.wait(alive(health, key), 60), pred.output()
    assert decisions.wait(lambda xs: len(xs) >= 4, 60), pred.output() + sim.output()
    assert all(d.task_index == -1 and d.error for d in decisions.items)
    assert any(d.error.startswith(("connection", "timeout", "no_frames")) for d in decisions.items)
    assert health.wait(gone(health, key), 30), "the predictor should report itself unhealthy"
    assert pred.proc.poll() is None  # still running, still deciding
    n = len(decisions.items)
    assert decisions.wait(lambda xs: len(xs) >= n + 2, 30)
    assert pred.terminate() == 0

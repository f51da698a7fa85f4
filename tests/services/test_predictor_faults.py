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
from tests.fakes.openai_stub import OpenAIStub, Reply, refused_url
from tests.services.conftest import Seen, alive, ep, free_port, gone, watch_health

pytestmark = pytest.mark.slow
ROBOT = "pf"


def _rendering_sim_and_camera(spawn, hub_port: int):
    """robot_sim rendering at rate 4 and the camera feeding on it: (robot_sim, its port)."""
    sim_port = free_port()
    sim = spawn(
        "robot_sim", "serve", "robot_sim", "--rate", "4", "--max-steps", "3000", "--render", "64x48",
        "--render-fps", "2", "--robot", ROBOT, "--zenoh-listen", ep(sim_port), "--zenoh-connect", ep(hub_port),
    )  # fmt: skip
    spawn(
        "camera", "serve", "camera", "--source", "zenoh", "--robot", ROBOT,
        "--zenoh-connect", ep(sim_port), "--zenoh-connect", ep(hub_port),
    )  # fmt: skip
    return sim, sim_port


def test_vlm_down_means_no_act_and_unhealthy(spawn, hub):
    session, hub_port = hub
    health = watch_health(session, ROBOT)
    decisions = Seen()
    subscribe(session, keys.DECISION.key(ROBOT), decision_pb2.Decision, decisions.add)
    sim, sim_port = _rendering_sim_and_camera(spawn, hub_port)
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


def test_a_slow_server_means_the_newest_window_and_counted_skips(spawn, hub):
    """1 s per answer at rate 2 put the decision for t=40 out at t=55 once; now each decision
    is for the newest window, the skipped ticks are counted, and no window lacks frames."""
    session, hub_port = hub
    decisions = Seen()
    subscribe(session, keys.DECISION.key(ROBOT), decision_pb2.Decision, decisions.add)
    answer = Reply.json({"observation": "o", "reasoning": "r", "task_index": -1})
    with OpenAIStub(model="m", default=Reply.slow(0.5, answer)) as stub:  # 2 simulated s
        _, sim_port = _rendering_sim_and_camera(spawn, hub_port)
        pred = spawn(
            "predictor", "serve", "predictor", "--backend", "vlm", "--vlm-url", stub.url, "--vlm-model", "m",
            "--vlm-deadline", "3", "--robot", ROBOT, "--zenoh-connect", ep(sim_port), "--zenoh-connect", ep(hub_port),
        )  # fmt: skip
        assert decisions.wait(lambda xs: len(xs) >= 12, 90), pred.output()
        assert pred.terminate() == 0
        assert stub.problems == []
    late = [d for d in decisions.items if d.time.t_s >= 10]  # the feed is up by then
    assert len(late) >= 6
    assert all(not d.error for d in late), [d.error for d in late]
    lag = [d.decided_at_s - d.time.t_s for d in late]
    assert max(lag) < 1.0 + 2.0 + 1.5, lag  # one tick + one answer (+ transport), never growing
    assert sum(d.dropped_ticks for d in late) >= len(late) - 2
    assert "stale tick(s) to decide" in pred.output()

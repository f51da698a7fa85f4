"""Lockstep on a real bus: the same live day twice whatever the speed; no hang on a crash.

The day runs the real services (robot_sim, camera, predictor with the embedded backend,
executor on robot_sim's world, memory over gRPC) as threads of this process, each with its
own Zenoh session on loopback, so the sentence model loads once for both runs; the crash
test kills a real ``pam serve camera`` process. Waits on events, never on fixed sleeps.
"""

import threading
import time
from pathlib import Path

import pytest

from pam.bus import keys
from pam.bus.session import ZenohConfig, subscribe
from pam.demo.stack import LOCKSTEP_PARTICIPANTS, DecisionLog
from pam.memory import load
from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey
from pam.opengl import choose_platform
from pam.v1 import common_pb2, decision_pb2
from tests.services.conftest import Seen, ep, free_port

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "memories" / "fsm_day5.yaml"
STEPS = 200  # 20 s of Scenario A with day 5's memory: a task dispatched at 7 s, the object taken
pytestmark = pytest.mark.slow


def _live_day(session, port: int, out: Path, robot: str, tick_delay: float, arm: str):
    """One lockstep day as fast as it goes, with robot_sim's ``arm`` ('scripted', or
    'physical': the FR3 in MuJoCo, commanded by the executor over the bus, as in
    ``make demo``): the decisions (time, task, dispatched, veto, skipped ticks) and the
    day's truth files."""
    choose_platform()  # robot_sim renders in this process: EGL before MuJoCo is imported
    from pam_camera_service.config import CameraConfig
    from pam_camera_service.service import CameraService
    from pam_executor_service.config import ExecutorServiceConfig
    from pam_executor_service.server import ExecutorServer
    from pam_memory_service.config import MemoryServiceConfig
    from pam_memory_service.server import MemoryServer
    from pam_predictor_service.config import PredictorServiceConfig
    from pam_predictor_service.service import PredictorService
    from pam_robot_sim_service.config import RobotSimConfig
    from pam_robot_sim_service.service import RobotSimService

    zenoh = ZenohConfig(connect=(ep(port),))
    out.mkdir()
    memory = MemoryServer(MemoryServiceConfig(db=out / "memory.db", addr="127.0.0.1:0")).start()
    store = RemoteMemoryStore(memory.address)
    store.create(MemoryKey("demo", "fsm"), load(EXAMPLE), author="import", reason="day 5's")
    bus = {"arm": "bus", "max_task_time": 60.0} if arm == "physical" else {}
    executor = ExecutorServer(ExecutorServiceConfig(addr="127.0.0.1:0", world="robot_sim",
                                                    robot=robot, zenoh=zenoh, **bus)).start()  # fmt: skip
    stop = threading.Event()
    camera = CameraService(CameraConfig(robot=robot, zenoh=zenoh), stop)
    predictor = PredictorService(
        PredictorServiceConfig(robot=robot, memory_addr=memory.address, executor_addr=executor.address,
                               tick_delay_s=tick_delay, zenoh=zenoh), stop)  # fmt: skip
    threads = [threading.Thread(target=s.run, daemon=True) for s in (camera, predictor)]
    log = DecisionLog()
    sub = subscribe(session, keys.DECISION.key(robot), decision_pb2.Decision, log.add)
    try:
        for t in threads:
            t.start()
        deadline = time.monotonic() + 60
        while predictor.memory_version != "demo/fsm@1" and time.monotonic() < deadline:
            time.sleep(0.05)
        sim = RobotSimService(RobotSimConfig(rate=0.0, render=(64, 48), render_fps=1.0, out=out, max_steps=STEPS,
                                             lockstep=True, lockstep_expect=LOCKSTEP_PARTICIPANTS,
                                             robot=robot, zenoh=zenoh, arm=arm))  # fmt: skip
        assert sim.run() == 0  # returns once every tick was acked
    finally:
        stop.set()
        for t in threads:
            t.join(10)
        sub.undeclare()
        executor.stop(0)
        store.close()
        memory.stop(0)
    decisions = [(t, d.task_index, d.dispatched, d.veto, d.dropped_ticks)
                 for t, d in sorted(log.day(1).items())]  # fmt: skip
    day = out / "day_01"
    truth = {str(p.relative_to(day)): p.read_bytes() for p in (day / "truth").rglob("*") if p.is_file()}  # fmt: skip
    return decisions, truth


@pytest.mark.parametrize("arm", ["scripted", "physical"])
def test_the_same_day_twice_in_lockstep_even_with_a_slow_predictor(hub, tmp_path, arm):
    session, port = hub
    fast, fast_truth = _live_day(session, port, tmp_path / "fast", f"ls1{arm}", 0.0, arm)
    slow, slow_truth = _live_day(session, port, tmp_path / "slow", f"ls2{arm}", 0.1, arm)
    assert [t for t, *_ in fast] == list(range(STEPS // 10 + 1))  # every second, t = 0 .. 20
    assert any(dispatched for _, _, dispatched, *_ in fast), fast  # a task was carried out
    assert all(dropped == 0 for *_, dropped in slow)  # slow, yet no tick skipped
    assert slow == fast
    assert slow_truth == fast_truth
    # The executor's task ran: the arm took the object (the physical arm's carry ends later).
    assert b'"kind":"robot_pick"' in fast_truth["truth/events.jsonl"]


def test_a_participant_killed_mid_day_does_not_hang_robot_sim(spawn, hub):
    session, port = hub

    def zargs() -> list[str]:
        return ["--zenoh-connect", ep(port), "--zenoh-listen", ep(free_port()), "--robot", "ls"]

    acks = Seen()
    subscribe(session, keys.lockstep_key("ls", "camera"), common_pb2.LockstepAck, acks.add)
    camera = spawn("camera", "serve", "camera", "--source", "zenoh", *zargs())
    sim = spawn("robot_sim", "serve", "robot_sim", "--rate", "max", "--max-steps", "300",
                "--lockstep", "--lockstep-expect", "camera", *zargs())  # fmt: skip
    assert acks.wait(lambda items: len(items) >= 20, 60), sim.output() + camera.output()
    camera.kill()  # SIGKILL: its token goes only when the Zenoh lease ends
    assert sim.proc.wait(60) == 0, sim.output()
    out = sim.output()
    assert "lockstep: camera left (at day 1 tick" in out, out
    assert "robot_sim day 1 ended" in out and "(300 ticks)" in out, out
    assert len(acks.items) < 300

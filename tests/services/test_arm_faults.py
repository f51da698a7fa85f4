"""Faults of the live arm with real processes: robot_sim (``--arm physical``), the executor
service (``--world robot_sim --arm bus``) and the test's own peer, on loopback Zenoh.

* The executor killed (SIGKILL) mid-carry: the watchdog holds the arm with the object in
  the gripper; the dispatcher's stream ends with no verdict and its calls fail
  (``ConnectionError``); a restarted executor, given the task again, carries the held
  object on to its destination (the skill resumes from the grasp), as the day's truth logs.
* The executor stalled (SIGSTOP) mid-carry: the watchdog holds within 0.2-0.35 s of
  simulated time; on SIGCONT the executor reads the watchdog's fault and fails the task
  with it (as libfranka ends a control loop on a communication violation); the next
  dispatch of the task resumes from the grasp.
* robot_sim killed and started again with the same day and seed: the running task fails
  (no RobotState), the executor follows the new process's streams and the next task
  succeeds; a memory version written before on the memory service (SQLite) is still there.

(The e-stop from another publisher mid-carry is ``test_robot_sim_arm.py``'s.)
"""

from __future__ import annotations

import json
import re
import signal
from pathlib import Path

import grpc
import numpy as np
import pytest
from pam_memory_service.process import ServiceProcess

from pam.bus import keys
from pam.bus.session import publish, subscribe
from pam.executor.client import RemoteExecutor
from pam.executor.status import Phase, Refusal, TaskStatus
from pam.memory.catalog import builtin_catalog
from pam.memory.client import RemoteMemoryStore
from pam.memory.model import ListMemory, Rule
from pam.memory.store import MemoryKey
from pam.v1 import perception_pb2, robot_pb2
from tests.services.conftest import Seen, ep, free_port
from tests.services.test_robot_sim_arm import ROBOT, T4, Arm, _sim

pytestmark = pytest.mark.slow
CARRY = 0.55  # the executor's progress in the skill's carry phase
# Refusals that pass by themselves: the world not read yet, the person still holding the milk.
TRANSIENT = (Refusal.UNKNOWN_OBJECT, Refusal.PERSON_HOLDS)


class Bus(Arm):
    """The arm's bus as the test sees it, plus the commands and the scene state."""

    def __init__(self, session) -> None:
        super().__init__(session)
        self.commands, self.scenes = Seen(), Seen()
        subscribe(session, keys.ARM_COMMAND.key(ROBOT), robot_pb2.ArmCommand, self.commands.add)
        subscribe(session, keys.SCENE_STATE.key(ROBOT), perception_pb2.SceneState, self.scenes.add)

    def place_of(self, name: str) -> str:
        scene = self.scenes.items[-1]
        place = next(o.place for o in scene.objects if o.name == name)
        return perception_pb2.ObjectPlace.Name(place).removeprefix("OBJECT_PLACE_").lower()

    def after(self, dt: float, timeout: float = 60.0) -> robot_pb2.RobotState:
        t = self.latest().time.t_s
        return self.wait(lambda s: s.time.t_s >= t + dt, timeout)


def _executor(spawn, hub_port: int, port: int):
    return spawn(
        "executor", "serve", "executor", "--world", "robot_sim", "--arm", "bus", "--robot", ROBOT,
        "--addr", f"127.0.0.1:{port}", "--max-task-time", "60", "--zenoh-connect", ep(hub_port),
    )  # fmt: skip


def _client(port: int, proc) -> RemoteExecutor:
    ex = RemoteExecutor(f"127.0.0.1:{port}", builtin_catalog("scenario_a"))
    try:
        grpc.channel_ready_future(ex._channel).result(timeout=90)
    except grpc.FutureTimeoutError:
        raise AssertionError(f"the executor did not come up: {proc.output()}") from None
    return ex


def _dispatch(ex: RemoteExecutor, bus: Bus, action: str, index: int, until: float) -> TaskStatus:
    """Dispatch at the first moment it is feasible (before ``until`` s of the day)."""
    status = ex.dispatch(action, task_index=index)
    while status.refusal in TRANSIENT and bus.latest().time.t_s < until:
        bus.after(0.5)
        status = ex.dispatch(action, task_index=index)
    assert status.phase is Phase.ACCEPTED, status
    return status


def _start(spawn, hub_port: int, out: Path | None = None, rate: str = "8"):
    """robot_sim (day 1, seed 0) and the executor service, with the test's client and its
    status stream: (robot_sim, executor, its port, client, stream)."""
    sim = _sim(spawn, hub_port, rate=rate, steps=1800, out=out)
    port = free_port()
    exe = _executor(spawn, hub_port, port)
    ex = _client(port, exe)
    return sim, exe, port, ex, ex.watch()


def _mid_carry(ex: RemoteExecutor, stream, bus: Bus) -> TaskStatus:
    """T4 (the milk to the shelf, appropriate from 65.3 s of day 1, seed 0) dispatched
    once feasible; returned once the executor reports its carry."""
    bus.wait(lambda s: s.time.t_s >= 65.0, timeout=120.0)
    task = _dispatch(ex, bus, T4, 3, until=90.0)
    for s in stream:
        if s.task_id == task.task_id and (s.progress >= CARRY or s.phase.terminal):
            assert not s.phase.terminal, s
            return task
    raise AssertionError("the status stream ended before the carry")


def _final(stream, task_id: str) -> TaskStatus:
    return next(s for s in stream if s.task_id == task_id and s.phase.terminal)


def _holds(bus: Bus, name: str, tripped: robot_pb2.RobotState) -> None:
    """The watchdog's hold: for a second of simulated time the TCP stays put, the joints
    still, the fingers closed on ``name``, which stays in the gripper (nothing dropped)."""
    a = bus.wait(lambda s: s.time.t_s >= tripped.time.t_s + 0.3)
    b = bus.wait(lambda s: s.time.t_s >= a.time.t_s + 1.0)
    moved = np.linalg.norm(
        [b.ee_pose.position.x - a.ee_pose.position.x, b.ee_pose.position.y - a.ee_pose.position.y,
         b.ee_pose.position.z - a.ee_pose.position.z]
    )  # fmt: skip
    assert moved < 3e-3, moved
    assert np.abs(np.array(b.dq)).max() < 0.05, b.dq
    assert b.gripper_width > 0.01 and "watchdog" in b.fault, b
    assert bus.place_of(name) == "gripper"


def _trip_gap(bus: Bus) -> tuple[robot_pb2.RobotState, float]:
    """The watchdog's fault and its delay (s of simulated time) after the state the last
    command answered."""
    tripped = bus.wait(lambda s: "watchdog" in s.fault, timeout=60.0)
    answered = max(c.time.t_s for c in bus.commands.items if c.HasField("ee_target"))
    return tripped, tripped.time.t_s - answered


def _robot_records(out: Path) -> list[dict]:
    lines = (out / "day_01" / "truth" / "actions.jsonl").read_text().splitlines()
    return [a for a in map(json.loads, lines) if a["actor"] == "robot"]


def test_executor_killed_mid_carry_the_arm_holds_and_a_restart_finishes(
    spawn, hub, tmp_path: Path
) -> None:
    session, hub_port = hub
    bus = Bus(session)
    out = tmp_path / "days"
    sim, exe, port, ex, stream = _start(spawn, hub_port, out)
    task = _mid_carry(ex, stream, bus)
    assert exe.kill() == -signal.SIGKILL
    tripped, gap = _trip_gap(bus)
    assert 0.2 <= gap + 1e-6 <= 0.35, gap
    _holds(bus, "milk", tripped)
    # What the dispatcher sees: the status stream ends with the task still running (no
    # verdict ever comes), and calls fail as the service being unavailable.
    rest = list(stream)
    assert all(not s.phase.terminal for s in rest if s.task_id == task.task_id), rest
    with pytest.raises(ConnectionError):
        ex.dispatch(T4, task_index=3)
    ex.close()
    killed_at = bus.latest().time.t_s

    exe = _executor(spawn, hub_port, port)
    with _client(port, exe) as ex:
        with pytest.raises(KeyError):  # the new process knows nothing of the old task
            ex.cancel(task.task_id)
        again = _dispatch(ex, bus, T4, 3, until=killed_at + 60.0)
        stream = ex.watch()
        final = _final(stream, again.task_id)
    # The restarted executor drives the arm again and the task ends with a verdict. After a
    # hold this long (the executor's restart: 10-20 s of wall time, over a minute of the
    # day) the carton used to turn in the fingers, and the place missed 3 runs in 10
    # (`placed outside the region`, `grasp slipped`); since the desk's harder friction
    # (`pam.sim.arm_scene.IMPRATIO`) it succeeded in 10 of 10 here. A miss is the grasp's
    # physics, not the recovery, which the stall test checks to success after a short hold.
    assert final.phase in (Phase.SUCCEEDED, Phase.FAILED), final
    moved = [c for c in bus.commands.items if c.time.t_s > killed_at]
    assert len(moved) > 20, "the restarted executor never commanded the arm"
    assert sim.proc.wait(300) == 0, sim.output()[-2000:]
    if final.phase is Phase.FAILED:
        assert final.reason.startswith(("placed outside", "grasp slipped")), final
        return
    assert bus.place_of("milk") == "storage"
    # The day's truth: one pick-and-place of the milk, picked before the kill, placed after
    # the restart.
    records = _robot_records(out)
    assert len(records) == 1, json.dumps(records)
    record = records[0]
    assert record["objects"] == ["milk"] and record["destination"] == "storage"
    assert record["result"] == "done"
    assert record["t_start"] < tripped.time.t_s < killed_at < record["t_end"]


def test_a_stalled_command_stream_trips_the_watchdog_and_fails_the_task(spawn, hub) -> None:
    session, hub_port = hub
    bus = Bus(session)
    sim, exe, _, ex, stream = _start(spawn, hub_port)
    with ex:
        task = _mid_carry(ex, stream, bus)
        exe.proc.send_signal(signal.SIGSTOP)
        try:
            tripped, gap = _trip_gap(bus)
            assert 0.2 <= gap + 1e-6 <= 0.35, gap
            # A command that answers a state from before the hold (a stalled sender's
            # backlog, here one opening the fingers 5 cm away) is late: dropped.
            last = bus.commands.items[-1]
            late = robot_pb2.ArmCommand(
                seq=last.seq + 1, time=last.time, ee_target=last.ee_target, gripper_width=0.08
            )
            late.ee_target.position.z += 0.05
            publish(session, keys.ARM_COMMAND.key(ROBOT), late)
            _holds(bus, "milk", tripped)
        finally:
            exe.proc.send_signal(signal.SIGCONT)
        final = _final(stream, task.task_id)
        assert final.phase is Phase.FAILED, final
        assert final.reason.startswith("watchdog: no ArmCommand for"), final
        # Nothing moved meanwhile: the executor sent no target after the stall.
        assert all(c.time.t_s <= tripped.time.t_s for c in bus.commands.items), bus.commands
        # The task again: the skill resumes from the grasp and places the milk.
        again = _dispatch(ex, bus, T4, 3, until=bus.latest().time.t_s + 30.0)
        final = _final(stream, again.task_id)
        assert final.phase is Phase.SUCCEEDED, (final, exe.output()[-2000:])
    assert bus.place_of("milk") == "storage"
    assert exe.terminate() == 0 and sim.terminate() == 0
    # The day's line counts the stall's reply that never came (the period went on).
    late = re.search(r"arm: .*?(\d+) late replies", sim.output())
    assert late and int(late[1]) >= 1, sim.output()[-2000:]


def test_robot_sim_restarted_mid_day_the_stack_recovers_and_keeps_memory(
    spawn, hub, tmp_path: Path
) -> None:
    session, hub_port = hub
    bus = Bus(session)
    key = MemoryKey("ann", "list")
    rule = Rule("Person sits down", "Pick up the milk and place it next to the person.")
    with ServiceProcess(tmp_path / "memory.db") as mem, RemoteMemoryStore(mem.address) as store:
        store.create(key, ListMemory(rules=(rule,)), author="reflector")
        sim, exe, _, ex, stream = _start(spawn, hub_port)
        with ex:
            task = _mid_carry(ex, stream, bus)
            assert sim.kill() == -signal.SIGKILL
            final = _final(stream, task.task_id)
            assert final.phase is Phase.FAILED and final.reason == "no RobotState for 5 s", final

            # The same day again (seed 0): the milk is back where the day has it.
            n = len(bus.states.items)
            sim = _sim(spawn, hub_port, rate="8", steps=1800)
            bus.states.wait(lambda items: len(items) > n, 90.0)
            assert bus.latest().time.t_s < 30.0  # a new day's clock
            bus.wait(lambda s: s.time.t_s >= 65.0, timeout=120.0)
            again = _dispatch(ex, bus, T4, 3, until=90.0)
            final = _final(stream, again.task_id)
            assert final.phase is Phase.SUCCEEDED, (final, exe.output()[-2000:])
        assert bus.place_of("milk") == "storage"
        assert [v.version for v in store.history(key)] == [1]
        assert store.get(key).memory == ListMemory(rules=(rule,))
        assert exe.terminate() == 0 and sim.terminate() == 0

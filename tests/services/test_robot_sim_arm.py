"""robot_sim's physical FR3 over the bus (``--arm physical``), with real processes.

A robot_sim process on a loopback Zenoh peer; the test's own peer publishes ArmCommand and
EStop and reads RobotState: the state streams at 20 Hz of simulated time, a stream that
stops trips the watchdog (the arm holds, the fault says so), bad commands are refused with
the reason and move nothing, and the e-stop brakes the arm. Then the executor in this
process (``BusDeskWorld`` + ``BusArmRuntime``, the service's ``--arm bus``) carries out a
Scenario A task at a moment it is feasible, judged by the day's truth folder, and an
e-stop mid-carry fails the next task with the reason. Waits on messages, never on sleeps.
"""

from __future__ import annotations

import json
import math
import threading
from pathlib import Path

import numpy as np
import pytest

from pam.bus import keys
from pam.bus.session import publish, subscribe
from pam.executor.bus_arm import BusArmRuntime, BusDeskWorld
from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.status import Phase, Refusal
from pam.memory.catalog import builtin_catalog
from pam.robot import description as desc
from pam.sim.routine import load_routine
from pam.v1 import common_pb2, robot_pb2
from tests.services.conftest import Seen, ep, free_port

pytestmark = pytest.mark.slow
ROBOT = "arm1"
T4 = "Pick up the milk and place it in the designated storage area."
T2 = "Pick up the milk and place it next to the person."


def _sim(spawn, hub_port: int, *, rate: str, steps: int, out: Path | None = None):
    args = [
        "serve", "robot_sim", "--routine", "scenario_a", "--day", "1", "--seed", "0",
        "--rate", rate, "--max-steps", str(steps), "--perception", "perfect",
        "--arm", "physical", "--robot", ROBOT,
        "--zenoh-listen", ep(free_port()), "--zenoh-connect", ep(hub_port),
    ]  # fmt: skip
    if out is not None:
        args += ["--out", str(out)]
    return spawn("robot_sim", *args)


class Arm:
    """The test's side of the arm's bus: RobotState received, commands and e-stops sent."""

    def __init__(self, session) -> None:
        self.session = session
        self.states = Seen()
        subscribe(session, keys.ARM_STATE.key(ROBOT), robot_pb2.RobotState, self.states.add)
        self.seq = 0

    def latest(self) -> robot_pb2.RobotState:
        return self.states.items[-1]

    def wait(self, pred, timeout: float = 30.0) -> robot_pb2.RobotState:
        start = len(self.states.items)
        ok = self.states.wait(lambda items: any(pred(s) for s in items[start:]), timeout)
        assert ok, f"no RobotState matched; last: {self.latest()}"
        return next(s for s in self.states.items[start:] if pred(s))

    def command(self, *, seq: int | None = None, **target) -> None:
        """Publish a command: the next ``seq``, or the one given (kept out of the count)."""
        if seq is None:
            self.seq = seq = self.seq + 1
        msg = robot_pb2.ArmCommand(seq=seq, gripper_width=0.08, **target)
        publish(self.session, keys.ARM_COMMAND.key(ROBOT), msg)

    def hold_here(self) -> None:
        self.command(ee_target=self.latest().ee_pose)

    def recover(self) -> None:
        msg = robot_pb2.ErrorRecovery(reason="the test")
        publish(self.session, keys.ARM_RECOVER.key(ROBOT), msg)

    def estop(self, engaged: bool, reason: str = "") -> None:
        publish(
            self.session, keys.ARM_ESTOP.key(ROBOT), robot_pb2.EStop(engaged=engaged, reason=reason)
        )


def _pose(x: float, y: float, z: float) -> common_pb2.Pose:
    return common_pb2.Pose(
        position=common_pb2.Vec3(x=x, y=y, z=z), orientation=common_pb2.Quat(w=0.0, x=1.0)
    )


class _Idle:
    """A policy that is only started (the runtime resets it)."""

    def reset(self) -> None:
        pass


def _latch_joint7_reflex(arm: Arm) -> robot_pb2.RobotState:
    """Stream a joint target 2 mrad inside joint 7's upper limit until the position reflex
    latches on the way there; the state that shows it."""
    goal = np.array(arm.latest().q)
    goal[6] = desc.Q_UPPER[6] - 0.002
    for _ in range(200):
        seen = len(arm.states.items)
        arm.command(joints=robot_pb2.JointTarget(q=list(goal)))
        arm.states.wait(lambda items, n=seen: len(items) > n, 5.0)
        if arm.latest().fault.startswith("reflex: joint 7 position"):
            return arm.latest()
    raise AssertionError(f"no reflex latched: {arm.latest()}")


def test_state_watchdog_refusals_and_estop_over_the_bus(spawn, hub) -> None:
    session, hub_port = hub
    arm = Arm(session)
    sim = _sim(spawn, hub_port, rate="2", steps=3000)
    try:
        first = arm.wait(lambda s: len(s.q) == 7, timeout=60.0)
        later = arm.wait(lambda s: s.time.t_s > first.time.t_s + 0.5)
        assert len(later.dq) == 7 and len(later.tau) == 7 and later.ee_pose.position.z > 0.8
        times = [s.time.t_s for s in arm.states.items[-8:]]
        assert np.allclose(np.diff(times), 0.05, atol=1e-6)  # 20 Hz of simulated time
        q0 = np.array(later.q)

        # A stream of holds, one per state, then silence: the watchdog holds the arm.
        for _ in range(6):
            seen = len(arm.states.items)
            answered = arm.latest().time.t_s
            arm.hold_here()
            arm.states.wait(lambda items, n=seen: len(items) > n, 5.0)
        tripped = arm.wait(lambda s: "watchdog" in s.fault)
        gap = tripped.time.t_s - answered  # from the state the last command answered
        assert 0.2 <= gap + 1e-6 <= 0.35, gap
        assert "holding" in tripped.fault

        # Bad commands: refused with the reason, the arm stays where it is.
        arm.hold_here()
        arm.wait(lambda s: s.fault == "")  # the new stream cleared the watchdog's note
        bad = [
            (dict(ee_target=_pose(math.nan, 0.0, 1.0)), "not finite"),
            (dict(ee_target=_pose(5.0, 0.0, 1.0)), "outside the workspace"),
            (dict(joints=robot_pb2.JointTarget(q=[0.0] * 6)), "needs 7 joints"),
        ]
        for target, why in bad:
            arm.command(**target)
            assert why in arm.wait(lambda s, w=why: w in s.fault).fault
            arm.hold_here()
            arm.wait(lambda s: s.fault == "")
        arm.command(seq=arm.seq - 3, ee_target=arm.latest().ee_pose)
        assert "stale ArmCommand" in arm.wait(lambda s: "stale" in s.fault).fault
        arm.hold_here()
        arm.wait(lambda s: s.fault == "")
        assert np.abs(np.array(arm.latest().q) - q0).max() < 2e-3

        # A reflex latched: commands are refused until an ErrorRecovery clears it, which
        # the executor's runtime sends before its next task.
        latched = _latch_joint7_reflex(arm)
        arm.hold_here()
        assert arm.wait(lambda s: s.time.t_s > latched.time.t_s + 0.2).fault == latched.fault
        world = BusDeskWorld(session, ROBOT, load_routine("scenario_a"))
        runtime = BusArmRuntime(session, ROBOT, world)
        try:
            assert runtime.wait(10.0)
            runtime.start(_Idle())
            assert runtime.fault == ""  # cleared before it returns
        finally:
            runtime.close()
            world.close()
        arm.wait(lambda s: s.fault == "")
        arm.hold_here()
        assert arm.wait(lambda s: s.time.t_s > latched.time.t_s + 0.5).fault == ""

        # The e-stop from this (any) publisher, and its release; an ErrorRecovery does not
        # release it.
        arm.estop(True, "test stop")
        stopped = arm.wait(lambda s: s.estop)
        assert stopped.fault == "e-stop engaged: test stop"
        arm.recover()
        assert arm.wait(lambda s: s.time.t_s > stopped.time.t_s + 0.5).estop
        arm.estop(False)
        assert arm.wait(lambda s: not s.estop).fault == ""
    finally:
        assert sim.terminate() == 0, sim.output()


def test_executor_carries_a_task_on_the_bus_and_an_estop_fails_the_next(
    spawn, hub, tmp_path: Path
) -> None:
    session, hub_port = hub
    arm = Arm(session)
    out = tmp_path / "days"
    sim = _sim(spawn, hub_port, rate="8", steps=1500, out=out)
    world = BusDeskWorld(session, ROBOT, load_routine("scenario_a"))
    runtime = BusArmRuntime(session, ROBOT, world)
    ex = Executor(
        builtin_catalog("scenario_a"),
        world,
        runtime,
        world.skill_factory,
        ExecutorConfig(max_task_time=60.0, success_on_release=True),
    )
    stream = ex.watch()
    try:
        assert runtime.wait(60.0) and world.wait(10.0), sim.output()
        # T4 (the milk to the shelf) is appropriate from 65.3 s of day 1 (seed 0), once the
        # person has let go of the milk: dispatch it at the first moment it is feasible.
        arm.wait(lambda s: s.time.t_s >= 65.0, timeout=120.0)
        status = ex.dispatch(T4, task_index=3)
        while status.refusal is Refusal.PERSON_HOLDS and runtime.time < 90.0:
            t = runtime.time
            arm.wait(lambda s, t=t: s.time.t_s >= t + 0.5)
            status = ex.dispatch(T4, task_index=3)
        assert status.phase is Phase.ACCEPTED, status
        final = ex.wait(status.task_id, timeout=240.0)
        assert final.phase is Phase.SUCCEEDED, (final, sim.output()[-2000:])
        assert world.place_of("milk") == "storage"

        # The next task, stopped mid-carry by an e-stop from another publisher.
        status = ex.dispatch(T2, task_index=1)
        assert status.phase is Phase.ACCEPTED, status
        carrying = threading.Event()
        for s in stream:
            if s.task_id == status.task_id and (s.progress or 0) >= 0.55:
                carrying.set()
            if s.task_id == status.task_id and (carrying.is_set() or s.phase.terminal):
                break
        assert carrying.is_set(), s
        arm.estop(True, "stop from the test")
        engaged = arm.wait(lambda s: s.estop)
        still = arm.wait(lambda s: s.estop and np.abs(np.array(s.dq)).max() < 0.05)
        assert still.time.t_s - engaged.time.t_s <= 0.3
        final = ex.wait(status.task_id, timeout=30.0)
        assert final.phase is Phase.FAILED and "e-stop engaged" in final.reason, final
        arm.estop(False)
        # The milk is still in the gripper: no task may open it over the desk.
        refused = ex.dispatch("Pick up the used wet wipe and place it in the trash can.")
        assert refused.phase is Phase.REFUSED, refused
        assert refused.reason == "busy: the gripper still holds the milk", refused
        assert sim.proc.wait(240) == 0, sim.output()[-2000:]
    finally:
        ex.close()
        runtime.close()
        world.close()
        sim.terminate()
    # The day's truth: the robot's pick-and-place of the milk to the shelf, as logged.
    day = out / "day_01" / "truth"
    actions = [json.loads(line) for line in (day / "actions.jsonl").read_text().splitlines()]
    robot = [a for a in actions if a["actor"] == "robot"]
    assert robot[0]["objects"] == ["milk"] and robot[0]["destination"] == "storage"
    assert robot[0]["result"] == "done"

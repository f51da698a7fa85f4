"""In lockstep the executor's bus arm answers every RobotState exactly once, and robot_sim
applies a recovery at the same simulated instant on any run.

The test plays robot_sim on a real Zenoh session: it publishes RobotState messages one at a
time, as robot_sim does in lockstep (the next only once the last is answered), and records
what the executor's ``BusArmRuntime``, on a session of its own connected over loopback TCP as
a separate process's would be, sends back, in arrival order. Idle, each state gets an
ArmCommand without a target; engaged, the policy's tick answers; a hold takes the next
state, not one already answered, and answers it only at the next start (the executor has
recorded the task's end by then); after a reflex the ErrorRecovery goes out alone and the
state published again once it is applied is the one answered; released, the answers are
idle again. Every answer is stamped
with the time of the state it answers. Waits on messages and routes, never on fixed sleeps.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from pam.bus import keys
from pam.bus.lockstep import Participant
from pam.bus.session import ZenohConfig, open_session, publish, subscribe
from pam.executor.bus_arm import BusArmRuntime, BusDeskWorld
from pam.robot import description as desc
from pam.robot.policy import Action
from pam.robot.pose import Pose
from pam.sim.routine import load_routine
from pam.v1 import common_pb2, robot_pb2
from tests.services.conftest import Seen, ep, free_port

pytestmark = pytest.mark.slow
ROBOT = "lsarm"
REFLEX = "reflex: joint 7 position 3.0100 rad at its upper limit 3.0159 rad"


class _Still:
    """A policy that holds the TCP where the state says it is."""

    outcome = None

    def reset(self) -> None:
        pass

    def act(self, obs) -> Action:
        return Action(Pose(np.array([0.4, 0.0, 0.9]), np.array([1.0, 0.0, 0.0, 0.0])), 0.08)


def _state(t: float, fault: str = "") -> robot_pb2.RobotState:
    pose = common_pb2.Pose(
        position=common_pb2.Vec3(x=0.4, y=0.0, z=0.9), orientation=common_pb2.Quat(w=1.0)
    )
    return robot_pb2.RobotState(
        time=common_pb2.SimTime(day=1, t_s=t), q=[0.0] * 7, dq=[0.0] * 7, tau=[0.0] * 7,
        ee_pose=pose, gripper_width=0.08, fault=fault,
    )  # fmt: skip


def test_every_state_is_answered_once_idle_engaged_held_recovered(hub) -> None:
    session, port = hub
    sent = Seen()  # ('command', ArmCommand) and ('recover', ErrorRecovery), in arrival order
    subscribe(session, keys.ARM_COMMAND.key(ROBOT), robot_pb2.ArmCommand,
              lambda m: sent.add(("command", m)))  # fmt: skip
    subscribe(session, keys.ARM_RECOVER.key(ROBOT), robot_pb2.ErrorRecovery,
              lambda m: sent.add(("recover", m)))  # fmt: skip
    executor = open_session(ZenohConfig(connect=(ep(port),)))
    exe = executor.__enter__()
    world = BusDeskWorld(exe, ROBOT, load_routine("scenario_a"))
    runtime = BusArmRuntime(exe, ROBOT, world, lockstep=lambda: True)
    policy = _Still()
    # Both ways routed before the first state (one published earlier is lost, never answered).
    probe = session.declare_publisher(keys.ARM_STATE.key(ROBOT))
    deadline = time.monotonic() + 10.0
    while not (probe.matching_status.matching and runtime._pub.matching_status.matching):
        assert time.monotonic() < deadline, "the executor's session never matched the test's"
        time.sleep(0.01)
    probe.undeclare()

    def answers(t: float) -> list[robot_pb2.ArmCommand]:
        return [m for k, m in sent.items if k == "command" and abs(m.time.t_s - t) < 1e-9]

    def step(t: float, fault: str = "", n: int = 1) -> list[robot_pb2.ArmCommand]:
        """Publish the state at ``t``; wait for ``n`` answers stamped with it."""
        publish(session, keys.ARM_STATE.key(ROBOT), _state(t, fault))
        assert sent.wait(lambda _: len(answers(t)) >= n, 10.0), sent.items
        return answers(t)

    def in_thread(fn) -> threading.Thread:
        th = threading.Thread(target=fn, daemon=True)
        th.start()
        return th

    try:
        # Idle: an ArmCommand without a target for each state.
        for t in (0.05, 0.10):
            (idle,) = step(t)
            assert idle.WhichOneof("target") is None
        # Engaged: the task's tick answers; the idle thread no longer does.
        runtime.start(policy)
        assert runtime.engaged
        th = in_thread(lambda: runtime.tick(policy, ""))
        (cmd,) = step(0.15)
        th.join(5)
        assert cmd.WhichOneof("target") == "ee_target"
        # A hold takes the next state (0.15 is answered already) and ends the episode
        # there: its answer (target, then the end) waits for the release (or the next
        # start), so robot_sim stays at 0.20 until the executor has recorded the task's end.
        th = in_thread(runtime.hold)
        publish(session, keys.ARM_STATE.key(ROBOT), _state(0.20))
        th.join(5)
        assert not th.is_alive()
        assert not sent.wait(lambda _: answers(0.20), 0.3), "answered before the end was recorded"
        runtime.release()
        assert sent.wait(lambda _: len(answers(0.20)) == 2, 10.0), sent.items
        assert [m.WhichOneof("target") for m in answers(0.20)] == ["ee_target", None]
        # A new task: its ticks answer 0.25 and 0.30.
        runtime.start(policy)
        for t in (0.25, 0.30):
            th = in_thread(lambda: runtime.tick(policy, ""))
            (cmd,) = step(t)
            th.join(5)
            assert cmd.WhichOneof("target") == "ee_target"
        # A reflex: the tick ends the episode and leaves the state unanswered; the next
        # start sends the ErrorRecovery alone and is not ready for a lockstep tick until
        # robot_sim publishes the state again, cleared, at the same time; the new episode's
        # first tick answers that one.
        outcome: list = []
        th = in_thread(lambda: outcome.append(runtime.tick(policy, "")))
        publish(session, keys.ARM_STATE.key(ROBOT), _state(0.35, REFLEX))
        th.join(5)
        assert outcome and not outcome[0].success and outcome[0].reason == REFLEX
        th = in_thread(lambda: runtime.start(policy))
        assert sent.wait(lambda items: any(k == "recover" for k, _ in items), 10.0)
        assert not runtime.ready and answers(0.35) == []
        publish(session, keys.ARM_STATE.key(ROBOT), _state(0.35))  # the reflex cleared
        th.join(5)
        assert not th.is_alive() and runtime.ready
        runtime.tick(policy, "")
        assert sent.wait(lambda _: len(answers(0.35)) == 1, 10.0), sent.items
        assert answers(0.35)[0].WhichOneof("target") == "ee_target"
        # Released: idle answers again.
        runtime.release()
        (idle,) = step(0.40)
        assert idle.WhichOneof("target") is None
        # Exactly one answer per state, the hold's two messages aside.
        stamps = [round(m.time.t_s, 3) for k, m in sent.items if k == "command"]
        assert stamps == [0.05, 0.10, 0.15, 0.20, 0.20, 0.25, 0.30, 0.35, 0.40]
        seqs = [m.seq for k, m in sent.items if k == "command"]
        assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    finally:
        runtime.close()
        world.close()
        executor.__exit__(None, None, None)


def test_robot_sim_in_lockstep_applies_a_recovery_then_publishes_the_same_instant_cleared(
    spawn, hub
) -> None:
    """robot_sim (``--arm physical --lockstep``) with the test as its only participant and
    as the executor, answering every state: joint 7 is driven into its position reflex;
    the faulted state is not answered, an ErrorRecovery is sent instead, and robot_sim,
    still waiting for that state's answer, applies it and publishes the same instant again
    with the fault cleared; once that is answered, time goes on one period later."""
    session, port = hub
    robot = "lsrec"
    states = Seen()
    subscribe(session, keys.ARM_STATE.key(robot), robot_pb2.RobotState, states.add)
    sim = spawn("robot_sim", "serve", "robot_sim", "--routine", "scenario_a", "--day", "1",
                "--seed", "0", "--rate", "max", "--max-steps", "400", "--perception",
                "perfect", "--arm", "physical", "--robot", robot, "--lockstep",
                "--lockstep-expect", "tester", "--zenoh-listen", ep(free_port()),
                "--zenoh-connect", ep(port))  # fmt: skip
    tester = Participant(session, robot, "tester", ready=lambda tick: True)
    seq = 0

    def answer(state: robot_pb2.RobotState, **target) -> None:
        nonlocal seq
        seq += 1
        msg = robot_pb2.ArmCommand(seq=seq, time=state.time, gripper_width=0.08, **target)
        publish(session, keys.ARM_COMMAND.key(robot), msg)

    def next_state(after: int) -> robot_pb2.RobotState:
        assert states.wait(lambda items: len(items) > after, 30.0), sim.output()[-2000:]
        return states.items[-1]

    try:
        state = next_state(0)
        goal = list(state.q)
        goal[6] = desc.Q_UPPER[6] - 0.002
        for _ in range(400):  # a joint target 2 mrad inside the limit, answered every state
            if state.fault.startswith("reflex: joint 7 position"):
                break
            n = len(states.items)
            answer(state, joints=robot_pb2.JointTarget(q=goal))
            state = next_state(n)
        faulted = state
        assert faulted.fault.startswith("reflex: joint 7 position"), faulted.fault
        n = len(states.items)
        publish(session, keys.ARM_RECOVER.key(robot), robot_pb2.ErrorRecovery(reason="test"))
        cleared = next_state(n)
        assert cleared.time.t_s == faulted.time.t_s and cleared.fault == "", cleared
        n = len(states.items)
        answer(cleared, ee_target=cleared.ee_pose)
        after = next_state(n)
        # (Joint 7 is still 0.009 rad from its limit, so its reflex may latch again.)
        assert abs(after.time.t_s - (faulted.time.t_s + 0.05)) < 1e-6, after
    finally:
        tester.close()
        sim.terminate()

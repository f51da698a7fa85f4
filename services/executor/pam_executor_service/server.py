"""The gRPC server of the executor service: the servicer, health checking and reflection.

``ExecutorServer`` builds and owns everything (usable in-process by tests); ``run`` is the
foreground loop of ``pam serve executor``: start, print the bound address, stop gracefully
on SIGTERM or SIGINT. The executor drives the standalone tabletop
(``pam.executor.tabletop``) with in-process physics, or ``robot_sim`` over Zenoh: its
scripted arm (``pam.executor.robot_sim``) or its physical FR3 (``pam.executor.bus_arm``),
with the skill (recording its successful tasks with ``--record-demos``:
``pam.executor.demo_recorder``) or a LeRobot checkpoint.
"""

from __future__ import annotations

import sys
import threading
from concurrent import futures
from typing import TYPE_CHECKING, TextIO

import grpc

from pam.executor.demos import VIEWS
from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.interface import PolicyFactory, skill_factory
from pam.executor.runtime import wanted_views
from pam.executor.status import Phase
from pam.executor.tabletop import Tabletop, build_tabletop
from pam.grpc_server import GrpcServer, run_until_stopped
from pam.memory.catalog import builtin_catalog
from pam.v1 import executor_pb2, executor_pb2_grpc
from pam_executor_service.config import ExecutorServiceConfig
from pam_executor_service.servicer import ExecutorServicer

if TYPE_CHECKING:
    from pam.executor.demo_recorder import DemoRecorder
    from pam.executor.lerobot_policy import LeRobotPolicy

SERVICE_NAME = executor_pb2.DESCRIPTOR.services_by_name["ExecutorService"].full_name


def _policy_factory(config: ExecutorServiceConfig, scene: Tabletop) -> PolicyFactory:
    if config.policy == "skill":
        return skill_factory(scene.skill_config())
    from pam.executor.lerobot_policy import LeRobotPolicy  # torch only when asked for

    assert config.checkpoint is not None
    policy = LeRobotPolicy.load(config.checkpoint, device=config.device, workspace=scene.workspace)
    return policy.for_task


class ExecutorServer(GrpcServer):
    """An executor service on ``config.addr``; ``executor`` defaults to the tabletop (owned)."""

    SERVICE_NAME = SERVICE_NAME

    def __init__(self, config: ExecutorServiceConfig, executor: Executor | None = None) -> None:
        self.config = config
        self._owns_executor = executor is None
        self.scene: Tabletop | None = None
        self._zenoh = None
        self._lockstep = None
        self.recorder: DemoRecorder | None = None
        if executor is None and config.world == "robot_sim":
            executor = self._robot_sim_executor(config)
        if executor is None:
            self.scene = build_tabletop(config.scenario, seed=config.seed)
            executor = Executor(
                builtin_catalog(config.scenario),
                self.scene.world,
                self.scene.loop,
                _policy_factory(config, self.scene),
                ExecutorConfig(max_task_time=config.max_task_time),
            )
        self.executor = executor
        if self._owns_executor:  # one line per finished task in the service's log
            threading.Thread(target=_log_outcomes, args=(executor,), daemon=True).start()
        self.servicer = ExecutorServicer(executor)
        server = grpc.server(
            futures.ThreadPoolExecutor(
                max_workers=config.max_workers, thread_name_prefix="executor"
            )
        )
        executor_pb2_grpc.add_ExecutorServiceServicer_to_server(self.servicer, server)
        self._listen(server, config.addr, config.grace_s)

    def _robot_sim_executor(self, config: ExecutorServiceConfig) -> Executor:
        """An executor whose world and arm are robot_sim's, over Zenoh; a lockstep
        participant after the predictor (a dispatch of a tick is in once the predictor acked
        it), done with a tick when idle or when its arm waits for a later time."""
        from pam.bus.clock import RemoteClock
        from pam.bus.lockstep import Participant
        from pam.bus.session import open_session
        from pam.executor.robot_sim import RobotSimRuntime, RobotSimWorld, sim_policy_factory

        bus = config.arm == "bus"
        learned = _learned_policy(config) if bus else None  # torch, before the bus
        if config.record_demos is not None:
            self.recorder = _recorder(config)
        self._zenoh = open_session(config.zenoh)
        session = self._zenoh.__enter__()
        clock = RemoteClock()
        if bus:
            from pam.executor.bus_arm import BusArmRuntime, BusDeskWorld
            from pam.sim.routine import load_routine

            world = BusDeskWorld(session, config.robot, load_routine(config.scenario))
            factory = world.skill_factory if learned is None else learned.for_task
            views = wanted_views(learned) if learned is not None else ()
            if self.recorder is not None:
                factory, views = self.recorder.factory(factory), VIEWS
            runtime = BusArmRuntime(
                session, config.robot, world, views=views, lockstep=lambda: clock.lockstep
            )
            # robot_sim waits for the answer to each RobotState itself, so the tick is done
            # for the executor once the predictor's dispatch is in and, if it brought a
            # task, that task has engaged the arm (its policy answers the next state) and
            # no ErrorRecovery it sent is still to show in a RobotState.
            ready = lambda tick: executor.idle or runtime.ready  # noqa: E731
        else:
            world = RobotSimWorld(session, config.robot)
            runtime = RobotSimRuntime(session, config.robot, world, clock=clock)
            factory = sim_policy_factory
            ready = lambda tick: executor.idle or clock.waiting_past(tick.now.t_s)  # noqa: E731
        skill = bus and learned is None  # the skill on the physical arm: it can resume a grasp
        settings = ExecutorConfig(
            max_task_time=config.max_task_time, success_on_release=skill, resume_held=skill
        )
        executor = Executor(builtin_catalog(config.scenario), world, runtime, factory, settings)
        if self.recorder is not None:
            self.recorder.follow(executor)
        self._lockstep = Participant(
            session, config.robot, "executor", clock, after=("predictor",), ready=ready
        )
        return executor

    def _end_streams(self) -> None:
        if self._lockstep is not None:  # a task waiting for a tick that will not come ends
            self._lockstep.clock.halt()
        if self._owns_executor:
            self.executor.close()  # cancels the running task, ends every WatchTasks stream

    def _release(self) -> None:
        if self.recorder is not None:  # the executor has stopped: the last episode is in
            report = self.recorder.close()
            print(
                f"demos: {report.episodes} episodes, {report.frames} frames in {report.root}",
                flush=True,
            )
        if self._lockstep is not None:
            self._lockstep.close()
        if self.scene is not None:
            self.scene.close()
        if self._zenoh is not None:
            self._zenoh.__exit__(None, None, None)


def _learned_policy(config: ExecutorServiceConfig) -> LeRobotPolicy | None:
    """The LeRobot policy that drives robot_sim's arm (``--arm bus``); None: the skill."""
    if config.policy != "lerobot":
        return None
    from pam.executor.lerobot_policy import LeRobotPolicy  # torch only when asked for
    from pam.sim.arm_scene import workspace

    assert config.checkpoint is not None
    return LeRobotPolicy.load(config.checkpoint, device=config.device, workspace=workspace())


def _recorder(config: ExecutorServiceConfig) -> DemoRecorder:
    """The recorder of ``--record-demos DIR``: a new dataset, one line per episode."""
    from pam.executor.demo_recorder import DemoRecorder  # LeRobot only when recording

    assert config.record_demos is not None
    w, h = config.record_size
    return DemoRecorder(config.record_demos, (h, w), say=lambda line: print(line, flush=True))


def _log_outcomes(executor: Executor) -> None:
    """Print the end of every accepted task (until the executor closes its streams)."""
    for status in executor.watch():
        if status.phase.terminal and status.phase is not Phase.REFUSED:
            why = f": {status.reason}" if status.reason else ""
            print(
                f"task {status.task_id} {status.phase.value} at t={status.time:.1f}s"
                f" ({status.action}){why}",
                flush=True,
            )


def run(config: ExecutorServiceConfig, out: TextIO = sys.stdout) -> int:
    """Serve until SIGTERM or SIGINT, then stop gracefully; the exit status is 0."""
    world = {
        "robot_sim": f"robot_sim over Zenoh, {config.arm} arm",
        "tabletop": "standalone tabletop",
    }[config.world]
    return run_until_stopped(
        "executor",
        lambda: ExecutorServer(config),
        lambda server: (
            f"executor service listening on {server.address}"
            f" (scenario {config.scenario}, policy {config.policy}, {world})"
        ),
        out,
    )

"""The gRPC server of the executor service: the servicer, health checking and reflection.

``ExecutorServer`` builds and owns everything (usable in-process by tests); ``run`` is the
foreground loop of ``pam serve executor``: start, print the bound address, stop gracefully
on SIGTERM or SIGINT. For now the executor drives the standalone tabletop
(``pam.executor.tabletop``) with in-process physics; driving ``robot_sim`` over Zenoh comes
with the services issue.
"""

from __future__ import annotations

import sys
from concurrent import futures
from typing import TextIO

import grpc

from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.interface import PolicyFactory, skill_factory
from pam.executor.tabletop import Tabletop, build_tabletop
from pam.grpc_server import GrpcServer, run_until_stopped
from pam.memory.catalog import builtin_catalog
from pam.v1 import executor_pb2, executor_pb2_grpc
from pam_executor_service.config import ExecutorServiceConfig
from pam_executor_service.servicer import ExecutorServicer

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

        self._zenoh = open_session(config.zenoh)
        session = self._zenoh.__enter__()
        world = RobotSimWorld(session, config.robot)
        clock = RemoteClock()
        runtime = RobotSimRuntime(session, config.robot, world, clock=clock)
        executor = Executor(
            builtin_catalog(config.scenario),
            world,
            runtime,
            sim_policy_factory,
            ExecutorConfig(max_task_time=config.max_task_time),
        )
        self._lockstep = Participant(session, config.robot, "executor", clock, after=("predictor",),
                                     ready=lambda tick: executor.idle or clock.waiting_past(tick.now.t_s))  # fmt: skip
        return executor

    def _end_streams(self) -> None:
        if self._lockstep is not None:  # a task waiting for a tick that will not come ends
            self._lockstep.clock.halt()
        if self._owns_executor:
            self.executor.close()  # cancels the running task, ends every WatchTasks stream

    def _release(self) -> None:
        if self._lockstep is not None:
            self._lockstep.close()
        if self.scene is not None:
            self.scene.close()
        if self._zenoh is not None:
            self._zenoh.__exit__(None, None, None)


def run(config: ExecutorServiceConfig, out: TextIO = sys.stdout) -> int:
    """Serve until SIGTERM or SIGINT, then stop gracefully; the exit status is 0."""
    world = "robot_sim over Zenoh" if config.world == "robot_sim" else "standalone tabletop"
    return run_until_stopped(
        "executor",
        lambda: ExecutorServer(config),
        lambda server: (
            f"executor service listening on {server.address}"
            f" (scenario {config.scenario}, policy {config.policy}, {world})"
        ),
        out,
    )

"""The gRPC server of the executor service: the servicer, health checking and reflection.

``ExecutorServer`` builds and owns everything (usable in-process by tests); ``run`` is the
foreground loop of ``pam serve executor``: start, print the bound address, stop gracefully
on SIGTERM or SIGINT. For now the executor drives the standalone tabletop
(``pam.executor.tabletop``) with in-process physics; driving ``robot_sim`` over Zenoh comes
with the services issue.
"""

from __future__ import annotations

import sys
import threading
from concurrent import futures
from typing import TextIO

import grpc
from grpc_health.v1 import health, health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection

from pam.bus.service import stop_on_signals
from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.interface import PolicyFactory, skill_factory
from pam.executor.tabletop import Tabletop, build_tabletop
from pam.memory.catalog import builtin_catalog
from pam.v1 import executor_pb2, executor_pb2_grpc
from pam_executor_service.config import ExecutorServiceConfig, split_addr
from pam_executor_service.servicer import ExecutorServicer

SERVICE_NAME = executor_pb2.DESCRIPTOR.services_by_name["ExecutorService"].full_name


def _policy_factory(config: ExecutorServiceConfig, scene: Tabletop) -> PolicyFactory:
    if config.policy == "skill":
        return skill_factory(scene.skill_config())
    from pam.executor.lerobot_policy import LeRobotPolicy  # torch only when asked for

    assert config.checkpoint is not None
    policy = LeRobotPolicy.load(config.checkpoint, device=config.device, workspace=scene.workspace)
    return policy.for_task


class ExecutorServer:
    """An executor service on ``config.addr``; ``executor`` defaults to the tabletop (owned)."""

    def __init__(self, config: ExecutorServiceConfig, executor: Executor | None = None) -> None:
        self.config = config
        self._owns_executor = executor is None
        self.scene: Tabletop | None = None
        self._zenoh = None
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
        self.health = health.HealthServicer()
        self._server = grpc.server(
            futures.ThreadPoolExecutor(
                max_workers=config.max_workers, thread_name_prefix="executor"
            )
        )
        executor_pb2_grpc.add_ExecutorServiceServicer_to_server(self.servicer, self._server)
        health_pb2_grpc.add_HealthServicer_to_server(self.health, self._server)
        reflection.enable_server_reflection(
            (SERVICE_NAME, health.SERVICE_NAME, reflection.SERVICE_NAME), self._server
        )
        self.port = self._server.add_insecure_port(config.addr)
        if not self.port:
            raise OSError(f"cannot listen on {config.addr}")
        self.address = f"{split_addr(config.addr)[0]}:{self.port}"
        self._stopped = threading.Event()

    def _robot_sim_executor(self, config: ExecutorServiceConfig) -> Executor:
        """An executor whose world and arm are robot_sim's, over Zenoh."""
        from pam.bus.session import open_session
        from pam.executor.robot_sim import RobotSimRuntime, RobotSimWorld, sim_policy_factory

        self._zenoh = open_session(config.zenoh)
        session = self._zenoh.__enter__()
        world = RobotSimWorld(session, config.robot)
        runtime = RobotSimRuntime(session, config.robot, world)
        return Executor(
            builtin_catalog(config.scenario),
            world,
            runtime,
            sim_policy_factory,
            ExecutorConfig(max_task_time=config.max_task_time),
        )

    def start(self) -> ExecutorServer:
        self._server.start()
        for name in ("", SERVICE_NAME):
            self.health.set(name, health_pb2.HealthCheckResponse.SERVING)
        return self

    def stop(self, grace: float | None = None) -> None:
        """Report NOT_SERVING, cancel the running task, end watches, close."""
        if self._stopped.is_set():
            return
        self._stopped.set()
        self.health.enter_graceful_shutdown()
        if self._owns_executor:
            self.executor.close()  # ends every WatchTasks stream
        self._server.stop(self.config.grace_s if grace is None else grace).wait()
        if self.scene is not None:
            self.scene.close()
        if self._zenoh is not None:
            self._zenoh.__exit__(None, None, None)

    def __enter__(self) -> ExecutorServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop(0)


def run(config: ExecutorServiceConfig, out: TextIO = sys.stdout) -> int:
    """Serve until SIGTERM or SIGINT, then stop gracefully; the exit status is 0."""
    with stop_on_signals() as stop:
        server = ExecutorServer(config).start()
        try:
            print(
                f"executor service listening on {server.address}"
                f" (scenario {config.scenario}, policy {config.policy}, "
                f"{'robot_sim over Zenoh' if config.world == 'robot_sim' else 'standalone tabletop'})",
                file=out,
                flush=True,
            )
            stop.wait()
            print("executor service stopping", file=out, flush=True)
        finally:
            server.stop()
    return 0

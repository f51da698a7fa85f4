"""Fixtures for the executor tests: tabletops, a local executor and the same over gRPC."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import pytest
from pam_executor_service.config import ExecutorServiceConfig
from pam_executor_service.server import ExecutorServer

from pam.executor.client import RemoteExecutor
from pam.executor.executor import Executor
from pam.executor.interface import TaskExecutor, skill_factory
from pam.executor.status import Phase, TaskStatus
from pam.executor.tabletop import Tabletop, build_tabletop
from pam.executor.watch import StatusStream
from pam.memory.catalog import TaskCatalog, builtin_catalog

T1 = "Pick up the cereal and place it next to the person."
T2 = "Pick up the milk and place it next to the person."
T4 = "Pick up the milk and place it in the designated storage area."
T6 = "Pick up the used wet wipe and place it in the trash can."


@dataclass
class Rig:
    """An executor under test (``api``: local or remote) and what stands behind it."""

    api: TaskExecutor
    local: Executor
    scene: Tabletop
    catalog: TaskCatalog


def make_local(scenario: str = "scenario_a", seed: int | None = None) -> Rig:
    scene = build_tabletop(scenario, seed=seed)
    catalog = builtin_catalog(scenario)
    local = Executor(catalog, scene.world, scene.loop, skill_factory(scene.skill_config()))
    return Rig(local, local, scene, catalog)


@pytest.fixture(params=["local", "remote"])
def rig(request: pytest.FixtureRequest) -> Iterator[Rig]:
    """The contract-test subject: the same suite runs on the local object and the client."""
    base = make_local()
    if request.param == "local":
        yield base
    else:
        server = ExecutorServer(ExecutorServiceConfig(addr="127.0.0.1:0"), base.local).start()
        client = RemoteExecutor(server.address, catalog=base.catalog)
        try:
            yield Rig(client, base.local, base.scene, base.catalog)
        finally:
            client.close()
            server.stop(0)
    base.local.close()
    base.scene.close()


def until_terminal(stream: StatusStream, task_id: str, timeout: float = 60.0) -> list[TaskStatus]:
    """The statuses of ``task_id`` from ``stream`` up to and including its terminal one."""
    seen: list[TaskStatus] = []
    while (status := stream.get(timeout)) is not None:
        if status.task_id == task_id:
            seen.append(status)
            if status.phase.terminal:
                return seen
    raise AssertionError(f"no terminal status for {task_id}; saw {seen}")


def phases(statuses: list[TaskStatus]) -> list[Phase]:
    """The phases in order, consecutive repeats (progress updates) folded."""
    out: list[Phase] = []
    for s in statuses:
        if not out or out[-1] is not s.phase:
            out.append(s.phase)
    return out


@pytest.fixture(scope="session")
def demo_dataset(tmp_path_factory: pytest.TempPathFactory):
    """Two skill demonstrations (T2, T6) recorded once for the whole session."""
    from pam.executor.demos import record_demos

    root = tmp_path_factory.mktemp("demos") / "fr3_demos"
    return record_demos(root, [T2, T6], episodes_per_task=1, first_seed=3)


@pytest.fixture(scope="session")
def tiny_checkpoint(demo_dataset, tmp_path_factory: pytest.TempPathFactory):
    """A tiny ACT trained for a few CPU steps on ``demo_dataset``."""
    from pam.executor.training import train_tiny_act

    out = tmp_path_factory.mktemp("ckpt") / "pretrained_model"
    return train_tiny_act(demo_dataset.root, out, demo_dataset.repo_id, steps=3, batch_size=2)

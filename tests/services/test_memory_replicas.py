"""Two memory service replicas on one PostgreSQL database, and the predictor's memory
follower on one of them: it is killed (SIGKILL) while the other keeps taking the
reflector's writes; once it is back the predictor has caught up with every version."""

from __future__ import annotations

import threading
import time

from pam_memory_service.process import ServiceProcess
from pam_predictor_service.config import PredictorServiceConfig
from pam_predictor_service.service import PredictorService

from pam.memory.client import RemoteMemoryStore
from pam.memory.model import ListMemory, Rule
from pam.memory.store import MemoryKey
from tests.services.conftest import free_port

KEY = MemoryKey("ann", "list")


def _memory(i: int) -> ListMemory:
    return ListMemory(
        rules=(Rule(f"Person waves {i} times", "Pick up the cup and place it next to the person."),)
    )


def _until(check, timeout: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return True
        time.sleep(0.05)
    return False


def test_the_predictor_follows_its_memory_across_a_replica_restart(pg_url: str) -> None:
    port = free_port()
    a = ServiceProcess(pg_url, addr=f"127.0.0.1:{port}")
    with ServiceProcess(pg_url) as b, RemoteMemoryStore(b.address, timeout=5) as writer:
        stop = threading.Event()
        config = PredictorServiceConfig(
            memory_addr=a.address, memory_user=KEY.user, memory_name=KEY.name
        )
        predictor = PredictorService(config, stop)
        follower = threading.Thread(target=predictor._follow_memory, daemon=True)
        follower.start()
        try:
            writer.create(KEY, _memory(1), author="reflector")  # through the other replica
            assert _until(lambda: predictor.memory_version == "ann/list@1")
            a.kill()  # the predictor's replica dies; the other one keeps writing
            for v in (2, 3):
                writer.update(KEY, _memory(v), expected_version=v - 1, author="reflector")
            assert predictor.memory_version == "ann/list@1"
            a = ServiceProcess(pg_url, addr=f"127.0.0.1:{port}")  # back on the same address
            assert _until(lambda: predictor.memory_version == "ann/list@3")
        finally:
            stop.set()
            follower.join(10)
            a.kill()

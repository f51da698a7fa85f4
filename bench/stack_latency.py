"""Whole-stack figures (issue 7): CPU per service over a simulated day, and the decision
latency from a tick's inputs to a dispatch answered by a real executor service, model
inference excluded. Frame transport latency (two 640x480 views at 30 fps, raw vs JPEG, SHM)
is bench/frame_latency.py.

    python bench/stack_latency.py [--rate 10] [--steps 1500] [--ticks 300]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from pam.demo.stack import DemoConfig, Stack
from pam.memory import load

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "memories" / "fsm_day5.yaml"
TICK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


def cpu_per_service(rate: float, steps: int) -> None:
    from pam.memory.client import RemoteMemoryStore
    from pam.memory.store import MemoryKey

    with tempfile.TemporaryDirectory() as tmp:
        cfg = DemoConfig(out=Path(tmp), days=1, rate=rate, dashboard=True, max_steps=steps)
        stack = Stack(cfg)
        stack.start()
        try:
            store = RemoteMemoryStore(f"127.0.0.1:{stack.mport}")
            store.create(
                MemoryKey(cfg.user, cfg.name), load(EXAMPLE), author="import", reason="bench"
            )
            before = {p.name: cpu_seconds(p.popen.pid) for p in stack.procs}
            t0 = time.monotonic()
            stack.run_day(1)
            wall = time.monotonic() - t0
            after = {p.name: cpu_seconds(p.popen.pid) for p in stack.procs}
            store.close()
        finally:
            stack.stop()
    sim_s = steps / 10
    print(
        f"CPU per service over one day cut at {sim_s:.0f} s of simulated time, {rate:g}x real time ({wall:.1f} s wall):"
    )
    for name in before:
        used = after[name] - before[name]
        print(f"  {name:<10} {used:6.2f} s CPU  {100 * used / wall:5.1f} % of one core")
    print("  (robot_sim ran in its own process per day and is not in this table)")


def decision_latency(n: int) -> None:
    from pam_executor_service.config import ExecutorServiceConfig
    from pam_executor_service.server import ExecutorServer

    from pam.executor.client import RemoteExecutor
    from pam.memory.catalog import builtin_catalog
    from pam.predictor.loop import PredictorLoop, TickInputs
    from pam.predictor.prediction import Prediction, SceneEvent

    catalog = builtin_catalog("scenario_a")

    class Instant:
        """A predictor that answers at once (inference excluded): always T2."""

        def predict(self, window):
            return Prediction("bench", "bench", 1)

        def set_memory(self, memory):
            pass

        def reset(self):
            pass

    inputs = TickInputs()
    for t in range(0, n + 10):
        inputs.add_event(
            SceneEvent(t=float(t), caption="Person pours cereal into the bowl", actor="person")
        )
        inputs.add_frame(float(t), b"\xff\xd8" + bytes(20000) + b"\xff\xd9")
    inputs.set_state({"person": {"posture": "seated", "activity": "pouring", "holding": []},
                      "objects": [{"name": "milk", "place": "storage", "touched_by_person": False}]})  # fmt: skip
    with ExecutorServer(ExecutorServiceConfig(addr="127.0.0.1:0")) as server:
        ex = RemoteExecutor(server.address, catalog)
        loop = PredictorLoop(catalog, Instant(), inputs, executor=ex)
        lat = []
        for t in range(n):
            t0 = time.perf_counter()
            loop.tick(float(t))
            lat.append((time.perf_counter() - t0) * 1000)
            loop.task_finished(loop.running_id or "")  # let every tick dispatch again
        ex.close()
    lat.sort()
    p = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))]  # noqa: E731
    print(f"decision latency (window + safety + gRPC dispatch to a real executor), {n} ticks:")
    print(f"  p50 {p(0.5):.2f} ms  p99 {p(0.99):.2f} ms  mean {statistics.fmean(lat):.2f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--rate", type=float, default=10.0)
    ap.add_argument("--steps", type=int, default=1500, help="simulation ticks (10 Hz) of the day")
    ap.add_argument("--ticks", type=int, default=300, help="ticks for the decision latency")
    args = ap.parse_args()
    decision_latency(args.ticks)
    cpu_per_service(args.rate, args.steps)


if __name__ == "__main__":
    main()

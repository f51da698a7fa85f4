"""Memory service latency: get and update (p50, p99), updates per second, watch notification.

Starts a real ``pam serve memory`` process on loopback with a temporary SQLite file (WAL,
synchronous=FULL, so each update includes an fsync), or with ``--db postgres`` on a
throwaway PostgreSQL cluster (fsync on, as a production server), and drives it with the
gRPC client. The same figures for the in-process store are printed for comparison.

    .venv/bin/python bench/memory_latency.py --n 1000
    .venv/bin/python bench/memory_latency.py --db postgres   # targets: get p50 <= 2 ms, update p50 <= 4 ms
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path

from pam_memory_service.process import ServiceProcess

from pam import memory
from pam.memory.client import RemoteMemoryStore
from pam.memory.sqlite_store import SqliteMemoryStore
from pam.memory.store import MemoryKey, MemoryStore, MemoryVersion

ROOT = Path(__file__).resolve().parents[1]
KEY = MemoryKey("bench", "fsm")


def _pct(samples: list[float], q: float) -> float:
    s = sorted(samples)
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def _timed(n: int, fn: Callable[[int], object]) -> tuple[list[float], float]:
    """Per-call seconds of n calls of fn(i), and the wall time of all of them."""
    samples = []
    t_all = time.perf_counter()
    for i in range(n):
        t0 = time.perf_counter()
        fn(i)
        samples.append(time.perf_counter() - t0)
    return samples, time.perf_counter() - t_all


def _row(name: str, samples: list[float]) -> str:
    ms = [s * 1e3 for s in samples]
    return f"  {name:<26} p50 {_pct(ms, 0.5):7.3f} ms   p99 {_pct(ms, 0.99):7.3f} ms   mean {statistics.fmean(ms):7.3f} ms"


def _watch_latency(store: MemoryStore, n: int, start_version: int, mems: list) -> list[float]:
    """Seconds from the start of an update call to the watcher receiving that version."""
    sent: dict[int, float] = {}
    got: dict[int, float] = {}
    stop, ready, arrived = threading.Event(), threading.Event(), threading.Event()

    def follow() -> None:
        for ev in store.watch(KEY, stop=stop):
            if isinstance(ev, MemoryVersion):
                if ev.version == start_version:
                    ready.set()
                else:
                    got[ev.version] = time.perf_counter()
                    arrived.set()
                    if len(got) == n:
                        return

    t = threading.Thread(target=follow, daemon=True)
    t.start()
    ready.wait(10)
    v = start_version
    for i in range(n):
        sent[v + 1] = time.perf_counter()
        v = store.update(KEY, mems[i % 2], expected_version=v).version
        arrived.wait(10)  # one at a time, so each sample is a quiet stream
        arrived.clear()
    stop.set()
    return [got[v] - sent[v] for v in got]


def bench(store: MemoryStore, n: int, label: str) -> None:
    day1 = memory.load(ROOT / "examples/memories/fsm_day1.yaml")
    day5 = memory.load(ROOT / "examples/memories/fsm_day5.yaml")
    mems = [day1, day5]
    store.create(KEY, day5, author="import")
    for _ in range(min(50, n)):  # warm up the channel and the caches
        store.get(KEY)
    gets, _ = _timed(n, lambda i: store.get(KEY))
    version = [1]

    def update(i: int) -> None:
        version[0] = store.update(KEY, mems[i % 2], expected_version=version[0]).version

    updates, wall = _timed(n, update)
    watch = _watch_latency(store, max(10, n // 10), version[0], mems)
    print(f"{label}:")
    print(_row("get (latest, FSM day 5)", gets))
    print(_row("update (fsync per write)", updates))
    print(f"  {'updates per second':<26} {n / wall:8.0f}   (sequential, one client)")
    print(_row("watch: write -> notified", watch))
    store.delete(KEY)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n", type=int, default=500, help="calls per measurement (default 500)")
    parser.add_argument("--no-local", action="store_true", help="skip the in-process store")
    parser.add_argument(
        "--db", choices=("sqlite", "postgres"), default="sqlite", help="the store (default sqlite)"
    )
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="pam-bench-") as tmp, ExitStack() as stack:
        if args.db == "postgres":
            from pam.memory.pg_local import LocalPostgres
            from pam.memory.pg_store import PostgresMemoryStore

            pg = stack.enter_context(LocalPostgres())
            remote_db: str | Path = pg.create_database("remote")
            local: Callable[[], MemoryStore] = lambda: PostgresMemoryStore(  # noqa: E731
                pg.create_database("local")
            )
        else:
            remote_db = Path(tmp) / "remote.db"
            local = lambda: SqliteMemoryStore(Path(tmp) / "local.db")  # noqa: E731
        with ServiceProcess(remote_db) as server, RemoteMemoryStore(server.address) as remote:
            print(f"memory service at {server.address} on {args.db}, n={args.n}")
            bench(remote, args.n, "gRPC client -> pam serve memory (loopback)")
        if not args.no_local:
            with local() as store:
                bench(store, args.n, f"in-process {type(store).__name__}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Many writers, many watchers, replicas killed: the memory service on PostgreSQL (or SQLite).

Three figures, each against real ``pam serve memory`` processes on loopback:
1. writers: W client threads, each on its own key, updating as fast as they can for
   ``--seconds`` through two replicas on one database; updates per second, and every
   acknowledged version checked in the history afterwards (lost or duplicated: 0).
2. watchers: N watch streams on one key (half on each replica) from ``--watch-procs``
   client processes, a write every 50 ms through the first replica; p50/p99 to each
   watcher's event from the start of the write and from its acknowledgement (the commit,
   with fsync, is about 5 ms of the first figure here).
3. kill -9: a replica is killed while writers stream updates through it, then restarted
   on the same database, ``--rounds`` times; every acknowledged version must still be there.

Targets (issue "Many robots"): >= 500 updates/s with 100 writers on 100 keys, 0 lost or
duplicated; 100 watchers p99 <= 20 ms; 50 kill -9 rounds, 0 acknowledged versions lost.

    .venv/bin/python bench/memory_scale.py                 # PostgreSQL, the full targets
    .venv/bin/python bench/memory_scale.py --rounds 5      # quicker
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import threading
import time
from contextlib import ExitStack
from pathlib import Path

import grpc
from memory_latency import _pct
from pam_memory_service.process import ServiceProcess
from tqdm import tqdm

from pam.memory.client import RemoteMemoryStore
from pam.memory.model import ListMemory, Rule
from pam.memory.store import MemoryKey, StoreError, VersionConflict
from pam.memory.store_wire import key_to_pb
from pam.v1 import memory_pb2 as pb
from pam.v1 import memory_pb2_grpc as pb_grpc


def _memory(i: int) -> ListMemory:
    return ListMemory(
        rules=(
            Rule(
                f"Person taps the desk {i} times",
                "Pick up the cup and place it next to the person.",
            ),
        )
    )


def _writer(store: RemoteMemoryStore, key: MemoryKey, until: threading.Event, acked: list) -> None:
    """Update ``key`` until ``until`` is set or the server is gone; record each ack."""
    version = store.get(key).version
    while not until.is_set():
        try:
            version = store.update(key, _memory(version + 1), expected_version=version).version
        except VersionConflict:
            version = store.get(key).version
            continue
        except StoreError:
            return
        acked.append(version)


def writers(urls: list[str], n: int, seconds: float) -> tuple[float, int, int]:
    """(updates per second, lost, duplicated) for n writers on n keys over the replicas."""
    clients = [RemoteMemoryStore(u, timeout=10) for u in urls]
    keys = [MemoryKey(f"writer{i}", "list") for i in range(n)]
    for key in keys:
        clients[0].create(key, _memory(1), author="import")
    acked: list[list[int]] = [[] for _ in keys]
    until = threading.Event()
    threads = [
        threading.Thread(target=_writer, args=(clients[i % len(clients)], k, until, acked[i]))
        for i, k in enumerate(keys)
    ]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    until.wait(seconds)
    until.set()
    for t in threads:
        t.join(30)
    wall = time.perf_counter() - t0
    lost = duplicated = 0
    for key, mine in zip(keys, acked, strict=True):
        history = [info.version for info in clients[0].history(key)]
        lost += len(set(mine) - set(history))
        duplicated += len(mine) - len(set(mine)) + len(history) - len(set(history))
    for c in clients:
        c.close()
    return sum(map(len, acked)) / wall, lost, duplicated


def _follow(urls: list[str], streams: range, writes: int, ready, out) -> None:
    """One watcher process: a thread per stream in ``streams`` (stream i on replica i mod
    len(urls)); sends back (version, monotonic time of arrival) for each event after the first.
    """
    channels = [grpc.insecure_channel(u) for u in urls]
    request = pb.WatchRequest(key=key_to_pb(WATCHED), after_version=0)
    first = threading.Barrier(len(streams) + 1)
    got: list[tuple[int, float]] = []

    def follow(i: int) -> None:
        stream = pb_grpc.MemoryServiceStub(channels[i % len(channels)]).Watch(request)
        for j, event in enumerate(stream):
            now = time.monotonic()  # CLOCK_MONOTONIC: the same clock in every process here
            if j == 0:
                first.wait(60)
                continue
            got.append((event.version.info.version, now))
            if event.version.info.version == writes + 1:
                stream.cancel()
                return

    threads = [threading.Thread(target=follow, args=(i,), daemon=True) for i in streams]
    for t in threads:
        t.start()
    first.wait(60)
    ready.wait(60)
    for t in threads:
        t.join(60)
    out.put(got)


WATCHED = MemoryKey("watched", "list")


def watchers(urls: list[str], n: int, writes: int, procs: int) -> tuple[list[float], list[float]]:
    """Seconds from each write to each of n watch streams receiving it: (from the start of
    the write call, from its acknowledgement, i.e. once the version is committed on disk).

    The streams are spread over ``procs`` client processes (as n predictors would be n
    processes: 100 threads in one Python process would measure that process's GIL, not the
    service), and read the raw stream (the generated stub, protobuf parsing only; the Python
    client also validates every version it decodes, about 3 ms for a day-5 FSM here).
    """
    writer = RemoteMemoryStore(urls[0], timeout=10)
    writer.create(WATCHED, _memory(1), author="import")
    ctx = mp.get_context("spawn")
    ready, out = ctx.Barrier(procs + 1), ctx.Queue()
    parts = [range(k, n, procs) for k in range(procs)]
    children = [ctx.Process(target=_follow, args=(urls, r, writes, ready, out)) for r in parts]
    for c in children:
        c.start()
    ready.wait(120)  # every stream has its first event
    sent: dict[int, float] = {}
    acked: dict[int, float] = {}
    version = 1
    for _ in range(writes):
        sent[version + 1] = time.monotonic()
        version = writer.update(WATCHED, _memory(version + 1), expected_version=version).version
        acked[version] = time.monotonic()
        time.sleep(0.05)
    arrivals = [a for _ in children for a in out.get(timeout=120)]
    for c in children:
        c.join(30)
    writer.close()
    return [at - sent[v] for v, at in arrivals], [at - acked[v] for v, at in arrivals]


def kill_rounds(db: str | Path, rounds: int) -> tuple[int, int]:
    """(acknowledged versions, of them lost) over ``rounds`` kill -9 of a replica mid-stream."""
    keys = [MemoryKey(f"killed{i}", "list") for i in range(3)]
    total = lost = 0
    for r in tqdm(range(rounds), desc="kill -9 rounds", unit="round"):
        acked: list[list[int]] = [[] for _ in keys]
        with ServiceProcess(db) as server:
            client = RemoteMemoryStore(server.address, timeout=5)
            if r == 0:
                for key in keys:
                    client.create(key, _memory(1), author="import")
            until = threading.Event()
            threads = [
                threading.Thread(target=_writer, args=(client, k, until, acked[i]))
                for i, k in enumerate(keys)
            ]
            for t in threads:
                t.start()
            time.sleep(0.3)
            server.kill()  # SIGKILL while the writers are mid-stream
            until.set()
            for t in threads:
                t.join(30)
            client.close()
        with ServiceProcess(db) as server, RemoteMemoryStore(server.address) as client:
            for key, mine in zip(keys, acked, strict=True):
                history = {info.version for info in client.history(key)}
                total += len(mine)
                lost += len(set(mine) - history)
            server.terminate()
    return total, lost


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--db", choices=("postgres", "sqlite"), default="postgres")
    parser.add_argument(
        "--writers", type=int, default=100, help="writer threads, one key each (0: skip)"
    )
    parser.add_argument("--seconds", type=float, default=10.0, help="how long the writers run")
    parser.add_argument("--watchers", type=int, default=100, help="watch streams (0: skip)")
    parser.add_argument("--writes", type=int, default=50, help="writes the watchers see")
    parser.add_argument(
        "--watch-procs", type=int, default=4, help="client processes the watchers are spread over"
    )
    parser.add_argument("--rounds", type=int, default=50, help="kill -9 rounds (0: skip)")
    args = parser.parse_args(argv)
    with ExitStack() as stack:
        if args.db == "postgres":
            from pam.memory.pg_local import LocalPostgres

            pg = stack.enter_context(LocalPostgres())
            dbs: list[str | Path] = [pg.create_database(n) for n in ("writers", "watch", "kill")]
            replicas = 2
        else:
            import tempfile

            tmp = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="pam-bench-")))
            dbs, replicas = [tmp / f"{n}.db" for n in ("writers", "watch", "kill")], 1
        print(f"memory service on {args.db}, {replicas} replica(s) per database")

        if args.writers:
            servers = [stack.enter_context(ServiceProcess(dbs[0])) for _ in range(replicas)]
            rate, lost, dup = writers([s.address for s in servers], args.writers, args.seconds)
            print(
                f"  {args.writers} writers on {args.writers} keys, {args.seconds:.0f} s:"
                f" {rate:7.0f} updates/s   lost {lost}   duplicated {dup}   (target >= 500, 0, 0)"
            )
        if args.watchers:
            # each open watch holds one of a replica's worker threads
            workers = str(args.watchers // replicas + 16)
            servers = [
                stack.enter_context(ServiceProcess(dbs[1], "--max-workers", workers))
                for _ in range(replicas)
            ]
            addrs = [s.address for s in servers]
            start, ack = watchers(addrs, args.watchers, args.writes, args.watch_procs)
            for what, delays in (("from the write's start", start), ("from its ack", ack)):
                ms = [d * 1e3 for d in delays]
                print(
                    f"  {args.watchers} watchers x {args.writes} writes, {what:22}: p50"
                    f" {_pct(ms, 0.5):6.2f} ms   p99 {_pct(ms, 0.99):6.2f} ms   ({len(ms)} events;"
                    " target p99 <= 20 ms)"
                )
        if args.rounds:
            total, lost = kill_rounds(dbs[2], args.rounds)
            print(
                f"  kill -9 of a replica under writes, {args.rounds} rounds: {total} acknowledged"
                f" versions, {lost} lost (target 0)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())

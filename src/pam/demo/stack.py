"""The main job: five simulated days of the whole stack, as separate processes.

Processes (all real ``pam serve NAME`` commands, Zenoh peers on loopback through one router,
a SQLite memory): router, memory, executor (acting on robot_sim's world), camera (recording
each day), predictor (embedded backend, or vlm, following the memory), reflector, dashboard (a rerun
recording), and robot_sim, started once per day. Day 1 starts with no memory (zero-shot); the
reflector writes one after each day and the predictor follows it. After each day the demo
scores the predictor's decisions against that day's labels and prints the row.

In lockstep (the default) robot_sim waits at every tick for the camera, the predictor and
the executor (``pam.bus.lockstep``), and each day starts only once the predictor follows the
newest memory version, so the same seed gives the same days on any machine at any load.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from pam.bus import keys
from pam.bus.session import ZenohConfig, open_session, subscribe
from pam.demo.processes import Proc, free_port, pam_cmd
from pam.eval.day_score import score_day
from pam.memory.store import MemoryKey, NotFound
from pam.v1 import decision_pb2

# The services robot_sim waits for in lockstep (each declares pam/<robot>/lockstep/<name>).
LOCKSTEP_PARTICIPANTS = ("camera", "predictor", "executor")


@dataclass(frozen=True)
class DemoConfig:
    out: Path
    days: int = 5
    rate: float = 20.0  # simulated seconds per wall second (0: as fast as possible)
    # robot_sim waits for the camera, predictor and executor at every tick (reproducible days);
    # False: the free-running clock, where a slow service skips ticks instead.
    lockstep: bool = True
    routine: str = "scenario_a"
    seed: int = 0
    user: str = "demo"
    name: str = "fsm"
    kind: str = "fsm"
    render: str | None = "160x120"  # robot_sim renders for the camera feed and the dashboard
    dashboard: bool = True  # record a rerun .rrd of the run
    max_steps: int | None = None  # cut each day short after this many simulation ticks (tests)
    initial_memory: Path | None = None  # a memory file to start day 1 with (default: none)
    perception: str = "realistic"  # what robot_sim puts on the bus: 'realistic' noise or 'perfect'
    backend: str = "embedded"  # System 2's backend for the predictor and the reflector, or 'vlm'
    vlm_url: str = "http://127.0.0.1:8000/v1"  # the OpenAI-compatible server (backend 'vlm')
    vlm_model: str = "Qwen/Qwen3.5-27B-FP8"
    gate: bool = False  # the predictor asks its model only on ticks with news (pam.predictor.gate)
    # 'scripted': robot_sim's scripted arm does the tasks (fast); 'physical': the FR3 in MuJoCo
    # (robot_sim --arm physical), driven by the executor over the bus (--arm bus).
    arm: str = "scripted"

    def __post_init__(self) -> None:
        if self.backend not in ("embedded", "vlm"):
            raise ValueError(f"backend must be 'embedded' or 'vlm', got {self.backend!r}")
        if self.arm not in ("scripted", "physical"):
            raise ValueError(f"arm must be 'scripted' or 'physical', got {self.arm!r}")
        if self.backend == "vlm" and self.render is None:
            raise ValueError("backend 'vlm' sees frames: robot_sim must render (render=None)")


class DecisionLog:
    """Every decision of the day, from the predictor's stream."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.by_day: dict[int, dict[int, decision_pb2.Decision]] = {}

    def add(self, msg: decision_pb2.Decision) -> None:
        with self._lock:
            self.by_day.setdefault(msg.time.day, {})[round(msg.time.t_s)] = msg

    def day(self, d: int) -> dict[int, decision_pb2.Decision]:
        with self._lock:
            return dict(self.by_day.get(d, {}))


class Stack:
    """The long-lived services of the demo."""

    def __init__(self, cfg: DemoConfig) -> None:
        self.cfg = cfg
        self.logs = cfg.out / "logs"
        self.zport = free_port()
        self.mport = free_port()
        self.eport = free_port()
        self.router_ep = f"tcp/127.0.0.1:{self.zport}"
        self.procs: list[Proc] = []

    def zargs(self) -> list[str]:
        return ["--zenoh-connect", self.router_ep, "--robot", "demo"]

    def backend_args(self) -> list[str]:
        """System 2's backend flags (the predictor's and the reflector's are the same)."""
        c = self.cfg
        if c.backend == "embedded":
            return []
        return ["--backend", c.backend, "--vlm-url", c.vlm_url, "--vlm-model", c.vlm_model]

    def join_args(self) -> list[str]:
        """In lockstep the reflector waits for the camera's recording however late it is
        (reflecting on robot_sim's folder instead would make the next day differ)."""
        return ["--join-wait", "600"] if self.cfg.lockstep else []

    def gate_args(self) -> list[str]:
        return ["--gate"] if self.cfg.gate else []

    def start(self) -> None:
        c, L = self.cfg, self.logs
        maddr, eaddr = f"127.0.0.1:{self.mport}", f"127.0.0.1:{self.eport}"
        import sys

        router = Proc(
            "router",
            [sys.executable, "-m", "pam.bus.router", "--listen", self.router_ep],
            L / "router.log",
            "listening",
        )
        memory = Proc(
            "memory",
            pam_cmd("serve", "memory", "--db", str(c.out / "memory.db"), "--addr", maddr),
            L / "memory.log",
            "listening",
        )
        for p in (router, memory):
            self.procs.append(p.start())
        for p in (router, memory):
            p.wait_ready()
        services = [
            Proc("executor", pam_cmd("serve", "executor", "--addr", eaddr, "--world", "robot_sim", *self.arm_args(), "--scenario", c.routine, *self.zargs()), L / "executor.log", "listening"),
            Proc("camera", pam_cmd("serve", "camera", "--source", "zenoh", "--record-dir", str(c.out / "recordings"), "--catalog", c.routine, *self.zargs()), L / "camera.log"),
            Proc("predictor", pam_cmd("serve", "predictor", "--routine", c.routine, "--memory-addr", maddr, "--memory-user", c.user, "--memory-name", c.name, "--executor-addr", eaddr, *self.backend_args(), *self.gate_args(), *self.zargs()), L / "predictor.log", "running"),
            Proc("reflector", pam_cmd("serve", "reflector", "--memory-addr", maddr, "--memory-user", c.user, "--memory-name", c.name, "--kind", c.kind, "--routine", c.routine, *self.backend_args(), *self.join_args(), *self.zargs()), L / "reflector.log", "running"),
        ]  # fmt: skip
        if c.dashboard:
            services.append(Proc("dashboard", pam_cmd("dashboard", "--save", str(c.out / "demo.rrd"), "--routine", c.routine, "--memory", maddr, "--user", c.user, "--name", c.name, *self.zargs()), L / "dashboard.log"))  # fmt: skip
        for p in services:
            self.procs.append(p.start())
        for p in services:
            p.wait_ready(120.0)

    def arm_args(self) -> list[str]:
        """The executor's arm: robot_sim's scripted one, or its physical FR3 over the bus (the
        skill's longest carry takes ~30 s there, so a task gets 60 s)."""
        if self.cfg.arm == "physical":
            return ["--arm", "bus", "--max-task-time", "60"]
        return ["--arm", "scripted"]

    def proc(self, name: str) -> Proc:
        return next(p for p in self.procs if p.name == name)

    def restart(self, name: str) -> Proc:
        """Kill a service (SIGKILL, no goodbye) and start the same command again."""
        old = self.proc(name)
        old.popen.kill()
        old.popen.wait()
        new = Proc(old.name, old.argv, old.log, old.ready)
        new.log.write_text("")
        self.procs[self.procs.index(old)] = new.start()
        new.wait_ready(120.0)
        return new

    def run_day(self, d: int, timeout: float = 3600) -> Path:
        """Play day ``d`` with robot_sim (a process of its own); its ground-truth folder."""
        c = self.cfg
        args = ["serve", "robot_sim", "--routine", c.routine, "--day", str(d), "--days", "1",
                "--seed", str(c.seed), "--rate", str(c.rate), "--out", str(c.out / "days"), "--perception", c.perception, "--arm", c.arm, *self.zargs()]  # fmt: skip
        if c.render:
            args += ["--render", c.render]
        if c.max_steps:
            args += ["--max-steps", str(c.max_steps)]
        if c.lockstep:
            args += ["--lockstep", "--lockstep-expect", ",".join(LOCKSTEP_PARTICIPANTS)]
        sim = Proc(f"robot_sim_day{d}", pam_cmd(*args), self.logs / f"robot_sim_day{d}.log").start()
        rc = sim.popen.wait(timeout=timeout)
        if rc != 0:
            raise RuntimeError(f"robot_sim exited with {rc} on day {d}; see {sim.log}")
        return c.out / "days" / f"day_{d:02d}"

    def wait_memory(self, version: int, timeout: float = 60.0) -> bool:
        """Wait until the predictor follows memory ``version`` (its log says so)."""
        line = f"predictor follows memory {self.cfg.user}/{self.cfg.name}@{version}\n"
        log = self.proc("predictor").log
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if line in log.read_text(errors="replace"):
                return True
            time.sleep(0.05)
        return False

    def stop(self) -> dict[str, int | None]:
        # The dashboard compacts its recording as it stops: give it the time to.
        return {
            p.name: p.stop(60.0 if p.name == "dashboard" else 10.0) for p in reversed(self.procs)
        }


def _wait_version(store, key: MemoryKey, reason: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if any(v.reason == reason for v in store.history(key)):
                return True
        except NotFound:
            pass
        time.sleep(0.1)
    return False


def _follow_newest(stack: Stack, store, key: MemoryKey) -> None:
    try:
        version = store.get(key).info.version
    except NotFound:
        return  # zero-shot
    if not stack.wait_memory(version):
        raise RuntimeError(f"the predictor did not load memory version {version} within 60 s")


def run(cfg: DemoConfig, *, echo=print) -> list[dict]:
    """Run the stack for ``cfg.days`` days; returns one result row per day."""
    from pam.memory.client import RemoteMemoryStore

    cfg.out.mkdir(parents=True, exist_ok=True)
    stack = Stack(cfg)
    rows: list[dict] = []
    log = DecisionLog()
    stack.start()
    try:
        store = RemoteMemoryStore(f"127.0.0.1:{stack.mport}")
        key = MemoryKey(cfg.user, cfg.name)
        if cfg.initial_memory is not None:
            from pam.memory import load

            store.create(key, load(cfg.initial_memory), author="import", reason="initial memory")
        zcfg = ZenohConfig(connect=(stack.router_ep,))
        with open_session(zcfg) as session:
            sub = subscribe(session, keys.DECISION.key("demo"), decision_pb2.Decision, log.add)
            for d in range(1, cfg.days + 1):
                t0 = time.monotonic()
                if cfg.lockstep:  # the day starts with the predictor on the newest memory
                    _follow_newest(stack, store, key)
                stack.run_day(d)
                # In lockstep the next day must start on this day's reflection, however
                # long it takes here (a version landing mid-day would change that day).
                wait = 900 if cfg.lockstep else 120
                reflected = _wait_version(store, key, f"reflection after day {d}", timeout=wait)
                if not reflected:
                    echo(f"day {d} was not reflected within {wait} s (see the reflector's log)")
                row = {
                    "day": d,
                    **score_day(cfg.out / "days" / f"day_{d:02d}", log.day(d)),
                    "wall_s": time.monotonic() - t0,
                }
                try:
                    v = store.get(key)
                    row["memory_version"], row["memory_rules"] = v.info.version, v.memory.n_rules
                except NotFound:
                    row["memory_version"], row["memory_rules"] = 0, 0
                row["reflected"] = reflected
                rows.append(row)
                ffd = row["first_fire_delay_s"]
                echo(
                    f"day {d}: P {row['precision']:.2f}  R {row['recall']:.2f}  F1 {row['f1']:.2f}  "
                    f"NO_ACT F1 {row['no_act_f1']:.2f}  first-fire {'-' if ffd is None else f'{ffd:.1f} s'}  "
                    f"robot did {row['robot_tasks_done']} tasks, person undid {row['person_undid']}  "
                    f"memory v{row['memory_version']} ({row['memory_rules']} rules)  [{row['wall_s']:.0f} s]"
                )
            sub.undeclare()
        store.close()
    finally:
        codes = stack.stop()
        (cfg.out / "demo.json").write_text(
            json.dumps({"days": rows, "exit_codes": codes}, indent=1)
        )
    return rows

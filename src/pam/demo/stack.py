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

With ``robots`` > 1 the desk is repeated: each robot (``demo1``, ``demo2``, ...) has its own
robot_sim, camera, predictor, executor and dashboard under ``pam/<robot>/...``, and its own
person (user ``<user>1``, ``<user>2``, ... each with a memory of their own, a routine from
``routine``'s comma list and a seed of their own). They share the one router, the memory
service (on PostgreSQL: two replicas on one database, the robots' predictors split between
them) and one reflector that serves every robot.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from urllib.parse import urlsplit

from pam.bus import keys
from pam.bus.session import ZenohConfig, open_session, subscribe
from pam.demo.processes import Proc, free_port, pam_cmd
from pam.eval.day_score import score_day
from pam.memory.store import MemoryKey, NotFound
from pam.threads import run_together
from pam.v1 import decision_pb2

# The services robot_sim waits for in lockstep (each declares pam/<robot>/lockstep/<name>).
LOCKSTEP_PARTICIPANTS = ("camera", "predictor", "executor")
PG_SCHEMES = ("postgresql", "postgres")
# s from a dispatch until the physical arm holds the object (see ``Stack.lead_args``)
PHYSICAL_START_LEAD_S = 6.0


@dataclass(frozen=True)
class Desk:
    """One robot of the demo and the person it helps."""

    robot: str  # its bus namespace, pam/<robot>/...
    user: str  # whose memory
    routine: str
    seed: int
    suffix: str  # of its processes' names and logs: '' with one robot, '-demo2' with several

    def name(self, service: str) -> str:
        return service + self.suffix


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
    # Raw views per simulated second: the camera's feed takes 1, the dashboard shows 2; more
    # costs robot_sim one render of every view each (at 10 fps, 60% of its time).
    render_fps: float = 2.0
    dashboard: bool = True  # record a rerun .rrd of the run
    max_steps: int | None = None  # cut each day short after this many simulation ticks (tests)
    initial_memory: Path | None = None  # a memory file to start day 1 with (default: none)
    perception: str = "realistic"  # what robot_sim puts on the bus: 'realistic' noise or 'perfect'
    backend: str = "embedded"  # System 2's backend for the predictor and the reflector, or 'vlm'
    vlm_url: str = "http://127.0.0.1:8000/v1"  # the OpenAI-compatible server (backend 'vlm')
    vlm_model: str = "Qwen/Qwen3.5-27B-FP8"
    gate: bool = False  # the predictor asks its model only on ticks with news (pam.predictor.gate)
    # 'physical': the FR3 in MuJoCo (robot_sim --arm physical), driven by the executor over
    # the bus (--arm bus); 'scripted': robot_sim's scripted arm does the tasks (faster).
    arm: str = "physical"
    robots: int = 1  # desks side by side on the bus, each with its own person (see above)
    # The memory service's database: 'sqlite' (a file in out/), 'postgres' (a throwaway
    # local cluster, pam.memory.pg_local; needs PostgreSQL's server programs), a
    # postgresql:// URL, or 'auto': postgres for several robots where it can start, else sqlite.
    db: str = "auto"

    def __post_init__(self) -> None:
        if self.robots < 1:
            raise ValueError(f"robots must be >= 1, got {self.robots}")
        if not (
            self.db in ("auto", "sqlite", "postgres") or urlsplit(self.db).scheme in PG_SCHEMES
        ):
            raise ValueError(
                f"db must be auto, sqlite, postgres or a postgresql:// URL, got {self.db!r}"
            )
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
        self.router_ep = f"tcp/127.0.0.1:{self.zport}"
        self.procs: list[Proc] = []
        self.desks = desks(cfg)
        self.eports = {d.robot: free_port() for d in self.desks}
        self.eport = self.eports[self.desks[0].robot]
        self.pg = None  # the throwaway PostgreSQL cluster, with db 'postgres'
        self.db = self._database()
        self.on_postgres = urlsplit(self.db).scheme in PG_SCHEMES
        # two replicas on one PostgreSQL database for several robots, else one
        replicas = 2 if len(self.desks) > 1 and self.on_postgres else 1
        self.mports = [free_port() for _ in range(replicas)]
        self.mport = self.mports[0]

    def _database(self) -> str:
        c = self.cfg
        db = c.db
        if db == "auto":
            db = "postgres" if len(self.desks) > 1 and postgres_available() else "sqlite"
        if db == "sqlite":
            return str(c.out / "memory.db")
        if db == "postgres":
            from pam.memory.pg_local import LocalPostgres, PostgresUnavailable

            try:
                self.pg = LocalPostgres()
                return self.pg.create_database("pam")
            except PostgresUnavailable as exc:
                raise RuntimeError(f"cannot start a local PostgreSQL: {exc}") from None
        return db

    def db_label(self) -> str:
        """The database for people to read (never a password)."""
        if not self.on_postgres:
            return f"SQLite {self.db}"
        u = urlsplit(self.db)
        where = "a throwaway local cluster" if self.pg else "your server"
        return f"PostgreSQL {u.hostname}:{u.port}{u.path} ({where})"

    def zargs(self, desk: Desk | None = None) -> list[str]:
        return ["--zenoh-connect", self.router_ep, "--robot", (desk or self.desks[0]).robot]

    def maddr(self, i: int = 0) -> str:
        return f"127.0.0.1:{self.mports[i % len(self.mports)]}"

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

    def lead_args(self) -> list[str]:
        """The physical arm holds the object about 6 s after a dispatch from its home pose
        (the grasp closes 6.3 s after it for Scenario A's T1): the predictor does not start a
        task the person usually does sooner (``pam.predictor.step.decide``)."""
        return ["--start-lead", str(PHYSICAL_START_LEAD_S)] if self.cfg.arm == "physical" else []

    def rrd(self, desk: Desk) -> Path:
        """The dashboard's recording of one robot."""
        return self.cfg.out / f"demo{desk.suffix}.rrd"

    def start(self) -> None:
        c, L = self.cfg, self.logs
        import sys

        first = [
            Proc(
                "router",
                [sys.executable, "-m", "pam.bus.router", "--listen", self.router_ep],
                L / "router.log",
                "listening",
            )
        ]
        for i in range(len(self.mports)):
            name = "memory" if i == 0 else f"memory{i + 1}"
            cmd = pam_cmd("serve", "memory", "--db", self.db, "--addr", self.maddr(i))
            first.append(Proc(name, cmd, L / f"{name}.log", "listening"))
        for p in first:
            self.procs.append(p.start())
        for p in first:
            p.wait_ready()
        services = [p for d in self.desks for p in self.desk_services(d)]
        serve = [f"--serve={d.robot}:{d.user}:{d.routine}" for d in self.desks]
        services.append(Proc("reflector", pam_cmd("serve", "reflector", "--memory-addr", self.maddr(), "--memory-name", c.name, "--kind", c.kind, *serve, *self.backend_args(), *self.join_args(), "--zenoh-connect", self.router_ep), L / "reflector.log", "running"))  # fmt: skip
        for p in services:
            self.procs.append(p.start())
        for p in services:
            p.wait_ready(120.0)

    def desk_services(self, d: Desk) -> list[Proc]:
        """One robot's executor, camera, predictor and dashboard (robot_sim runs per day)."""
        c, L, n = self.cfg, self.logs, d.name
        i = self.desks.index(d)
        eaddr = f"127.0.0.1:{self.eports[d.robot]}"
        procs = [
            Proc(n("executor"), pam_cmd("serve", "executor", "--addr", eaddr, "--world", "robot_sim", *self.arm_args(), "--scenario", d.routine, *self.zargs(d)), L / f"{n('executor')}.log", "listening"),
            Proc(n("camera"), pam_cmd("serve", "camera", "--source", "zenoh", "--record-dir", str(c.out / f"recordings{d.suffix}"), "--catalog", d.routine, *self.zargs(d)), L / f"{n('camera')}.log"),
            Proc(n("predictor"), pam_cmd("serve", "predictor", "--routine", d.routine, "--memory-addr", self.maddr(i), "--memory-user", d.user, "--memory-name", c.name, "--executor-addr", eaddr, *self.backend_args(), *self.gate_args(), *self.lead_args(), *self.zargs(d)), L / f"{n('predictor')}.log", "running"),
        ]  # fmt: skip
        if c.dashboard:
            procs.append(Proc(n("dashboard"), pam_cmd("dashboard", "--save", str(self.rrd(d)), "--routine", d.routine, "--memory", self.maddr(i), "--user", d.user, "--name", c.name, *self.zargs(d)), L / f"{n('dashboard')}.log"))  # fmt: skip
        return procs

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

    def days_dir(self, desk: Desk | None = None) -> Path:
        return self.cfg.out / f"days{(desk or self.desks[0]).suffix}"

    def run_day(self, d: int, timeout: float = 3600) -> Path:
        """Play day ``d`` on every desk at once (robot_sim, a process of its own per robot);
        the first desk's ground-truth folder."""
        run_together({k.robot: partial(self.run_desk_day, k, d, timeout) for k in self.desks})
        return self.days_dir() / f"day_{d:02d}"

    def run_desk_day(self, desk: Desk, d: int, timeout: float = 3600) -> Path:
        """Play day ``d`` of one desk; its ground-truth folder."""
        c = self.cfg
        args = ["serve", "robot_sim", "--routine", desk.routine, "--day", str(d), "--days", "1",
                "--seed", str(desk.seed), "--rate", str(c.rate), "--out", str(self.days_dir(desk)), "--perception", c.perception, "--arm", c.arm, *self.zargs(desk)]  # fmt: skip
        if c.render:
            args += ["--render", c.render, "--render-fps", f"{c.render_fps:g}"]
        if c.max_steps:
            args += ["--max-steps", str(c.max_steps)]
        if c.lockstep:
            args += ["--lockstep", "--lockstep-expect", ",".join(LOCKSTEP_PARTICIPANTS)]
        name = desk.name(f"robot_sim_day{d}")
        sim = Proc(name, pam_cmd(*args), self.logs / f"{name}.log").start()
        rc = sim.popen.wait(timeout=timeout)
        if rc != 0:
            raise RuntimeError(
                f"robot_sim of {desk.robot} exited with {rc} on day {d}; see {sim.log}"
            )
        return self.days_dir(desk) / f"day_{d:02d}"

    def wait_memory(self, version: int, timeout: float = 60.0, desk: Desk | None = None) -> bool:
        """Wait until the predictor follows memory ``version`` (its log says so)."""
        desk = desk or self.desks[0]
        line = f"predictor follows memory {desk.user}/{self.cfg.name}@{version}\n"
        log = self.proc(desk.name("predictor")).log
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if line in log.read_text(errors="replace"):
                return True
            time.sleep(0.05)
        return False

    def stop(self) -> dict[str, int | None]:
        # The dashboard compacts its recording as it stops: give it the time to.
        codes = {
            p.name: p.stop(60.0 if p.name.startswith("dashboard") else 10.0)
            for p in reversed(self.procs)
        }
        if self.pg is not None:
            self.pg.stop()
        return codes


def desks(cfg: DemoConfig) -> list[Desk]:
    """The robots of the demo: one named 'demo' helping ``cfg.user``, or ``cfg.robots`` of
    them named demo1, demo2, ... helping <user>1, <user>2, ... (routines from the comma list
    in ``cfg.routine``, in turn; seeds cfg.seed, cfg.seed + 1, ...)."""
    routines = [r.strip() for r in cfg.routine.split(",") if r.strip()] or ["scenario_a"]
    if cfg.robots == 1:
        return [Desk("demo", cfg.user, routines[0], cfg.seed, "")]
    return [
        Desk(f"demo{i}", f"{cfg.user}{i}", routines[(i - 1) % len(routines)], cfg.seed + i - 1, f"-demo{i}")
        for i in range(1, cfg.robots + 1)
    ]  # fmt: skip


def postgres_available() -> bool:
    from pam.memory.pg_local import PostgresUnavailable, find_bindir

    try:
        find_bindir()
    except PostgresUnavailable:
        return False
    return True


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


def _follow_newest(stack: Stack, store, key: MemoryKey, desk: Desk) -> None:
    try:
        version = store.get(key).info.version
    except NotFound:
        return  # zero-shot
    if not stack.wait_memory(version, desk=desk):
        raise RuntimeError(
            f"the predictor of {desk.robot} did not load memory version {version} within 60 s"
        )


def run(cfg: DemoConfig, *, echo=print) -> list[dict]:
    """Run the stack for ``cfg.days`` days; returns one result row per robot and day."""
    from pam.memory.client import RemoteMemoryStore

    cfg.out.mkdir(parents=True, exist_ok=True)
    stack = Stack(cfg)
    rows: list[dict] = []
    logs = {d.robot: DecisionLog() for d in stack.desks}
    several = len(stack.desks) > 1
    if several:
        echo(f"   {len(stack.desks)} robots on one bus, memory on {stack.db_label()}:")
        for d in stack.desks:
            echo(f"     {d.robot}: {d.user}'s memory, {d.routine}, seed {d.seed}")
    try:
        stack.start()
        store = RemoteMemoryStore(stack.maddr())
        keys_of = {d.robot: MemoryKey(d.user, cfg.name) for d in stack.desks}
        if cfg.initial_memory is not None:
            from pam.memory import load

            for key in keys_of.values():
                store.create(
                    key, load(cfg.initial_memory), author="import", reason="initial memory"
                )
        zcfg = ZenohConfig(connect=(stack.router_ep,))
        with open_session(zcfg) as session:
            subs = [
                subscribe(session, keys.DECISION.key(d.robot), decision_pb2.Decision, logs[d.robot].add)
                for d in stack.desks
            ]  # fmt: skip
            for day in range(1, cfg.days + 1):
                t0 = time.monotonic()
                if cfg.lockstep:  # the day starts with each predictor on its newest memory
                    for d in stack.desks:
                        _follow_newest(stack, store, keys_of[d.robot], d)
                stack.run_day(day)
                # In lockstep the next day must start on this day's reflection, however
                # long it takes here (a version landing mid-day would change that day).
                wait = 900 if cfg.lockstep else 120
                for d in stack.desks:
                    key = keys_of[d.robot]
                    reflected = _wait_version(store, key, f"reflection after day {day}", wait)
                    if not reflected:
                        echo(f"day {day} of {d.robot} was not reflected within {wait} s (see the reflector's log)")  # fmt: skip
                    row = {
                        "day": day,
                        **({"robot": d.robot, "user": d.user} if several else {}),
                        **score_day(stack.days_dir(d) / f"day_{day:02d}", logs[d.robot].day(day)),
                        "wall_s": time.monotonic() - t0,
                    }
                    try:
                        v = store.get(key)
                        row["memory_version"], row["memory_rules"] = (
                            v.info.version,
                            v.memory.n_rules,
                        )
                    except NotFound:
                        row["memory_version"], row["memory_rules"] = 0, 0
                    row["reflected"] = reflected
                    rows.append(row)
                    echo(("  " + d.robot + " " if several else "") + _row_line(row))
            for sub in subs:
                sub.undeclare()
        store.close()
    finally:
        codes = stack.stop()
        (cfg.out / "demo.json").write_text(
            json.dumps({"days": rows, "exit_codes": codes}, indent=1)
        )
    return rows


def _row_line(row: dict) -> str:
    ffd = row["first_fire_delay_s"]
    return (
        f"day {row['day']}: P {row['precision']:.2f}  R {row['recall']:.2f}  F1 {row['f1']:.2f}  "
        f"NO_ACT F1 {row['no_act_f1']:.2f}  first-fire {'-' if ffd is None else f'{ffd:.1f} s'}  "
        f"robot did {row['robot_tasks_done']} tasks, person undid {row['person_undid']}  "
        f"memory v{row['memory_version']} ({row['memory_rules']} rules)  [{row['wall_s']:.0f} s]"
    )

"""The compose deployment, run for real (``make compose-smoke``; deploy/compose_smoke.sh).

Steps, each timed: make the local base (deploy/make_base.sh) unless PAM_BASE_IMAGE names
one; build the image; bad input (the router without its TLS certificates, robot-sim with an
unknown routine: each exits 2 with a one-line reason, printed here; the router's TLS port
taken on the host: the engine refuses to start it, its line printed too); bring the CPU profile
up in depends_on order, waiting for every health check; one simulated day, killing the
predictor's container (SIGKILL) mid-day: it is restarted and healthy again and the day goes
on; the reflector wrote a new memory version and the day's recording is in the ``runs``
volume; ``compose stop`` (SIGTERM): every container exited 0; then the memory service on
the 'postgres' profile's database (the PostgreSQL image built from Debian's packages,
deploy/postgres): three versions written through it survive a kill -9 of PostgreSQL and a
``down``/``up`` (skip with --no-postgres); ``compose down -v``.

Engines: podman with podman-compose, or docker with docker compose. Exit 0 when every step
passed, 1 when a check failed (with its reason), 2 for bad usage, 3 when the engine
cannot start a container here (nothing tested).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import yaml

DEPLOY = Path(__file__).resolve().parent
ROOT = DEPLOY.parent
PROJECT = "pam"
LOCAL_BASE = "localhost/pam-base:3.12"
steps: list[tuple[str, float]] = []


class Failed(Exception):
    """A check of the smoke test failed: its one-line reason."""


class NoEngine(Exception):
    """The engine cannot start a container on this machine (exit 3: nothing was tested)."""


def say(msg: str) -> None:
    print(f"compose-smoke: {msg}", flush=True)


def run(cmd: list[str], *, check: bool = True, timeout: float = 900, **kw) -> str:
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)
    if check and p.returncode != 0:
        tail = (p.stderr or p.stdout).strip().splitlines()[-3:]
        raise Failed(f"`{' '.join(cmd[:4])} ...` exited {p.returncode}: {' | '.join(tail)}")
    return p.stdout


def wait_for(what: str, cond: Callable[[], bool], timeout: float, every: float = 2.0) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise Failed(f"timed out after {timeout:.0f} s waiting for {what}")
        time.sleep(every)


class Step:
    def __init__(self, name: str) -> None:
        self.name = name

    def __enter__(self) -> Step:
        self.t0 = time.monotonic()
        say(f"== {self.name}")
        return self

    def __exit__(self, *exc) -> None:
        dt = time.monotonic() - self.t0
        steps.append((self.name, dt))
        say(f"   {self.name}: {dt:.1f} s{' (failed)' if exc[0] else ''}")


class Engine:
    """The container engine and its compose front end, for project ``pam``."""

    def __init__(self, kind: str, env: dict[str, str]) -> None:
        self.kind, self.env = kind, env
        here = Path(sys.executable).parent
        self.compose_cmd = (
            [str(here / "podman-compose")] if kind == "podman" else ["docker", "compose"]
        )

    def __call__(self, *args: str, **kw) -> str:
        return run([self.kind, *args], env=self.env, **kw)

    def compose(self, *args: str, env: dict[str, str] | None = None, **kw) -> str:
        cmd = [*self.compose_cmd, "-p", PROJECT, "-f", str(DEPLOY / "compose.yaml"), *args]
        return run(cmd, env={**self.env, **(env or {})}, cwd=DEPLOY, **kw)

    def container(self, service: str) -> str:
        ids = self(
            "ps", "-a", "-q",
            "--filter", f"label=com.docker.compose.project={PROJECT}",
            "--filter", f"label=com.docker.compose.service={service}",
        ).split()  # fmt: skip
        if not ids:
            raise Failed(f"no container for service {service}")
        return ids[0]

    def state(self, service: str) -> dict:
        return json.loads(self("inspect", self.container(service)))[0]["State"]

    def healthy(self, service: str) -> bool:
        state = self.state(service)
        if state.get("Status") != "running":
            raise Failed(f"{service} is {state.get('Status')} (exit {state.get('ExitCode')}): "
                         f"{self.last_line(service)}")  # fmt: skip
        if self.kind == "podman":  # no systemd timers here to run the checks: run them now
            p = subprocess.run(["podman", "healthcheck", "run", self.container(service)],
                               env=self.env, capture_output=True, text=True, timeout=60)  # fmt: skip
            return p.returncode == 0
        return (state.get("Health") or {}).get("Status") == "healthy"

    def logs(self, service: str) -> str:
        p = subprocess.run([self.kind, "logs", self.container(service)], env=self.env,
                           capture_output=True, text=True, timeout=60)  # fmt: skip
        return p.stdout + p.stderr

    def last_line(self, service: str) -> str:
        lines = [ln for ln in self.logs(service).splitlines() if ln.strip()]
        errors = [ln for ln in lines if "error" in ln.lower()]
        return (errors or lines or ["(empty log)"])[-1].strip()


def tiers(config: dict, services: list[str]) -> list[list[str]]:
    """The services in start order: each tier depends only on the tiers before it."""
    deps = {s: set(config["services"][s].get("depends_on") or ()) & set(services) for s in services}
    out, done = [], set()
    while len(done) < len(services):
        tier = sorted(s for s in services if s not in done and deps[s] <= done)
        if not tier:
            raise Failed(f"depends_on has a cycle among {sorted(set(services) - done)}")
        out.append(tier)
        done |= set(tier)
    return out


def bad_input(eng: Engine, service: str, env: dict[str, str], why: str) -> None:
    """``compose run`` ``service`` with a wrong variable: it must exit 2 with one line."""
    p = subprocess.run(
        [*eng.compose_cmd, "-p", PROJECT, "-f", str(DEPLOY / "compose.yaml"),
         "run", "--rm", "--no-deps", service],
        env={**eng.env, **env}, cwd=DEPLOY, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    lines = [ln.strip() for ln in (p.stdout + p.stderr).splitlines() if "pam: error:" in ln]
    if not lines:
        raise Failed(f"{why}: {service} printed no 'pam: error:' line (exit {p.returncode})")
    say(f"   {why}: {service} says: {lines[0]}")
    if p.returncode != 2:
        raise Failed(f"{why}: {service} exited {p.returncode}, not 2")


def port_taken(eng: Engine) -> None:
    """The router's TLS port already taken on the host: the engine refuses to start it."""
    with socket.socket() as held:
        held.bind(("0.0.0.0", 0))
        held.listen()
        port = held.getsockname()[1]
        p = subprocess.run(
            [*eng.compose_cmd, "-p", PROJECT, "-f", str(DEPLOY / "compose.yaml"),
             "up", "-d", "--no-deps", "zenoh"],
            env={**eng.env, "PAM_ZENOH_TLS_PORT": str(port)}, cwd=DEPLOY,
            capture_output=True, text=True, timeout=300,
        )  # fmt: skip
    eng.compose("down", "-v", check=False)
    lines = [ln.strip() for ln in (p.stdout + p.stderr).splitlines() if "already in use" in ln]
    if not lines:
        raise Failed(f"port {port} taken: zenoh started anyway or said nothing about it")
    say(f"   port taken: the engine says: {lines[0]}")


def memory_versions(eng: Engine, user: str) -> tuple[int, str]:
    """How many versions ``user``'s memories have in all (asked inside the memory
    container) and who wrote the latest ones."""
    out = eng("exec", eng.container("memory"), "pam", "memory", "--addr", "127.0.0.1:50051",
              "--json", "list", user)  # fmt: skip
    rows = json.loads(out or "[]")
    total = sum(int(r["latest"]["version"]) for r in rows)
    return total, ", ".join(
        sorted(
            {f"{r['name']}@{r['latest']['version']} by {r['latest'].get('author')}" for r in rows}
        )
    )


def recordings(eng: Engine) -> list[str]:
    """Files under /runs/recorded in the ``runs`` volume, read through the volume's mount."""
    vol = json.loads(eng("volume", "inspect", f"{PROJECT}_runs"))[0]["Mountpoint"]
    base = Path(vol) / "recorded"
    return sorted(str(p.relative_to(base)) for p in base.rglob("*") if p.is_file())


NEED_GIB = 22


def prune_ours(eng: Engine) -> None:
    """Remove the untagged images of earlier builds of this project (label in the Dockerfile)."""
    out = eng("image", "prune", "-f", "--filter", "label=org.pam.project=pam", check=False)
    if gone := [ln for ln in out.splitlines() if ln.strip()]:
        say(f"   removed {len(gone)} untagged image(s) of earlier builds")


def free_gib(eng: Engine) -> tuple[str, float]:
    """Where the engine keeps its layers, and the GiB free there."""
    fmt = "{{.Store.GraphRoot}}" if eng.kind == "podman" else "{{.DockerRootDir}}"
    where = eng("info", "--format", fmt, check=False).strip() or "/"
    path = Path(where)
    while not path.exists():
        path = path.parent
    return where, shutil.disk_usage(path).free / 2**30


def smoke(args: argparse.Namespace, eng: Engine) -> None:
    env = eng.env
    if not args.base:
        with Step("base image (deploy/make_base.sh)"):
            if subprocess.run([eng.kind, "image", "exists", LOCAL_BASE], env=env).returncode:
                run([str(DEPLOY / "make_base.sh"), LOCAL_BASE], env=env, timeout=1800)
            else:
                say(f"   {LOCAL_BASE} is already there")
    base = args.base or LOCAL_BASE
    probe = subprocess.run([eng.kind, "run", "--rm", base, "true"], env=env, capture_output=True,
                           text=True, timeout=300)  # fmt: skip
    if probe.returncode != 0:
        raise NoEngine(f"{eng.kind} cannot start a container from {base}: "
                       f"{(probe.stderr.strip().splitlines() or [''])[-1]}")  # fmt: skip
    with Step("build the image"):
        prune_ours(eng)
        free = free_gib(eng)
        say(f"   {free[1]:.1f} GiB free under {free[0]}")
        try:
            # --force-rm: a failed step's working container goes too (else it keeps its layer,
            # ~7 GB for the dependency step, on disk until someone removes it by hand)
            eng("build", "--force-rm", "-f", str(DEPLOY / "Dockerfile"), "--target", "base",
                "--build-arg", f"BASE={base}", "-t", env["PAM_IMAGE"], str(ROOT), timeout=3600)  # fmt: skip
        except Failed as exc:
            if "no space left on device" in str(exc):
                where, left = free_gib(eng)
                raise Failed(
                    f"the build ran out of disk ({left:.1f} GiB free under {where} now, "
                    f"{free[1]:.1f} before): rebuilding the dependency layer needs about "
                    f"{NEED_GIB} GiB (the layer, its copy while committed, and the image)"
                ) from None
            raise
        size = eng("image", "inspect", "--format", "{{.Size}}", env["PAM_IMAGE"]).strip()
        say(f"   {env['PAM_IMAGE']}: {int(size) / 1e9:.2f} GB")
        prune_ours(eng)  # the image this build replaced, now untagged
    certs = Path(tempfile.mkdtemp(prefix="pam-certs-"))
    empty = Path(tempfile.mkdtemp(prefix="pam-nocerts-"))
    run([str(DEPLOY / "zenoh/make_certs.sh"), "zenoh"], env={**env, "PAM_CERTS_DIR": str(certs)})
    for d in (certs, empty):
        d.chmod(0o755)
    for f in certs.iterdir():  # as deploy/README.md says: the image's user reads the key
        f.chmod(0o644 if not f.name.endswith("-key.pem") else 0o600)
    os.chown(certs / "router-key.pem", 10001, -1)
    env["PAM_ZENOH_CERTS"] = str(certs)
    eng.compose("down", "-v", check=False)  # whatever an earlier run left
    with Step("bad input"):
        bad_input(eng, "zenoh", {"PAM_ZENOH_CERTS": str(empty)}, "no TLS certificate")
        bad_input(eng, "robot-sim", {"PAM_ROUTINE": "no_such_routine"}, "unknown routine")
        port_taken(eng)
    config = yaml.safe_load(eng.compose("config"))
    services = sorted(s for s, c in config["services"].items() if not c.get("profiles"))
    with Step("up and healthy"):
        for tier in tiers(config, services):
            eng.compose("up", "-d", "--no-deps", *tier)
            for s in tier:
                wait_for(f"{s} to be healthy", lambda s=s: eng.healthy(s), args.health_timeout)
                say(f"   {s}: healthy")
    v0, _ = memory_versions(eng, env["PAM_USER"])
    with Step("a simulated day, the predictor killed mid-day"):
        time.sleep(args.kill_after)
        if memory_versions(eng, env["PAM_USER"])[0] != v0:
            raise Failed("the day ended before the kill: lower --rate or --kill-after")
        pid = eng.state("predictor")["Pid"]
        os.kill(pid, 9)
        say(f"   killed the predictor (pid {pid}) with SIGKILL")
        wait_for("the predictor to be restarted", lambda: eng.state("predictor").get("Pid") not in (0, pid), 60, 1)  # fmt: skip
        wait_for("the predictor to be healthy again", lambda: eng.healthy("predictor"), 180)
        say("   the predictor is back and healthy")
        user = env["PAM_USER"]
        wait_for("a new memory version", lambda: memory_versions(eng, user)[0] > v0, args.day_timeout, 5)  # fmt: skip
        v1, latest = memory_versions(eng, user)
        say(f"   memory of {user}: {v0} -> {v1} versions ({latest})")
        files = recordings(eng)
        if not files:
            raise Failed("no recording under /runs/recorded in the runs volume")
        say(f"   runs volume: {len(files)} files under recorded/, e.g. {files[0]}")
    with Step("stop (SIGTERM), every container exits 0"):
        eng.compose("stop", timeout=300)
        bad = []
        for s in services:
            st = eng.state(s)
            say(f"   {s}: {st.get('Status')}, exit {st.get('ExitCode')}")
            if st.get("ExitCode") != 0:
                bad.append(f"{s} exited {st.get('ExitCode')}: {eng.last_line(s)}")
        if bad:
            raise Failed("; ".join(bad))
    if not args.no_postgres:
        postgres_phase(eng, base)


PG_IMAGE = "localhost/pam-postgres:latest"


def postgres_phase(eng: Engine, base: str) -> None:
    """The memory service on the 'postgres' profile's database: versions written through
    it survive a kill -9 of PostgreSQL (the service reconnects) and a down/up of both
    (the pg-data volume)."""
    with Step("build the PostgreSQL image (deploy/postgres)"):
        eng("build", "--force-rm", "-f", str(DEPLOY / "postgres/Dockerfile"), "--build-arg",
            f"BASE={base}", "-t", PG_IMAGE, str(DEPLOY / "postgres"), timeout=1800)  # fmt: skip
        prune_ours(eng)
    password = os.urandom(12).hex()
    pg_env = {"PAM_PG_IMAGE": PG_IMAGE, "PAM_PG_PASSWORD": password,
              "PAM_MEMORY_DB": f"postgresql://pam:{password}@postgres:5432/pam"}  # fmt: skip
    eng.env.update(pg_env)
    user = "pg-smoke"
    memory_file = ROOT / "examples/memories/fsm_day5.yaml"

    def up() -> None:
        for s in ("postgres", "memory"):
            eng.compose("--profile", "postgres", "up", "-d", "--no-deps", s)
            wait_for(f"{s} to be healthy", lambda s=s: eng.healthy(s), 180)

    def put() -> None:
        container = eng.container("memory")
        eng("cp", str(memory_file), f"{container}:/tmp/m.yaml")
        eng("exec", container, "pam", "memory", "--addr", "127.0.0.1:50051", "put", user,
            "fsm", "/tmp/m.yaml", "--reason", "smoke")  # fmt: skip

    with Step("memory on PostgreSQL: kill -9 of the database, down and up"):
        eng.compose("down", check=False)
        up()
        if "postgresql postgres:5432/pam" not in eng.logs("memory"):
            raise Failed(f"the memory service is not on PostgreSQL: {eng.last_line('memory')}")
        put()
        put()
        pid = eng.state("postgres")["Pid"]
        os.kill(pid, 9)
        say(f"   killed PostgreSQL (pid {pid}) with SIGKILL")
        wait_for("PostgreSQL to be restarted", lambda: eng.state("postgres").get("Pid") not in (0, pid), 60, 1)  # fmt: skip
        wait_for("PostgreSQL to be healthy again", lambda: eng.healthy("postgres"), 120)
        wait_for("a write through the memory service", lambda: _tried(put), 60)
        eng.compose("--profile", "postgres", "down", timeout=300)  # keeps the volumes
        up()
        versions, latest = memory_versions(eng, user)
        if versions != 3:
            raise Failed(f"{user} has {versions} versions after down and up, not 3 ({latest})")
        say(f"   {user}: 3 versions kept over a kill -9 and a down/up ({latest})")


def _tried(action: Callable[[], None]) -> bool:
    try:
        action()
    except Failed:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--engine", choices=("podman", "docker"), default=None)
    p.add_argument("--base", default=os.environ.get("PAM_BASE_IMAGE"), help="base image")
    p.add_argument("--rate", default=os.environ.get("PAM_SIM_RATE", "3"), help="sim rate")
    p.add_argument("--kill-after", type=float, default=15, help="seconds into the day")
    p.add_argument("--health-timeout", type=float, default=300)
    p.add_argument("--day-timeout", type=float, default=600)
    p.add_argument("--keep", action="store_true", help="leave the stack up (no down -v)")
    p.add_argument(
        "--no-postgres",
        action="store_true",
        help="skip the memory service on the 'postgres' profile's database",
    )
    args = p.parse_args(argv)
    kind = args.engine or ("podman" if shutil.which("podman") else "docker")
    env = dict(os.environ, PAM_DAYS="1", PAM_SIM_RATE=str(args.rate))
    env.setdefault("PAM_IMAGE", "localhost/pam:latest")
    env.setdefault("PAM_USER", "alice")
    if kind == "podman":
        env.setdefault("CONTAINERS_CONF", str(DEPLOY / "podman/containers.conf"))
    eng = Engine(kind, env)
    t0 = time.monotonic()
    status = 0
    try:
        smoke(args, eng)
    except NoEngine as exc:
        say(f"SKIPPED: {exc}")
        return 3
    except (Failed, subprocess.TimeoutExpired) as exc:
        say(f"FAILED: {exc}")
        status = 1
    finally:
        logs = ROOT / "runs/compose-smoke"
        logs.mkdir(parents=True, exist_ok=True)
        for s in (
            "zenoh",
            "memory",
            "robot-sim",
            "camera",
            "executor",
            "predictor",
            "reflector",
            "postgres",
        ):
            with contextlib.suppress(Failed):
                (logs / f"{s}.log").write_text(eng.logs(s))
        if not args.keep:
            with Step("down -v"):
                eng.compose("--profile", "postgres", "down", "-v", check=False, timeout=300)
    say("times: " + ", ".join(f"{n} {t:.0f} s" for n, t in steps))
    say(f"{'passed' if status == 0 else 'failed'} in {time.monotonic() - t0:.0f} s "
        f"(container logs in {logs.relative_to(ROOT)})")  # fmt: skip
    return status


if __name__ == "__main__":
    sys.exit(main())

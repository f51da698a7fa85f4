"""deploy/compose.yaml cannot rot: its commands are real ``pam serve NAME ...`` invocations the
CLI accepts, its variables, volumes and ports are consistent, and the memory, robot-sim and
camera containers' commands, run as local processes (hostnames -> 127.0.0.1, ports -> free
ones, container paths -> temporary folders), come up and stop on SIGTERM.

A service whose ``pam serve NAME`` is not registered yet is skipped, with a message.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import grpc
import pytest
import yaml
from pam_memory_service.cli import config_from_args

from pam.bus import keys
from pam.bus.session import ZenohConfig, open_session, subscribe
from pam.cli.main import build_parser
from pam.v1 import perception_pb2
from tests.services.conftest import Seen, alive, ep, free_port, gone, watch_health

ROOT = Path(__file__).resolve().parents[2]
DEPLOY = ROOT / "deploy"
_VAR = re.compile(r"\$\{(\w+)(?:(:?-)([^}]*))?\}")


def _dotenv() -> dict[str, str]:
    env = {}
    for line in (DEPLOY / ".env").read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            name, _, value = line.partition("=")
            env[name.strip()] = value.strip()
    return env


def interpolate(text: str, env: dict[str, str]) -> str:
    """Compose's ${VAR}, ${VAR:-default} and ${VAR-default}; KeyError if VAR is undefined."""

    def sub(m: re.Match) -> str:
        name, op, default = m.group(1), m.group(2), m.group(3)
        if name in env and not (op == ":-" and env[name] == ""):
            return env[name]
        if op:
            return default
        raise KeyError(f"${{{name}}} is neither in deploy/.env nor given a default")

    return _VAR.sub(sub, text).replace("$$", "$")


COMPOSE: dict[str, Any] = yaml.safe_load((DEPLOY / "compose.yaml").read_text())
SERVICES: dict[str, dict] = COMPOSE["services"]
ENV = _dotenv()
PAM = {name: s for name, s in SERVICES.items() if (s.get("command") or [None])[0] == "serve"}


def _command(service: dict) -> list[str]:
    cmd = service["command"]
    return [interpolate(str(a), ENV) for a in (cmd if isinstance(cmd, list) else cmd.split())]


def _strings(node: Any):
    if isinstance(node, str):
        yield node
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from _strings(k)
            yield from _strings(v)
    elif isinstance(node, list):
        for v in node:
            yield from _strings(v)


def _flag(cmd: list[str], name: str) -> list[str]:
    return [cmd[i + 1] for i, a in enumerate(cmd[:-1]) if a == name]


def test_every_variable_is_defined() -> None:
    for text in _strings(COMPOSE):
        interpolate(text, ENV)  # raises naming the variable


def test_pam_services_are_the_stack() -> None:
    assert {c[1] for c in map(_command, PAM.values())} == {
        "memory", "robot_sim", "camera", "predictor", "reflector", "executor",
    }  # fmt: skip
    for name, s in PAM.items():
        assert s["image"].startswith("${PAM_IMAGE"), name
        assert s.get("stop_signal") == "SIGTERM", name


@pytest.mark.parametrize("name", sorted(PAM))
def test_command_is_accepted_by_the_cli(name: str) -> None:
    cmd = _command(PAM[name])
    help_run = subprocess.run(
        [sys.executable, "-m", "pam.cli.main", "serve", cmd[1], "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    if help_run.returncode != 0:
        pytest.skip(f"`pam serve {cmd[1]}` is not registered yet: {help_run.stderr.strip()[-200:]}")
    if "(not installed)" in help_run.stdout:
        pytest.skip(f"the {cmd[1]} service package is not installed")
    try:
        args = build_parser().parse_args(cmd)
    except SystemExit as exc:
        pytest.fail(f"compose service {name!r}: `pam {' '.join(cmd)}` is refused (exit {exc.code})")
    assert getattr(args, "func", None) is not None


def test_volumes_ports_and_addresses_are_consistent() -> None:
    declared = set(COMPOSE.get("volumes", {}))
    used, host_ports = set(), []
    for name, s in SERVICES.items():
        for v in s.get("volumes", []):
            src = interpolate(v, ENV).split(":")[0]
            if src.startswith("."):
                assert (DEPLOY / src).exists(), f"{name}: bind mount {src} does not exist"
            else:
                assert src in declared, f"{name}: volume {src!r} is not declared"
                used.add(src)
        for p in s.get("ports", []):
            host, _, container = interpolate(p, ENV).rpartition(":")
            host_ports.append(host)
            if name in PAM:
                listen = [a.rpartition(":")[2] for a in _flag(_command(s), "--addr")]
                assert container in listen, f"{name}: port {container} is not where it listens"
        for dep in s.get("depends_on", []):
            assert dep in SERVICES, f"{name}: depends on unknown {dep!r}"
    assert used == declared, f"declared but unused volumes: {declared - used}"
    assert len(host_ports) == len(set(host_ports)), f"a host port is published twice: {host_ports}"
    assert "memory-db" in {interpolate(v, ENV).split(":")[0] for v in SERVICES["memory"]["volumes"]}
    router = (DEPLOY / "zenoh/router.json5").read_text()
    for name, s in PAM.items():
        cmd = _command(s)
        for endpoint in _flag(cmd, "--zenoh-connect"):
            proto, _, hostport = endpoint.partition("/")
            host, _, port = hostport.rpartition(":")
            assert host in SERVICES and f"{proto}/0.0.0.0:{port}" in router, (name, endpoint)
        for flag in ("--memory", "--executor"):
            for addr in _flag(cmd, flag):
                host, _, port = addr.rpartition(":")
                assert host in SERVICES, f"{name}: {flag} {addr}: no service {host!r}"
                assert f"0.0.0.0:{port}" in _flag(_command(SERVICES[host]), "--addr"), (name, addr)


def _published(port: str | dict) -> tuple[str, str, str]:
    """(host IP, host port, container port) of a ``ports:`` entry; host IP '' means all."""
    if isinstance(port, dict):  # the long syntax
        return str(port.get("host_ip", "")), str(port.get("published", "")), str(port["target"])
    parts = interpolate(str(port), ENV).split(":")
    if len(parts) == 1:
        return "", "", parts[0]
    if len(parts) == 2:
        return "", parts[0], parts[1]
    return ":".join(parts[:-2]).strip("[]"), parts[-2], parts[-1]


def test_grpc_ports_are_published_on_loopback_only() -> None:
    # A gRPC service's writes are open without a token (the executor has none at all), so
    # its port may leave the host only by a deliberate edit, never by default.
    grpc_ports = []
    for name, s in PAM.items():
        listen = {a.rpartition(":")[2] for a in _flag(_command(s), "--addr")}
        for port in s.get("ports", []):
            host_ip, published, container = _published(port)
            if container.split("/")[0] in listen:
                grpc_ports.append(f"{name}:{published}")
                assert host_ip == "127.0.0.1", f"{name}: gRPC port {port!r} is not on loopback"
    assert grpc_ports == ["memory:50051"]
    assert _published("127.0.0.1:${PAM_MEMORY_PORT:-50051}:50051") == (
        "127.0.0.1",
        "50051",
        "50051",
    )
    assert _published("50051:50051")[0] == "" and _published({"target": 1})[0] == ""


def test_vllm_block_serves_qwen_on_a_gpu() -> None:
    v = SERVICES["vllm"]
    cmd = [interpolate(str(a), ENV) for a in v["command"]]
    assert _flag(cmd, "--reasoning-parser") == ["qwen3"] and "Qwen/" in _flag(cmd, "--model")[0]
    devices = v["deploy"]["resources"]["reservations"]["devices"]
    assert devices[0]["driver"] == "nvidia" and "gpu" in devices[0]["capabilities"]
    assert "gpu" in v.get("profiles", [])


def test_zenoh_configs_parse() -> None:
    import zenoh

    assert zenoh.Config.from_file(str(DEPLOY / "zenoh/router.json5")).get_json("mode") == '"router"'
    assert zenoh.Config.from_file(str(DEPLOY / "zenoh/client.json5")).get_json("mode") == '"client"'


# --- the containers' commands as local processes ------------------------------------------


def _local(name: str, router_port: int, ports: dict[str, int], tmp: Path) -> tuple[list[str], dict]:
    """The service's command and environment with hostnames, ports and paths made local."""
    s = SERVICES[name]
    mounts = []
    for v in s.get("volumes", []):
        src, dst = interpolate(v, ENV).split(":")[:2]
        host = (DEPLOY / src).resolve() if src.startswith(".") else tmp / src
        if not src.startswith("."):
            host.mkdir(parents=True, exist_ok=True)
        mounts.append((dst, host))
    out = []
    for arg in _command(s):
        arg = re.sub(r"tcp/zenoh:\d+", f"tcp/127.0.0.1:{router_port}", arg)
        arg = re.sub(r"^0\.0\.0\.0:\d+$", f"127.0.0.1:{ports[name]}", arg)
        if (m := re.match(r"^([\w-]+):(\d+)$", arg)) and m.group(1) in ports:
            arg = f"127.0.0.1:{ports[m.group(1)]}"
        for dst, host in mounts:
            if arg == dst or arg.startswith(dst + "/"):
                arg = str(host) + arg[len(dst) :]
        out.append(arg)
    env = {k: interpolate(str(v), ENV) for k, v in (s.get("environment") or {}).items()}
    return out, env


@pytest.mark.slow
def test_memory_robot_sim_and_camera_come_up_and_stop(spawn, tmp_path: Path) -> None:
    from pam.memory.client import RemoteMemoryStore

    router_port = free_port()
    ports = {n: free_port() for n in SERVICES}
    robot = ENV["PAM_ROBOT"]
    with open_session(ZenohConfig(mode="router", listen=(ep(router_port),))) as router:
        health = watch_health(router, robot)
        feed = Seen()
        subscribe(router, keys.CAMERA_FEED.key(robot), perception_pb2.Frame, feed.add)
        procs = {}
        for name in ("memory", "robot-sim", "camera"):
            args, env = _local(name, router_port, ports, tmp_path)
            procs[name] = spawn(name, *args, env=env)
        for name, service in (("robot-sim", "robot_sim"), ("camera", "camera")):
            assert health.wait(alive(health, f"pam/{robot}/health/{service}"), 40), procs[
                name
            ].output()
        assert feed.wait(lambda xs: len(xs) >= 1, 40), procs["camera"].output()
        # The memory service has no Zenoh token: wait for its gRPC channel, then call it.
        address = f"127.0.0.1:{ports['memory']}"
        with grpc.insecure_channel(address) as channel:
            grpc.channel_ready_future(channel).result(timeout=30)
        with RemoteMemoryStore(address) as store:
            assert list(store.list()) == []
        for name, p in procs.items():
            assert p.terminate() == 0, f"{name} did not stop cleanly: {p.output()}"
        assert health.wait(gone(health, f"pam/{robot}/health/robot_sim"), 10)
        assert health.wait(gone(health, f"pam/{robot}/health/camera"), 10)
    assert (tmp_path / "memory-db/memory.db").exists()  # the DB lives on the named volume


# --- health checks, start order, restarts, the router (issue 17) ---------------------------


def _health_test(name: str) -> list[str]:
    test = [interpolate(str(a), ENV) for a in SERVICES[name]["healthcheck"]["test"]]
    assert test[:4] == ["CMD", "python", "-m", "pam.healthcheck"], (name, test)
    return test[4:]


def test_every_service_has_a_health_check_restart_and_healthy_dependencies() -> None:
    for name, s in SERVICES.items():
        if s.get("profiles"):
            continue  # vllm: its image's own server
        assert s.get("restart") in ("unless-stopped", "always", "on-failure"), name
        kind, *args = _health_test(name)
        assert len(args) == {"grpc": 1, "router": 1, "token": 2}[kind], (name, args)
        if kind == "grpc":  # memory and executor: their own gRPC port
            assert args[0].rpartition(":")[2] in {
                a.rpartition(":")[2] for a in _flag(_command(s), "--addr")
            }, name
        elif kind == "token":  # the token the service declares, on the router it uses
            assert args[0] in _flag(_command(s), "--zenoh-connect"), name
            service = _command(s)[1]
            assert args[1] == f"pam/{ENV['PAM_ROBOT']}/health/{service}", name
        else:
            assert name == "zenoh" and kind == "router", name
        deps = s.get("depends_on") or {}
        assert isinstance(deps, dict), f"{name}: depends_on needs conditions"
        for dep, cond in deps.items():
            assert cond == {"condition": "service_healthy"}, (name, dep)
            assert "healthcheck" in SERVICES[dep], (name, dep)


def test_the_simulated_day_starts_after_the_stack_is_listening() -> None:
    # robot_sim owns the clock: it starts last, so the camera records and System 2 sees
    # the whole day; every service but memory waits for the router.
    assert set(SERVICES["robot-sim"]["depends_on"]) == {
        "zenoh", "camera", "executor", "predictor", "reflector",
    }  # fmt: skip
    for name in PAM:
        assert name == "memory" or "zenoh" in SERVICES[name]["depends_on"], name


def test_router_runs_router_json5_from_the_stack_image() -> None:
    z = SERVICES["zenoh"]
    assert z["image"].startswith("${PAM_IMAGE") and z["entrypoint"][-1] == "pam.bus.router"
    assert z["command"] == ["--config", "/etc/zenoh/router.json5"]


def test_router_without_its_certificates_exits_2_with_one_line(tmp_path: Path) -> None:
    port, tls = free_port(), free_port()
    text = (DEPLOY / "zenoh/router.json5").read_text()
    text = text.replace("/etc/zenoh/certs", str(tmp_path / "missing"))
    text = text.replace("tcp/0.0.0.0:7447", f"tcp/127.0.0.1:{port}")
    cfg = tmp_path / "router.json5"
    cfg.write_text(text.replace("tls/0.0.0.0:7448", f"tls/127.0.0.1:{tls}"))
    p = subprocess.run(
        [sys.executable, "-m", "pam.bus.router", "--config", str(cfg)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pam: error: zenoh router: "), p.stderr
    assert "TLS" in lines[0] and ".rs:" not in lines[0], lines[0]


def test_router_health_check_sees_the_router_come_and_go(tmp_path: Path) -> None:
    from pam.healthcheck import main as healthcheck

    port = free_port()
    assert healthcheck(["--timeout", "1", "router", ep(port)]) == 1
    router = subprocess.Popen(
        [sys.executable, "-m", "pam.bus.router", "--listen", ep(port)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert "listening" in router.stdout.readline()
        assert healthcheck(["router", ep(port)]) == 0
        assert healthcheck(["--timeout", "1", "token", ep(port), "pam/x/health/none"]) == 1
        with open_session(ZenohConfig(connect=(ep(port),))) as s:
            token = s.liveliness().declare_token("pam/x/health/thing")
            assert healthcheck(["token", ep(port), "pam/x/health/thing"]) == 0
            token.undeclare()
    finally:
        router.terminate()
        assert router.wait(10) == 0
    assert healthcheck(["--timeout", "1", "grpc", f"127.0.0.1:{free_port()}"]) == 1


def test_image_builds_from_a_base_argument_and_the_cpu_extras() -> None:
    build = COMPOSE["x-pam-service"]["build"]
    assert build["target"] == "base" and build["dockerfile"] == "deploy/Dockerfile"
    assert interpolate(build["args"]["BASE"], ENV) == "python:3.12-slim"
    dockerfile = (DEPLOY / "Dockerfile").read_text()
    assert "ARG BASE=python:3.12-slim\nFROM ${BASE} AS base" in dockerfile
    extras = re.search(r"^ARG EXTRAS=(\S+)$", dockerfile, re.M).group(1).split(",")
    import tomllib

    optional = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    assert set(extras) <= set(optional) and "lerobot" not in extras  # lerobot: its own target
    assert not any("lerobot" in d for e in extras for d in optional[e])
    assert any(d.startswith("torch") for d in optional["embed"])  # the embedded System 2


def test_an_unknown_routine_in_the_compose_variables_is_exit_2_with_one_line() -> None:
    cmd = [a if a != ENV["PAM_ROUTINE"] else "no_such_routine" for a in _command(PAM["robot-sim"])]
    cmd = [a for a in cmd if a != "--hold"][:4]  # serve robot_sim --routine no_such_routine
    p = subprocess.run(
        [sys.executable, "-m", "pam.cli.main", *cmd], capture_output=True, text=True, timeout=60
    )
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "no routine file 'no_such_routine'" in lines[0], p.stderr


def test_the_postgres_profile_backs_the_memory_service() -> None:
    pg = SERVICES["postgres"]
    assert pg["profiles"] == ["postgres"] and "ports" not in pg  # the compose network only
    assert "pg_isready" in pg["healthcheck"]["test"]
    assert any(v.startswith("pg-data:") for v in pg["volumes"])
    env = {**ENV, "PAM_MEMORY_DB": "postgresql://pam:pw@postgres:5432/pam"}
    cmd = [interpolate(str(a), env) for a in SERVICES["memory"]["command"]]
    config = config_from_args(build_parser().parse_args(cmd))
    assert config.db == "postgresql://pam:pw@postgres:5432/pam"
    assert config.db_label == "postgresql postgres:5432/pam"  # never the password

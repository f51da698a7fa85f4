"""The stack on four machines that share no disk, joined by a switch (network namespaces).

hub: the Zenoh router (mutual TLS only) and the memory service (TLS, a write token);
robot: robot_sim, the camera (its recordings stay on this host) and the executor;
brain: the predictor; night: the reflector. Every process runs in its host's namespace
with the other hosts' folders hidden, so the reflector can only get the camera's day over
the bus, and every call crosses the switch (no loopback shortcut between hosts).

Day 1 runs end to end: the predictor decides from the feed, the reflector fetches the
recording and writes version 1 over TLS. During day 2 the brain's cable is pulled for a
few seconds: the predictor is back on the bus and deciding after it, and day 2 is
reflected too.
"""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import pytest

from pam.bus import keys
from pam.bus.session import RECONNECT, ZenohConfig, open_session, subscribe
from pam.demo.processes import Proc, pam_cmd
from pam.demo.stack import _wait_version
from pam.memory.client import RemoteMemoryStore
from pam.memory.store import MemoryKey
from pam.v1 import decision_pb2
from tests.netns import Network

pytestmark = pytest.mark.skipif(
    (why := Network.unavailable()) is not None, reason=f"no separate hosts: {why}"
)

ROBOT, KEY, TOKEN = "lab", MemoryKey("ann", "fsm"), "s3cret"
HOSTS = ["hub", "robot", "brain", "night"]


def _certs(out: Path, hub_ip: str, clients: list[str]) -> None:
    """A private CA, the hub's certificate (for its IP) and one client certificate each."""
    out.mkdir(parents=True)

    def run(*args: str) -> None:
        subprocess.run(["openssl", *args], cwd=out, check=True, capture_output=True)

    run("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
        "-days", "2", "-subj", "/CN=pam-test-ca", "-keyout", "ca-key.pem", "-out", "ca.pem")  # fmt: skip
    for name, san in [("hub", f"IP:{hub_ip}"), *((c, f"DNS:{c}") for c in clients)]:
        (out / f"{name}.ext").write_text(f"subjectAltName={san}\n")
        run("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
            "-subj", f"/CN={name}", "-keyout", f"{name}-key.pem", "-out", f"{name}.csr")  # fmt: skip
        run("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca-key.pem",
            "-CAcreateserial", "-days", "2", "-extfile", f"{name}.ext", "-out", f"{name}.pem")  # fmt: skip


def _tls(folder: Path, name: str, role: str) -> dict:
    certs = folder / "certs"
    return {
        "root_ca_certificate": f"{certs}/ca.pem",
        f"{role}_certificate": f"{certs}/{name}.pem",
        f"{role}_private_key": f"{certs}/{name}-key.pem",
    }


def _zenoh_client(folder: Path, hub_ip: str, name: str) -> Path:
    """A Zenoh client config: mutual TLS to the hub's router, certificates on this host."""
    never = {"router": False, "peer": False, "client": False}
    cfg = {
        "mode": "client",
        "scouting": {"multicast": {"enabled": False}},
        "connect": {
            "endpoints": [f"tls/{hub_ip}:7448"],
            "timeout_ms": {"router": -1, "peer": -1, "client": -1},
            "exit_on_failure": never,
            "retry": RECONNECT,  # as deploy/zenoh/client.json5: back within a second
        },
        "transport": {
            "link": {
                "tx": {"lease": 2000},
                # enable_mtls: without it the client presents no certificate at all
                "tls": {**_tls(folder, name, "connect"), "enable_mtls": True},
            }
        },
    }
    path = folder / "zenoh.json5"
    path.write_text(json.dumps(cfg))
    return path


def _router(folder: Path, hub_ip: str) -> Path:
    tls = {**_tls(folder, "hub", "listen"), "enable_mtls": True}
    cfg = {
        "mode": "router",
        "scouting": {"multicast": {"enabled": False}},
        "listen": {"endpoints": [f"tls/{hub_ip}:7448"]},
        "transport": {"link": {"tx": {"lease": 2000}, "tls": tls}},
    }
    path = folder / "router.json5"
    path.write_text(json.dumps(cfg))
    return path


class Lab:
    """The four hosts and their long-lived services."""

    def __init__(self, root: Path) -> None:
        self.net = Network(HOSTS, root, private=["ca", "observer"])
        self.procs: list[Proc] = []
        hub = self.hub = self.net.addr["hub"]
        _certs(root / "ca", hub, [h for h in HOSTS if h != "hub"] + ["observer"])
        for host in [*HOSTS, "observer"]:  # each machine gets the CA and its own key only
            (root / host / "certs").mkdir(parents=True, exist_ok=True)
            for f in ("ca.pem", f"{host}.pem", f"{host}-key.pem"):
                (root / host / "certs" / f).write_bytes((root / "ca" / f).read_bytes())
        self.observer_zenoh = _zenoh_client(root / "observer", hub, "observer")
        self.memory_addr = f"{hub}:50051"
        self.executor_addr = f"{self.net.addr['robot']}:50061"

    def start(self, host: str, name: str, argv: list[str], ready: str | None) -> Proc:
        log = self.net.root / "logs" / f"{name}.log"
        proc = Proc(name, self.net.command(host, argv), log, ready).start()
        self.procs.append(proc)
        return proc

    def zenoh(self, host: str) -> list[str]:
        cfg = _zenoh_client(self.net.folder(host), self.hub, host)
        return ["--zenoh-config", str(cfg), "--robot", ROBOT]

    def up(self) -> None:
        hub = self.net.folder("hub")
        self.start("hub", "router", [pam_cmd()[0], "-m", "pam.bus.router", "--config",
                   str(_router(hub, self.hub))], "listening").wait_ready(60)  # fmt: skip
        self.start("hub", "memory", pam_cmd("serve", "memory", "--db", str(hub / "memory.db"),
                   "--addr", self.memory_addr, "--token", TOKEN, "--tls-cert",
                   str(hub / "certs/hub.pem"), "--tls-key", str(hub / "certs/hub-key.pem")),
                   "listening").wait_ready(60)  # fmt: skip
        ca = "certs/ca.pem"  # relative: each process runs in its host's folder
        services = [
            self.start("robot", "executor", pam_cmd("serve", "executor", "--addr",
                       self.executor_addr, "--world", "robot_sim", "--scenario", "scenario_a",
                       *self.zenoh("robot")), "listening"),
            self.start("robot", "camera", pam_cmd("serve", "camera", "--source", "zenoh",
                       "--record-dir", "recordings", "--catalog", "scenario_a",
                       *self.zenoh("robot")), "camera running"),
            self.start("brain", "predictor", pam_cmd("serve", "predictor", "--routine",
                       "scenario_a", "--memory-addr", self.memory_addr, "--memory-tls-ca", ca,
                       "--memory-user", KEY.user, "--memory-name", KEY.name, "--executor-addr",
                       self.executor_addr, *self.zenoh("brain")), "running"),
            self.start("night", "reflector", pam_cmd("serve", "reflector", "--memory-addr",
                       self.memory_addr, "--memory-tls-ca", ca, "--memory-token", TOKEN,
                       "--memory-user", KEY.user, "--memory-name", KEY.name, "--routine",
                       "scenario_a", *self.zenoh("night")), "running"),
        ]  # fmt: skip
        for p in services:
            p.wait_ready(120)

    def day(self, d: int, steps: int) -> Proc:
        return self.start("robot", f"robot_sim_day{d}", pam_cmd("serve", "robot_sim",
                          "--routine", "scenario_a", "--day", str(d), "--days", "1", "--seed",
                          "3", "--rate", "10", "--max-steps", str(steps), "--render",
                          "96x72", "--out", "days", *self.zenoh("robot")), None)  # fmt: skip

    def memory(self) -> RemoteMemoryStore:
        return RemoteMemoryStore(
            self.memory_addr, tls_ca=self.net.root / "observer/certs/ca.pem", timeout=5
        )

    def close(self) -> None:
        for p in reversed(self.procs):
            p.stop(5)
        self.net.close()


def _wait_reflected(store: RemoteMemoryStore, day: int, timeout: float) -> bool:
    return _wait_version(store, KEY, f"reflection after day {day}", timeout)


def test_a_day_on_four_hosts_and_a_pulled_cable(tmp_path: Path) -> None:
    lab = Lab(tmp_path)
    decisions: list[tuple[float, int, float]] = []  # (wall, day, t_s)
    try:
        lab.up()
        cfg = ZenohConfig(config_file=str(lab.observer_zenoh))
        with open_session(cfg) as bus, lab.memory() as store:
            sub = subscribe(
                bus,
                keys.DECISION.key(ROBOT),
                decision_pb2.Decision,
                lambda m: decisions.append((time.monotonic(), m.time.day, m.time.t_s)),
            )
            assert lab.day(1, 300).popen.wait(240) == 0
            assert _wait_reflected(store, 1, 120), "day 1 was not reflected"
            assert any(d == 1 for _, d, _ in decisions), "the predictor decided nothing on day 1"
            night = (tmp_path / "logs/reflector.log").read_text()
            assert "day 1: fetched day_01 over the bus" in night, night[-2000:]

            sim = lab.day(2, 1000)  # 10 s of wall time at least: the cut, and 4 s or more after it
            deadline = time.monotonic() + 60
            while not any(d == 2 for _, d, _ in decisions) and time.monotonic() < deadline:
                time.sleep(0.2)
            lab.net.cut("brain")
            cut = time.monotonic()
            time.sleep(5.0)  # beyond the 2 s lease: the router and the predictor part
            lab.net.restore("brain")
            restored = time.monotonic()
            assert sim.popen.wait(300) == 0
            assert _wait_reflected(store, 2, 120), "day 2 was not reflected"
            sub.undeclare()
        during = [t for wall, d, t in decisions if cut + 0.5 < wall < restored]
        assert not during, f"decisions crossed a pulled cable: {during}"
        after = [t for wall, d, t in decisions if d == 2 and wall > restored + 1.0]
        assert after, "the predictor never decided again after its cable came back"
    finally:
        lab.close()

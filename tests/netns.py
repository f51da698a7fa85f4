"""Hosts made of Linux network namespaces, for tests that need separate machines.

``Network`` makes one namespace per host, each with its own ``eth0`` and address on
10.<net>.0.0/24, all joined by a bridge that lives in a namespace of its own (the switch),
plus an ``observer`` address in the test's own namespace. ``command(host, argv)`` runs a
program on a host, in a private mount namespace where every other host's folder is hidden
under an empty tmpfs: hosts share no files. ``cut(host)``/``restore(host)`` pull and put
back its cable. Needs root and ``ip``/``unshare``; ``Network.unavailable()`` says why not.
"""

from __future__ import annotations

import os
import secrets
import shutil
import subprocess
from pathlib import Path


def _ip(*args: str) -> None:
    done = subprocess.run(["ip", *args], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {done.stderr.strip()}")


class Network:
    """Hosts named ``names`` at 10.<net>.0.11, .12, ...; the test itself at 10.<net>.0.1."""

    def __init__(
        self, names: list[str], root: Path, net: int = 77, private: list[str] = ()
    ) -> None:
        self.tag = secrets.token_hex(2)
        self.switch = f"pamsw{self.tag}"
        self.root = root
        self.names = list(names)
        self.private = list(private)  # folders of root no host may see (the test's own)
        self.addr = {n: f"10.{net}.0.{11 + i}" for i, n in enumerate(names)}
        self.observer = f"10.{net}.0.1"
        self.ns: dict[str, str] = {}
        self._ports: dict[str, str] = {}
        try:
            _ip("netns", "add", self.switch)
            _ip("-n", self.switch, "link", "add", "br0", "type", "bridge")
            _ip("-n", self.switch, "link", "set", "br0", "up")
            for i, name in enumerate(names):
                ns = f"pam{self.tag}{i}"
                _ip("netns", "add", ns)
                self.ns[name] = ns
                self._plug(f"v{self.tag}{i}", ns, self.addr[name])
                (root / name).mkdir(parents=True, exist_ok=True)
            self._plug(f"v{self.tag}o", None, self.observer)
        except Exception:
            self.close()
            raise

    def _plug(self, port: str, ns: str | None, addr: str) -> None:
        """A veth cable from the switch's bridge to ``ns`` (None: the test's namespace)."""
        end = f"{port}e"
        _ip("link", "add", port, "type", "veth", "peer", "name", end)
        _ip("link", "set", port, "netns", self.switch)
        _ip("-n", self.switch, "link", "set", port, "master", "br0")
        _ip("-n", self.switch, "link", "set", port, "up")
        if ns is None:
            _ip("addr", "add", f"{addr}/24", "dev", end)
            _ip("link", "set", end, "up")
            return
        _ip("link", "set", end, "netns", ns)
        _ip("-n", ns, "link", "set", end, "name", "eth0")
        _ip("-n", ns, "addr", "add", f"{addr}/24", "dev", "eth0")
        _ip("-n", ns, "link", "set", "eth0", "up")
        _ip("-n", ns, "link", "set", "lo", "up")
        self._ports[ns] = port

    @staticmethod
    def unavailable() -> str | None:
        """Why hosts cannot be made here, or None."""
        if os.geteuid() != 0:
            return "network namespaces need root"
        for tool in ("ip", "unshare"):
            if shutil.which(tool) is None:
                return f"{tool} is not installed"
        probe = f"pamprobe{secrets.token_hex(2)}"
        done = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
        if done.returncode != 0:
            return f"cannot make a network namespace: {done.stderr.strip()}"
        subprocess.run(["ip", "netns", "del", probe], check=False)
        return None

    def folder(self, host: str) -> Path:
        """The host's own disk (the others cannot see it)."""
        return self.root / host

    def command(self, host: str, argv: list[str]) -> list[str]:
        """``argv`` run on ``host``, with the other hosts' folders hidden."""
        others = [h for h in self.names if h != host] + self.private
        for h in self.private:
            self.folder(h).mkdir(parents=True, exist_ok=True)
        hide = " ".join(f"mount -t tmpfs tmpfs {self.folder(h)} &&" for h in others)
        script = f'{hide} cd {self.folder(host)} && exec "$@"'
        return [
            "ip", "netns", "exec", self.ns[host],
            "unshare", "--mount", "--propagation", "private",
            "sh", "-c", script, "sh", *argv,
        ]  # fmt: skip

    def cut(self, host: str) -> None:
        _ip("-n", self.switch, "link", "set", self._ports[self.ns[host]], "down")

    def restore(self, host: str) -> None:
        _ip("-n", self.switch, "link", "set", self._ports[self.ns[host]], "up")

    def close(self) -> None:
        for ns in [*self.ns.values(), self.switch]:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, check=False)
        self.ns.clear()

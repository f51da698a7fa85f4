"""One way for every service to open a Zenoh session, and typed publish/subscribe on it.

Defaults suit tests and single-machine runs: peer mode, multicast scouting off (so tests
never find each other by accident), and a 2 s lease so a dead peer's liveliness token
disappears within seconds. Multi-machine deployments set ``connect`` to the router.

Pitfalls handled here (see shared/design/ecosystem-facts.md): a session with callback
subscribers must be closed explicitly, not from atexit, so ``open_session`` is a context
manager; sessions must not be opened before a fork.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import zenoh
from google.protobuf.message import DecodeError, Message

from pam import datafile
from pam.bus.keys import encoding_of
from pam.datafile import DataFileError

MODES = ("peer", "client", "router")


# A lost link is tried again every second at most (Zenoh's default backs off to 4 s), so a
# service whose network came back is on the bus again within about a second.
RECONNECT = {"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2}


@dataclass(frozen=True)
class ZenohConfig:
    """How a service joins the bus."""

    mode: str = "peer"
    connect: tuple[str, ...] = ()  # e.g. ("tcp/127.0.0.1:7447",): a router or a peer to join
    listen: tuple[str, ...] = ()  # e.g. ("tcp/127.0.0.1:0",); empty = Zenoh's default
    multicast_scouting: bool = False  # off: discovery only through connect/listen endpoints
    lease_ms: int = 2000  # a silent peer is declared dead after this long
    config_file: str | None = None  # a full Zenoh JSON5 config; the fields above override it

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"zenoh mode must be one of {MODES}, got {self.mode!r}")
        if not 100 <= self.lease_ms <= 600_000:
            raise ValueError(f"lease_ms must be between 100 and 600000, got {self.lease_ms}")
        for ep in (*self.connect, *self.listen):
            if "/" not in ep:
                raise ValueError(f"zenoh endpoint must look like 'tcp/HOST:PORT', got {ep!r}")
        if self.mode == "client" and not self.connect:
            raise ValueError("zenoh client mode needs at least one connect endpoint (the router)")
        if self.config_file is not None:
            _check_config_file(self.config_file)

    def to_zenoh(self) -> zenoh.Config:
        cfg = zenoh.Config.from_file(self.config_file) if self.config_file else zenoh.Config()
        cfg.insert_json5("mode", json.dumps(self.mode))
        cfg.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast_scouting))
        cfg.insert_json5("transport/link/tx/lease", json.dumps(self.lease_ms))
        if not self.config_file:  # (a file says how it wants to reconnect)
            cfg.insert_json5("connect/retry", json.dumps(RECONNECT))
        if self.connect:
            cfg.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        if self.listen:
            cfg.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        return cfg


def _check_config_file(path: str) -> None:
    """Refuse a Zenoh config file now, with its name (DataFileError, a ValueError), rather
    than when the session opens; Zenoh's own message is trimmed to its line and problem."""
    datafile.read_text(path)  # exists, is a file, not too large, UTF-8
    try:
        zenoh.Config.from_file(path)
    except zenoh.ZError as exc:
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        where = next((ln[3:].strip() for ln in lines if ln.startswith("-->")), "")
        problem = next(
            (ln[1:].strip() for ln in lines if ln.startswith("=")), lines[0] if lines else ""
        )
        problem = re.sub(r" at \S+:\d+\.?$", "", problem)  # the Rust source location
        raise DataFileError(
            path, f"not a valid Zenoh config ({problem}{f', at {where}' if where else ''})"
        ) from None


@contextmanager
def open_session(config: ZenohConfig) -> Iterator[zenoh.Session]:
    """Open a session and always close it (which also undeclares its subscribers)."""
    session = zenoh.open(config.to_zenoh())
    try:
        yield session
    finally:
        session.close()


def publish(
    session: zenoh.Session, key: str, message: Message, *, attachment: bytes | None = None
) -> None:
    """Put one protobuf message on ``key`` with its type in the encoding."""
    session.put(
        key, message.SerializeToString(), encoding=encoding_of(type(message)), attachment=attachment
    )


def decode[M: Message](sample: zenoh.Sample, message_type: type[M]) -> M:
    """Parse a sample's payload as ``message_type``; ValueError if it is something else."""
    enc = str(sample.encoding)
    want = message_type.DESCRIPTOR.full_name
    if ";" in enc and not enc.endswith(want):
        raise ValueError(f"{sample.key_expr}: expected {want}, got encoding {enc!r}")
    msg = message_type()
    try:
        msg.ParseFromString(sample.payload.to_bytes())
    except DecodeError as exc:
        raise ValueError(f"{sample.key_expr}: payload is not a valid {want}: {exc}") from None
    return msg


def subscribe[M: Message](
    session: zenoh.Session,
    key: str,
    message_type: type[M],
    callback: Callable[[M], None],
    *,
    on_error: Callable[[str], None] | None = None,
) -> zenoh.Subscriber:
    """A callback subscriber that decodes each sample; undecodable ones go to ``on_error``.

    The callback runs on a Zenoh thread: keep it short and never call Zenoh from it.
    """

    def handle(sample: zenoh.Sample) -> None:
        try:
            msg = decode(sample, message_type)
        except ValueError as exc:
            if on_error:
                on_error(str(exc))
            return
        callback(msg)

    return session.declare_subscriber(key, handle)

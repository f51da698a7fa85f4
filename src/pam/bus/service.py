"""What every Zenoh service shares: its bus flags, its stop signal and its liveliness token.

``add_zenoh_arguments`` / ``zenoh_config_from_args`` give every ``pam serve NAME`` the same
``--robot``, ``--zenoh-mode``, ``--zenoh-connect``, ``--zenoh-listen``, ``--zenoh-config``
and ``--zenoh-lease-ms`` flags. ``stop_on_signals`` turns SIGTERM/SIGINT into an Event the
service loop waits on (no work in the signal handler); ``wait_for_stop`` is how a main
thread with nothing else to do waits on it.
"""

from __future__ import annotations

import argparse
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import zenoh

from pam.bus.keys import health_key
from pam.bus.session import MODES, ZenohConfig


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the shared bus flags to a service's parser."""
    g = parser.add_argument_group("bus (Zenoh)")
    g.add_argument("--robot", default="desk", help="robot name in every key (default %(default)s)")
    g.add_argument("--zenoh-mode", default="peer", choices=MODES, help="peer, client or router")
    g.add_argument(
        "--zenoh-connect",
        action="append",
        default=[],
        metavar="EP",
        help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    g.add_argument(
        "--zenoh-listen",
        action="append",
        default=[],
        metavar="EP",
        help="endpoint to listen on, e.g. tcp/127.0.0.1:7448 (repeatable)",
    )
    g.add_argument("--zenoh-config", metavar="FILE", help="a full Zenoh JSON5 config file")
    g.add_argument(
        "--zenoh-lease-ms", type=int, default=2000, metavar="MS", help="peer lease (dead after)"
    )
    g.add_argument(
        "--zenoh-multicast",
        action="store_true",
        help="enable multicast scouting (off by default: discovery only through endpoints)",
    )


def zenoh_config_from_args(args: argparse.Namespace) -> ZenohConfig:
    """The ``ZenohConfig`` the shared flags describe (ValueError on a bad value)."""
    return ZenohConfig(
        mode=args.zenoh_mode,
        connect=tuple(args.zenoh_connect),
        listen=tuple(args.zenoh_listen),
        multicast_scouting=args.zenoh_multicast,
        lease_ms=args.zenoh_lease_ms,
        config_file=args.zenoh_config,
    )


@contextmanager
def stop_on_signals() -> Iterator[threading.Event]:
    """An Event set by SIGTERM or SIGINT while the block runs (handlers restored after)."""
    stop = threading.Event()
    previous = {}
    for sig in (signal.SIGTERM, signal.SIGINT):
        previous[sig] = signal.signal(sig, lambda *_: stop.set())
    try:
        yield stop
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


# A signal sent to the process may be delivered to any of its threads (gRPC's and Zenoh's
# native threads included); Python then runs the handler only once the main thread executes
# bytecode again. A main thread asleep in Event.wait() without a timeout never does, so the
# SIGTERM would be ignored: wake up this often to let the handler run.
SIGNAL_POLL_S = 0.2


def wait_for_stop(stop: threading.Event) -> None:
    """Block the main thread until ``stop`` is set, acting on signals within SIGNAL_POLL_S."""
    while not stop.wait(SIGNAL_POLL_S):
        pass


def declare_health(session: zenoh.Session, robot: str, service: str) -> zenoh.LivelinessToken:
    """Declare the service's liveliness token ``pam/<robot>/health/<service>``."""
    return session.liveliness().declare_token(health_key(robot, service))

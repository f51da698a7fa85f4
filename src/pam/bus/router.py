"""A Zenoh router in a Python process (``python -m pam.bus.router --listen tcp/HOST:PORT``).

Deployments run ``zenohd`` (deploy/zenoh); the demo and the tests, which run everything on one
machine with nothing installed but the wheels, start this instead: it is the same router,
opened through the Python binding in router mode.
"""

from __future__ import annotations

import argparse
import sys

from pam.bus.service import stop_on_signals, wait_for_stop
from pam.bus.session import ZenohConfig, open_session


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument(
        "--listen", action="append", required=True, metavar="EP", help="e.g. tcp/127.0.0.1:7447"
    )
    p.add_argument("--lease-ms", type=int, default=2000)
    args = p.parse_args(argv)
    cfg = ZenohConfig(mode="router", listen=tuple(args.listen), lease_ms=args.lease_ms)
    with stop_on_signals() as stop, open_session(cfg):
        print(f"zenoh router listening on {', '.join(args.listen)}", flush=True)
        wait_for_stop(stop)
    return 0


if __name__ == "__main__":
    sys.exit(main())

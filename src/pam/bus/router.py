"""A Zenoh router in a Python process (``python -m pam.bus.router --listen tcp/HOST:PORT``).

The demo and the tests, which run everything on one machine with nothing installed but the
wheels, start it with ``--listen``. The compose deployment starts it with ``--config
deploy/zenoh/router.json5`` (listeners, mutual TLS, access control): the same router as
``zenohd -c router.json5``, opened through the Python binding in router mode, so the stack's
image needs no second one. A listener that cannot open (a port taken, a certificate
missing) ends it at once with one line, ``pam: error: zenoh router: ...``, and exit 2.
"""

from __future__ import annotations

import argparse
import re
import sys

import zenoh

from pam.bus.service import stop_on_signals, wait_for_stop
from pam.bus.session import ZenohConfig, open_session
from pam.cli.errors import EXIT_USAGE, report_error
from pam.datafile import DataFileError


def zenoh_reason(exc: BaseException) -> str:
    """Zenoh's error without its Rust source locations (`` at /path/file.rs:12.``)."""
    return re.sub(r"\s+at \S+\.rs:\d+\.?", "", str(exc)).strip()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--listen", action="append", default=[], metavar="EP", help="tcp/HOST:PORT")
    p.add_argument("--config", metavar="FILE", help="a Zenoh JSON5 router config (zenohd -c)")
    p.add_argument("--lease-ms", type=int, default=2000)
    args = p.parse_args(argv)
    if not args.listen and not args.config:
        p.error("give --listen EP or --config FILE")
    try:
        cfg = ZenohConfig(
            mode="router",
            listen=tuple(args.listen),
            lease_ms=args.lease_ms,
            config_file=args.config,
        )
        with stop_on_signals() as stop, open_session(cfg):
            where = ", ".join(args.listen) or f"the endpoints of {args.config}"
            print(f"zenoh router listening on {where}", flush=True)
            wait_for_stop(stop)
    except (zenoh.ZError, DataFileError, ValueError) as exc:
        return report_error(f"zenoh router: {zenoh_reason(exc)}", EXIT_USAGE)
    return 0


if __name__ == "__main__":
    sys.exit(main())

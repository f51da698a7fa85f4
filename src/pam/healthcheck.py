"""A container's health check (``python -m pam.healthcheck KIND TARGET``): exit 0 when healthy.

  grpc HOST:PORT            the gRPC health service answers SERVING (memory, executor)
  router EP                 a Zenoh client session to the router at EP opens
  token EP KEY              the router at EP knows the liveliness token KEY
                            (``pam/<robot>/health/<service>``, declared by a running service)

Unhealthy: exit 1 with one line on stderr saying why. Each check gives up after --timeout
seconds, so an engine's health check never hangs on it.
"""

from __future__ import annotations

import argparse
import json
import sys

EXIT_HEALTHY, EXIT_UNHEALTHY = 0, 1


def grpc_serving(address: str, timeout: float) -> str | None:
    """None when the server at ``address`` reports SERVING, else why not."""
    import grpc
    from grpc_health.v1 import health_pb2, health_pb2_grpc

    with grpc.insecure_channel(address) as channel:
        try:
            reply = health_pb2_grpc.HealthStub(channel).Check(
                health_pb2.HealthCheckRequest(), timeout=timeout
            )
        except grpc.RpcError as exc:
            return f"{address}: {exc.code().name.lower()}"
    if reply.status != health_pb2.HealthCheckResponse.SERVING:
        return f"{address}: {health_pb2.HealthCheckResponse.ServingStatus.Name(reply.status)}"
    return None


def _client(endpoint: str, timeout: float):
    import zenoh

    cfg = zenoh.Config()
    cfg.insert_json5("mode", '"client"')
    cfg.insert_json5("connect/endpoints", json.dumps([endpoint]))
    cfg.insert_json5("connect/timeout_ms", str(int(timeout * 1000)))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(cfg)


def router_up(endpoint: str, timeout: float) -> str | None:
    """None when a client session to the router at ``endpoint`` opens."""
    import zenoh

    try:
        _client(endpoint, timeout).close()
    except zenoh.ZError:
        return f"no Zenoh router at {endpoint}"
    return None


def token_alive(endpoint: str, key: str, timeout: float) -> str | None:
    """None when the router at ``endpoint`` answers a liveliness query for ``key``."""
    import zenoh

    try:
        session = _client(endpoint, timeout)
    except zenoh.ZError:
        return f"no Zenoh router at {endpoint}"
    try:
        replies = session.liveliness().get(key, timeout=timeout)
        if any(r.ok is not None for r in replies):
            return None
        return f"no liveliness token {key}"
    finally:
        session.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m pam.healthcheck",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--timeout", type=float, default=3.0, metavar="S")
    kinds = p.add_subparsers(dest="kind", required=True)
    kinds.add_parser("grpc", help="gRPC health: SERVING").add_argument("address")
    kinds.add_parser("router", help="a Zenoh router answers").add_argument("endpoint")
    t = kinds.add_parser("token", help="a liveliness token is declared")
    t.add_argument("endpoint")
    t.add_argument("key")
    args = p.parse_args(argv)
    if args.kind == "grpc":
        why = grpc_serving(args.address, args.timeout)
    elif args.kind == "router":
        why = router_up(args.endpoint, args.timeout)
    else:
        why = token_alive(args.endpoint, args.key, args.timeout)
    if why is None:
        return EXIT_HEALTHY
    print(f"unhealthy: {why}", file=sys.stderr)
    return EXIT_UNHEALTHY


if __name__ == "__main__":
    sys.exit(main())

"""``HOST:PORT`` addresses of the gRPC services, checked where they are configured."""

from __future__ import annotations

import ipaddress


def split_addr(addr: str, example: str = "127.0.0.1:50051") -> tuple[str, int]:
    """'HOST:PORT' -> (host, port); ValueError naming the bad value otherwise ('[::1]:0' works)."""
    host, sep, port = addr.rpartition(":")
    if not sep or not host:
        raise ValueError(f"addr must be HOST:PORT (e.g. {example}), got {addr!r}")
    try:
        number = int(port)
    except ValueError:
        raise ValueError(f"addr port must be a number, got {port!r} in {addr!r}") from None
    if not 0 <= number <= 65535:
        raise ValueError(f"addr port must be between 0 and 65535, got {number}")
    return host, number


def is_loopback(host: str) -> bool:
    """Whether ``host`` reaches this machine only: 'localhost', 127.0.0.0/8 or ::1.

    Any other name may resolve to a reachable interface, so it counts as not loopback;
    '0.0.0.0' and '[::]' listen on every interface.
    """
    host = host.strip().removeprefix("[").removesuffix("]")
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False

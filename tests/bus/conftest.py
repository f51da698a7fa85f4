import socket

import pytest

from pam.bus.session import ZenohConfig, open_session


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def zenoh_pair():
    """Two peers on loopback: A listens, B connects; multicast scouting off."""
    port = free_port()
    a_cfg = ZenohConfig(listen=(f"tcp/127.0.0.1:{port}",))
    b_cfg = ZenohConfig(
        connect=(f"tcp/127.0.0.1:{port}",), listen=(f"tcp/127.0.0.1:{free_port()}",)
    )
    with open_session(a_cfg) as a, open_session(b_cfg) as b:
        yield a, b, port

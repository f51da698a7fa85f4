"""MemoryServiceConfig refuses bad values with the value in the message."""

from __future__ import annotations

from pathlib import Path

import pytest
from pam_memory_service.config import MemoryServiceConfig, split_addr


def test_defaults_are_valid(tmp_path: Path) -> None:
    c = MemoryServiceConfig(db=tmp_path / "m.db")
    assert (c.addr, c.token, c.tls) == ("127.0.0.1:50051", None, False)
    assert split_addr("[::1]:0") == ("[::1]", 0)


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"addr": "localhost"}, "'localhost'"),
        ({"addr": "localhost:http"}, "'http'"),
        ({"addr": "127.0.0.1:70000"}, "got 70000"),
        ({"db": "/no/such/folder/m.db"}, "'/no/such/folder'"),
        ({"token": "has space"}, "'has space'"),
        ({"tls_cert": "cert.pem"}, "tls_key=None"),
        ({"tls_cert": "nope.pem", "tls_key": "nope.key"}, "'nope.pem'"),
        ({"max_message_bytes": 10}, "got 10"),
        ({"max_workers": 0}, "got 0"),
        ({"grace_s": -1.0}, "got -1.0"),
    ],
)
def test_bad_values_are_named(tmp_path: Path, changes: dict, needle: str) -> None:
    kwargs = {"db": tmp_path / "m.db", **changes}
    with pytest.raises(ValueError, match=None) as info:
        MemoryServiceConfig(**kwargs)
    assert needle in str(info.value)


def test_db_may_not_be_a_directory(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="directory"):
        MemoryServiceConfig(db=tmp_path)


@pytest.mark.parametrize(
    ("addr", "token", "warned"),
    [
        ("127.0.0.1:50051", None, False),
        ("127.0.0.2:0", None, False),
        ("localhost:50051", None, False),
        ("[::1]:50051", None, False),
        ("0.0.0.0:50051", None, True),
        ("[::]:50051", None, True),
        ("192.168.1.20:50051", None, True),
        ("memory-host:50051", None, True),  # a name may resolve to any interface
        ("0.0.0.0:50051", "tok", False),
    ],
)
def test_writes_open_to_the_network_are_warned_about(
    tmp_path: Path, addr: str, token: str | None, warned: bool
) -> None:
    warning = MemoryServiceConfig(db=tmp_path / "m.db", addr=addr, token=token).open_writes_warning
    assert (warning is not None) == warned
    if warned:
        assert "\n" not in warning and addr in warning and "--token" in warning

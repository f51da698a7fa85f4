"""Day folders over a real Zenoh session: what the camera serves is what the reflector gets."""

from __future__ import annotations

from pathlib import Path

import pytest

from pam.day.transfer import MANIFEST, RecordingServer, TransferError, fetch_day


def _day(root: Path, name: str = "day_03") -> Path:
    folder = root / name
    (folder / "frames" / "left_back").mkdir(parents=True)
    for i in range(40):
        (folder / "frames" / "left_back" / f"{i:06d}.jpg").write_bytes(bytes([i]) * (1000 + i))
    (folder / "events.jsonl").write_text('{"t": 1.0, "caption": "someone sits"}\n')
    (folder / "meta.json").write_text('{"day": 3}')
    return folder


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_a_day_fetched_over_the_bus_is_byte_for_byte_the_camera_s(zenoh_pair, tmp_path) -> None:
    a, b, _ = zenoh_pair
    served = _day(tmp_path / "camera")
    server = RecordingServer(a, "desk", tmp_path / "camera")
    try:
        got = fetch_day(b, "desk", "day_03", tmp_path / "reflector", timeout_s=10)
    finally:
        server.close()
    assert got == tmp_path / "reflector" / "day_03"
    assert _tree(got) == _tree(served)
    assert not (got / MANIFEST).exists()
    assert [p.name for p in (tmp_path / "reflector").iterdir()] == ["day_03"]  # no partial left


def test_a_day_the_camera_does_not_have_is_a_clear_error(zenoh_pair, tmp_path) -> None:
    a, b, _ = zenoh_pair
    _day(tmp_path / "camera")
    server = RecordingServer(a, "desk", tmp_path / "camera")
    try:
        with pytest.raises(TransferError, match="no finished recording 'day_04'"):
            fetch_day(b, "desk", "day_04", tmp_path / "reflector", timeout_s=10)
        with pytest.raises(TransferError, match="not a day folder name"):
            fetch_day(b, "desk", "..", tmp_path / "reflector", timeout_s=10)
    finally:
        server.close()
    with pytest.raises(TransferError, match="no reply within 1 s"):  # nobody serves it now
        fetch_day(b, "desk", "day_03", tmp_path / "reflector", timeout_s=1)
    assert not (tmp_path / "reflector").exists()

"""Uniform frame sampling and frame loading for the reflector."""

from __future__ import annotations

import io

import pytest
from PIL import Image

from pam.reflector import frame_paths, load_frames, sample_uniform
from pam.reflector.frames import REFLECTOR_FRAME_PIXELS
from pam.vlm.images import is_jpeg


def test_sample_uniform_spreads_over_the_day():
    picked = sample_uniform(list(range(1000)), 200)
    assert len(picked) == 200 == len(set(picked))
    assert picked[0] == 0 and picked[-1] == 999 and picked == sorted(picked)
    gaps = {b - a for a, b in zip(picked, picked[1:], strict=False)}
    assert gaps <= {5, 6}


def test_sample_uniform_short_days_and_edges():
    assert sample_uniform([1, 2, 3], 200) == [1, 2, 3]
    assert sample_uniform(list(range(10)), 1) == [5]
    assert sample_uniform([], 5) == []
    with pytest.raises(ValueError):
        sample_uniform([1], 0)


def test_load_frames_reads_paths_and_reencodes_png(tmp_path):
    for i in range(4):
        img = Image.new("RGB", (8, 8), (i * 40, 0, 0))
        fmt = "PNG" if i % 2 else "JPEG"
        buf = io.BytesIO()
        img.save(buf, format=fmt)
        (tmp_path / f"{i:06d}.jpg").write_bytes(buf.getvalue())
    paths = frame_paths(tmp_path)
    assert [p.name for p in paths] == ["000000.jpg", "000001.jpg", "000002.jpg", "000003.jpg"]
    frames = load_frames(paths, 3)
    assert len(frames) == 3 and all(is_jpeg(f) for f in frames)


def _jpeg(size: tuple[int, int]) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", size, (10, 200, 30)).save(buf, format="JPEG")
    return buf.getvalue()


@pytest.mark.parametrize(
    ("size", "expected"),
    [((640, 240), (448, 168)), ((2560, 720), (517, 145)), ((300, 200), (300, 200))],
)
def test_load_frames_bounds_each_frame_to_the_pixel_budget(size, expected):
    original = _jpeg(size)
    (frame,) = load_frames([original], 1)
    with Image.open(io.BytesIO(frame)) as img:
        assert img.size == expected and img.width * img.height <= REFLECTOR_FRAME_PIXELS
    assert (frame == original) is (size == expected)  # small enough: sent as recorded

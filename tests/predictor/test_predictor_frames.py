"""Side-by-side frames and the Observation's frame bookkeeping."""

from __future__ import annotations

import io
from datetime import datetime

import pytest
from PIL import Image

from pam.predictor import Observation
from pam.vlm.images import is_jpeg, side_by_side, to_jpeg


def _img(size, fmt="JPEG") -> bytes:
    out = io.BytesIO()
    Image.new("RGB", size, (200, 10, 10)).save(out, format=fmt)
    return out.getvalue()


def test_side_by_side_concatenates_and_scales():
    pair = side_by_side(_img((40, 30)), _img((20, 15)))
    assert is_jpeg(pair)
    with Image.open(io.BytesIO(pair)) as img:
        assert img.size == (80, 30)


def test_to_jpeg_keeps_jpeg_and_converts_png():
    jpg = _img((8, 8))
    assert to_jpeg(jpg) is jpg
    assert is_jpeg(to_jpeg(_img((8, 8), "PNG")))


def test_window_offsets_clock_and_limits():
    w = Observation(t=30.0, frames=(b"a",) * 5, wall_clock=datetime(2026, 1, 2, 9, 0, 5))
    assert w.frame_offsets_s == (-8, -6, -4, -2, 0)
    assert w.clock_text == "2026-01-02 09:00:05"
    assert Observation(t=12.4).clock_text == "12 s after the start of the day"
    with pytest.raises(ValueError, match="at most 5"):
        Observation(t=0.0, frames=(b"a",) * 6)

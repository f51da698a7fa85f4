"""Choosing the frames the reflector sees: the day downsampled uniformly (200 in the paper)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from pam.vlm.images import to_jpeg

REFLECTOR_FRAMES = 200  # appendix A.2


def sample_uniform[T](items: Sequence[T], n: int = REFLECTOR_FRAMES) -> list[T]:
    """``n`` items spread evenly over ``items``, first and last included, order kept.

    All of them when there are no more than ``n``.
    """
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    count = len(items)
    if count <= n:
        return list(items)
    if n == 1:
        return [items[count // 2]]
    return [items[round(i * (count - 1) / (n - 1))] for i in range(n)]


def frame_paths(folder: Path, pattern: str = "*.jpg") -> list[Path]:
    """The frame files of a folder, in name order (the recorder names them by time)."""
    return sorted(folder.glob(pattern))


def load_frames(frames: Sequence[bytes | Path], n: int = REFLECTOR_FRAMES) -> list[bytes]:
    """``n`` frames sampled uniformly, read and JPEG-encoded if they are not JPEG already."""
    out = []
    for f in sample_uniform(frames, n):
        data = f if isinstance(f, bytes | bytearray) else Path(f).read_bytes()
        out.append(to_jpeg(bytes(data)))
    return out

"""Choosing the frames the reflector sees: the day downsampled uniformly, each frame bounded.

The paper's reflector watches 200 frames of the day (appendix A.2). Sent as the camera
recorded them, 200 frames do not fit a VLM's context beside the answer: a 640x240 pair
(two 320x240 cameras, the evaluation's render) costs a Qwen vision encoder 209 tokens
(Qwen2.5-VL's 28-px patches; 162 with Qwen3-VL's 32 px), so 200 of them are 41,800 tokens,
and the request was 45,500 prompt tokens (text 3,700) plus ``max_tokens`` 32,768: 78,300,
beyond the 32,768 context the compose file served and more than the 65,536 README now
documents.

So each frame is scaled down, aspect kept, to at most ``REFLECTOR_FRAME_PIXELS`` (448x168
for that pair, each camera 224x168): 98 tokens (Qwen2.5-VL; 72 with Qwen3-VL, whose
processor scales anything smaller up to 64 tokens anyway). The count stays the paper's 200:
fewer frames would miss short steps (a put-back lasts 5 s of a 280 s day; 200 frames are
one every 1.4 s), while a smaller frame keeps the objects recognisable. The request is then
200 x 98 = 19,600 image tokens + about 3,700 of text + 32,768 for the thinking answer
= 56,100 of the served 65,536 (``--max-model-len`` in README.md), leaving about 9,400
tokens for a longer summary or memory. A test sends it to the vLLM fake built from the
README's command.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from pam.vlm.images import fit_pixels, to_jpeg

REFLECTOR_FRAMES = 200  # appendix A.2
REFLECTOR_FRAME_PIXELS = 448 * 168  # per frame; see the module docstring for the budget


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


def load_frames(
    frames: Sequence[bytes | Path],
    n: int = REFLECTOR_FRAMES,
    max_pixels: int = REFLECTOR_FRAME_PIXELS,
) -> list[bytes]:
    """``n`` frames sampled uniformly, as JPEGs of at most ``max_pixels`` pixels each."""
    out = []
    for f in sample_uniform(frames, n):
        data = f if isinstance(f, bytes | bytearray) else Path(f).read_bytes()
        out.append(fit_pixels(to_jpeg(bytes(data)), max_pixels))
    return out

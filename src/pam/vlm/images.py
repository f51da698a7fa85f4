"""Images for the VLM: the two back cameras side by side, JPEG re-encoding, data URLs.

The paper's predictor and reflector both read the horizontal concatenation of the left and
right back cameras (appendix A.2); the wrist camera is never shown to System 2.
"""

from __future__ import annotations

import base64
import io


def side_by_side(left_jpeg: bytes, right_jpeg: bytes, *, quality: int = 85) -> bytes:
    """One JPEG with ``left_jpeg`` on the left half and ``right_jpeg`` on the right.

    The right image is scaled to the left one's height if they differ.
    """
    from PIL import Image  # the sim extra; imported here so the predictor's core needs only httpx

    with Image.open(io.BytesIO(left_jpeg)) as left, Image.open(io.BytesIO(right_jpeg)) as right:
        left, right = left.convert("RGB"), right.convert("RGB")
        if right.height != left.height:
            width = round(right.width * left.height / right.height)
            right = right.resize((width, left.height))
        canvas = Image.new("RGB", (left.width + right.width, left.height))
        canvas.paste(left, (0, 0))
        canvas.paste(right, (left.width, 0))
    out = io.BytesIO()
    canvas.save(out, format="JPEG", quality=quality)
    return out.getvalue()


def is_jpeg(data: bytes) -> bool:
    """Whether ``data`` starts and ends like a JPEG file (SOI ... EOI markers)."""
    return len(data) > 4 and data[:2] == b"\xff\xd8" and data.rstrip(b"\x00")[-2:] == b"\xff\xd9"


def to_jpeg(data: bytes, *, quality: int = 85) -> bytes:
    """``data`` unchanged if it is a JPEG, else re-encoded as one (a PNG frame, say)."""
    if is_jpeg(data):
        return data
    from PIL import Image

    with Image.open(io.BytesIO(data)) as img:
        rgb = img.convert("RGB")
    out = io.BytesIO()
    rgb.save(out, format="JPEG", quality=quality)
    return out.getvalue()


def data_url(jpeg: bytes) -> str:
    """A JPEG as a data URL, the form OpenAI-compatible servers accept for an image."""
    return "data:image/jpeg;base64," + base64.b64encode(jpeg).decode("ascii")


def fit_pixels(jpeg: bytes, max_pixels: int, *, quality: int = 85) -> bytes:
    """``jpeg`` unchanged when it has at most ``max_pixels`` pixels, else scaled down (aspect
    kept) to that area and re-encoded: a bound on what one image costs a VLM in tokens."""
    from PIL import Image

    with Image.open(io.BytesIO(jpeg)) as img:
        w, h = img.size
        if w * h <= max_pixels:
            return jpeg
        scale = (max_pixels / (w * h)) ** 0.5
        size = (max(1, int(w * scale + 1e-9)), max(1, int(h * scale + 1e-9)))
        small = img.convert("RGB").resize(size, Image.Resampling.BILINEAR)
    out = io.BytesIO()
    small.save(out, format="JPEG", quality=quality)
    return out.getvalue()

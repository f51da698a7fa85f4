"""The feed image: two views decoded, side by side (left | right), encoded as one JPEG."""

from __future__ import annotations

import cv2
import numpy as np

from pam.perception.wire import frame_bgr as decode  # ValueError when it does not decode
from pam.v1 import perception_pb2

JPEG = perception_pb2.IMAGE_ENCODING_JPEG


def encode_jpeg(bgr: np.ndarray, quality: int) -> bytes:
    ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def jpeg_bytes(frame: perception_pb2.Frame, quality: int) -> bytes:
    """The frame as JPEG bytes (as is when it already is JPEG)."""
    return frame.data if frame.encoding == JPEG else encode_jpeg(decode(frame), quality)


def side_by_side(
    left: perception_pb2.Frame, right: perception_pb2.Frame, quality: int
) -> tuple[bytes, int, int]:
    """left | right as one JPEG, the right view scaled to the left's height; (jpeg, w, h)."""
    a, b = decode(left), decode(right)
    if b.shape[0] != a.shape[0]:
        scale = a.shape[0] / b.shape[0]
        b = cv2.resize(b, (round(b.shape[1] * scale), a.shape[0]))
    pair = np.concatenate([a, b], axis=1)
    return encode_jpeg(pair, quality), pair.shape[1], pair.shape[0]

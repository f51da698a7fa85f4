"""Camera views for the dashboard: AV1 or H.264 video streams (or JPEGs), one entity per view.

The 1 fps feed is one side-by-side JPEG (``back_pair``: left_back | right_back). The
dashboard splits it into its two views so that each gets its own labelled panel, and encodes
each view as a video stream (rerun's ``VideoStream``): the desk barely changes from one
second to the next, so a five-day run at 320x240 takes well under a MiB of video instead of
the JPEGs' tens. AV1 is the default: rerun's viewers decode it themselves (H.264 needs
ffmpeg beside the native viewer). Without PyAV (or with ``codec="jpeg"``) each view is
logged as a JPEG, as before.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import numpy as np
import rerun as rr

KEYFRAME_EVERY = 30  # frames: seeking decodes at most this many (30 s of the 1 fps feed)
# Encoder and options per codec: real-time modes with no look-ahead and no B-frames, so each
# frame put in comes out as one packet at once. The qualities keep the objects and the
# person legible at 320x240.
ENCODERS = {
    "av1": (
        "libaom-av1",
        {"usage": "realtime", "cpu-used": "8", "lag-in-frames": "0", "crf": "38"},
    ),
    "h264": ("libx264", {"preset": "veryfast", "tune": "zerolatency", "crf": "30"}),
}
CODECS = (*ENCODERS, "jpeg")


def split_pair(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two halves of a side-by-side frame (left_back, right_back)."""
    half = rgb.shape[1] // 2
    return rgb[:, :half], rgb[:, half : 2 * half]


def decode_jpeg(data: bytes) -> np.ndarray | None:
    """JPEG/PNG bytes -> RGB (H x W x 3 uint8), or None when they do not decode."""
    import cv2

    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    return None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def encode_jpeg(rgb: np.ndarray, quality: int = 80) -> bytes:
    import cv2

    ok, buf = cv2.imencode(
        ".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality]
    )
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def video_available() -> bool:
    """Whether PyAV (the video encoders) is installed."""
    try:
        import av  # noqa: F401
    except ImportError:
        return False
    return True


class _Encoder:
    """One view's encoder (``codec`` a key of ``ENCODERS``): every frame put in comes out as
    one packet, in order, before the next one goes in."""

    def __init__(self, codec: str, width: int, height: int) -> None:
        import av

        name, options = ENCODERS[codec]
        self.size = (width, height)
        self.ctx = av.CodecContext.create(name, "w")
        self.ctx.width, self.ctx.height = width, height
        self.ctx.pix_fmt = "yuv420p"
        self.ctx.time_base = Fraction(1, 1000)
        self.ctx.gop_size = KEYFRAME_EVERY
        self.ctx.max_b_frames = 0
        self.ctx.options = dict(options)
        self.pts = 0

    def encode(self, rgb: np.ndarray, keyframe: bool) -> list[bytes]:
        import av

        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
        frame.pts = self.pts
        self.pts += 1000
        if keyframe:
            frame.pict_type = av.video.frame.PictureType.I
        return [bytes(p) for p in self.ctx.encode(frame)]


class CameraViews:
    """Logs RGB views to ``camera/<view>``; ``set_time`` sets the time of each sample.

    ``codec`` is ``"av1"`` or ``"h264"`` (a VideoStream per view) or ``"jpeg"`` (an
    EncodedImage per frame). A new day starts each view on a keyframe, so every day can be
    seeked into on its own.
    """

    def __init__(self, rec: rr.RecordingStream, codec: str = "av1") -> None:
        if codec not in CODECS:
            raise ValueError(f"codec must be one of {', '.join(CODECS)}, got {codec!r}")
        self.rec, self.codec = rec, codec
        self._enc: dict[str, _Encoder] = {}
        self._day: dict[str, int] = {}

    def log(self, view: str, rgb: np.ndarray, day: int, set_time: Callable[[], None]) -> int:
        """Log one frame of ``view``; returns the bytes logged (0 while the encoder warms)."""
        path = f"camera/{view}"
        if self.codec == "jpeg":
            data = encode_jpeg(rgb)
            set_time()
            self.rec.log(path, rr.EncodedImage(contents=data, media_type="image/jpeg"))
            return len(data)
        h, w = rgb.shape[:2]
        rgb = rgb[: h - h % 2, : w - w % 2]  # yuv420p needs even sizes
        enc = self._enc.get(view)
        if enc is None or enc.size != (rgb.shape[1], rgb.shape[0]):
            enc = self._enc[view] = _Encoder(self.codec, rgb.shape[1], rgb.shape[0])
            codec = rr.VideoCodec.AV1 if self.codec == "av1" else rr.VideoCodec.H264
            self.rec.log(path, rr.VideoStream(codec=codec), static=True)
        keyframe = self._day.get(view) != day
        self._day[view] = day
        n = 0
        for sample in enc.encode(rgb, keyframe):
            set_time()
            self.rec.log(path, rr.VideoStream.from_fields(sample=sample))
            n += len(sample)
        return n

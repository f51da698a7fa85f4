"""The event-driven baseline (paper section 4.1, [18]): act only when the scene changes.

Each tick, ``EventDrivenPredictor`` measures dense optical flow (OpenCV's Farneback) between
the pre-change frame (t-2, the second-to-last frame of the window) and the post-change frame
(t, the last one), on grayscale images downscaled to ``FlowConfig.width`` pixels wide. The
score of a pair is the mean flow magnitude in pixels of the downscaled image. When the score
exceeds the threshold, the tick is a scene change and the inner zero-shot predictor
(``EmbeddedPredictor(catalog, None)`` or ``VlmPredictor(catalog, None)``) decides, given the
pre- and post-change frames and the window's events and state; otherwise the answer is
NO_ACT with reasoning 'no scene change'. The baseline has no memory: ``set_memory`` is
ignored.

Calibration (unsupervised, never from labels). Most pairs of a desk day show a static
scene, so the day's own scores estimate the noise floor: every adjacent pair of every
window seen today (t-8/t-6, ..., t-2/t) adds its score to the day's history, and

    threshold = max(median + k_mad * 1.4826 * MAD, floor_factor * median, min_threshold)

with k_mad = 6, floor_factor = 4 and min_threshold = 0.005 px, over the history once it
holds ``min_samples`` (8) scores; before that, ``warmup_threshold`` (0.02 px). A fixed
``FlowConfig.threshold`` replaces the rule (e.g. one calibrated on a recording of the
empty desk with ``calibrate_threshold``).

Measured (Scenario A, day 1, seed 7, 96x72 views: the pair is 192x72, scored at 96x36):
a static pair scores 0.0026 px (Farneback's floor on identical renders; 0 % of pixels move
more than 1 px); 87 % of stride-2 pairs score exactly that, so median = 0.0026 and
MAD = 0, and the rule gives threshold = 4 x 0.0026 = 0.0104 px. Pairs with motion score
0.014 to 0.97 px (picking up a small flat object 0.017, sliding a dish aside 0.026,
pouring 0.14, opening a lid 0.22). The simulator's renders are noise-free; on a real camera the MAD term
carries the sensor noise.
"""

from __future__ import annotations

import statistics
import threading
from collections.abc import Sequence
from dataclasses import dataclass, replace

import cv2
import numpy as np

from pam.memory.catalog import TaskCatalog
from pam.memory.model import Memory
from pam.perception import Observation
from pam.predictor.prediction import Prediction, TaskPredictor

MAD_TO_SIGMA = 1.4826  # MAD of a normal distribution times this is its standard deviation


@dataclass(frozen=True)
class FlowConfig:
    """The change detector's settings; the defaults follow the calibration in the module doc."""

    width: int = 96  # downscaled width of the scored image: flow is cheap and JPEG noise blurs out
    # A fixed threshold in px of mean flow magnitude; None: calibrate on the day's own scores.
    threshold: float | None = None
    k_mad: float = 6.0  # how many robust sigmas above the static median a change must be
    floor_factor: float = 4.0  # noise-free renders have MAD 0: a change is 4x the static median
    min_threshold: float = 0.005  # never below this (px), whatever the day's statistics
    min_samples: int = 8  # scores needed before the day's statistics are trusted
    warmup_threshold: float = 0.02  # before then: about 8x the measured static floor (px)
    history: int = 600  # most recent pair scores kept per day (ten minutes at 1 Hz)

    def __post_init__(self) -> None:
        if not 16 <= self.width <= 1024:
            raise ValueError(f"width must be in 16..1024, got {self.width}")
        if self.threshold is not None and self.threshold <= 0:
            raise ValueError(f"threshold must be positive or None, got {self.threshold}")
        for name in ("k_mad", "floor_factor", "min_threshold", "warmup_threshold"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.min_samples < 1 or self.history < self.min_samples:
            raise ValueError(
                f"need 1 <= min_samples <= history, got {self.min_samples}, {self.history}"
            )


def calibrate_threshold(scores: Sequence[float], config: FlowConfig | None = None) -> float:
    """The change threshold (px) from pair scores that are mostly of a static scene.

    ``max(median + k_mad * 1.4826 * MAD, floor_factor * median, min_threshold)``; with fewer
    than ``min_samples`` scores, ``warmup_threshold``.
    """
    cfg = config or FlowConfig()
    if len(scores) < cfg.min_samples:
        return cfg.warmup_threshold
    median = statistics.median(scores)
    mad = statistics.median(abs(s - median) for s in scores)
    return max(
        median + cfg.k_mad * MAD_TO_SIGMA * mad, cfg.floor_factor * median, cfg.min_threshold
    )


class FlowChangeDetector:
    """Scores frame pairs by dense optical flow; stateless apart from its settings."""

    def __init__(self, config: FlowConfig | None = None) -> None:
        self.config = config or FlowConfig()

    def gray(self, jpeg: bytes) -> np.ndarray:
        """A JPEG as a grayscale image ``config.width`` wide; ValueError if it does not decode."""
        image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise ValueError("frame is not a decodable image")
        h, w = image.shape
        width = min(self.config.width, w)
        height = max(8, round(h * width / w))
        return cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)

    def score(self, pre: bytes, post: bytes) -> float:
        """Mean Farneback flow magnitude (px of the downscaled image) from ``pre`` to ``post``."""
        a, b = self.gray(pre), self.gray(post)
        if a.shape != b.shape:
            b = cv2.resize(b, (a.shape[1], a.shape[0]), interpolation=cv2.INTER_AREA)
        # pyr_scale, levels, winsize, iterations, poly_n, poly_sigma, flags: small images
        # need few levels and a small window.
        flow = cv2.calcOpticalFlowFarneback(a, b, None, 0.5, 2, 9, 3, 5, 1.1, 0)
        return float(np.linalg.norm(flow, axis=2).mean())


class EventDrivenPredictor:
    """A ``TaskPredictor`` that asks ``inner`` only on ticks where optical flow sees a change.

    Counters: ``ticks`` (predict calls), ``changes`` (ticks with a detected change) and
    ``delegated`` (calls made to ``inner``); ``last_score`` and ``threshold`` describe the
    last tick.
    """

    def __init__(
        self,
        catalog: TaskCatalog,
        inner: TaskPredictor,
        config: FlowConfig | None = None,
    ) -> None:
        self.catalog = catalog
        self.inner = inner
        self.config = config or FlowConfig()
        self.detector = FlowChangeDetector(self.config)
        self._lock = threading.Lock()
        self._scores: dict[float, float] = {}  # pair score by the time of its later frame
        # Pair score by the two frames' bytes: a still scene sends the same JPEG again and
        # again, and the flow of the same two images is the same number.
        self._by_content: dict[tuple[bytes, bytes], float] = {}
        self.ticks = 0
        self.changes = 0
        self.delegated = 0
        self.last_score: float | None = None
        self.threshold: float = self.config.threshold or self.config.warmup_threshold

    def set_memory(self, memory: Memory | None) -> None:
        """Ignored: the event-driven baseline has no memory (the inner predictor keeps none)."""

    def reset(self) -> None:
        """Forget the day's flow statistics and reset the inner predictor."""
        with self._lock:
            self._scores.clear()
            self._by_content.clear()
            self.last_score = None
            self.threshold = self.config.threshold or self.config.warmup_threshold
        self.inner.reset()

    def predict(self, window: Observation) -> Prediction:
        """NO_ACT unless the flow from t-2 to t exceeds the threshold; then ``inner`` decides."""
        if not window.frames:
            with self._lock:
                self.ticks += 1
            return Prediction.no_act("no_frames: event-driven baseline needs frames")
        with self._lock:
            self.ticks += 1
            try:
                score, threshold = self._score_window(window)
            except Exception as exc:  # a broken frame must not stop the tick loop
                return Prediction.no_act(f"internal: {type(exc).__name__}: {exc}")
            self.last_score, self.threshold = score, threshold
            if score is None or score <= threshold:
                shown = "one frame" if score is None else f"flow {score:.4f} px"
                return Prediction.no_act(
                    observation=f"No scene change ({shown} <= {threshold:.4f} px).",
                    reasoning="no scene change",
                )
            self.changes += 1
            self.delegated += 1
        # Outside the lock: the inner call may be a slow model request.
        pair = replace(window, frames=window.frames[-2:])
        try:
            out = self.inner.predict(pair)
        except Exception as exc:  # the inner contract says never raises; hold it to that
            return Prediction.no_act(f"internal: {type(exc).__name__}: {exc}")
        note = f"scene change (flow {score:.4f} px > {threshold:.4f} px); "
        return replace(out, reasoning=note + out.reasoning)

    # --- internals ---------------------------------------------------------------------

    def _score_window(self, window: Observation) -> tuple[float | None, float]:
        """The last pair's score and the threshold, adding the window's new pairs to the day."""
        frames, offsets = window.frames, window.frame_offsets_s
        last: float | None = None
        for i in range(1, len(frames)):
            key = round(window.t + offsets[i], 3)
            if key not in self._scores:
                self._scores[key] = self._pair_score(frames[i - 1], frames[i])
            last = self._scores[key]
        while len(self._scores) > self.config.history:
            del self._scores[min(self._scores)]
        if self.config.threshold is not None:
            return last, self.config.threshold
        return last, calibrate_threshold(list(self._scores.values()), self.config)

    def _pair_score(self, pre: bytes, post: bytes) -> float:
        pair = (pre, post)
        score = self._by_content.get(pair)
        if score is None:
            score = self._by_content[pair] = self.detector.score(pre, post)
            while len(self._by_content) > self.config.history:
                del self._by_content[next(iter(self._by_content))]  # the oldest
        return score


__all__ = [
    "EventDrivenPredictor",
    "FlowChangeDetector",
    "FlowConfig",
    "calibrate_threshold",
]

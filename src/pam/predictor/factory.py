"""Building a predictor: one place that knows the backends and the memory-free baselines.

The predictor service, ``pam predict``, the evaluation and the benchmarks all build their
predictor here, so a backend is configured the same way everywhere.
"""

from __future__ import annotations

from typing import Any, Literal

from pam.memory.catalog import TaskCatalog
from pam.memory.model import Memory
from pam.predictor.gate import GateConfig, GatedPredictor
from pam.predictor.prediction import TaskPredictor
from pam.vlm.chat import VlmConfig

Backend = Literal["embedded", "vlm"]
Baseline = Literal["zero_shot", "event_driven", "lit"]
BACKENDS: tuple[str, ...] = ("embedded", "vlm")
BASELINES: tuple[str, ...] = ("zero_shot", "event_driven", "lit")


def make_predictor(
    catalog: TaskCatalog,
    memory: Memory | None = None,
    *,
    backend: Backend = "embedded",
    baseline: Baseline | None = None,
    vlm: VlmConfig | None = None,
    embedder: Any = None,
    gate: GateConfig | None = None,
) -> TaskPredictor:
    """A ``TaskPredictor`` for ``catalog``.

    ``baseline`` picks a memory-free baseline (``memory`` is then ignored): ``zero_shot``
    (the backend with no memory), ``event_driven`` (the backend asked only on a scene
    change) or ``lit`` (object-progress tracking, no model at all). ``vlm`` configures the
    ``vlm`` backend (required for it); ``embedder`` shares one sentence-embedding model
    between several embedded predictors. ``gate`` puts the predictor behind a
    ``GatedPredictor`` (``pam.predictor.gate``): the model is asked only on ticks with news.
    """
    made = _make(catalog, memory, backend=backend, baseline=baseline, vlm=vlm, embedder=embedder)
    return made if gate is None else GatedPredictor(made, gate)


def _make(
    catalog: TaskCatalog,
    memory: Memory | None,
    *,
    backend: Backend,
    baseline: Baseline | None,
    vlm: VlmConfig | None,
    embedder: Any,
) -> TaskPredictor:
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    if baseline is not None and baseline not in BASELINES:
        raise ValueError(f"unknown baseline {baseline!r}; choose from {', '.join(BASELINES)}")
    if baseline == "lit":
        from pam.predictor.lit import LitPredictor

        return LitPredictor(catalog)
    base_memory = None if baseline is not None else memory
    if backend == "vlm":
        if vlm is None:
            raise ValueError("the vlm backend needs a VlmConfig (the server's URL and model)")
        from pam.predictor.vlm import VlmPredictor

        base: TaskPredictor = VlmPredictor(catalog, base_memory, vlm)
    else:
        from pam.predictor.embedded import EmbeddedPredictor
        from pam.predictor.matcher import TriggerMatcher

        matcher = TriggerMatcher(embedder=embedder) if embedder is not None else None
        base = EmbeddedPredictor(catalog, base_memory, matcher=matcher)
    if baseline == "event_driven":
        from pam.predictor.event_driven import EventDrivenPredictor

        return EventDrivenPredictor(catalog, base)
    return base

"""Building a reflector: one place that knows the backends.

The reflector service, ``pam reflect`` and the evaluation all build their reflector here.
"""

from __future__ import annotations

from typing import Any, Literal

from pam.memory.catalog import TaskCatalog
from pam.reflector.reflection import MemoryKind, Reflector
from pam.vlm.chat import VlmConfig

BACKENDS: tuple[str, ...] = ("embedded", "vlm")


def make_reflector(
    kind: MemoryKind,
    catalog: TaskCatalog,
    *,
    backend: Literal["embedded", "vlm"] = "embedded",
    vlm: VlmConfig | None = None,
    embedder: Any = None,
) -> Reflector:
    """A ``Reflector`` writing ``kind`` memories for ``catalog``.

    ``vlm`` configures the ``vlm`` backend (required for it; ``VlmConfig.for_reflector``
    gives the reflector's defaults: thinking on, a long answer); ``embedder`` shares one
    sentence-embedding model with embedded predictors.
    """
    if kind not in ("fsm", "list"):
        raise ValueError(f"kind must be 'fsm' or 'list', got {kind!r}")
    if backend == "vlm":
        if vlm is None:
            raise ValueError("the vlm backend needs a VlmConfig (the server's URL and model)")
        from pam.reflector.vlm import VlmReflector

        return VlmReflector(kind, vlm, catalog=catalog)
    if backend != "embedded":
        raise ValueError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    from pam.reflector.embedded import EmbeddedReflector

    return EmbeddedReflector(kind, catalog, embedder=embedder)

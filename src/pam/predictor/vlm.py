"""The ``vlm`` backend of System 2: one chat completion per tick against an OpenAI-compatible server.

The system prompt is built once per memory (``set_memory`` swaps it atomically, so the
memory service's watch stream can call it from its own thread); the user turn carries the
tick's time and frames. Thinking is off and the answer is constrained by a JSON schema
where the server allows it (appendix A.2). Every failure is a NO_ACT with the reason.
"""

from __future__ import annotations

import threading

import httpx

from pam.memory.catalog import TaskCatalog
from pam.memory.model import Memory
from pam.perception import Observation
from pam.predictor.answer import ErrorCounts, parse_prediction
from pam.predictor.prediction import Prediction
from pam.predictor.prompts import (
    PREDICTION_SCHEMA,
    Variant,
    system_prompt,
    user_content,
    variant_of,
)
from pam.vlm.chat import ChatClient, ChatStats, VlmConfig


class VlmPredictor:
    """A ``TaskPredictor`` backed by a vision-language model server.

    ``catalog`` is the scenario's task list; ``memory`` the memory to start with (None: the
    zero-shot baseline). ``client`` may be shared or injected; by default one is built from
    ``config`` (with ``transport`` for tests) and owned, so ``close`` closes it.
    """

    def __init__(
        self,
        catalog: TaskCatalog,
        memory: Memory | None = None,
        config: VlmConfig | None = None,
        *,
        client: ChatClient | None = None,
        transport: httpx.BaseTransport | None = None,
        environment: str | None = None,
    ) -> None:
        self.catalog = catalog
        self.config = config or (client.config if client else VlmConfig())
        self._owns_client = client is None
        self._client = client or ChatClient(self.config, transport=transport)
        self._environment = environment
        self._lock = threading.Lock()
        self.errors = ErrorCounts()
        self._memory: Memory | None = None
        self._system = ""
        self.set_memory(memory)

    @property
    def stats(self) -> ChatStats:
        """Calls, tokens and wall time spent on the server, for cost reporting."""
        return self._client.stats

    @property
    def memory(self) -> Memory | None:
        return self._memory

    @property
    def variant(self) -> Variant:
        return variant_of(self._memory)

    @property
    def system_prompt(self) -> str:
        return self._system

    def set_memory(self, memory: Memory | None) -> None:
        """Use ``memory`` (and its variant's prompt) from the next tick on."""
        prompt = system_prompt(memory, self.catalog, environment=self._environment)
        with self._lock:
            self._memory, self._system = memory, prompt

    def reset(self) -> None:
        """Nothing to forget: each tick is answered from its own window."""

    def messages(self, window: Observation) -> list[dict]:
        """The chat messages for ``window`` (system prompt, then the tick's user turn)."""
        with self._lock:
            system = self._system
        return [
            {"role": "system", "content": system},
            {"role": "user", "content": user_content(window)},
        ]

    def predict(self, window: Observation) -> Prediction:
        """Ask the server; a transport, truncation or parse failure is NO_ACT with ``error``."""
        if not window.frames:
            return self.errors.add(
                Prediction.no_act("no_frames: the vlm backend needs at least one frame")
            )
        try:
            reply = self._client.complete(self.messages(window), schema=PREDICTION_SCHEMA)
        except Exception as exc:  # a bug must not stop the tick loop: NO_ACT, counted, logged
            return self.errors.add(Prediction.no_act(f"internal: {type(exc).__name__}: {exc}"))
        if reply.error is not None:
            return self.errors.add(Prediction.no_act(reply.error, raw=reply.content or None))
        text = reply.content
        if not text.strip() and reply.reasoning.strip():
            # vLLM with a mismatched reasoning parser puts the answer in the reasoning field
            # when thinking is off (vllm#17349, #17609): read it from there.
            text = reply.reasoning
        return self.errors.add(parse_prediction(text, len(self.catalog)))

    def close(self) -> None:
        if self._owns_client:
            self._client.close()

    def __enter__(self) -> VlmPredictor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

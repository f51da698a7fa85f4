"""The ``vlm`` reflector: one thinking-enabled call per day, one repair round trip if needed.

The day is downsampled to 200 frames (appendix A.2), each scaled to at most 448x168 px so
that the request fits the served context (``pam.reflector.frames``); the prior memory, the
summary of what was perceived (``pam.reflector.summary``) and the feedback go in the user
turn as text. The answer is validated; on errors the model gets
them back once and answers again; if that answer is invalid too, the prior memory is kept
and the reflection carries the error.
"""

from __future__ import annotations

from dataclasses import dataclass

import httpx

from pam.memory.catalog import TaskCatalog
from pam.memory.model import Memory
from pam.perception import DayObservation
from pam.reflector.answer import read_memory, split_thinking
from pam.reflector.frames import REFLECTOR_FRAMES, load_frames
from pam.reflector.prompts import repair_request, system_prompt, user_content
from pam.reflector.reflection import MemoryKind, Reflection
from pam.reflector.summary import day_summary
from pam.vlm.chat import ChatClient, ChatReply, VlmConfig


@dataclass
class _Tally:
    calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    wall_s: float = 0.0

    def add(self, reply: ChatReply) -> None:
        self.calls += 1
        self.prompt_tokens += reply.prompt_tokens
        self.completion_tokens += reply.completion_tokens
        self.wall_s += reply.wall_s


class VlmReflector:
    """A ``Reflector`` backed by a reasoning VLM on an OpenAI-compatible server.

    ``kind`` is the memory kind it writes; ``config`` defaults to
    ``VlmConfig.for_reflector()`` (thinking on); ``catalog``, when given, is listed in the
    prompt and every action of the answer must be one of its tasks.
    """

    def __init__(
        self,
        kind: MemoryKind,
        config: VlmConfig | None = None,
        *,
        catalog: TaskCatalog | None = None,
        n_frames: int = REFLECTOR_FRAMES,
        client: ChatClient | None = None,
        transport: httpx.BaseTransport | None = None,
        environment: str | None = None,
    ) -> None:
        if kind not in ("fsm", "list"):
            raise ValueError(f"kind must be 'fsm' or 'list', got {kind!r}")
        if n_frames < 1:
            raise ValueError(f"n_frames must be at least 1, got {n_frames}")
        self.kind: MemoryKind = kind
        self.catalog = catalog
        self.n_frames = n_frames
        self.config = config or (client.config if client else VlmConfig.for_reflector())
        self._owns_client = client is None
        self._client = client or ChatClient(self.config, transport=transport)
        self._environment = environment

    def system_prompt(self, update: bool) -> str:
        return system_prompt(
            self.kind, update=update, catalog=self.catalog, environment=self._environment
        )

    def build(self, day: DayObservation) -> Reflection:
        """A first memory from one day, with no prior."""
        return self.reflect(day, None)

    def update(self, day: DayObservation, prior: Memory) -> Reflection:
        """The prior memory revised with the day's video, summary and feedback."""
        return self.reflect(day, prior)

    def reflect(self, day: DayObservation, prior: Memory | None) -> Reflection:
        """Build (``prior`` None) or update; the result never holds an invalid memory."""
        if prior is not None and prior.kind != self.kind:
            return Reflection(
                prior, error=f"bad_request: a {self.kind} reflector got a {prior.kind} memory"
            )
        try:
            frames = load_frames(day.frames, self.n_frames)
        except (OSError, ValueError) as exc:
            return Reflection(prior, error=f"no_frames: cannot read the day's frames ({exc})")
        if not frames:
            return Reflection(prior, error="no_frames: the day has no frames")
        messages = [
            {"role": "system", "content": self.system_prompt(update=prior is not None)},
            {
                "role": "user",
                "content": user_content(day.day, frames, prior, day_summary(day), day.feedback),
            },
        ]
        tally = _Tally()
        traces: list[str] = []
        answer, error = self._ask(messages, tally, traces)
        if error is not None:
            return self._result(prior, tally, traces, error=error, raw=answer)
        memory, issues = read_memory(answer, self.kind, self.catalog)
        if memory is not None:
            return self._result(memory, tally, traces, raw=answer)
        messages += [
            {"role": "assistant", "content": answer},
            {"role": "user", "content": repair_request(issues)},
        ]
        answer, error = self._ask(messages, tally, traces)
        if error is not None:
            return self._result(
                prior, tally, traces, error=f"{error} (in the repair round trip)", raw=answer
            )
        memory, issues2 = read_memory(answer, self.kind, self.catalog)
        if memory is not None:
            return self._result(memory, tally, traces, raw=answer, repaired=True)
        listed = "; ".join(str(i) for i in issues2[:10])
        more = f" (+{len(issues2) - 10} more)" if len(issues2) > 10 else ""
        err = f"invalid_memory: still invalid after one repair, prior memory kept: {listed}{more}"
        return self._result(prior, tally, traces, error=err, raw=answer)

    def _ask(
        self, messages: list[dict], tally: _Tally, traces: list[str]
    ) -> tuple[str, str | None]:
        reply = self._client.complete(messages)
        tally.add(reply)
        answer, reasoning = split_thinking(reply.content, reply.reasoning)
        if reasoning:
            traces.append(reasoning)
        return answer, reply.error

    @staticmethod
    def _result(memory: Memory | None, tally: _Tally, traces: list[str], **kw) -> Reflection:
        return Reflection(
            memory,
            reasoning="\n\n--- repair ---\n\n".join(traces),
            calls=tally.calls,
            prompt_tokens=tally.prompt_tokens,
            completion_tokens=tally.completion_tokens,
            wall_s=tally.wall_s,
            **kw,
        )

    def close(self) -> None:
        if self._owns_client:
            self._client.close()

    def __enter__(self) -> VlmReflector:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

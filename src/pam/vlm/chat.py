"""An OpenAI-compatible chat-completions client (vLLM, Ollama, ...) over one httpx.Client.

Shared by the VLM predictor and the VLM reflector. ``ChatClient.complete`` never raises:
transport and protocol failures come back as ``ChatReply.error`` ("<kind>: <detail>", the
kinds of ``pam.vlm.errors.ERROR_KINDS``). One retry with backoff covers connection
errors, timeouts and 5xx; a 400 on a request that carried ``response_format`` is retried
once without it, and if that succeeds the client stops sending it (the server does not
support it).

``VlmConfig.deadline_s`` bounds a whole call (every attempt, the backoff and the body):
httpx's ``timeout_s`` is per socket read, so a server that sends its headers and then
dribbles the body a byte at a time would never time out on it alone. With a deadline the
attempt runs on a worker thread that reads the body in chunks; the caller waits until the
deadline at most, and the abandoned worker stops at its next chunk or read timeout.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import httpx

from pam.vlm.errors import error_kind, is_size_refusal


@dataclass(frozen=True)
class VlmConfig:
    """How to reach and sample the model server."""

    base_url: str = "http://127.0.0.1:8000/v1"  # up to and including /v1
    model: str = "Qwen/Qwen3.5-27B-FP8"  # the paper's backbone, FP8 to fit one GPU
    api_key: str = ""  # sent as a Bearer token when set (vLLM --api-key, hosted servers)
    temperature: float = 0.3  # the paper's setting for both predictor and reflector
    top_p: float | None = None  # None: the server's default
    max_tokens: int = 512  # the predictor answers one short JSON object; caps a runaway answer
    timeout_s: float = 30.0  # per HTTP attempt; the paper measures ~1 s per predictor call
    use_json_schema: bool = True  # send response_format json_schema (falls back on a 400)
    enable_thinking: bool = (
        False  # chat_template_kwargs; off for the predictor, on for the reflector
    )
    retries: int = 1  # extra attempts on connection errors, timeouts and 5xx
    backoff_s: float = 0.5  # wait before a retry, doubled each time
    # Wall-clock bound on one call, retries and a slowly dribbled body included; None: only
    # timeout_s per read. The live predictor sets a few seconds: a late answer is stale.
    deadline_s: float | None = None

    def __post_init__(self) -> None:
        if not self.base_url.startswith(("http://", "https://")):
            raise ValueError(f"base_url must start with http:// or https://, got {self.base_url!r}")
        if not self.model:
            raise ValueError("model must name the served model, got ''")
        if not 0.0 <= self.temperature <= 2.0:
            raise ValueError(f"temperature must be between 0 and 2, got {self.temperature}")
        if self.top_p is not None and not 0.0 < self.top_p <= 1.0:
            raise ValueError(f"top_p must be in (0, 1], got {self.top_p}")
        if self.max_tokens < 1:
            raise ValueError(f"max_tokens must be positive, got {self.max_tokens}")
        if self.timeout_s <= 0:
            raise ValueError(f"timeout_s must be positive, got {self.timeout_s}")
        if self.deadline_s is not None and self.deadline_s <= 0:
            raise ValueError(f"deadline_s must be positive, got {self.deadline_s}")
        if self.retries < 0 or self.backoff_s < 0:
            raise ValueError(
                f"retries and backoff_s must be >= 0, got {self.retries}, {self.backoff_s}"
            )

    @classmethod
    def for_reflector(cls, **overrides: Any) -> VlmConfig:
        """Defaults for the reflector: thinking on, a long answer, minutes per call (at most
        half an hour, however the server dribbles its answer)."""
        base = cls(
            max_tokens=32768,
            timeout_s=900.0,
            deadline_s=1800.0,
            use_json_schema=False,
            enable_thinking=True,
        )
        return replace(base, **overrides)


@dataclass(frozen=True)
class ChatReply:
    """One logical call's outcome. ``error`` is None when ``content`` is a complete answer."""

    content: str = ""
    reasoning: str = ""  # message.reasoning (vLLM >= 0.9) or message.reasoning_content
    finish_reason: str | None = None
    prompt_tokens: int = 0
    completion_tokens: int = 0
    wall_s: float = 0.0
    error: str | None = None
    status: int | None = None  # the HTTP status, None when no response came


@dataclass
class ChatStats:
    """Cost counters for the evaluation's report; ``calls`` counts logical calls."""

    calls: int = 0
    attempts: int = 0  # HTTP requests, retries and fallbacks included
    failures: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    wall_s: float = 0.0
    schema_fallbacks: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    def record(self, reply: ChatReply, attempts: int) -> None:
        with self._lock:
            self.calls += 1
            self.attempts += attempts
            self.failures += reply.error is not None
            self.prompt_tokens += reply.prompt_tokens
            self.completion_tokens += reply.completion_tokens
            self.wall_s += reply.wall_s


class ChatClient:
    """Chat completions against ``config.base_url``; one connection pool for its lifetime."""

    def __init__(
        self,
        config: VlmConfig,
        *,
        transport: httpx.BaseTransport | None = None,
        sleep: Callable[[float], None] = time.sleep,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.config = config
        self.stats = ChatStats()
        self._sleep = sleep
        self._clock = clock
        self._schema_ok = config.use_json_schema
        headers = {"Authorization": f"Bearer {config.api_key}"} if config.api_key else {}
        self._http = httpx.Client(
            base_url=config.base_url.rstrip("/"),
            headers=headers,
            timeout=httpx.Timeout(config.timeout_s),
            transport=transport,
        )

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> ChatClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def body(
        self, messages: list[dict[str, Any]], schema: dict[str, Any] | None = None
    ) -> dict[str, Any]:
        """The request body for ``messages``; ``schema`` becomes response_format if enabled."""
        cfg = self.config
        body: dict[str, Any] = {
            "model": cfg.model,
            "messages": messages,
            "temperature": cfg.temperature,
            "max_tokens": cfg.max_tokens,
            "chat_template_kwargs": {"enable_thinking": cfg.enable_thinking},
        }
        if cfg.top_p is not None:
            body["top_p"] = cfg.top_p
        if schema is not None and self._schema_ok:
            body["response_format"] = {
                "type": "json_schema",
                "json_schema": {
                    "name": schema.get("title", "answer"),
                    "schema": schema,
                    "strict": True,
                },
            }
        return body

    def complete(
        self, messages: list[dict[str, Any]], schema: dict[str, Any] | None = None
    ) -> ChatReply:
        """One chat completion; never raises. A 'length' finish is an error ('truncated')."""
        start = self._clock()
        limit = self.config.deadline_s
        deadline = None if limit is None else time.monotonic() + limit
        body = self.body(messages, schema)
        attempts = 0
        retries_left = self.config.retries
        delay = self.config.backoff_s
        fell_back = False
        while True:
            attempts += 1
            reply, retryable = self._bounded(body, deadline)
            too_large = error_kind(reply.error) == "too_large"
            if reply.status == 400 and "response_format" in body and not too_large:
                # Perhaps the server rejects structured output: ask again without it.
                body = {k: v for k, v in body.items() if k != "response_format"}
                fell_back = True
                continue
            if deadline is not None and time.monotonic() + delay >= deadline:
                retryable = False  # no time left for another attempt
            if retryable and retries_left > 0:
                retries_left -= 1
                self._sleep(delay)
                delay *= 2
                continue
            break
        if fell_back and reply.error is None:
            # It was the response_format: stop sending it to this server.
            self._schema_ok = False
            self.stats.schema_fallbacks += 1
        reply = replace(reply, wall_s=self._clock() - start)
        self.stats.record(reply, attempts)
        return reply

    def _bounded(self, body: dict[str, Any], deadline: float | None) -> tuple[ChatReply, bool]:
        """``_attempt``, given up at ``deadline`` (time.monotonic) however the server answers."""
        if deadline is None:
            return self._attempt(body)
        left = deadline - time.monotonic()
        late = ChatReply(
            error=f"timeout: no complete answer within the {self.config.deadline_s} s deadline"
        )
        if left <= 0:
            return late, False
        out: list[tuple[ChatReply, bool]] = []
        cancel = threading.Event()
        worker = threading.Thread(
            target=lambda: out.append(
                self._attempt(body, cancel, min(left, self.config.timeout_s))
            ),
            name="vlm-request",
            daemon=True,
        )
        worker.start()
        worker.join(left)
        if not out:
            cancel.set()  # the worker drops the response at its next chunk or read timeout
            return late, False
        return out[0]

    def _attempt(
        self,
        body: dict[str, Any],
        cancel: threading.Event | None = None,
        timeout_s: float | None = None,
    ) -> tuple[ChatReply, bool]:
        """(reply, whether a retry may help)."""
        try:
            resp = self._post(body, cancel, timeout_s)
        except httpx.TimeoutException as exc:
            return ChatReply(
                error=f"timeout: no answer within {self.config.timeout_s} s ({type(exc).__name__})"
            ), True
        except (httpx.ConnectError, httpx.RemoteProtocolError, httpx.ReadError) as exc:
            return ChatReply(error=f"connection: {type(exc).__name__}: {exc}"), True
        except httpx.HTTPError as exc:
            return ChatReply(error=f"connection: {type(exc).__name__}: {exc}"), False
        if resp.status_code >= 500:
            err = f"server_error: HTTP {resp.status_code}: {resp.text[:200]}"
            return ChatReply(error=err, status=resp.status_code), True
        if resp.status_code >= 400:
            message = _error_message(resp)
            kind = "too_large" if is_size_refusal(message) else "bad_request"
            err = f"{kind}: HTTP {resp.status_code}: {message}"
            return ChatReply(error=err, status=resp.status_code), False
        return replace(_reply_from(resp), status=resp.status_code), False

    def _post(
        self, body: dict[str, Any], cancel: threading.Event | None, timeout_s: float | None
    ) -> httpx.Response:
        """POST the request; the body read in chunks when ``cancel`` may end it early."""
        if cancel is None:
            return self._http.post("/chat/completions", json=body)
        with self._http.stream(
            "POST", "/chat/completions", json=body, timeout=httpx.Timeout(timeout_s)
        ) as resp:
            chunks = []
            for chunk in resp.iter_bytes():
                if cancel.is_set():
                    raise httpx.ReadTimeout("past the call's deadline", request=resp.request)
                chunks.append(chunk)
            return httpx.Response(
                resp.status_code,
                headers=resp.headers,
                content=b"".join(chunks),
                request=resp.request,
            )


def _reply_from(resp: httpx.Response) -> ChatReply:
    try:
        data = resp.json()
        choice = data["choices"][0]
        message = choice["message"]
    except (ValueError, KeyError, IndexError, TypeError) as exc:
        return ChatReply(error=f"bad_response: not a chat completion ({type(exc).__name__}: {exc})")
    if not isinstance(message, dict):
        return ChatReply(error="bad_response: choices[0].message is not an object")
    usage = data.get("usage") if isinstance(data.get("usage"), dict) else {}
    content = message.get("content") or ""
    reasoning = message.get("reasoning") or message.get("reasoning_content") or ""
    finish = choice.get("finish_reason")
    reply = ChatReply(
        content=content if isinstance(content, str) else "",
        reasoning=reasoning if isinstance(reasoning, str) else "",
        finish_reason=finish,
        prompt_tokens=_count(usage.get("prompt_tokens")),
        completion_tokens=_count(usage.get("completion_tokens")),
    )
    if finish == "length":
        return replace(reply, error="truncated: the answer hit max_tokens (finish_reason 'length')")
    return reply


def _error_message(resp: httpx.Response) -> str:
    """The server's own words: ``error.message`` (OpenAI, vLLM) or ``message``, else the body."""
    try:
        data = resp.json()
        error = data.get("error") if isinstance(data.get("error"), dict) else data
        message = error.get("message")
    except (ValueError, AttributeError):
        message = None
    text = message if isinstance(message, str) and message else resp.text
    return " ".join(text.split())[:400]


def _count(value: object) -> int:
    return value if isinstance(value, int) and not isinstance(value, bool) and value > 0 else 0

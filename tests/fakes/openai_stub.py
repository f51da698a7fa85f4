"""An OpenAI-compatible chat-completions server for tests, on a free loopback port.

A full fake, not a mock: it speaks HTTP, checks every request it gets against the wire
format and the test's ``Expectations``, records it, and answers from a script of
``Reply`` values (then the default reply). Each check that fails is added to the
request's ``problems`` and to ``stub.problems``; a test asserts that list is empty.

    with OpenAIStub(model="m") as stub:
        stub.expect = Expectations(n_images=5, temperature=0.3, enable_thinking=False)
        stub.script(Reply.server_error(), Reply.json({"task_index": 1}))
        ...  # client under test uses stub.url
        assert stub.problems == []
"""

from __future__ import annotations

import base64
import io
import json
import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from PIL import Image

_DATA_URL = "data:image/jpeg;base64,"


@dataclass(frozen=True)
class Reply:
    """One scripted answer: a status, a message, or a raw body, optionally after a delay."""

    content: str | None = ""
    reasoning: str | None = None
    finish_reason: str = "stop"
    status: int = 200
    raw_body: str | None = None  # sent verbatim instead of a chat completion
    delay_s: float = 0.0  # wait before answering (beyond the client's timeout: a hang)
    usage: bool = True  # include a usage block
    hang: bool = False  # send the status and headers, then never the body (a stalled stream)

    @classmethod
    def json(cls, obj: Any, **kw: Any) -> Reply:
        return cls(content=json.dumps(obj), **kw)

    @classmethod
    def fenced(cls, obj: Any, **kw: Any) -> Reply:
        return cls(
            content="Sure, here it is.\n```json\n" + json.dumps(obj, indent=2) + "\n```\n", **kw
        )

    @classmethod
    def malformed(cls) -> Reply:
        return cls(content='{"observation": "a person", "task_index": ')

    @classmethod
    def length(cls) -> Reply:
        return cls(content='{"observation": "The person is pouring cer', finish_reason="length")

    @classmethod
    def server_error(cls, status: int = 500) -> Reply:
        return cls(status=status, raw_body=json.dumps({"error": {"message": "internal error"}}))

    @classmethod
    def hung(cls) -> Reply:
        """Headers sent, body never: the client must give up on its own deadline."""
        return cls(hang=True)

    @classmethod
    def slow(cls, delay_s: float, then: Reply | None = None) -> Reply:
        base = then or cls.json({"observation": "late", "reasoning": "late", "task_index": -1})
        return cls(**{**base.__dict__, "delay_s": delay_s})


@dataclass
class Expectations:
    """What every request must carry; None (or empty) skips a check."""

    model: str | None = None
    n_images: int | None = None
    max_images: int | None = None
    system_contains: tuple[str, ...] = ()
    system_excludes: tuple[str, ...] = ()
    temperature: float | None = None
    enable_thinking: bool | None = None
    response_format: bool | None = None  # True: must carry the json_schema; False: must not
    schema_keys: tuple[str, ...] = ("observation", "reasoning", "task_index")
    max_tokens_at_most: int | None = None


@dataclass
class RecordedRequest:
    """A request as received: the parsed body, the headers, the decoded images, the problems."""

    path: str
    headers: dict[str, str]
    body: dict[str, Any]
    images: list[bytes] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    prompt_tokens: int | None = None  # what a server that counts them (the vLLM fake) counted

    @property
    def system(self) -> str:
        msgs = [m for m in self.body.get("messages", []) if m.get("role") == "system"]
        return msgs[0]["content"] if msgs and isinstance(msgs[0].get("content"), str) else ""

    @property
    def user_text(self) -> str:
        parts = []
        for m in self.body.get("messages", []):
            if m.get("role") != "user":
                continue
            content = m.get("content")
            if isinstance(content, str):
                parts.append(content)
            else:
                parts += [p.get("text", "") for p in content if p.get("type") == "text"]
        return "\n".join(parts)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def refused_url() -> str:
    """A base URL on which nothing listens (connection refused)."""
    return f"http://127.0.0.1:{free_port()}/v1"


class OpenAIStub:
    """The stub server. ``url`` is the base URL (ending in /v1) to give the client."""

    def __init__(
        self,
        *,
        model: str = "stub-model",
        api_key: str | None = None,
        default: Reply | Callable[[RecordedRequest], Reply] | None = None,
        reject_response_format: bool = False,
        decode_images: bool = True,
    ) -> None:
        self.model = model
        self.api_key = api_key
        self.default = default or Reply.json({"observation": "", "reasoning": "", "task_index": -1})
        self.reject_response_format = reject_response_format
        self.decode_images = decode_images  # off only for benchmarks: the JPEG check is slow
        self.expect = Expectations(model=model)
        self.requests: list[RecordedRequest] = []
        self._script: deque[Reply] = deque()
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), self._handler_class())
        self._server.daemon_threads = True
        self._thread = threading.Thread(
            target=self._server.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True
        )

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self._server.server_address[1]}/v1"

    @property
    def problems(self) -> list[str]:
        with self._lock:
            return [f"request {i}: {p}" for i, r in enumerate(self.requests) for p in r.problems]

    def script(self, *replies: Reply) -> None:
        """Answer the next requests with ``replies``, in order, then with the default."""
        with self._lock:
            self._script.extend(replies)

    def start(self) -> OpenAIStub:
        self._thread.start()
        return self

    def close(self) -> None:
        self._stopping.set()  # releases slow replies
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)

    def __enter__(self) -> OpenAIStub:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- serving ----------------------------------------------------------------------

    def _handler_class(self) -> type[BaseHTTPRequestHandler]:
        stub = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"  # keep-alive, so the client's connection reuse is real
            disable_nagle_algorithm = True  # headers and body go out separately: no 40 ms ACK stall

            def do_POST(self) -> None:  # noqa: N802 - http.server's naming
                length = int(self.headers.get("Content-Length") or 0)
                raw = self.rfile.read(length)
                status, body, delay = stub._serve(self.path, dict(self.headers), raw)
                if delay and stub._stopping.wait(delay):
                    return
                data = b"" if body is None else body.encode()
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data) if body is not None else 4096))
                    self.end_headers()
                    if body is None:  # a stalled stream: the promised body never comes
                        self.wfile.flush()
                        stub._stopping.wait()
                        return
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (timeout); nothing to answer

            def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
                pass

        return Handler

    def _serve(
        self, path: str, headers: dict[str, str], raw: bytes
    ) -> tuple[int, str | None, float]:
        """(status, body, delay) of the answer; body None: headers, then nothing."""
        try:
            body = json.loads(raw)
        except ValueError:
            body = {}
        rec = RecordedRequest(
            path=path, headers=headers, body=body if isinstance(body, dict) else {}
        )
        if not isinstance(body, dict):
            rec.problems.append("the body is not a JSON object")
        self._check(rec, headers)
        refusal = self._refusal(rec)
        with self._lock:
            self.requests.append(rec)
            reply = self._script.popleft() if self._script and refusal is None else None
        if refusal is not None:
            status, message = refusal
            kind = {404: "NotFoundError", 503: "ServiceUnavailableError"}.get(
                status, "BadRequestError"
            )
            err = {"error": {"message": message, "type": kind, "code": status}}
            return status, json.dumps(err), 0.0
        if reply is None:
            reply = self.default(rec) if callable(self.default) else self.default
        if reply.hang:
            return reply.status, None, reply.delay_s
        if reply.raw_body is not None:
            return reply.status, reply.raw_body, reply.delay_s
        return reply.status, json.dumps(self._completion(rec, reply)), reply.delay_s

    def _refusal(self, rec: RecordedRequest) -> tuple[int, str] | None:
        """(status, message) when the server refuses ``rec`` before answering; None to answer.

        A refused request does not use up a scripted reply."""
        if self.reject_response_format and "response_format" in rec.body:
            return 400, "response_format is not supported by this server"
        return None

    def _completion(self, rec: RecordedRequest, reply: Reply) -> dict[str, Any]:
        message: dict[str, Any] = {"role": "assistant", "content": reply.content}
        if reply.reasoning is not None:
            message["reasoning"] = reply.reasoning
        out: dict[str, Any] = {
            "id": f"chatcmpl-{len(self.requests)}",
            "object": "chat.completion",
            "created": int(time.time()),
            "model": rec.body.get("model", self.model),
            "choices": [{"index": 0, "message": message, "finish_reason": reply.finish_reason}],
        }
        if reply.usage:
            prompt = len(json.dumps(rec.body.get("messages", ""))) // 4
            completion = len(reply.content or "") // 4 + len(reply.reasoning or "") // 4 + 1
            out["usage"] = {
                "prompt_tokens": prompt,
                "completion_tokens": completion,
                "total_tokens": prompt + completion,
            }
        return out

    # --- checks -----------------------------------------------------------------------

    def _check(self, rec: RecordedRequest, headers: dict[str, str]) -> None:
        bad, body, exp = rec.problems.append, rec.body, self.expect
        if rec.path.rstrip("/") != "/v1/chat/completions":
            bad(f"path {rec.path!r} is not /v1/chat/completions")
        if self.api_key is not None:
            auth = {k.lower(): v for k, v in headers.items()}.get("authorization")
            if auth != f"Bearer {self.api_key}":
                bad(f"authorization header {auth!r} is not the Bearer token")
        if exp.model is not None and body.get("model") != exp.model:
            bad(f"model {body.get('model')!r} != {exp.model!r}")
        messages = body.get("messages")
        if not isinstance(messages, list) or not messages:
            bad("messages must be a non-empty list")
            return
        for i, m in enumerate(messages):
            self._check_message(rec, i, m)
        system = rec.system
        for part in exp.system_contains:
            if part not in system:
                bad(f"the system prompt lacks {part!r}")
        for part in exp.system_excludes:
            if part in system:
                bad(f"the system prompt must not contain {part!r}")
        n = len(rec.images)
        if exp.n_images is not None and n != exp.n_images:
            bad(f"{n} images, expected {exp.n_images}")
        if exp.max_images is not None and n > exp.max_images:
            bad(f"{n} images, at most {exp.max_images} expected")
        if exp.temperature is not None and body.get("temperature") != exp.temperature:
            bad(f"temperature {body.get('temperature')!r} != {exp.temperature}")
        thinking = (body.get("chat_template_kwargs") or {}).get("enable_thinking")
        if exp.enable_thinking is not None and thinking is not exp.enable_thinking:
            bad(f"chat_template_kwargs.enable_thinking {thinking!r} != {exp.enable_thinking}")
        max_tokens = body.get("max_tokens")
        if exp.max_tokens_at_most is not None and not (
            isinstance(max_tokens, int) and max_tokens <= exp.max_tokens_at_most
        ):
            bad(f"max_tokens {max_tokens!r} is not capped at {exp.max_tokens_at_most}")
        self._check_schema(rec)

    def _check_message(self, rec: RecordedRequest, i: int, m: Any) -> None:
        bad = rec.problems.append
        if not isinstance(m, dict) or m.get("role") not in ("system", "user", "assistant"):
            bad(f"messages[{i}] has no valid role")
            return
        content = m.get("content")
        if isinstance(content, str):
            return
        if not isinstance(content, list):
            bad(f"messages[{i}].content is neither a string nor a list of parts")
            return
        for j, part in enumerate(content):
            kind = part.get("type") if isinstance(part, dict) else None
            if kind == "text" and isinstance(part.get("text"), str):
                continue
            if kind != "image_url":
                bad(f"messages[{i}].content[{j}] is not a text or image_url part")
                continue
            url = (part.get("image_url") or {}).get("url", "")
            if not url.startswith(_DATA_URL):
                bad(f"messages[{i}].content[{j}] is not a base64 JPEG data URL")
                continue
            if not self.decode_images:
                rec.images.append(b"")
                continue
            try:
                data = base64.b64decode(url[len(_DATA_URL) :], validate=True)
                with Image.open(io.BytesIO(data)) as img:
                    if img.format != "JPEG":
                        raise ValueError(f"format {img.format}")
                    img.verify()
            except Exception as exc:
                bad(f"messages[{i}].content[{j}] does not decode as a JPEG ({exc})")
                continue
            rec.images.append(data)

    def _check_schema(self, rec: RecordedRequest) -> None:
        bad, want = rec.problems.append, self.expect.response_format
        rf = rec.body.get("response_format")
        if want is False and rf is not None:
            bad("response_format must be absent")
        if want is True and rf is None:
            bad("response_format is missing")
        if rf is None:
            return
        schema = ((rf.get("json_schema") or {}) if rf.get("type") == "json_schema" else {}).get(
            "schema"
        )
        if not isinstance(schema, dict):
            bad("response_format is not {type: json_schema, json_schema: {schema}}")
            return
        props = set((schema.get("properties") or {}).keys())
        for key in self.expect.schema_keys:
            if key not in props or key not in schema.get("required", []):
                bad(f"the response schema does not require {key!r}")

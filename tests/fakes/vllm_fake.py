"""A fake vLLM server: the OpenAI-compatible stub with the limits vLLM enforces.

``VllmFake`` is an ``OpenAIStub`` (same script, expectations and recorded requests) that
also refuses what a vLLM server started with a given command line would refuse, with the
status and the kind of message vLLM sends:

- a model it does not serve: HTTP 404 "The model `x` does not exist.";
- more images than ``--limit-mm-per-prompt`` allows: HTTP 400 "At most N image(s) may be
  provided in one prompt." (vLLM's default, without the flag, is one per modality);
- prompt tokens + ``max_tokens`` beyond ``--max-model-len``: HTTP 400 "This model's maximum
  context length is N tokens. However, you requested M tokens (P in the messages, C in the
  completion). ..." (vLLM may instead cut the answer at the context's end when the images
  are expanded after its text check; either way the request does not fit, so the fake
  refuses it);
- ``response_format`` when built with ``structured_output=False``: HTTP 400;
- while ``loading`` is set: HTTP 503, as a server still loading its weights behind a proxy.

It also behaves like one: ``latency_s`` makes every answer slow, ``Reply.hung()`` sends the
headers and then nothing, a scripted ``reasoning`` comes back in ``message.reasoning``
only with ``--reasoning-parser`` (without one it stays in the content as a ``<think>``
block), an answer longer than ``max_tokens`` is cut with ``finish_reason`` "length", and
``usage`` reports the fake's own token counts.

The limits come from a serving command: ``ServeCommand.from_readme()`` parses the one the
README documents, so that a test against ``VllmFake(ServeCommand.from_readme())`` fails when
our requests would not fit the documented server.

Prompt tokens are estimated conservatively (above what Qwen's tokenizer counts):

- text: one token per digit (Qwen's tokenizer splits numbers into digits) plus one per 3
  other characters (English runs near 4 characters a token), plus 8 tokens of chat
  template per message and 8 for the assistant turn's header;
- an image: resized as the Qwen vision processors do (``smart_resize``: each side rounded
  to a multiple of patch x merge pixels, the area kept between the processor's minimum and
  maximum), one token per merged patch, plus the vision start and end tokens. Both Qwen2.5-VL
  (28 px, 3,136..12,845,056 px) and Qwen3-VL / Qwen3.5 (32 px, 65,536..16,777,216 px) are
  computed and the larger count is used: 209 tokens for a 640x240 frame (Qwen2.5-VL's; 162
  for Qwen3-VL).
"""

from __future__ import annotations

import io
import math
import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from PIL import Image

from tests.fakes.openai_stub import OpenAIStub, RecordedRequest, Reply

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
COMPOSE = ROOT / "deploy" / "compose.yaml"

# (patch x merge pixels, min pixels, max pixels) of the Qwen vision processors.
QWEN_VISION = {
    "qwen2.5-vl": (28, 56 * 56, 16384 * 28 * 28),
    "qwen3-vl": (32, 65536, 16777216),
}
VISION_MARKERS = 2  # <|vision_start|> ... <|vision_end|> around each image's pads
TEMPLATE_PER_MESSAGE = 8  # <|im_start|>role\n ... <|im_end|>\n, rounded up
TEMPLATE_ASSISTANT = 8  # <|im_start|>assistant\n and an empty think block
CHARS_PER_TOKEN = 3


@dataclass(frozen=True)
class ServeCommand:
    """What a ``vllm serve`` command line sets that a client must fit."""

    model: str
    max_model_len: int | None = None  # None: the model's own (not known here)
    limit_mm: dict[str, int] = field(default_factory=dict)
    reasoning_parser: str | None = None

    def limit(self, modality: str) -> int:
        return self.limit_mm.get(modality, 1)  # vLLM's default: one item per modality

    @classmethod
    def parse(cls, args: list[str]) -> ServeCommand:
        """``vllm serve MODEL --flag value ...`` or the container's ``--model MODEL ...``."""
        import json

        args = list(args)
        if args[:2] == ["vllm", "serve"]:
            args = ["--model", *args[2:]]
        opts: dict[str, str] = {}
        i = 0
        while i < len(args):
            flag = args[i]
            if not flag.startswith("--"):
                raise ValueError(f"unexpected argument {flag!r} in the serving command")
            name, _, value = flag[2:].partition("=")
            if not value:
                value = args[i + 1] if i + 1 < len(args) else ""
                i += 1
            opts[name] = value
            i += 1
        if "model" not in opts:
            raise ValueError("the serving command names no model")
        mm = json.loads(opts["limit-mm-per-prompt"]) if "limit-mm-per-prompt" in opts else {}
        max_len = opts.get("max-model-len")
        return cls(
            model=opts["model"],
            max_model_len=int(max_len) if max_len else None,
            limit_mm={k: int(v) for k, v in mm.items()},
            reasoning_parser=opts.get("reasoning-parser"),
        )

    @classmethod
    def from_readme(cls, path: Path = README) -> ServeCommand:
        """The ```bash block under "## Pointing it at a real VLM server"."""
        text = path.read_text()
        section = text.split("## Pointing it at a real VLM server", 1)[1].split("\n## ", 1)[0]
        block = re.search(r"```bash\n(.*?)```", section, re.DOTALL)
        if block is None:
            raise ValueError(f"{path}: no ```bash block in the VLM server section")
        line = " ".join(block.group(1).replace("\\\n", " ").split())
        return cls.parse(shlex.split(line))

    @classmethod
    def from_compose(cls, path: Path = COMPOSE) -> ServeCommand:
        """The ``vllm`` service's command in deploy/compose.yaml (``${VAR:-default}`` as default)."""
        import yaml

        service = yaml.safe_load(path.read_text())["services"]["vllm"]
        args = [re.sub(r"\$\{\w+:-([^}]*)\}", r"\1", str(a)) for a in service["command"]]
        return cls.parse(args)


def vision_tokens(width: int, height: int, processor: str) -> int:
    """Tokens a Qwen vision encoder gives one ``width`` x ``height`` image (markers included)."""
    factor, min_px, max_px = QWEN_VISION[processor]
    h = max(factor, round(height / factor) * factor)
    w = max(factor, round(width / factor) * factor)
    if h * w > max_px:
        beta = math.sqrt(height * width / max_px)
        h = max(factor, math.floor(height / beta / factor) * factor)
        w = max(factor, math.floor(width / beta / factor) * factor)
    elif h * w < min_px:
        beta = math.sqrt(min_px / (height * width))
        h = math.ceil(height * beta / factor) * factor
        w = math.ceil(width * beta / factor) * factor
    return (h // factor) * (w // factor) + VISION_MARKERS


def image_tokens(width: int, height: int) -> int:
    """The larger of the Qwen2.5-VL and Qwen3-VL counts."""
    return max(vision_tokens(width, height, p) for p in QWEN_VISION)


def text_tokens(text: str) -> int:
    digits = sum(c.isdigit() for c in text)
    return digits + math.ceil((len(text) - digits) / CHARS_PER_TOKEN)


def prompt_tokens(messages: list[Any], image_sizes: list[tuple[int, int]]) -> int:
    """The conservative prompt estimate of a chat request (see the module docstring)."""
    total = TEMPLATE_ASSISTANT
    for m in messages:
        total += TEMPLATE_PER_MESSAGE
        content = m.get("content") if isinstance(m, dict) else None
        if isinstance(content, str):
            total += text_tokens(content)
        elif isinstance(content, list):
            total += sum(
                text_tokens(p.get("text", ""))
                for p in content
                if isinstance(p, dict) and p.get("type") == "text"
            )
    return total + sum(image_tokens(w, h) for w, h in image_sizes)


class VllmFake(OpenAIStub):
    """The stub server with ``command``'s limits; ``url`` ends in /v1 as vLLM's does."""

    def __init__(
        self,
        command: ServeCommand | None = None,
        *,
        structured_output: bool = True,
        latency_s: float = 0.0,
        **kw: Any,
    ) -> None:
        self.command = command or ServeCommand.from_readme()
        super().__init__(model=self.command.model, **kw)
        self.structured_output = structured_output
        self.latency_s = latency_s  # added to every answer: a server slower than a tick
        self.loading = False  # True: 503 to everything, as while the weights load
        self.refusals: list[str] = []  # every refusal's message, in order

    def _refusal(self, rec: RecordedRequest) -> tuple[int, str] | None:
        refusal = self._vllm_refusal(rec)
        if refusal is not None:
            with self._lock:
                self.refusals.append(refusal[1])
        return refusal

    def _vllm_refusal(self, rec: RecordedRequest) -> tuple[int, str] | None:
        body, cmd = rec.body, self.command
        if self.loading:
            return 503, "The server is loading the model; try again later."
        if body.get("model") != cmd.model:
            return 404, f"The model `{body.get('model')}` does not exist."
        if "response_format" in body and not self.structured_output:
            return 400, "response_format json_schema is not supported by this server"
        limit = cmd.limit("image")
        if len(rec.images) > limit:
            return 400, (
                f"At most {limit} image(s) may be provided in one prompt. "
                "Set `--limit-mm-per-prompt` to increase this limit."
            )
        sizes = [Image.open(io.BytesIO(data)).size for data in rec.images]
        rec.prompt_tokens = prompt_tokens(body.get("messages") or [], sizes)
        max_tokens = body.get("max_tokens")
        completion = max_tokens if isinstance(max_tokens, int) else 0
        if cmd.max_model_len is not None and rec.prompt_tokens + completion > cmd.max_model_len:
            return 400, (
                f"This model's maximum context length is {cmd.max_model_len} tokens. However, "
                f"you requested {rec.prompt_tokens + completion} tokens ({rec.prompt_tokens} in "
                f"the messages, {completion} in the completion). Please reduce the length of "
                "the messages or completion."
            )
        return super()._refusal(rec)

    def _serve(
        self, path: str, headers: dict[str, str], raw: bytes
    ) -> tuple[int, str | None, float]:
        status, body, delay = super()._serve(path, headers, raw)
        return status, body, delay + (self.latency_s if status == 200 else 0.0)

    def _completion(self, rec: RecordedRequest, reply: Reply) -> dict[str, Any]:
        content, reasoning = reply.content or "", reply.reasoning
        if reasoning is not None and self.command.reasoning_parser is None:
            content, reasoning = f"<think>{reasoning}</think>\n{content}", None
        thinking = (rec.body.get("chat_template_kwargs") or {}).get("enable_thinking", True)
        if not thinking:
            reasoning = None  # Qwen's template closes the think block before the answer
        max_tokens = rec.body.get("max_tokens")
        finish = reply.finish_reason
        used = text_tokens(reasoning or "")
        if isinstance(max_tokens, int) and used + text_tokens(content) > max_tokens:
            keep = max(0, (max_tokens - used) * CHARS_PER_TOKEN)
            content, finish = content[:keep], "length"
        out = super()._completion(
            rec, Reply(content=content, reasoning=reasoning, finish_reason=finish, usage=False)
        )
        if reply.usage:
            prompt = rec.prompt_tokens or 0
            completion = max(1, used + text_tokens(content))
            out["usage"] = {
                "prompt_tokens": prompt,
                "completion_tokens": completion,
                "total_tokens": prompt + completion,
            }
        return out

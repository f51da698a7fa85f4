"""The vLLM fake refuses what the documented server would, in vLLM's words, and our chat
client classifies each refusal; the README's serving command and compose's agree."""

from __future__ import annotations

import io
import json

import httpx
import pytest
from PIL import Image

from pam.vlm.chat import ChatClient, VlmConfig
from pam.vlm.errors import error_kind
from pam.vlm.images import data_url
from tests.fakes.openai_stub import Reply
from tests.fakes.vllm_fake import ServeCommand, VllmFake, image_tokens, text_tokens, vision_tokens

README_CMD = ServeCommand.from_readme()
SCHEMA = {
    "title": "answer",
    "type": "object",
    "properties": {"observation": {}, "reasoning": {}, "task_index": {"type": "integer"}},
    "required": ["observation", "reasoning", "task_index"],
}


def jpeg(width: int, height: int) -> bytes:
    out = io.BytesIO()
    Image.new("RGB", (width, height), (90, 40, 200)).save(out, format="JPEG")
    return out.getvalue()


def messages(n_images: int, size=(640, 240), text: str = "What now?") -> list[dict]:
    frame = data_url(jpeg(*size))
    parts = [{"type": "image_url", "image_url": {"url": frame}} for _ in range(n_images)]
    return [
        {"role": "system", "content": "You help."},
        {"role": "user", "content": [*parts, {"type": "text", "text": text}]},
    ]


def client(fake: VllmFake, **kw) -> ChatClient:
    cfg = {"base_url": fake.url, "model": fake.command.model, "timeout_s": 2.0, "backoff_s": 0.01}
    return ChatClient(VlmConfig(**{**cfg, **kw}))


def command(**kw) -> ServeCommand:
    base = {"model": "qwen", "max_model_len": 4096, "limit_mm": {"image": 5}}
    return ServeCommand(**{**base, **kw, "reasoning_parser": kw.get("reasoning_parser", "qwen3")})


def test_readme_and_compose_serve_the_same_model_with_the_same_limits():
    compose = ServeCommand.from_compose()
    assert compose == README_CMD
    assert README_CMD.max_model_len and README_CMD.reasoning_parser == "qwen3"
    assert README_CMD.limit("image") >= 200 and README_CMD.limit("video") == 0


def test_parse_reads_both_spellings():
    a = ServeCommand.parse(["vllm", "serve", "m", "--max-model-len=100"])
    b = ServeCommand.parse(["--model", "m", "--max-model-len", "100", "--port", "8000"])
    assert a == b == ServeCommand(model="m", max_model_len=100)
    assert a.limit("image") == 1  # vLLM's default
    with pytest.raises(ValueError, match="no model"):
        ServeCommand.parse(["--max-model-len", "100"])


def test_qwen_image_tokens():
    # 640x240: Qwen2.5-VL 252x644 -> 9x23 patches; Qwen3-VL 256x640 -> 8x20; + 2 markers.
    assert vision_tokens(640, 240, "qwen2.5-vl") == 209
    assert vision_tokens(640, 240, "qwen3-vl") == 162
    assert image_tokens(640, 240) == 209 and image_tokens(448, 168) == 98
    # Small images are scaled up to Qwen3-VL's minimum of 65,536 px (64 tokens).
    assert vision_tokens(128, 48, "qwen3-vl") >= 64 + 2
    # Huge ones are scaled down to the processor's maximum.
    assert vision_tokens(40000, 40000, "qwen2.5-vl") <= 16384 + 2
    assert text_tokens("00:05 sits") == 4 + 2  # every digit a token


def test_a_request_that_fits_is_answered_with_usage():
    with VllmFake(command()) as fake:
        fake.script(Reply.json({"task_index": 1}))
        with client(fake, max_tokens=512) as c:
            reply = c.complete(messages(5), schema=SCHEMA)
    assert reply.error is None and json.loads(reply.content) == {"task_index": 1}
    (req,) = fake.requests
    assert reply.prompt_tokens == req.prompt_tokens > 5 * 209
    assert 0 < reply.completion_tokens <= 512
    assert fake.refusals == [] and fake.problems == []


def test_too_many_images_is_a_size_refusal_and_no_schema_fallback():
    with VllmFake(command()) as fake, client(fake) as c:
        reply = c.complete(messages(6), schema=SCHEMA)
    assert reply.status == 400 and error_kind(reply.error) == "too_large"
    assert "At most 5 image(s) may be provided in one prompt" in reply.error
    assert len(fake.requests) == 1  # not asked again without response_format: it would not help


def test_prompt_plus_max_tokens_beyond_the_context_is_refused():
    with VllmFake(command(max_model_len=3000)) as fake:
        with client(fake, max_tokens=512) as c:
            fits = c.complete(messages(5))
        with client(fake, max_tokens=2048) as c:
            refused = c.complete(messages(5))
    assert fits.error is None
    n = fake.requests[1].prompt_tokens
    assert error_kind(refused.error) == "too_large"
    assert "maximum context length is 3000 tokens" in refused.error
    assert f"you requested {n + 2048} tokens ({n} in the messages, 2048" in refused.error


def test_response_format_unsupported_is_a_400_and_the_client_falls_back():
    with VllmFake(command(), structured_output=False) as fake, client(fake) as c:
        fake.script(Reply.json({"task_index": 2}))
        reply = c.complete(messages(1), schema=SCHEMA)
    assert reply.error is None and c.stats.schema_fallbacks == 1
    assert "response_format" in fake.refusals[0]
    assert "response_format" not in fake.requests[1].body


def test_unknown_model_is_a_404():
    with VllmFake(command()) as fake, client(fake, model="other") as c:
        reply = c.complete(messages(1))
    assert reply.status == 404 and "`other` does not exist" in reply.error


def test_loading_is_a_503_until_it_is_ready():
    with VllmFake(command()) as fake, client(fake, retries=0) as c:
        fake.loading = True
        down = c.complete(messages(1))
        fake.loading = False
        up = c.complete(messages(1))
    assert down.status == 503 and error_kind(down.error) == "server_error"
    assert up.error is None


def test_slow_answers_and_a_hung_stream_end_in_timeouts():
    with VllmFake(command(), latency_s=1.0) as fake, client(fake, timeout_s=0.3, retries=0) as c:
        slow = c.complete(messages(1))
        fake.latency_s = 0.0
        fake.script(Reply.hung())
        hung = c.complete(messages(1))
    assert error_kind(slow.error) == "timeout" and error_kind(hung.error) == "timeout"


def test_a_hung_stream_sends_its_headers():
    with VllmFake(command()) as fake:
        fake.script(Reply.hung())
        body = {"model": "qwen", "messages": messages(1), "max_tokens": 16}
        with (
            httpx.Client(timeout=httpx.Timeout(2.0, read=0.3)) as http,
            http.stream("POST", fake.url + "/chat/completions", json=body) as resp,
        ):
            assert resp.status_code == 200  # the headers came
            with pytest.raises(httpx.ReadTimeout):
                resp.read()


@pytest.mark.parametrize(("parser", "in_content"), [("qwen3", False), (None, True)])
def test_reasoning_goes_where_the_reasoning_parser_puts_it(parser, in_content):
    with VllmFake(command(reasoning_parser=parser)) as fake:
        fake.script(Reply(content="{}", reasoning="thinking"))
        with client(fake, enable_thinking=True) as c:
            reply = c.complete(messages(1))
    assert ("<think>thinking</think>" in reply.content) is in_content
    assert (reply.reasoning == "thinking") is not in_content


def test_an_answer_longer_than_max_tokens_is_cut():
    with VllmFake(command()) as fake:
        fake.script(Reply(content="word " * 400))
        with client(fake, max_tokens=50) as c:
            reply = c.complete(messages(1))
    assert error_kind(reply.error) == "truncated" and reply.completion_tokens <= 50

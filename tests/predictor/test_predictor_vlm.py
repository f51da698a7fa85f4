"""Contract tests of the vlm backend against the OpenAI-compatible stub server."""

from __future__ import annotations

from datetime import datetime

import pytest

from pam.memory import render
from pam.predictor import NO_ACT, Observation, TaskPredictor, VlmConfig, VlmPredictor, error_kind
from pam.vlm.images import is_jpeg
from tests.fakes.openai_stub import Expectations, OpenAIStub, Reply, refused_url

ANSWER = {"observation": "The person pours cereal.", "reasoning": "Milk is next.", "task_index": 1}


def _config(url: str, **kw) -> VlmConfig:
    base = {
        "base_url": url,
        "model": "qwen-test",
        "api_key": "secret",
        "timeout_s": 2.0,
        "backoff_s": 0.01,
    }
    return VlmConfig(**{**base, **kw})


@pytest.fixture
def window(frames) -> Observation:
    return Observation(t=42.0, frames=frames, wall_clock=datetime(2026, 3, 2, 8, 15, 42))


def _predictor(stub, catalog, memory=None, **kw) -> VlmPredictor:
    return VlmPredictor(catalog, memory, _config(stub.url, **kw))


def _expect(stub: OpenAIStub, **kw) -> None:
    stub.expect = Expectations(
        model="qwen-test",
        n_images=5,
        temperature=0.3,
        enable_thinking=False,
        response_format=True,
        max_tokens_at_most=1024,
        **kw,
    )


def test_is_a_task_predictor(stub, catalog):
    with _predictor(stub, catalog) as p:
        assert isinstance(p, TaskPredictor)


@pytest.mark.parametrize("variant", ["none", "list", "fsm"])
def test_a_good_answer_and_a_well_formed_request(stub, catalog, window, variant, request):
    memory = None if variant == "none" else request.getfixturevalue(f"{variant}_memory")
    common = (
        "# Environment",
        "## Inputs",
        "## Objective",
        "off limits to the robot",
        "## Available Tasks",
    )
    common += (catalog.render(), "## Output Schema", '"task_index"')
    if variant == "none":
        _expect(stub, system_contains=common, system_excludes=("## Memory", "MEMORY"))
    else:
        marker = "finite-state machine" if variant == "fsm" else "plain list of rules"
        _expect(stub, system_contains=(*common, "## Memory", marker, render(memory)))
    stub.script(Reply.json(ANSWER))
    with _predictor(stub, catalog, memory) as p:
        assert p.variant == variant
        pred = p.predict(window)
    assert (pred.task_index, pred.observation, pred.error) == (1, ANSWER["observation"], None)
    assert stub.problems == []
    (req,) = stub.requests
    assert "2026-03-02 08:15:42" in req.user_text
    assert req.images == list(window.frames)  # oldest first, unchanged
    assert all(is_jpeg(i) for i in req.images)


def test_set_memory_swaps_the_prompt(stub, catalog, window, fsm_memory):
    with _predictor(stub, catalog) as p:
        p.predict(window)
        p.set_memory(fsm_memory)
        p.predict(window)
    first, second = stub.requests
    assert "## Memory" not in first.system and render(fsm_memory) in second.system


def test_fenced_answer_and_usage_counted(stub, catalog, window):
    stub.script(Reply.fenced(ANSWER))
    with _predictor(stub, catalog) as p:
        assert p.predict(window).task_index == 1
        s = p.stats
    assert (s.calls, s.attempts, s.failures) == (1, 1, 0)
    assert s.prompt_tokens > 0 and s.completion_tokens > 0 and s.wall_s > 0


@pytest.mark.parametrize(
    ("reply", "kind"),
    [
        (Reply.malformed(), "bad_json"),
        (Reply.length(), "truncated"),
        (Reply(content=""), "empty"),
        (Reply(content=None), "empty"),
        (Reply.json({"task_index": 17}), "out_of_range"),
        (Reply(raw_body="<html>oops</html>"), "bad_response"),
        (Reply.server_error(404), "bad_request"),
    ],
)
def test_bad_answers_become_no_act(stub, catalog, window, reply, kind):
    stub.script(reply)
    with _predictor(stub, catalog) as p:
        pred = p.predict(window)
        assert p.errors[kind] == 1
    assert pred.task_index == NO_ACT and error_kind(pred) == kind
    assert len(stub.requests) == 1


def test_500_then_success_is_retried(stub, catalog, window):
    stub.script(Reply.server_error(), Reply.json(ANSWER))
    with _predictor(stub, catalog) as p:
        assert p.predict(window).task_index == 1
        assert (p.stats.calls, p.stats.attempts) == (1, 2)
    assert len(stub.requests) == 2 and stub.problems == []


def test_two_500s_give_up_after_one_retry(stub, catalog, window):
    stub.script(Reply.server_error(), Reply.server_error(503))
    with _predictor(stub, catalog) as p:
        assert error_kind(p.predict(window)) == "server_error"
    assert len(stub.requests) == 2


def test_a_slow_server_times_out_then_the_retry_answers(stub, catalog, window):
    stub.script(Reply.slow(5.0), Reply.json(ANSWER))
    with _predictor(stub, catalog, timeout_s=0.3) as p:
        assert p.predict(window).task_index == 1


def test_a_hung_server_is_a_timeout(stub, catalog, window):
    stub.script(Reply.slow(5.0), Reply.slow(5.0))
    with _predictor(stub, catalog, timeout_s=0.3) as p:
        pred = p.predict(window)
    assert error_kind(pred) == "timeout" and pred.task_index == NO_ACT


def test_connection_refused(catalog, window):
    with VlmPredictor(catalog, config=_config(refused_url())) as p:
        pred = p.predict(window)
        assert p.stats.attempts == 2
    assert error_kind(pred) == "connection"


def test_response_format_rejected_falls_back_for_good(catalog, window):
    with OpenAIStub(model="qwen-test", reject_response_format=True) as stub:
        stub.default = Reply.json(ANSWER)
        with VlmPredictor(catalog, config=_config(stub.url, api_key="")) as p:
            assert p.predict(window).task_index == 1
            assert p.predict(window).task_index == 1
            assert p.stats.schema_fallbacks == 1
        with_rf = ["response_format" in r.body for r in stub.requests]
    assert with_rf == [True, False, False]


def test_schema_off_by_configuration(stub, catalog, window):
    _expect(stub, system_contains=())
    stub.expect.response_format = False
    stub.script(Reply.json(ANSWER))
    with _predictor(stub, catalog, use_json_schema=False) as p:
        p.predict(window)
    assert stub.problems == []


def test_wrong_api_key_is_flagged_by_the_stub(stub, catalog, window):
    with _predictor(stub, catalog, api_key="wrong") as p:
        p.predict(window)
    assert any("authorization" in pr for pr in stub.problems)


def test_no_frames_is_no_act_without_a_call(stub, catalog):
    with _predictor(stub, catalog) as p:
        assert error_kind(p.predict(Observation(t=0.0))) == "no_frames"
    assert stub.requests == []


def test_config_rejects_bad_values():
    with pytest.raises(ValueError, match="temperature"):
        VlmConfig(temperature=3.0)
    with pytest.raises(ValueError, match="base_url"):
        VlmConfig(base_url="localhost:8000")
    with pytest.raises(ValueError, match="max_tokens"):
        VlmConfig(max_tokens=0)


def test_a_400_unrelated_to_the_schema_keeps_the_schema(stub, catalog, window):
    stub.script(Reply.server_error(400), Reply.server_error(400), Reply.json(ANSWER))
    with _predictor(stub, catalog) as p:
        assert error_kind(p.predict(window)) == "bad_request"
        assert p.predict(window).task_index == 1
        assert p.stats.schema_fallbacks == 0
    assert ["response_format" in r.body for r in stub.requests] == [True, False, True]


def test_prompts_join_wrapped_bullets_but_keep_the_memory_block(catalog, fsm_memory):
    from pam.predictor.prompts import reflow, system_prompt

    assert reflow('- a\n  b\n  c\n{\n  "k": 1\n}') == '- a b c\n{\n  "k": 1\n}'
    text = system_prompt(fsm_memory, catalog)
    assert render(fsm_memory) in text  # the memory's own indented lines are untouched
    assert "\n  " not in text.split("## Memory")[0]
    # The frames are the window's: WINDOW_STRIDE_S apart (t-8, -6, -4, -2, 0), not 1 s.
    assert "frames taken 2 s apart" in text and "once per second" not in text


def test_answer_in_the_reasoning_field_is_read(stub, catalog, window):
    stub.script(Reply(content=None, reasoning='{"task_index": 3}'))
    with _predictor(stub, catalog) as p:
        assert p.predict(window).task_index == 3

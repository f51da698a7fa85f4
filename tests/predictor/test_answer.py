"""The answer parser: every shape a model answers in, and never an exception."""

from __future__ import annotations

import json
import time

from hypothesis import given, settings
from hypothesis import strategies as st

from pam.predictor import NO_ACT, ErrorCounts, error_kind, extract_json_object, parse_prediction
from pam.predictor.answer import MAX_ANSWER_CHARS

N = 6
GOOD = {"observation": "The person pours cereal.", "reasoning": "Milk comes next.", "task_index": 1}


def test_plain_json():
    p = parse_prediction(json.dumps(GOOD), N)
    assert (p.observation, p.reasoning, p.task_index, p.error) == (
        "The person pours cereal.",
        "Milk comes next.",
        1,
        None,
    )


def test_fenced_json_with_prose_around():
    text = "Here is my answer:\n```json\n" + json.dumps(GOOD, indent=2) + "\n```\nHope it helps."
    assert parse_prediction(text, N).task_index == 1


def test_unlabelled_fence():
    assert parse_prediction("```\n" + json.dumps(GOOD) + "\n```", N).task_index == 1


def test_prose_before_and_after_without_fence():
    text = "Looking at the frames, " + json.dumps(GOOD) + " That is all."
    assert parse_prediction(text, N).task_index == 1


def test_the_first_top_level_object_is_the_answer():
    # A later object is not searched for a task_index: the first one is what the model said.
    p = parse_prediction('Scene: {"cereal": "on desk"}. Answer: {"task_index": 3}', N)
    assert p.task_index == NO_ACT and error_kind(p) == "missing_field"
    assert parse_prediction('{"task_index": 2} and later {"task_index": 3}', N).task_index == 2


def test_missing_observation_and_reasoning_are_empty():
    p = parse_prediction('{"task_index": 2}', N)
    assert (p.observation, p.reasoning, p.task_index, p.error) == ("", "", 2, None)


def test_task_index_as_string_or_integral_float():
    assert parse_prediction('{"task_index": "4"}', N).task_index == 4
    assert parse_prediction('{"task_index": " -1 "}', N).task_index == NO_ACT
    assert parse_prediction('{"task_index": 5.0}', N).task_index == 5


def test_no_act_is_not_an_error():
    p = parse_prediction('{"observation": "", "reasoning": "", "task_index": -1}', N)
    assert p.is_no_act and p.error is None


def _kind(text: str) -> str | None:
    p = parse_prediction(text, N)
    assert p.task_index == NO_ACT
    assert p.raw == text
    return error_kind(p)


def test_failures_become_no_act_with_a_precise_kind():
    assert _kind("") == "empty"
    assert _kind("   \n") == "empty"
    assert _kind("I would bring the milk.") == "no_json"
    assert _kind('{"observation": "x", "task_index": 1') == "bad_json"
    assert _kind("{not json at all}") == "bad_json"
    assert _kind('{"observation": "x"}') == "missing_field"
    assert _kind('{"task_index": 6}') == "out_of_range"
    assert _kind('{"task_index": -2}') == "out_of_range"
    assert _kind('{"task_index": "two"}') == "bad_type"
    assert _kind('{"task_index": true}') == "bad_type"
    assert _kind('{"task_index": 1.5}') == "bad_type"
    assert _kind('{"task_index": null}') == "bad_type"
    assert _kind('{"observation": ["a"], "task_index": 1}') == "bad_type"
    assert _kind("[1, 2, 3]") == "no_json"


def test_error_messages_say_what_was_wrong():
    assert (
        parse_prediction('{"task_index": 9}', N).error
        == "out_of_range: task_index 9 is not in -1..5"
    )
    assert "cut off" in parse_prediction('{"task_index": 1, "obs', N).error


def test_extract_reports_the_object_and_no_error():
    obj, err = extract_json_object('```json\n{"rules": []}\n```')
    assert obj == {"rules": []} and err is None


def test_error_counts_by_kind():
    counts = ErrorCounts()
    for text in ("", "", "no json here", '{"task_index": 0}'):
        counts.add(parse_prediction(text, N))
    assert counts.as_dict() == {"empty": 2, "no_json": 1}
    assert (counts.total, counts.errors, counts["empty"]) == (4, 3, 2)


@settings(max_examples=400, deadline=None)
@given(st.text())
def test_never_raises_on_arbitrary_text(text):
    p = parse_prediction(text, N)
    assert -1 <= p.task_index < N
    assert (p.error is None) or p.task_index == NO_ACT


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet='{}[]":,0123456789-ta_skindex ', max_size=80))
def test_never_raises_on_json_like_noise(text):
    parse_prediction(text, N)


wrappers = st.sampled_from(
    [
        lambda s: s,
        lambda s: f"```json\n{s}\n```",
        lambda s: f"Answer:\n{s}\nDone.",
        lambda s: f"```\n{s}\n```\nThe robot should act.",
    ]
)


@settings(max_examples=300, deadline=None)
@given(st.text(), st.text(), st.integers(min_value=-1, max_value=N - 1), wrappers, st.booleans())
def test_round_trips_well_formed_answers(observation, reasoning, index, wrap, indent):
    body = json.dumps(
        {"observation": observation, "reasoning": reasoning, "task_index": index},
        indent=2 if indent else None,
    )
    p = parse_prediction(wrap(body), N)
    assert (p.observation, p.reasoning, p.task_index, p.error) == (
        observation,
        reasoning,
        index,
        None,
    )


# Regressions: each answer below was once acted on, raised, or took seconds.


def test_a_huge_digit_string_is_a_bad_type_not_an_exception():
    p = parse_prediction('{"task_index": "' + "1" * 5000 + '"}', N)
    assert p.task_index == NO_ACT and error_kind(p) == "bad_type"
    assert "5000 characters" in p.error


def test_a_huge_integer_literal_is_a_bad_type_not_an_exception():
    p = parse_prediction('{"task_index": ' + "1" * 5000 + "}", N)
    assert p.task_index == NO_ACT
    assert p.error == "bad_type: task_index must be an integer, got a number of 5000 digits"


def test_an_index_nested_in_a_field_is_not_the_answer():
    p = parse_prediction('{"observation": {"task_index": 1}, "reasoning": "y"}', N)
    assert p.task_index == NO_ACT and error_kind(p) == "bad_type"
    assert _kind('{"answer": {"task_index": 1}}') == "missing_field"
    # Cut off, the outer object no longer decodes; the inner one still does not count.
    assert _kind('{"observation": {"task_index": 1}, "reaso') == "bad_json"


def test_objects_inside_a_list_are_not_the_answer():
    assert _kind('[{"task_index": 1}, {"task_index": 2}]') == "no_json"
    assert _kind('Examples: [{"task_index": 1}, {"task_in') == "bad_json"
    # A list of examples in the prose is skipped; the object after it is the answer.
    text = 'Examples: [{"task_index": 1}]. My answer: {"task_index": 4}'
    assert parse_prediction(text, N).task_index == 4


def test_only_ascii_digits_make_an_index():
    for digits in ("٣", "３", "१", "1٣"):
        assert _kind(f'{{"task_index": "{digits}"}}') == "bad_type", digits


def test_non_finite_huge_and_fractional_numbers_are_bad_types():
    for literal in ("NaN", "Infinity", "-Infinity", "1e400", "1.5", "1e300", "[1]", "{}"):
        assert _kind(f'{{"task_index": {literal}}}') == "bad_type", literal


def test_a_duplicated_task_index_is_refused():
    assert _kind('{"task_index": -1, "task_index": 1}') == "bad_json"


def test_text_that_is_not_a_string_is_a_bad_type():
    for value in (b'{"task_index": 1}', None, 3, ["{}"]):
        p = parse_prediction(value, N)
        assert p.task_index == NO_ACT and error_kind(p) == "bad_type" and p.raw is None


def test_only_the_first_max_answer_chars_are_read():
    padded = json.dumps(GOOD) + " " * (2 * MAX_ANSWER_CHARS)
    assert parse_prediction(padded, N).task_index == 1
    long = json.dumps({**GOOD, "observation": "x" * MAX_ANSWER_CHARS})
    p = parse_prediction(long, N)
    assert p.task_index == NO_ACT and error_kind(p) == "bad_json"
    assert f"first {MAX_ANSWER_CHARS} characters" in p.error


def test_five_megabyte_answers_parse_quickly():
    cut = '{"observation": "' + "x" * 5_000_000
    bomb = "{" * 5_000_000
    for text in (cut, bomb):
        t0 = time.perf_counter()
        p = parse_prediction(text, N)
        assert time.perf_counter() - t0 < 0.5  # was 0.4-1.8 s; about 3-20 ms now
        assert error_kind(p) == "bad_json"

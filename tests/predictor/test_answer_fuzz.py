"""The answer parser against 10,000 generated answers: it never raises, and it acts only on
an answer whose top-level object holds a valid ASCII task_index.

Each generated answer carries the outcome it must have, decided from how it was built
(never by asking the parser's own helpers): the index a well-formed answer names, or
None for an answer that must not be acted on. Families: well-formed answers (the index
as an int, an integral float or a string of ASCII digits), the same in prose, fences and
after a list of examples; decoys nested in a field or a list, or a top-level object before
the real one; non-ASCII digits; huge digit strings and literals; NaN, infinities,
fractions, booleans, lists and objects as the index; answers cut off anywhere; random
text and random bytes read as text.
"""

from __future__ import annotations

import json
import string
from collections import Counter
from dataclasses import dataclass

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pam.predictor import NO_ACT, error_kind, parse_prediction
from pam.vlm import ERROR_KINDS

N = 6
EXAMPLES = 10_000
_SLOT = "@@INDEX@@"  # replaced by a raw literal after json.dumps


@dataclass(frozen=True)
class Case:
    family: str
    text: str
    expected: int | None  # the index to act on (NO_ACT included), or None: must not act


texts = st.text(max_size=30)
# Prose that opens no bracket, so nothing in it is a top-level object or list.
prose = st.text(
    alphabet=st.characters(blacklist_characters="{[", blacklist_categories=("Cs",)), max_size=30
)
in_range = st.integers(min_value=NO_ACT, max_value=N - 1)
blank = st.sampled_from(["", " ", "\n", "\t", " \r\n "])


@st.composite
def ascii_index(draw: st.DrawFn) -> tuple[str, int]:
    """(JSON literal, the integer it stands for): every spelling the parser must accept."""
    i = draw(in_range)
    form = draw(st.sampled_from(["int", "float", "exp", "str", "plus", "zeros", "blank"]))
    if form == "int":
        return str(i), i
    if form == "float":
        return f"{i}.0", i
    if form == "exp":
        return f"{i}e0", i
    sign = "+" if form == "plus" and i >= 0 else ""
    zeros = "0" * draw(st.integers(0, 5)) if form == "zeros" else ""
    digits = f"{sign}{zeros}{i}" if i >= 0 else f"-{zeros}{-i}"
    if form == "blank":
        digits = draw(blank) + digits + draw(blank)
    return json.dumps(digits), i


non_ascii_digits = st.text(
    alphabet=st.characters(whitelist_categories=("Nd",)), min_size=1, max_size=4
).filter(lambda s: any(c not in string.digits for c in s))

bad_literal = st.one_of(
    st.sampled_from(
        ["true", "false", "null", "NaN", "Infinity", "-Infinity", "1e400", "-1e999", "1e300"]
    ),
    st.sampled_from(["[1]", "[]", "{}", '{"task_index": 1}', '"1.0"', '"1e0"', '"0x1"', '""']),
    st.sampled_from(['"one"', '"1 2"', '"- 1"', '"+-1"', '"١"', '"1\\u00a0"', '"\\u0661"']),
    st.floats(allow_nan=False, allow_infinity=False).filter(lambda f: not f.is_integer()).map(repr),
    st.integers().filter(lambda i: not NO_ACT <= i < N).map(str),
    st.integers().filter(lambda i: not NO_ACT <= i < N).map(lambda i: json.dumps(str(i))),
    st.integers(19, 40).map(lambda n: json.dumps("0" * (n - 1) + "1")),  # too long a string
    non_ascii_digits.map(json.dumps),
    st.tuples(st.integers(4_301, 6_000), st.sampled_from("19")).map(lambda t: t[1] * t[0]),
    st.tuples(st.integers(41, 6_000), st.sampled_from(['"', '"-'])).map(
        lambda t: t[1] + "1" * t[0] + '"'
    ),
)

extra_value = st.one_of(
    st.integers(),
    texts,
    st.lists(st.integers(), max_size=3),
    in_range.map(lambda k: {"task_index": k}),
)


@st.composite
def body(draw: st.DrawFn, literal: str) -> str:
    """A JSON object whose task_index is ``literal``, with the other fields drawn."""
    obj: dict[str, object] = {}
    keys = draw(st.permutations(["observation", "reasoning", "task_index", "extra"]))
    for key in keys:
        if key == "task_index":
            obj[key] = _SLOT
        elif key == "extra":
            if draw(st.booleans()):
                obj[draw(st.sampled_from(["confidence", "notes", "next"]))] = draw(extra_value)
        elif draw(st.integers(0, 3)):
            obj[key] = draw(texts)
    text = json.dumps(
        obj, ensure_ascii=draw(st.booleans()), indent=draw(st.sampled_from([None, 2]))
    )
    return text.replace(json.dumps(_SLOT), literal, 1)


@st.composite
def wrapped(draw: st.DrawFn, inner: str, *, more: bool = True) -> str:
    """``inner`` as a model might present it: bare, fenced, or amid prose (no bracket before).

    With ``more``, the text after ``inner`` may hold anything, another answer included;
    without, it opens no bracket (for an ``inner`` that is not itself an object).
    """
    form = draw(st.sampled_from(["bare", "fence", "plain_fence", "prose", "examples"]))
    tail = st.one_of(texts, in_range.map(lambda k: f' {{"task_index": {k}}}')) if more else prose
    after = draw(st.one_of(st.just(""), tail))
    if form == "bare":
        return draw(blank) + inner + draw(blank)
    if form == "fence":
        return f"{draw(prose)}\n```json\n{inner}\n```\n{after}"
    if form == "plain_fence":
        return f"```\n{inner}\n```{after}"
    if form == "prose":
        return f"{draw(prose)} {inner} {after}"
    # A list of examples first: skipped whole, whatever it holds.
    examples = json.dumps(draw(st.lists(in_range.map(lambda k: {"task_index": k}), max_size=3)))
    return f"{draw(prose)}{examples}{draw(prose)}{inner}{after}"


@st.composite
def valid(draw: st.DrawFn) -> Case:
    literal, index = draw(ascii_index())
    return Case("valid", draw(wrapped(draw(body(literal)))), index)


@st.composite
def bad_index(draw: st.DrawFn) -> Case:
    return Case("bad_index", draw(wrapped(draw(body(draw(bad_literal))))), None)


@st.composite
def nested(draw: st.DrawFn) -> Case:
    """An acceptable task_index that is not in the top-level object."""
    k = draw(st.integers(0, N - 1))
    decoy = {"task_index": k}
    first = draw(st.sampled_from(['{"reasoning": "y"}', '{"observation": "x"}', "{}"]))
    form = draw(
        st.sampled_from(["in_field", "in_answer", "in_list_field", "list", "after", "prose_braces"])
    )
    if form == "in_field":
        text = json.dumps({"observation": decoy, "reasoning": "y"})
    elif form == "in_answer":
        text = json.dumps({"reasoning": draw(texts), "answer": decoy})
    elif form == "in_list_field":
        text = json.dumps({"examples": [decoy, decoy]})
    elif form == "list":
        text = json.dumps([decoy] * draw(st.integers(1, 3)))
    elif form == "after":  # the first top-level object is the answer, and it has no index
        text = f"{first} {json.dumps(decoy)}"
    else:  # braces in the prose that are not JSON come first
        text = f"I see {{{draw(prose)}}} on the desk. {json.dumps(decoy)}"
    return Case(f"nested_{form}", draw(wrapped(text, more=form != "list")), None)


@st.composite
def truncated(draw: st.DrawFn) -> Case:
    """A well-formed answer cut off anywhere before its object closes."""
    literal, _ = draw(ascii_index())
    obj = draw(body(literal))
    cut = obj[: draw(st.integers(0, len(obj) - 1))]
    before = draw(st.sampled_from(["", "```json\n", "Answer: ", '[{"task_index": 1}] ']))
    return Case("truncated", before + cut, None)


def _no_key(case: Case) -> bool:
    return "task_index" not in case.text


@st.composite
def noise(draw: st.DrawFn) -> Case:
    """Text that cannot spell a task_index key: random text, bytes, JSON-like punctuation."""
    form = draw(st.sampled_from(["text", "utf8", "latin1", "jsonish"]))
    if form == "text":
        text = draw(st.text(max_size=200))
    elif form == "utf8":
        text = draw(st.binary(max_size=200)).decode("utf-8", "replace")
    elif form == "latin1":
        text = draw(st.binary(max_size=200)).decode("latin-1")
    else:
        text = draw(st.text(alphabet='{}[]":,0123456789-+.eE \n\\', max_size=120))
    return Case(f"noise_{form}", text, None)


answers = st.one_of(valid(), bad_index(), nested(), truncated(), noise().filter(_no_key))


@pytest.mark.slow  # about 20 s
def test_ten_thousand_answers_none_raises_none_invalid_is_acted_on():
    seen: Counter[str] = Counter()
    acted_on_invalid: list[Case] = []

    @settings(
        max_examples=EXAMPLES,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(answers)
    def check(case: Case) -> None:
        p = parse_prediction(case.text, N)  # an exception fails the test here
        seen[case.family] += 1
        assert NO_ACT <= p.task_index < N
        if case.expected is None:
            if p.task_index != NO_ACT:
                acted_on_invalid.append(case)
            assert p.task_index == NO_ACT, case
            assert error_kind(p) in ERROR_KINDS, p.error
        else:
            assert (p.task_index, p.error) == (case.expected, None), (case, p.error)

    check()  # its speed is bench/answer_parse.py's to measure, not this test's
    assert sum(seen.values()) >= EXAMPLES, seen
    families = {"valid", "bad_index", "truncated", "nested_in_field", "nested_list", "noise_utf8"}
    assert families <= set(seen), seen
    assert acted_on_invalid == []

"""Contract tests of the vlm reflector against the OpenAI-compatible stub server."""

from __future__ import annotations

import copy
import json

import pytest

from pam.memory import ListMemory, builtin_catalog, to_dict
from pam.perception import DayObservation, RobotOutcome, SceneEvent
from pam.predictor import VlmConfig
from pam.reflector import Reflector, VlmReflector
from tests.fakes.openai_stub import Expectations, Reply, refused_url

EVENTS = (
    SceneEvent(5.0, "Person sits down at the desk", "sit_down", "person"),
    SceneEvent(130.0, "Person puts the milk away", "put_back", "person", ("milk",)),
)
ROBOT = (RobotOutcome(40.0, 0, "Pick up the cereal and place it next to the person.", "succeeded"),)
# What the reflector's summary of that day says (pam.reflector.summary).
SUMMARY = (
    "00:05 Person sits down at the desk\n"
    "00:40 Robot did: Pick up the cereal and place it next to the person.\n"
    "02:10 Person puts the milk away"
)


def perceived_day(day, frames=(), summary="", feedback=""):
    """A perceived day for the tests: frames, and when ``summary`` is asked for, the events
    and robot outcomes it summarises."""
    full = bool(summary)
    return DayObservation(
        day=day,
        catalog=builtin_catalog("scenario_a"),
        events=EVENTS if full else (),
        robot=ROBOT if full else (),
        frames=frames,
        feedback=feedback,
    )


def _reflector(stub, kind, catalog=None, **kw) -> VlmReflector:
    base = {"base_url": stub.url, "model": "qwen-reflect", "timeout_s": 2.0, "backoff_s": 0.01}
    cfg = VlmConfig.for_reflector(**{**base, **kw})
    return VlmReflector(kind, cfg, catalog=catalog)


def _expect(stub, *, contains=(), excludes=(), n_images=200) -> None:
    stub.expect = Expectations(
        model="qwen-reflect",
        n_images=n_images,
        temperature=0.3,
        enable_thinking=True,
        response_format=False,
        system_contains=contains,
        system_excludes=excludes,
    )


def test_is_a_reflector(stub):
    with _reflector(stub, "fsm") as r:
        assert isinstance(r, Reflector) and r.kind == "fsm"


def test_build_fsm_from_day_one(stub, catalog, day_frames, fsm_day1):
    rules = (
        "Same-object triggers are forbidden",
        "a cue the person produces",
        "off limits to the robot",
    )
    _expect(
        stub,
        contains=("BUILD", "# Memory structure", "initial_state", *rules, *catalog.actions),
        excludes=("UPDATE", "Current memory"),
    )
    stub.script(Reply.fenced(to_dict(fsm_day1), reasoning="The person first sat down..."))
    with _reflector(stub, "fsm", catalog) as r:
        result = r.build(perceived_day(day=1, frames=day_frames))
    assert result.ok and result.memory == fsm_day1
    assert result.reasoning == "The person first sat down..."
    assert (result.calls, result.repaired) == (1, False)
    assert result.tokens > 0 and result.wall_s > 0
    assert stub.problems == []
    (req,) = stub.requests
    assert req.user_text.startswith("Day 1.")
    assert req.images[0] == day_frames[0] and req.images[-1] == day_frames[-1]


def test_update_list_sends_memory_summary_and_feedback(stub, day_frames, list_day5):
    rules = ('" or "', "Keep every existing cue", "authoritative", "plainly wrong", "undid")
    _expect(
        stub, contains=("UPDATE", *rules), excludes=("# Memory structure", "BUILD"), n_images=50
    )
    new = copy.deepcopy(to_dict(list_day5))
    new["rules"][0]["trigger"] += " or Person opens the laptop"
    stub.script(Reply.json(new, reasoning="broaden rule 1"))
    # The paper's list memory has a bowl -> person rule outside scenario A's catalogue: no catalogue.
    with _reflector(stub, "list") as r:
        r.n_frames = 50
        day = perceived_day(
            day=6, frames=day_frames, summary=SUMMARY, feedback="Bring the milk sooner."
        )
        result = r.update(day, list_day5)
    assert result.ok and isinstance(result.memory, ListMemory)
    assert result.memory.rules[0].clauses[-1] == "Person opens the laptop"
    assert stub.problems == []
    text = stub.requests[0].user_text
    assert "Day 6." in text and SUMMARY in text and "Bring the milk sooner." in text
    assert list_day5.rules[0].trigger in text


def _broken(memory):
    data = copy.deepcopy(to_dict(memory))
    data["states"][0]["next"][0]["to"] = "eatting"
    return data


def test_one_repair_round_trip_fixes_an_invalid_answer(stub, day_frames, fsm_day1):
    stub.script(
        Reply.json(_broken(fsm_day1), reasoning="first"),
        Reply.json(to_dict(fsm_day1), reasoning="fixed"),
    )
    with _reflector(stub, "fsm") as r:
        result = r.reflect(perceived_day(day=2, frames=day_frames, summary=SUMMARY), fsm_day1)
    assert result.ok and result.repaired and result.calls == 2
    assert result.memory == fsm_day1
    assert "first" in result.reasoning and "fixed" in result.reasoning
    second = stub.requests[1].body["messages"]
    assert [m["role"] for m in second] == ["system", "user", "assistant", "user"]
    assert "states[0].next[0].to" in second[3]["content"] and "eatting" in second[3]["content"]
    assert stub.problems == []


def test_still_invalid_after_repair_keeps_the_prior(stub, day_frames, fsm_day1, fsm_day5):
    stub.script(Reply.json(_broken(fsm_day5)), Reply(content="I cannot do this."))
    with _reflector(stub, "fsm") as r:
        result = r.reflect(perceived_day(day=3, frames=day_frames), fsm_day1)
    assert result.memory is fsm_day1 and result.calls == 2 and not result.repaired
    assert result.error.startswith("invalid_memory") and "no_json" in result.error


def test_failed_first_day_has_no_memory(stub, day_frames):
    stub.script(Reply.malformed(), Reply.malformed())
    with _reflector(stub, "list") as r:
        result = r.build(perceived_day(day=1, frames=day_frames))
    assert result.memory is None and result.error.startswith("invalid_memory")


def test_wrong_kind_and_unknown_action_are_sent_back(stub, catalog, day_frames, fsm_day1):
    bad = {
        "rules": [
            {
                "trigger": "Person sits down",
                "action": "Pick up the spoon and place it next to the person.",
            }
        ]
    }
    stub.script(Reply.json(bad), Reply.json(to_dict(fsm_day1)))
    with _reflector(stub, "fsm", catalog) as r:
        result = r.build(perceived_day(day=1, frames=day_frames))
    assert result.ok and result.repaired
    repair = stub.requests[1].body["messages"][3]["content"]
    assert "expected an FSM memory" in repair and "spoon" in repair


def test_think_block_in_content_becomes_reasoning(stub, day_frames, fsm_day1):
    stub.script(Reply(content="<think>sat, poured, ate</think>\n" + json.dumps(to_dict(fsm_day1))))
    with _reflector(stub, "fsm") as r:
        result = r.build(perceived_day(day=1, frames=day_frames))
    assert result.ok and result.reasoning == "sat, poured, ate"


@pytest.mark.parametrize(
    ("replies", "kind"),
    [
        ((Reply.server_error(), Reply.server_error()), "server_error"),
        ((Reply.length(),), "truncated"),
        ((Reply.slow(5.0), Reply.slow(5.0)), "timeout"),
    ],
)
def test_transport_failures_keep_the_prior(stub, day_frames, fsm_day1, replies, kind):
    stub.script(*replies)
    with _reflector(stub, "fsm", timeout_s=0.3) as r:
        result = r.reflect(perceived_day(day=2, frames=day_frames), fsm_day1)
    assert result.memory is fsm_day1 and result.error.startswith(kind)


def test_connection_refused_keeps_the_prior(day_frames, fsm_day1):
    cfg = VlmConfig.for_reflector(base_url=refused_url(), backoff_s=0.01)
    with VlmReflector("fsm", cfg) as r:
        result = r.reflect(perceived_day(day=2, frames=day_frames[:3]), fsm_day1)
    assert result.memory is fsm_day1 and result.error.startswith("connection")


def test_kind_mismatch_and_missing_frames_need_no_call(stub, list_day5):
    with _reflector(stub, "fsm") as r:
        assert r.reflect(perceived_day(day=2, frames=[b"x"]), list_day5).error.startswith(
            "bad_request"
        )
        assert r.reflect(perceived_day(day=2), None).error.startswith("no_frames")
    assert stub.requests == []


def test_a_failed_repair_call_keeps_the_prior(stub, day_frames, fsm_day1):
    stub.script(Reply.malformed(), Reply.server_error(), Reply.server_error())
    with _reflector(stub, "fsm") as r:
        result = r.reflect(perceived_day(day=2, frames=day_frames), fsm_day1)
    assert result.memory is fsm_day1 and result.calls == 2
    assert result.error.startswith("server_error") and "repair" in result.error

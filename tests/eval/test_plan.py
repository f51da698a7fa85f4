"""The run's plan: which chains go first on the workers."""

from __future__ import annotations

from pathlib import Path

from pam.eval.conditions import DEFAULT_CONDITIONS
from pam.eval.datasets import EVAL_PERCEPTION
from pam.eval.plan import EvalPlan, longest_first
from pam.sim.routine import load_routine


def _plan(tmp_path: Path, **kw) -> EvalPlan:
    return EvalPlan(out=tmp_path, days=2, seeds=2, backend="embedded",
                    conditions=DEFAULT_CONDITIONS, variants=(("main", EVAL_PERCEPTION),),
                    routine=load_routine("scenario_b"), **kw)  # fmt: skip


def test_the_costliest_chains_go_first_and_every_chain_goes_once(tmp_path):
    plan = _plan(tmp_path, needs_frames=True, closed_loop=True)
    jobs = [j for s in range(plan.seeds) for j in plan.chain_jobs(s)]
    order = longest_first(plan, jobs)
    assert sorted(map(repr, order)) == sorted(map(repr, jobs))
    names = [(j.closed, j.condition, j.days.seed) for j in order]
    # Closed-loop chains simulate their days: first, the event-driven one (frames) leading.
    assert names[:2] == [(True, "event_driven", 0), (True, "event_driven", 1)]
    assert all(closed for closed, _, _ in names[:12]) and not any(c for c, _, _ in names[12:])
    # Then frames, evolving memories, the frozen one, zero-shot; LIT (no model) last.
    assert [c for _, c, s in names[12:] if s == 0] == [
        "event_driven", "list", "fsm", "fsm_frozen", "zero_shot", "lit"
    ]  # fmt: skip
    assert [s for _, c, s in names[12:] if c == "list"] == [0, 1]  # equals keep their order


def test_without_frames_the_event_driven_chain_is_not_the_costliest(tmp_path):
    plan = _plan(tmp_path, needs_frames=False)
    order = longest_first(plan, plan.chain_jobs(0))
    assert [j.condition for j in order][:2] == ["list", "fsm"]

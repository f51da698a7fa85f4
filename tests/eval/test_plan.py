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


def test_rotated_days_play_every_variant_at_every_day_index(tmp_path):
    """Over as many seeds as the routine lists days, each day index plays each variant
    once; seed 0 plays the list as written, and the training day is always its first."""
    from pam.eval.datasets import chain_specs

    routine = load_routine("scenario_b")
    n = len(routine.days)
    by_day = {d: [] for d in range(1, 6)}
    for seed in range(n):
        training, days = chain_specs(routine, 5, seed, tmp_path, order="rotated")
        assert training.variant == routine.days[0]
        listed = chain_specs(routine, 5, seed, tmp_path)[1]
        assert [s.variant for s in listed] == [routine.day_variant(d) for d in range(1, 6)]
        if seed == 0:
            assert [s.variant for s in days] == [s.variant for s in listed]
        for s in days:
            by_day[s.day].append(s.variant)
    assert all(sorted(v) == sorted(routine.days) for v in by_day.values())


def test_a_cached_day_of_another_variant_is_drawn_again(tmp_path):
    from pam.eval.datasets import chain_specs, ensure_day

    routine = load_routine("scenario_b")
    listed = chain_specs(routine, 2, 1, tmp_path)[1][1]
    rotated = chain_specs(routine, 2, 1, tmp_path, order="rotated")[1][1]
    assert listed.path == rotated.path and listed.variant != rotated.variant
    assert ensure_day(routine, listed).truth.annotation["variant"] == listed.variant
    assert ensure_day(routine, rotated).truth.annotation["variant"] == rotated.variant


def test_the_eval_cli_and_the_datasets_offer_the_same_day_orders():
    import argparse

    from pam.eval import cli
    from pam.eval.datasets import DAY_ORDERS

    parser = argparse.ArgumentParser()
    cli.register(parser.add_subparsers())
    action = next(a for a in parser._subparsers._group_actions[0].choices["eval"]._actions
                  if a.dest == "day_order")  # fmt: skip
    assert tuple(action.choices) == DAY_ORDERS

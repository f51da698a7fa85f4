"""What the truth System 2 used to read was worth: the same evaluation with pieces of it put back.

Since the perception boundary, System 2 sees only what perception reports. This benchmark
measures, on the evaluation's generated days (default perception noise), how much each
piece of simulator truth that an earlier version read would add back, by handing it over
again in a test harness (System 2's own code never reads it):

- ``honest``: what System 2 gets now (perceived events, the noisy tracker);
- ``+ongoing``: a caption of what the person is doing, made every tick from the *true*
  state (the activity the simulator knows, what the person holds);
- ``+true state``: the tracker replaced by the simulator's true state, for the predictor
  (safety rules, LIT, what changed around an event) and the reflector alike;
- ``+both``.

    .venv/bin/python bench/boundary_cost.py --seeds 3 --out runs/bench_boundary
"""

from __future__ import annotations

import argparse
import bisect
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONDITIONS = ("zero_shot", "lit", "list", "fsm")


def true_states(day):
    """The simulator's true states as tracker reports (with the activity it knows)."""
    from pam.perception import SceneState

    return tuple(SceneState.from_json(s) for s in day.truth.states())


def ongoing(state) -> str | None:
    """What the person is visibly doing, from a true state (the earlier replay's caption)."""
    if state.posture == "absent":
        return None
    quiet = state.activity in ("idle", "absent", "")
    text = f"Person is {state.activity}" if not quiet else f"Person is {state.posture} at the desk"
    held = [h.replace("_", " ") for h in state.holding]
    return text + (", holding the " + " and the ".join(held) if held else "")


class WithOngoing:
    """A predictor given, every tick, a caption of the person's true activity."""

    def __init__(self, inner, states) -> None:
        self.inner, self.states, self.times = inner, states, [s.t for s in states]

    def predict(self, window):
        from pam.perception import SceneEvent

        i = bisect.bisect_right(self.times, window.t + 1e-6) - 1
        text = ongoing(self.states[i]) if i >= 0 else None
        if text:
            event = SceneEvent(window.t, text, "ongoing", "person")
            window = replace(window, events=(*window.events, event))
        return self.inner.predict(window)

    def set_memory(self, memory) -> None:
        self.inner.set_memory(memory)

    def reset(self) -> None:
        self.inner.reset()

    @property
    def state(self):
        return getattr(self.inner, "state", None)


def run(routine, seeds: int, days: int, out: Path) -> dict:
    from pam.eval.conditions import MAIN
    from pam.eval.datasets import generated_chain
    from pam.eval.runner import Evaluation, default_predictor
    from pam.memory.sqlite_store import SqliteMemoryStore
    from pam.predictor.matcher import Embedder
    from pam.reflector.factory import make_reflector

    embedder = Embedder()
    base = default_predictor(embedder)
    out.mkdir(parents=True, exist_ok=True)
    store = SqliteMemoryStore(out / "memory.db")
    results: dict[str, dict[str, list[float]]] = {}
    for variant in ("honest", "+ongoing", "+true state", "+both"):
        with_truth_state = variant in ("+true state", "+both")
        with_ongoing = variant in ("+ongoing", "+both")
        truth_of: dict[Path, tuple] = {}

        def predictor(cond, catalog, memory, _base=base):
            return _base(cond, catalog, memory)

        ev = Evaluation(
            out / variant.replace(" ", "_").replace("+", "plus_"),
            store,
            predictor,
            lambda kind, cat: make_reflector(kind, cat, embedder=embedder),
            experiment=variant,
        )
        for seed in range(seeds):
            chain = generated_chain(routine, days, seed, out / "days" / routine.name)
            training, chain_days = chain.training, list(chain.days)
            for d in (training, *chain_days):
                truth_of[d.path] = true_states(d)
            if with_truth_state:
                training = replace(training, states=truth_of[training.path])
                chain_days = [replace(d, states=truth_of[d.path]) for d in chain_days]
            for name in CONDITIONS:
                if with_ongoing:
                    current = iter(chain_days)

                    def wrapped(cond, catalog, memory, _it=current, _truth=truth_of):
                        day = next(_it)
                        return WithOngoing(base(cond, catalog, memory), _truth[day.path])

                    ev.make_predictor = wrapped
                else:
                    ev.make_predictor = predictor
                records = ev.run_chain(MAIN[name], seed, training, chain_days).records
                by = results.setdefault(variant, {})
                by.setdefault(name, [0.0] * days)
                for r in records:
                    by[name][r["day"] - 1] += r["f1"] / seeds
    store.close()
    return results


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--days", type=int, default=5)
    parser.add_argument("--routines", default="scenario_a,scenario_b")
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "bench_boundary")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    from pam.sim.routine import load_routine

    for name in args.routines.split(","):
        routine = load_routine(name)
        t0 = time.perf_counter()
        res = run(routine, args.seeds, args.days, args.out / routine.name)
        print(f"\n== {routine.name}: F1 on the tasks, mean over {args.seeds} seeds "
              f"({time.perf_counter() - t0:.0f} s)")  # fmt: skip
        print(f"{'condition':<10} {'variant':<12} {'mean':>6} " + " ".join(
            f"{'day' + str(d):>6}" for d in range(1, args.days + 1)))  # fmt: skip
        for cond in CONDITIONS:
            for variant, by in res.items():
                f1 = by[cond]
                mean = sum(f1) / len(f1)
                days = " ".join(f"{x:6.3f}" for x in f1)
                print(f"{cond:<10} {variant:<12} {mean:6.3f} {days}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Where macro F1 is lost: every wrong frame of a memory condition's day, classified.

For each routine, seed and memory condition (fsm, list) it lives the evaluation's chain
(training day, then days 1..N, the embedded reflector each night, open loop) and, on the
chosen day(s), compares each frame's prediction (after the safety rules) with its label.
Since 1 - F1 of a task is (FP + FN) / (2 TP + FP + FN), every wrong frame carries an exact
share of the lost macro F1: 1 / (n_tasks * (2 TP + FP + FN)) for its task. A wrong frame is
a missed frame (FN) of the true task and/or a false frame (FP) of the predicted one:

- FN ``missed``: the true task was never predicted in that window (label segment); split by
  what the backend said on those frames: ``missed:vetoed`` (it said the task, a safety rule
  blocked it), ``missed:other`` (it said another task), ``missed:silent`` (NO_ACT), and
  ``missed:norule`` when the memory holds no rule for the task at all;
- FN ``late``: frames of the window before its first correct one;
- FN ``stopped``: frames after the last correct one (predicting stopped before the window ended);
- FN ``gap``: frames between correct ones;
- FP ``early``: NO_ACT frames within ``--near`` s before a window of the predicted task;
- FP ``after``: NO_ACT frames within ``--near`` s after one;
- FP ``stray``: other NO_ACT frames; FP ``wrong_task``: frames where another task was due.

Only the truth of the day is read, here, to score (System 2 never sees it).

    .venv/bin/python bench/f1_loss.py --routines scenario_a,scenario_b,scenario_c --seeds 3
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FN_CLASSES = ("missed:norule", "missed:silent", "missed:other", "missed:vetoed")
FN_CLASSES += ("late", "stopped", "gap")
FP_CLASSES = ("early", "after", "stray", "wrong_task")


def segments(labels: list[int], c: int) -> list[tuple[int, int]]:
    """The [start, end) frame spans labelled ``c``."""
    out, start = [], None
    for i, lab in enumerate([*labels, None]):
        if lab == c and start is None:
            start = i
        elif lab != c and start is not None:
            out.append((start, i))
            start = None
    return out


def classify(labels, pred, raw, n_tasks, fps, near_s, has_rule) -> dict[int, dict[str, int]]:
    """Error frames per task and class (see the module docstring)."""
    out: dict[int, dict[str, int]] = {c: defaultdict(int) for c in range(n_tasks)}
    near = int(round(near_s * fps))
    for c in range(n_tasks):
        segs = segments(labels, c)
        for a, b in segs:
            hits = [i for i in range(a, b) if pred[i] == c]
            if not hits:
                for i in range(a, b):
                    if not has_rule[c]:
                        kind = "missed:norule"
                    elif raw[i] == c:
                        kind = "missed:vetoed"
                    elif raw[i] >= 0:
                        kind = "missed:other"
                    else:
                        kind = "missed:silent"
                    out[c][kind] += 1
                continue
            for i in range(a, b):
                if pred[i] == c:
                    continue
                out[c]["late" if i < hits[0] else "stopped" if i > hits[-1] else "gap"] += 1
        starts = [a for a, _ in segs]
        ends = [b for _, b in segs]
        for i, p in enumerate(pred):
            if p != c or labels[i] == c:
                continue
            if labels[i] >= 0:
                out[c]["wrong_task"] += 1
            elif any(0 < s - i <= near for s in starts):
                out[c]["early"] += 1
            elif any(0 <= i - e < near for e in ends):
                out[c]["after"] += 1
            else:
                out[c]["stray"] += 1
    return out


def live_chain(routine, seed, n_days, root, kind, embedder, perception, order="listed"):
    """Yield (d, day, run, memory) for days 1..N of ``kind``'s evolving chain, open loop, the
    days in ``order`` (pam.eval.datasets.DAY_ORDERS)."""
    from pam.eval.datasets import generated_chain
    from pam.eval.runner import replay_day
    from pam.predictor.factory import make_predictor
    from pam.reflector.factory import make_reflector

    chain = generated_chain(routine, n_days, seed, root, perception=perception, order=order)
    catalog = chain.days[0].catalog
    reflector = make_reflector(kind, catalog, embedder=embedder)
    memory = reflector.reflect(chain.training.observation(), None).memory
    for d, day in enumerate(chain.days, 1):
        predictor = make_predictor(catalog, memory, embedder=embedder)
        run = replay_day(predictor, day)
        yield d, day, run, memory
        seen = day.observation(robot=run.dispatches(day), replayed=True)
        memory = reflector.reflect(seen, memory).memory


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--routines", default="scenario_a,scenario_b,scenario_c")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--days", type=int, default=5)
    parser.add_argument("--score-days", default="5", help="comma-separated days to classify")
    parser.add_argument("--conditions", default="fsm,list")
    parser.add_argument("--near", type=float, default=10.0, help="early/after horizon (s)")
    parser.add_argument("--captions", default="default", help="caption bank name or file")
    parser.add_argument("--per-task", action="store_true", help="also print each task's row")
    parser.add_argument(
        "--day-order", choices=("listed", "rotated"), default="listed", help="see pam eval"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "bench_f1_loss")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    from pam.eval.datasets import EVAL_NOISE
    from pam.eval.metrics import frame_metrics
    from pam.eval.runner import score
    from pam.predictor.matcher import Embedder
    from pam.sim.perception import Perception
    from pam.sim.routine import load_routine

    embedder = Embedder()
    perception = Perception(EVAL_NOISE, captions=args.captions)
    wanted = {int(d) for d in args.score_days.split(",")}
    classes = FN_CLASSES + FP_CLASSES
    try:
        routines = [load_routine(name) for name in args.routines.split(",")]
    except (FileNotFoundError, ValueError) as e:
        print(f"f1_loss: --routines: {e}", file=sys.stderr)
        return 2
    for routine in routines:
        for kind in args.conditions.split(","):
            share: dict[str, float] = defaultdict(float)
            frames: dict[str, int] = defaultdict(int)
            task_share: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
            f1s, ff, noact, n = [], [], [], 0
            every: dict[int, list[float]] = defaultdict(list)  # day -> F1 per seed
            fire: dict[int, list[float]] = defaultdict(list)
            for seed in range(args.seeds):
                root = args.out / "days" / routine.name / perception.to_json()["captions"]
                for d, day, run, memory in live_chain(
                    routine, seed, args.days, root, kind, embedder, perception, args.day_order
                ):
                    rec = score(day, run)
                    every[d].append(rec["f1"])
                    fire[d].append(rec["first_fire_delay_s"] or 0.0)
                    if d not in wanted:
                        continue
                    cat = day.catalog
                    labels = day.truth.label_indices(cat)
                    m = frame_metrics(labels, run.pred, len(cat))
                    f1s.append(m.f1)
                    noact.append(m.no_act.f1)
                    ff.append(rec["first_fire_delay_s"] or 0.0)
                    n += 1
                    ruled = {cat.index_of(r.action) for _, r in memory.iter_rules()}
                    has_rule = [c in ruled for c in range(len(cat))]
                    errs = classify(
                        labels, run.pred, run.raw, len(cat), day.fps, args.near, has_rule
                    )
                    for c, by in errs.items():
                        s = m.classes[c]
                        tp = round(s.recall * s.support)
                        denom = 2 * tp + (s.predicted - tp) + (s.support - tp)
                        for cls, k in by.items():
                            w = k / (len(cat) * denom) if denom else 0.0
                            share[cls] += w
                            frames[cls] += k
                            task_share[cat[c].id][cls] += w
            lost = sum(share.values())
            mean = sum(sum(v) for v in every.values()) / sum(len(v) for v in every.values())
            last = max(every)
            print(
                f"\nSUMMARY {routine.name} {kind} {args.captions}: mean F1 {mean:.3f}, "
                f"day 1 {sum(every[1]) / len(every[1]):.3f}, "
                f"day {last} {sum(every[last]) / len(every[last]):.3f}, first fire day 1 "
                f"{sum(fire[1]) / len(fire[1]):.1f} -> {sum(fire[last]) / len(fire[last]):.1f} s"
            )
            print(
                f"\n== {routine.name} {kind} days {args.score_days} ({n} day(s)): "
                f"F1 {sum(f1s) / n:.3f}, NO_ACT F1 {sum(noact) / n:.3f}, "
                f"first fire {sum(ff) / n:.1f} s, lost {lost / n:.3f}"
            )
            print(f"{'class':<15} {'lost F1':>8} {'share':>6} {'frames':>7}")
            for cls in classes:
                if frames[cls]:
                    print(
                        f"{cls:<15} {share[cls] / n:8.3f} {share[cls] / lost:6.0%} "
                        f"{frames[cls] / n:7.1f}"
                    )
            if args.per_task:
                for tid, by in sorted(task_share.items()):
                    top = sorted(by.items(), key=lambda kv: -kv[1])[:4]
                    print(f"  {tid}: " + ", ".join(f"{k} {v / n:.3f}" for k, v in top))
    return 0


if __name__ == "__main__":
    sys.exit(main())

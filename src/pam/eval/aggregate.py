"""metrics.json: every record (condition x day x seed) and the aggregates over seeds.

Schema ``pam.metrics/v1`` (stable: fields may be added, never renamed):

- ``records``: one per experiment x condition x day x seed with ``experiment`` ("main",
  "closed:main" for the main experiment lived closed loop, "transfer:<src>-><dst>", ...),
  ``loop`` ("open": the day was replayed, "closed": the robot acted in it; records
  written before the field existed are open loop), ``scenario``, ``condition``, ``label``, ``day`` (1-based),
  ``seed``, ``precision``, ``recall``, ``f1`` (macro over the scenario's tasks),
  ``no_act_precision``, ``no_act_recall``, ``no_act_f1``, ``accuracy``,
  ``first_fire_delay_s`` (mean over the day's task occurrences; null if none), ``fires``
  (per occurrence), ``per_class`` (class -> precision, recall, f1, support, predicted),
  ``model_calls`` (the predictor's, the day-1 build's on day 1, the night's reflection),
  ``prompt_tokens``, ``completion_tokens`` (of all those calls; null when no backend
  reports them), ``reflect_prompt_tokens``, ``reflect_completion_tokens`` (the reflector's
  share), ``wall_s`` (prediction), ``reflect_s``, ``errors`` (predictions that failed),
  ``build_error`` (day 1: the build from the training day failed, the day ran without
  memory), ``reflection_error`` (the night's reflection failed, the prior memory kept),
  ``reflection_failures`` (how many of those two failed), the memory's size
  (``memory_states``, ``memory_rules``, ``memory_clauses``, ``memory_transitions``), the
  memory used that day (``memory``) and its diff from the previous day's
  (``memory_diff``).
- ``aggregates``: one per experiment x condition x day with ``n_seeds`` and, for every
  metric above, ``<metric>_mean`` and ``<metric>_std`` (population standard deviation
  over seeds), plus ``per_class`` with the same for each class's precision, recall, f1.
- ``config``: how the run was made (routine, days, seeds, conditions, noise, perception,
  render, ...) and what it cost: ``jobs`` (worker processes), ``wall_s``, ``cpu_s`` (user
  plus system, workers included) and ``phases`` ("generate", "replay", "transfer": each
  with ``jobs``, ``wall_s`` and ``cpu_s``, the CPU of its jobs on every worker).
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

SCHEMA = "pam.metrics/v1"
METRICS = (
    "precision",
    "recall",
    "f1",
    "no_act_precision",
    "no_act_recall",
    "no_act_f1",
    "accuracy",
    "first_fire_delay_s",
    "ticks",
    "model_calls",
    "prompt_tokens",
    "completion_tokens",
    "wall_s",
    "reflect_s",
    "errors",
    "reflection_failures",
    "memory_states",
    "memory_rules",
    "memory_clauses",
    "memory_transitions",
)


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    values = [v for v in values if v is not None]
    if not values:
        return None, None
    return statistics.fmean(values), statistics.pstdev(values) if len(values) > 1 else 0.0


def aggregate(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        groups[(r["experiment"], r["scenario"], r["condition"], r["day"])].append(r)
    out = []
    for (exp, scen, cond, day), rs in sorted(
        groups.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2], kv[0][3])
    ):
        agg: dict[str, Any] = {
            "experiment": exp,
            "scenario": scen,
            "condition": cond,
            "label": rs[0].get("label", cond),
            "day": day,
            "n_seeds": len(rs),
        }
        for m in METRICS:
            agg[f"{m}_mean"], agg[f"{m}_std"] = _stats([r.get(m) for r in rs])
        classes = sorted({c for r in rs for c in r.get("per_class", {})})
        agg["per_class"] = {}
        for c in classes:
            entry = {}
            for m in ("precision", "recall", "f1", "support"):
                entry[f"{m}_mean"], entry[f"{m}_std"] = _stats(
                    [r["per_class"][c][m] for r in rs if c in r["per_class"]]
                )
            agg["per_class"][c] = entry
        out.append(agg)
    return out


def metrics_document(records: list[dict[str, Any]], config: dict[str, Any]) -> dict[str, Any]:
    return {
        "schema": SCHEMA,
        "config": config,
        "records": records,
        "aggregates": aggregate(records),
    }

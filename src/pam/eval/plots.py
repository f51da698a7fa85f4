"""PNG figures like the paper's, drawn from a metrics.json document (``pam.metrics/v1``).

- ``plot_days``: Fig. 5 / 11 / 21 - per-day precision, recall and F1 on T1-T6 (macro)
  and on NO_ACT, first-fire delay and the memory's size, one line per condition with
  the mean over seeds and a shaded +-std band.
- ``plot_per_task``: Fig. 10 - per-class precision, recall and F1 as grouped bars, one
  bar per condition, for the first and the last day.
- ``plot_memory_evolution``: Fig. 12 - what each day's memory added or removed (states,
  rules, trigger clauses, transitions) and its size, for one condition and seed.
- ``plot_transfer``: Fig. 22 - the transfer experiment, one row per direction.

Every function writes one PNG and returns its path. Colours are fixed per condition name
(``color_of``) so a condition looks the same in every figure. The Agg backend is used;
nothing needs a display.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from pam.memory import codec  # noqa: E402
from pam.memory.diff import MemoryDiff, RuleChange, RulesDiff, StateDiff  # noqa: E402
from pam.memory.diff import diff as diff_memories  # noqa: E402
from pam.memory.model import Rule, Transition  # noqa: E402

# One colour per condition name, the same in every figure.
COLORS: dict[str, str] = {
    "zero_shot": "#7f7f7f",
    "event_driven": "#2ca02c",
    "lit": "#9467bd",
    "list": "#1f77b4",
    "fsm": "#ff7f0e",
    "fsm_frozen": "#8c564b",
    "scratch_evolving": "#17becf",
    "source_frozen": "#e377c2",
    "source_evolving": "#d62728",
}
_EXTRA = ["#bcbd22", "#393b79", "#637939", "#843c39", "#7b4173", "#3182bd"]
LINESTYLES: dict[str, str] = {"fsm_frozen": "--", "source_frozen": "--"}
# The order conditions are listed in (legends, bars, tables); unknown names go last.
ORDER: tuple[str, ...] = tuple(COLORS)

DPI = 110


def color_of(condition: str) -> str:
    """The colour of ``condition`` in every figure (a stable pick for unknown names)."""
    if condition in COLORS:
        return COLORS[condition]
    return _EXTRA[sum(map(ord, condition)) % len(_EXTRA)]


def condition_order(names: Iterable[str]) -> list[str]:
    """``names`` in the paper's order (baselines, memories, ablations, transfer)."""
    rank = {n: i for i, n in enumerate(ORDER)}
    return sorted(set(names), key=lambda n: (rank.get(n, len(rank)), n))


def class_order(names: Iterable[str]) -> list[str]:
    """Task classes first in their natural order (T1, T2, ... T10), NO_ACT last."""

    def key(n: str) -> tuple[int, int, str]:
        if n == "NO_ACT":
            return (2, 0, n)
        digits = "".join(ch for ch in n if ch.isdigit())
        return (0, int(digits), n) if digits else (1, 0, n)

    return sorted(set(names), key=key)


def select(
    aggregates: Iterable[dict[str, Any]], experiment: str, scenario: str | None = None
) -> dict[str, list[dict[str, Any]]]:
    """Aggregates of one experiment (and scenario), condition -> rows sorted by day."""
    out: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for a in aggregates:
        if a.get("experiment") != experiment:
            continue
        if scenario is not None and a.get("scenario") != scenario:
            continue
        out[a["condition"]].append(a)
    return {c: sorted(out[c], key=lambda a: a["day"]) for c in condition_order(out)}


def _label(rows: Sequence[dict[str, Any]], condition: str) -> str:
    return str(rows[0].get("label") or condition) if rows else condition


def _series(rows: Sequence[dict[str, Any]], metric: str) -> tuple[np.ndarray, ...]:
    days, mean, std = [], [], []
    for a in rows:
        m = a.get(f"{metric}_mean")
        if m is None:
            continue
        days.append(a["day"])
        mean.append(m)
        std.append(a.get(f"{metric}_std") or 0.0)
    return np.array(days), np.array(mean, dtype=float), np.array(std, dtype=float)


def _line(ax: Any, rows: Sequence[dict[str, Any]], condition: str, metric: str) -> None:
    days, mean, std = _series(rows, metric)
    if not len(days):
        return
    color = color_of(condition)
    ax.plot(
        days,
        mean,
        marker="o",
        ms=4,
        lw=1.8,
        color=color,
        ls=LINESTYLES.get(condition, "-"),
        label=_label(rows, condition),
    )
    if np.any(std > 0):
        ax.fill_between(days, mean - std, mean + std, color=color, alpha=0.15, lw=0)


def _style_axis(ax: Any, title: str, ylabel: str, days: Sequence[int], unit: bool) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("Day")
    ax.set_ylabel(ylabel)
    if days:
        ax.set_xticks(sorted(set(days)))
    if unit:
        ax.set_ylim(-0.02, 1.02)
    else:
        ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)


def _all_days(by_cond: dict[str, list[dict[str, Any]]]) -> list[int]:
    return sorted({a["day"] for rows in by_cond.values() for a in rows})


def _legend_below(fig: Figure, axes: Iterable[Any]) -> None:
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if handles:
        fig.legend(
            handles,
            labels,
            loc="lower center",
            ncol=min(len(labels), 6),
            frameon=False,
            fontsize=9,
        )


def _save(fig: Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


DAY_PANELS: tuple[tuple[str, str, str, bool], ...] = (
    ("precision", "Precision (T1-T6)", "precision", True),
    ("recall", "Recall (T1-T6)", "recall", True),
    ("f1", "F1 (T1-T6)", "F1", True),
    ("first_fire_delay_s", "First-fire delay", "seconds", False),
    ("no_act_precision", "Precision (NO_ACT)", "precision", True),
    ("no_act_recall", "Recall (NO_ACT)", "recall", True),
    ("no_act_f1", "F1 (NO_ACT)", "F1", True),
    ("memory_rules", "Memory size", "rules in memory", False),
)


def plot_days(
    aggregates: Iterable[dict[str, Any]],
    experiment: str,
    scenario: str | None,
    path: Path,
    *,
    conditions: Sequence[str] | None = None,
    title: str | None = None,
) -> Path:
    """Fig. 5/11/21: a 2x4 grid of per-day metrics, one line (mean +- std) per condition.

    Top row: precision, recall, F1 (macro over T1-T6) and first-fire delay; bottom row:
    precision, recall, F1 on NO_ACT and the number of rules in memory.
    """
    by_cond = select(aggregates, experiment, scenario)
    if conditions is not None:
        by_cond = {c: r for c, r in by_cond.items() if c in conditions}
    days = _all_days(by_cond)
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.6))
    for ax, (metric, panel, ylabel, unit) in zip(axes.flat, DAY_PANELS, strict=True):
        for cond, rows in by_cond.items():
            if metric.startswith("memory_") and not any(a.get(f"{metric}_mean") for a in rows):
                continue  # a memory-free condition: nothing to show
            _line(ax, rows, cond, metric)
        _style_axis(ax, panel, ylabel, days, unit)
    fig.suptitle(title or f"{experiment} - {scenario or 'all scenarios'}: per-day results")
    n_seeds = sorted({a.get("n_seeds", 1) for rows in by_cond.values() for a in rows})
    fig.text(
        0.99,
        0.965,
        f"mean ± std over {'/'.join(map(str, n_seeds)) or '0'} seed(s)",
        ha="right",
        fontsize=8,
        color="#555555",
    )
    _legend_below(fig, axes.flat)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    return _save(fig, path)


def plot_per_task(
    aggregates: Iterable[dict[str, Any]],
    experiment: str,
    scenario: str | None,
    path: Path,
    *,
    days: Sequence[int] | None = None,
    conditions: Sequence[str] | None = None,
    title: str | None = None,
) -> Path:
    """Fig. 10: per-class precision, recall, F1 as grouped bars (one per condition).

    One row per day in ``days`` (default: the first and the last day), with error bars
    of +-std over seeds.
    """
    by_cond = select(aggregates, experiment, scenario)
    if conditions is not None:
        by_cond = {c: r for c, r in by_cond.items() if c in conditions}
    all_days = _all_days(by_cond)
    if days is None:
        days = sorted({all_days[0], all_days[-1]}) if all_days else []
    classes = class_order(
        c for rows in by_cond.values() for a in rows for c in a.get("per_class", {})
    )
    n_rows = max(len(days), 1)
    fig, axes = plt.subplots(n_rows, 3, figsize=(17, 3.6 * n_rows + 1), squeeze=False)
    x = np.arange(len(classes))
    width = 0.8 / max(len(by_cond), 1)
    for row, day in zip(axes, days, strict=False):
        for ax, metric in zip(row, ("precision", "recall", "f1"), strict=True):
            for i, (cond, rows) in enumerate(by_cond.items()):
                agg = next((a for a in rows if a["day"] == day), None)
                if agg is None:
                    continue
                pc = agg.get("per_class", {})
                mean = [(pc.get(c, {}).get(f"{metric}_mean") or 0.0) for c in classes]
                std = [(pc.get(c, {}).get(f"{metric}_std") or 0.0) for c in classes]
                ax.bar(
                    x - 0.4 + width * (i + 0.5),
                    mean,
                    width,
                    yerr=std if any(std) else None,
                    color=color_of(cond),
                    label=_label(rows, cond),
                    error_kw={"lw": 0.8, "capsize": 1.5},
                )
            ax.set_xticks(x, classes)
            ax.set_ylim(0, 1.05)
            ax.set_ylabel({"f1": "F1"}.get(metric, metric))
            ax.set_title(f"Day {day}: per-task {'F1' if metric == 'f1' else metric}", fontsize=10)
            ax.grid(axis="y", alpha=0.3)
    fig.suptitle(title or f"{experiment} - {scenario or 'all scenarios'}: per-task results")
    _legend_below(fig, axes.flat)
    fig.tight_layout(rect=(0, 0.07, 1, 0.96))
    return _save(fig, path)


# What the memory-evolution bars show, from change_counts(): (key, label, sign, colour).
CHANGE_KINDS: tuple[tuple[str, str, int, str], ...] = (
    ("states_added", "states added", 1, "#ff7f0e"),
    ("rules_added", "rules added", 1, "#d62728"),
    ("clauses_added", "or-clauses added", 1, "#2ca02c"),
    ("triggers_rewritten", "triggers rewritten", 1, "#bcbd22"),
    ("transitions_added", "transitions added", 1, "#1f77b4"),
    ("rules_moved", "rules moved", 1, "#9467bd"),
    ("states_removed", "states removed", -1, "#ffbb78"),
    ("rules_removed", "rules removed", -1, "#ff9896"),
    ("transitions_removed", "transitions removed", -1, "#aec7e8"),
)


def chain(
    records: Iterable[dict[str, Any]],
    *,
    experiment: str = "main",
    scenario: str | None = None,
    condition: str = "fsm",
    seed: int | None = None,
) -> list[dict[str, Any]]:
    """One chain's records sorted by day: ``condition`` and ``seed`` (default: the first)."""
    rs = [
        r
        for r in records
        if r.get("experiment") == experiment
        and r.get("condition") == condition
        and (scenario is None or r.get("scenario") == scenario)
    ]
    if not rs:
        return []
    if scenario is None:
        scenario = min(r["scenario"] for r in rs)
        rs = [r for r in rs if r["scenario"] == scenario]
    if seed is None:
        seed = min(r["seed"] for r in rs)
    return sorted((r for r in rs if r["seed"] == seed), key=lambda r: r["day"])


def _rules(items: Sequence[dict[str, Any]]) -> list[Rule]:
    return [Rule(trigger=r["trigger"], action=r["action"]) for r in items]


def _rules_diff(d: dict[str, Any] | None) -> RulesDiff:
    d = d or {}
    return RulesDiff(
        added=_rules(d.get("added", [])),
        removed=_rules(d.get("removed", [])),
        changed=[
            RuleChange(
                action=c["action"],
                old_trigger=c["old_trigger"],
                new_trigger=c["new_trigger"],
                clauses_added=tuple(c.get("clauses_added", [])),
                clauses_removed=tuple(c.get("clauses_removed", [])),
            )
            for c in d.get("changed", [])
        ],
    )


def diff_from_dict(d: dict[str, Any]) -> MemoryDiff:
    """Rebuild a ``MemoryDiff`` from its ``to_dict()`` (a record's ``memory_diff``)."""
    init = d.get("initial_state")
    return MemoryDiff(
        old_kind=d.get("old_kind"),
        new_kind=d["new_kind"],
        initial_state=(init[0], init[1]) if init else None,
        states=[
            StateDiff(
                id=s["id"],
                status=s["status"],
                old_description=s.get("old_description"),
                new_description=s.get("new_description"),
                rules=_rules_diff(s.get("rules")),
                transitions_added=[Transition(t["to"], t["on"]) for t in s["transitions_added"]],
                transitions_removed=[
                    Transition(t["to"], t["on"]) for t in s["transitions_removed"]
                ],
                transitions_changed=[
                    (t["to"], t["old_on"], t["new_on"]) for t in s.get("transitions_changed", [])
                ],
            )
            for s in d.get("states", [])
        ],
        rules=_rules_diff(d.get("rules")),
        moved=[(m["action"], m["from"], m["to"]) for m in d.get("moved", [])],
    )


def change_counts(md: MemoryDiff) -> dict[str, int]:
    """``md.counts()`` plus ``triggers_rewritten``: changed rules that gained no or-clause."""
    c = md.counts()
    changes = [ch for rd in [md.rules, *(s.rules for s in md.states)] for ch in rd.changed]
    c["triggers_rewritten"] = sum(not ch.clauses_added for ch in changes)
    return c


def diff_counts(records: Sequence[dict[str, Any]]) -> list[dict[str, int]]:
    """Per record (one chain, sorted by day): the ``change_counts`` of its memory's diff.

    The diff is the record's ``memory_diff``; when that is missing but the record has a
    ``memory``, its memory is diffed against the previous record's (the first against
    nothing). ``{}`` for a record without memory.
    """
    out: list[dict[str, int]] = []
    previous = None
    for r in records:
        md = r.get("memory_diff")
        mem = codec.from_dict(r["memory"]) if r.get("memory") else None
        if md:
            out.append(change_counts(diff_from_dict(md)))
        elif mem is not None:
            out.append(change_counts(diff_memories(previous, mem)))
        else:
            out.append({})
        previous = mem if mem is not None else previous
    return out


def plot_memory_evolution(
    records: Iterable[dict[str, Any]],
    path: Path,
    *,
    experiment: str = "main",
    scenario: str | None = None,
    condition: str = "fsm",
    seed: int | None = None,
    title: str | None = None,
) -> Path:
    """Fig. 12 as numbers: per day, what the memory gained or lost, and its size.

    Left: stacked bars of the changes in the memory used on each day relative to the
    previous day's (day 1: the initial build); additions up, removals down. Right: the
    memory's states, rules, trigger clauses and transitions per day.
    """
    rs = chain(records, experiment=experiment, scenario=scenario, condition=condition, seed=seed)
    counts = diff_counts(rs)
    days = [r["day"] for r in rs]
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.6))
    x = np.arange(len(days))
    up = np.zeros(len(days))
    down = np.zeros(len(days))
    for key, label, sign, color in CHANGE_KINDS:
        vals = np.array([c.get(key, 0) for c in counts], dtype=float)
        if not vals.any():
            continue
        base = up if sign > 0 else down
        ax.bar(x, sign * vals, 0.6, bottom=base, color=color, label=label)
        if sign > 0:
            up = up + vals
        else:
            down = down - vals
    for xi, u in zip(x, up, strict=True):
        if u:
            ax.text(xi, u, f"+{int(u)}", ha="center", va="bottom", fontsize=8)
    ax.axhline(0, color="black", lw=0.8)
    ax.set_xticks(x, [f"Day {d}" for d in days])
    ax.set_ylabel("items changed vs previous day")
    ax.set_title("Changes in the memory used each day (day 1: initial build)", fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="upper right")
    sizes = (
        ("memory_states", "states", "o"),
        ("memory_rules", "rules", "s"),
        ("memory_clauses", "trigger clauses", "^"),
        ("memory_transitions", "transitions", "D"),
    )
    for key, label, marker in sizes:
        vals = [r.get(key) for r in rs]
        if any(v is not None for v in vals):
            ax2.plot(
                days, [v if v is not None else np.nan for v in vals], marker=marker, label=label
            )
    ax2.set_xticks(days)
    ax2.set_xlabel("Day")
    ax2.set_ylabel("count")
    ax2.set_ylim(bottom=0)
    ax2.set_title("Memory size per day", fontsize=10)
    ax2.grid(alpha=0.3)
    if ax2.get_legend_handles_labels()[0]:
        ax2.legend(fontsize=8)
    label = rs[0].get("label", condition) if rs else condition
    where = f"{experiment} - {rs[0]['scenario']}" if rs else experiment
    seed_s = f", seed {rs[0]['seed']}" if rs else " (no records)"
    fig.suptitle(title or f"{where}: memory evolution of {label}{seed_s}")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return _save(fig, path)


TRANSFER_PANELS: tuple[tuple[str, str, str, bool], ...] = (
    ("precision", "Precision (T1-T6)", "precision", True),
    ("recall", "Recall (T1-T6)", "recall", True),
    ("f1", "F1 (T1-T6)", "F1", True),
    ("first_fire_delay_s", "First-fire delay", "seconds", False),
)


def transfer_experiments(aggregates: Iterable[dict[str, Any]]) -> list[tuple[str, str]]:
    """The (experiment, scenario) pairs of the transfer experiment, sorted."""
    return sorted(
        {
            (a["experiment"], a["scenario"])
            for a in aggregates
            if str(a.get("experiment", "")).startswith("transfer:")
        }
    )


def plot_transfer(
    aggregates: Iterable[dict[str, Any]],
    path: Path,
    *,
    title: str | None = None,
) -> Path:
    """Fig. 22: one row per transfer direction present (P, R, F1 on T1-T6, delay)."""
    aggregates = list(aggregates)
    pairs = transfer_experiments(aggregates)
    n_rows = max(len(pairs), 1)
    fig, axes = plt.subplots(n_rows, 4, figsize=(19, 3.9 * n_rows + 0.6), squeeze=False)
    for row, (exp, scen) in zip(axes, pairs, strict=False):
        by_cond = select(aggregates, exp, scen)
        days = _all_days(by_cond)
        direction = exp.split(":", 1)[1]
        for ax, (metric, panel, ylabel, unit) in zip(row, TRANSFER_PANELS, strict=True):
            for cond, rows in by_cond.items():
                _line(ax, rows, cond, metric)
            _style_axis(ax, f"{direction}: {panel}", ylabel, days, unit)
        if row[0].get_legend_handles_labels()[0]:
            row[-1].legend(
                *row[0].get_legend_handles_labels(),
                loc="upper left",
                bbox_to_anchor=(1.02, 1.0),
                fontsize=8,
                frameon=False,
            )
    if not pairs:
        axes[0][0].text(0.5, 0.5, "no transfer experiment in this run", ha="center")
    fig.suptitle(title or "Memory adaptation across scenarios (transfer)")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return _save(fig, path)

"""Do the paper's qualitative findings hold? Judged from a run's aggregates only.

Each finding is checked per experiment and scenario (the main experiment once per
scenario, the transfer experiment once per direction) from the means over seeds in the
``aggregates`` of a ``pam.metrics/v1`` document. The thresholds are fixed here, stated
in every finding's detail, and never depend on the run: a finding that does not come
out is reported as such (``holds=False``), and one whose conditions or days are missing
from the run as not measured (``holds=None``).

Main experiment (section 4.2, appendices C.1 and D.1):

- ``baselines_near_zero_recall``: every memory-free baseline present (zero_shot,
  event_driven, lit) has mean T1-T6 recall over the days below ``NEAR_ZERO_RECALL``.
- ``baselines_flat``: for each of them, |last day - first day| of T1-T6 recall and F1
  is at most ``FLAT_DELTA``.
- ``fsm_improves``: FSM memory's F1 on the last day exceeds day 1's and the
  least-squares slope of F1 over the days is positive.
- ``fsm_leads_f1``: FSM memory has the highest mean F1 over the days of all conditions.
- ``fsm_delay_falls``: FSM memory's first-fire delay on the last day is below day 1's.
- ``list_saturates_lower``: list memory's mean F1 over the last ``LAST_DAYS`` days is
  below FSM memory's.
- ``frozen_plateaus``: the F1 gain from day 2 to the last day of the memory frozen after
  day 1 is smaller than FSM memory's (needs 3 days or more).

Transfer (appendix D.2), per direction:

- ``stale_frozen_hurts``: the source memory kept frozen has a lower mean F1 over the
  days than the zero-shot predictor.
- ``evolving_recovers``: the source memory that keeps evolving comes within
  ``TRANSFER_MARGIN`` of (or above) the scratch-evolving memory's F1 on day 2 or 3.

Routine change (section 4.4; experiment ``change:<variant>@<day>``, the routine switching
to ``<variant>`` on day D):

- ``change_evolving_recovers``: FSM memory's F1 ``CHANGE_AFTER`` days after the change
  (day D+2) is within ``CHANGE_MARGIN`` of (or above) its F1 on day D-1, the last day
  before the change.
- ``change_frozen_below``: on that day the memory frozen after day 1 has a lower F1 than
  the FSM memory that kept evolving.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from pam.eval.plots import select

NEAR_ZERO_RECALL = 0.15  # mean T1-T6 recall below this is "near zero"
FLAT_DELTA = 0.05  # |last - first| at most this is "flat"
LAST_DAYS = 2  # "the last days" for the saturation comparison
TRANSFER_MARGIN = 0.05  # "within a small margin" of the scratch-evolving F1
RECOVERY_DAYS = (2, 3)  # "by day 2-3"
BASELINES = ("zero_shot", "event_driven", "lit")
CHANGE_MARGIN = 0.05  # "within 0.05 of its pre-change F1"
CHANGE_AFTER = 2  # "two days after the change"


@dataclass(frozen=True)
class Finding:
    """One of the paper's claims, checked on one experiment and scenario.

    ``holds`` is True or False from the measured numbers, None when the run lacks the
    conditions or days needed; ``detail`` quotes the numbers and the threshold used.
    """

    name: str
    holds: bool | None
    detail: str
    claim: str = ""
    experiment: str = ""
    scenario: str = ""

    @property
    def verdict(self) -> str:
        """'HOLDS', 'DOES NOT HOLD' or 'not measured'."""
        return {True: "HOLDS", False: "DOES NOT HOLD", None: "not measured"}[self.holds]


CLAIMS: dict[str, str] = {
    "baselines_near_zero_recall": "Memory-free baselines have near-zero recall on T1-T6",
    "baselines_flat": "Memory-free baselines stay flat across days",
    "fsm_improves": "FSM memory improves day over day",
    "fsm_leads_f1": "FSM memory leads on F1",
    "fsm_delay_falls": "FSM memory's first-fire delay falls",
    "list_saturates_lower": "List memory saturates lower than FSM memory",
    "frozen_plateaus": "FSM memory frozen after day 1 plateaus",
    "stale_frozen_hurts": "A stale frozen source memory falls below zero-shot",
    "evolving_recovers": "An evolving source memory catches up with scratch by day 2-3",
    "change_evolving_recovers": "After a routine change the evolving memory recovers in two days",
    "change_frozen_below": "After a routine change the frozen memory stays below the evolving one",
}


def _f(x: float | None, nd: int = 3) -> str:
    return "n/a" if x is None else f"{x:.{nd}f}"


def _by_day(rows: Sequence[dict[str, Any]], metric: str) -> dict[int, float]:
    return {a["day"]: a[f"{metric}_mean"] for a in rows if a.get(f"{metric}_mean") is not None}


def _mean(values: Iterable[float]) -> float | None:
    values = list(values)
    return sum(values) / len(values) if values else None


def slope(days: Sequence[float], values: Sequence[float]) -> float | None:
    """The least-squares slope of ``values`` over ``days`` (None with fewer than 2)."""
    n = len(days)
    if n < 2:
        return None
    mx, my = sum(days) / n, sum(values) / n
    sxx = sum((x - mx) ** 2 for x in days)
    if sxx == 0:
        return None
    return sum((x - mx) * (y - my) for x, y in zip(days, values, strict=True)) / sxx


def _finding(name: str, holds: bool | None, detail: str, experiment: str, scenario: str) -> Finding:
    return Finding(name, holds, detail, CLAIMS[name], experiment, scenario)


def _main_findings(
    by: dict[str, list[dict[str, Any]]], experiment: str, scenario: str
) -> list[Finding]:
    out: list[Finding] = []

    def add(name: str, holds: bool | None, detail: str) -> None:
        out.append(_finding(name, holds, detail, experiment, scenario))

    baselines = [b for b in BASELINES if by.get(b)]
    # Near-zero recall.
    if baselines:
        parts, ok = [], True
        for b in baselines:
            m = _mean(_by_day(by[b], "recall").values())
            this = m is not None and m < NEAR_ZERO_RECALL
            ok = ok and this
            parts.append(f"{b} {_f(m)}{'' if this else ' (not near zero)'}")
        add(
            "baselines_near_zero_recall",
            ok,
            f"mean T1-T6 recall over days: {', '.join(parts)} (near zero: < {NEAR_ZERO_RECALL})",
        )
    else:
        add("baselines_near_zero_recall", None, "no memory-free baseline in this run")
    # Flat across days.
    if baselines:
        parts, ok, measured = [], True, True
        for b in baselines:
            rec, f1 = _by_day(by[b], "recall"), _by_day(by[b], "f1")
            if len(rec) < 2:
                measured = False
                parts.append(f"{b} has {len(rec)} day(s)")
                continue
            d_r = rec[max(rec)] - rec[min(rec)]
            d_f = f1[max(f1)] - f1[min(f1)]
            this = abs(d_r) <= FLAT_DELTA and abs(d_f) <= FLAT_DELTA
            ok = ok and this
            parts.append(f"{b} recall {d_r:+.3f}, F1 {d_f:+.3f}{'' if this else ' (not flat)'}")
        add(
            "baselines_flat",
            ok if measured else None,
            f"last - first day: {'; '.join(parts)} (flat: |delta| <= {FLAT_DELTA})",
        )
    else:
        add("baselines_flat", None, "no memory-free baseline in this run")

    fsm_f1 = _by_day(by.get("fsm", []), "f1")
    # FSM improves.
    if len(fsm_f1) >= 2:
        days = sorted(fsm_f1)
        s = slope(days, [fsm_f1[d] for d in days])
        first, last = fsm_f1[days[0]], fsm_f1[days[-1]]
        add(
            "fsm_improves",
            last > first and s is not None and s > 0,
            f"FSM F1 day {days[0]} {_f(first)} -> day {days[-1]} {_f(last)}, "
            f"slope {_f(s)} per day (holds: last > first and slope > 0)",
        )
    else:
        add("fsm_improves", None, "needs the fsm condition on 2 days or more")
    # FSM leads on F1.
    means = {c: _mean(_by_day(rows, "f1").values()) for c, rows in by.items()}
    means = {c: m for c, m in means.items() if m is not None}
    if "fsm" in means and len(means) >= 2:
        ranked = ", ".join(f"{c} {_f(m)}" for c, m in sorted(means.items(), key=lambda kv: -kv[1]))
        others = max(m for c, m in means.items() if c != "fsm")
        add(
            "fsm_leads_f1",
            means["fsm"] > others,
            f"mean F1 over days: {ranked} (holds: fsm strictly highest; a tie does not hold)",
        )
    else:
        add("fsm_leads_f1", None, "needs fsm and at least one other condition")
    # First-fire delay falls.
    delay = _by_day(by.get("fsm", []), "first_fire_delay_s")
    if len(delay) >= 2:
        d0, d1 = min(delay), max(delay)
        add(
            "fsm_delay_falls",
            delay[d1] < delay[d0],
            f"FSM first-fire delay day {d0} {_f(delay[d0], 2)} s -> day {d1} "
            f"{_f(delay[d1], 2)} s (holds: last < first)",
        )
    else:
        add("fsm_delay_falls", None, "needs the fsm condition on 2 days or more")
    # List saturates lower.
    list_f1 = _by_day(by.get("list", []), "f1")
    common = sorted(set(fsm_f1) & set(list_f1))
    if common:
        last_days = common[-LAST_DAYS:]
        mf = _mean(fsm_f1[d] for d in last_days)
        ml = _mean(list_f1[d] for d in last_days)
        assert mf is not None and ml is not None
        gain = list_f1[common[-1]] - list_f1[common[0]]
        add(
            "list_saturates_lower",
            ml < mf,
            f"mean F1 over days {last_days[0]}-{last_days[-1]}: list {_f(ml)} vs fsm {_f(mf)}"
            f" (holds: list lower); list F1 gain day {common[0]} -> {common[-1]}: {gain:+.3f}",
        )
    else:
        add("list_saturates_lower", None, "needs the list and fsm conditions")
    # Frozen plateaus.
    frozen_f1 = _by_day(by.get("fsm_frozen", []), "f1")
    common = sorted(d for d in set(fsm_f1) & set(frozen_f1) if d >= 2)
    if len(common) >= 2:
        a, b = common[0], common[-1]
        g_frozen, g_fsm = frozen_f1[b] - frozen_f1[a], fsm_f1[b] - fsm_f1[a]
        add(
            "frozen_plateaus",
            g_frozen < g_fsm,
            f"F1 gain day {a} -> {b}: fsm_frozen {g_frozen:+.3f} vs fsm {g_fsm:+.3f} "
            "(holds: frozen gains less)",
        )
    else:
        add("frozen_plateaus", None, "needs fsm and fsm_frozen on days 2..N with N >= 3")
    return out


def _transfer_findings(
    by: dict[str, list[dict[str, Any]]], experiment: str, scenario: str
) -> list[Finding]:
    out: list[Finding] = []

    def add(name: str, holds: bool | None, detail: str) -> None:
        out.append(_finding(name, holds, detail, experiment, scenario))

    frozen = by.get("source_frozen", [])
    zero = by.get("zero_shot", [])
    if frozen and zero:
        parts = []
        for metric, nd in (("precision", 3), ("recall", 3), ("f1", 3), ("first_fire_delay_s", 2)):
            a = _mean(_by_day(frozen, metric).values())
            b = _mean(_by_day(zero, metric).values())
            parts.append(f"{metric} {_f(a, nd)} vs {_f(b, nd)}")
        f_frozen = _mean(_by_day(frozen, "f1").values())
        f_zero = _mean(_by_day(zero, "f1").values())
        add(
            "stale_frozen_hurts",
            None if f_frozen is None or f_zero is None else f_frozen < f_zero,
            "mean over days, source_frozen vs zero_shot: "
            + "; ".join(parts)
            + " (holds: source_frozen F1 lower)",
        )
    else:
        add("stale_frozen_hurts", None, "needs source_frozen and zero_shot")
    evolving = _by_day(by.get("source_evolving", []), "f1")
    scratch = _by_day(by.get("scratch_evolving", []), "f1")
    days = [d for d in RECOVERY_DAYS if d in evolving and d in scratch]
    if days:
        gaps = {d: evolving[d] - scratch[d] for d in days}
        d1 = (
            f"day 1 gap {evolving[1] - scratch[1]:+.3f}; " if 1 in evolving and 1 in scratch else ""
        )
        add(
            "evolving_recovers",
            any(g >= -TRANSFER_MARGIN for g in gaps.values()),
            "source_evolving - scratch_evolving F1: "
            + d1
            + ", ".join(f"day {d} {g:+.3f}" for d, g in gaps.items())
            + f" (holds: some day in {RECOVERY_DAYS} within {TRANSFER_MARGIN} or above)",
        )
    else:
        add("evolving_recovers", None, "needs source_evolving and scratch_evolving on day 2 or 3")
    return out


def change_day(experiment: str) -> int | None:
    """D of 'change:<variant>@<D>' (None for any other experiment)."""
    if not experiment.startswith("change:") or "@" not in experiment:
        return None
    try:
        return int(experiment.rsplit("@", 1)[1])
    except ValueError:
        return None


def _change_findings(
    by: dict[str, list[dict[str, Any]]], experiment: str, scenario: str
) -> list[Finding]:
    out: list[Finding] = []

    def add(name: str, holds: bool | None, detail: str) -> None:
        out.append(_finding(name, holds, detail, experiment, scenario))

    d = change_day(experiment)
    fsm = _by_day(by.get("fsm", []), "f1")
    frozen = _by_day(by.get("fsm_frozen", []), "f1")
    if d is None:
        add("change_evolving_recovers", None, f"no change day in {experiment!r}")
        return out
    before, after = d - 1, d + CHANGE_AFTER
    if before in fsm and after in fsm:
        gap = fsm[after] - fsm[before]
        add(
            "change_evolving_recovers",
            gap >= -CHANGE_MARGIN,
            f"FSM F1 day {before} (before the change) {_f(fsm[before])} -> day {d} "
            f"{_f(fsm.get(d))} -> day {after} {_f(fsm[after])}, gap {gap:+.3f} "
            f"(holds: gap >= -{CHANGE_MARGIN})",
        )
    else:
        add("change_evolving_recovers", None, f"needs fsm on days {before} and {after}")
    if after in fsm and after in frozen:
        add(
            "change_frozen_below",
            frozen[after] < fsm[after],
            f"F1 day {after}: fsm_frozen {_f(frozen[after])} vs fsm {_f(fsm[after])} "
            "(holds: frozen lower)",
        )
    else:
        add("change_frozen_below", None, f"needs fsm and fsm_frozen on day {after}")
    return out


def check_findings(aggregates: Iterable[dict[str, Any]]) -> list[Finding]:
    """Every finding for every experiment x scenario in ``aggregates`` (main ones first)."""
    aggregates = list(aggregates)
    pairs = sorted(
        {(a["experiment"], a["scenario"]) for a in aggregates},
        key=lambda p: (p[0] != "main", p[0], p[1]),
    )
    out: list[Finding] = []
    for exp, scen in pairs:
        by = select(aggregates, exp, scen)
        if exp.startswith("transfer:"):
            out.extend(_transfer_findings(by, exp, scen))
        elif exp.startswith("change:"):
            out.extend(_change_findings(by, exp, scen))
        else:
            out.extend(_main_findings(by, exp, scen))
    return out

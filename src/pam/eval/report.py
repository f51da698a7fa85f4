"""report.md and the PNG figures from a metrics.json document (``pam.metrics/v1``).

``write_report(metrics, out_dir)`` writes ``out_dir/report.md`` with: the run's config;
open against closed loop per condition when both ran; whether each of the paper's findings holds (``pam.eval.findings``) with its numbers;
then per experiment and scenario a per-day table of every condition (P/R/F1 on T1-T6,
NO_ACT P/R/F1, first-fire delay, model calls, wall time, memory rules, as mean +- std
over seeds), what each day cost next to its F1 (model calls, prompt and completion tokens,
failed predictions, failed reflections, means over seeds) and every failed reflection with
its error, a per-task table for the last day, the memory's evolution per day as text
diffs for one chain (FSM memory, first seed; in a transfer experiment the evolving
source memory) and that chain's last memory as YAML; the figures of ``pam.eval.plots``
are written next to it as ``*.png`` and embedded with relative links.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pam.eval import plots
from pam.eval.findings import Finding, change_day, check_findings
from pam.eval.plots import diff_from_dict
from pam.memory import codec
from pam.memory.diff import MemoryDiff
from pam.memory.diff import diff as diff_memories

# Per-day table columns: (metric, header, decimals).
DAY_COLUMNS: tuple[tuple[str, str, int], ...] = (
    ("precision", "P", 3),
    ("recall", "R", 3),
    ("f1", "F1", 3),
    ("no_act_precision", "NO_ACT P", 3),
    ("no_act_recall", "NO_ACT R", 3),
    ("no_act_f1", "NO_ACT F1", 3),
    ("first_fire_delay_s", "first-fire delay (s)", 2),
    ("model_calls", "model calls", 0),
    ("wall_s", "wall (s)", 2),
    ("memory_rules", "memory rules", 1),
)


def pm(mean: float | None, std: float | None, nd: int = 3) -> str:
    """'0.512 ± 0.034' (or 'n/a' when there is no value)."""
    if mean is None:
        return "n/a"
    return f"{mean:.{nd}f} ± {(std or 0.0):.{nd}f}"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower() or "x"


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|")


# --- memory diffs from records -------------------------------------------------------


def chain_diffs(records: Sequence[dict[str, Any]]) -> list[tuple[int, MemoryDiff | None]]:
    """(day, diff of the memory used that day vs the previous day's) for one chain.

    Uses each record's ``memory_diff``; where that is missing, re-diffs consecutive
    ``memory`` fields. None for a day without memory.
    """
    out: list[tuple[int, MemoryDiff | None]] = []
    previous = None
    for r in records:
        mem = codec.from_dict(r["memory"]) if r.get("memory") else None
        if r.get("memory_diff"):
            out.append((r["day"], diff_from_dict(r["memory_diff"])))
        elif mem is not None:
            out.append((r["day"], diff_memories(previous, mem)))
        else:
            out.append((r["day"], None))
        previous = mem if mem is not None else previous
    return out


# --- markdown pieces -----------------------------------------------------------------


def _findings_md(findings: Sequence[Finding]) -> list[str]:
    out = ["## Findings", ""]
    if not findings:
        return [*out, "No experiment in this run.", ""]
    out.append(
        "Each of the paper's qualitative findings, judged from the means over seeds "
        "(thresholds in `pam.eval.findings`; never tuned to the expected answer)."
    )
    out.append("")
    scope = None
    for f in findings:
        here = f"{f.experiment} / {f.scenario}"
        if here != scope:
            out += ["", f"### {here}", ""]
            scope = here
        out.append(f"- **{f.verdict}** - {f.claim or f.name} (`{f.name}`): {f.detail}")
    out.append("")
    counts = {v: sum(f.verdict == v for f in findings) for v in ("HOLDS", "DOES NOT HOLD")}
    out.append(
        f"Summary: {counts['HOLDS']} hold, {counts['DOES NOT HOLD']} do not hold, "
        f"{sum(f.holds is None for f in findings)} not measured."
    )
    out.append("")
    return out


def day_table(by_cond: dict[str, list[dict[str, Any]]]) -> list[str]:
    """A markdown table: one row per condition x day, every metric as mean ± std."""
    head = ["condition", "day", "seeds", *(h for _, h, _ in DAY_COLUMNS)]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for cond, rows in by_cond.items():
        for a in rows:
            cells = [
                _md_escape(a.get("label") or cond),
                str(a["day"]),
                str(a.get("n_seeds", "")),
                *(pm(a.get(f"{m}_mean"), a.get(f"{m}_std"), nd) for m, _, nd in DAY_COLUMNS),
            ]
            out.append("| " + " | ".join(cells) + " |")
    return out


# Cost table columns: (metric, header); means over seeds.
COST_COLUMNS: tuple[tuple[str, str], ...] = (
    ("f1", "F1"),
    ("ticks", "ticks"),
    ("model_calls", "model calls"),
    ("prompt_tokens", "prompt tokens"),
    ("completion_tokens", "completion tokens"),
    ("errors", "prediction errors"),
    ("reflection_failures", "reflection failures"),
)


def _mean_cell(value: float | None, metric: str) -> str:
    if value is None:
        return "n/a"
    return f"{value:.3f}" if metric == "f1" else f"{value:,.0f}" if value >= 100 else f"{value:g}"


def cost_table(by_cond: dict[str, list[dict[str, Any]]]) -> list[str]:
    """A markdown table: per condition x day, what the day cost (tokens: n/a when the backend
    does not count them) beside its F1."""
    head = ["condition", "day", *(h for _, h in COST_COLUMNS)]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for cond, rows in by_cond.items():
        for a in rows:
            cells = [_md_escape(a.get("label") or cond), str(a["day"])]
            cells += [_mean_cell(a.get(f"{m}_mean"), m) for m, _ in COST_COLUMNS]
            out.append("| " + " | ".join(cells) + " |")
    return out


def reflection_failures(records: Sequence[dict[str, Any]], experiment: str, scenario: str):
    """One line per failed reflection of an experiment: the day-1 build or a night's update."""
    out = []
    rs = [r for r in records if r["experiment"] == experiment and r["scenario"] == scenario]
    for r in sorted(rs, key=lambda r: (r["condition"], r["seed"], r["day"])):
        where = f"{_md_escape(r.get('label') or r['condition'])}, seed {r['seed']}"
        if r.get("build_error"):
            out.append(
                f"- {where}, day {r['day']}: the build from the training day failed, the day "
                f"ran without memory: `{_md_escape(r['build_error'])}`"
            )
        if r.get("reflection_error"):
            out.append(
                f"- {where}, night after day {r['day']}: the reflection failed, day "
                f"{r['day'] + 1} keeps the prior memory: `{_md_escape(r['reflection_error'])}`"
            )
    return out


def per_task_table(by_cond: dict[str, list[dict[str, Any]]], day: int) -> list[str]:
    """A markdown table for ``day``: one row per class x condition with P, R, F1, support."""
    aggs = {c: next((a for a in rows if a["day"] == day), None) for c, rows in by_cond.items()}
    classes = plots.class_order(c for a in aggs.values() if a for c in a.get("per_class", {}))
    out = [
        "| class | condition | P | R | F1 | support |",
        "|---|---|---|---|---|---|",
    ]
    for cls in classes:
        for cond, a in aggs.items():
            if a is None or cls not in a.get("per_class", {}):
                continue
            e = a["per_class"][cls]
            out.append(
                f"| {cls} | {_md_escape(a.get('label') or cond)} | "
                f"{pm(e.get('precision_mean'), e.get('precision_std'))} | "
                f"{pm(e.get('recall_mean'), e.get('recall_std'))} | "
                f"{pm(e.get('f1_mean'), e.get('f1_std'))} | "
                f"{pm(e.get('support_mean'), e.get('support_std'), 1)} |"
            )
    return out


def _memory_md(records: Sequence[dict[str, Any]], experiment: str, scenario: str) -> list[str]:
    condition = "source_evolving" if experiment.startswith("transfer:") else "fsm"
    rs = plots.chain(records, experiment=experiment, scenario=scenario, condition=condition)
    if not any(r.get("memory") or r.get("memory_diff") for r in rs):
        return []
    label = rs[0].get("label") or condition
    out = [
        f"### Memory evolution: {label}, seed {rs[0]['seed']}",
        "",
        "The memory used on each day, as changes from the previous day's (what that "
        "night's reflection did; day 1: the initial memory). `+` added, `-` removed, "
        "`~` changed (`+ or` an added trigger clause), `>` moved.",
        "",
    ]
    build_errors = {r["day"]: r.get("build_error") for r in rs}
    for day, md in chain_diffs(rs):
        if md is None:
            why = f" (the build failed: `{build_errors[day]}`)" if build_errors.get(day) else ""
            out += [f"**Day {day}**: no memory{why}.", ""]
            continue
        c = md.counts()
        summary = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in c.items() if v)
        out += [f"**Day {day}** ({summary or 'no changes'})", "", "```", md.format(), "```", ""]
    last = rs[-1]
    if last.get("memory"):
        yaml_text = codec.dumps(codec.from_dict(last["memory"]), "yaml").rstrip()
        out += [
            f"The memory used on the last day (day {last['day']}), as YAML:",
            "",
            "```yaml",
            yaml_text,
            "```",
            "",
        ]
    return out


# --- perception robustness ----------------------------------------------------------

WORDING_TOLERANCE = 0.05  # another caption bank: each memory condition's mean F1 within this
MEMORY_CONDITIONS = ("list", "fsm", "fsm_frozen")
CAPTION_ONLY_TOLERANCE = 0.10  # captions alone: FSM mean F1 within this of structured events


def is_perception_variant(experiment: str) -> bool:
    return experiment == "main" or experiment.startswith(("wording:", "caption_only:"))


def mean_f1(aggregates: Sequence[dict[str, Any]], experiment: str, condition: str) -> float | None:
    """A condition's F1 averaged over the days (each day already a mean over seeds)."""
    vals = [
        a["f1_mean"]
        for a in aggregates
        if a["experiment"] == experiment
        and a["condition"] == condition
        and a.get("f1_mean") is not None
    ]
    return sum(vals) / len(vals) if vals else None


def _day_f1(aggregates, experiment: str, condition: str, day: int) -> float | None:
    return next(
        (
            a["f1_mean"]
            for a in aggregates
            if a["experiment"] == experiment and a["condition"] == condition and a["day"] == day
        ),
        None,
    )


def perception_checks(aggregates: Sequence[dict[str, Any]], config: dict) -> list[str]:
    """One line per check of System 2's robustness to how the days were perceived."""
    exps = sorted({a["experiment"] for a in aggregates if is_perception_variant(a["experiment"])})
    conds = sorted({a["condition"] for a in aggregates if a["experiment"] == "main"})
    banks = {e: (config.get("perception") or {}).get(e, {}).get("captions") for e in exps}
    lines = []

    def verdict(ok: bool) -> str:
        return "**HOLDS**" if ok else "**DOES NOT HOLD**"

    for exp in (e for e in exps if e.startswith("wording:")):
        for cond in (c for c in conds if c in MEMORY_CONDITIONS):
            a, b = mean_f1(aggregates, "main", cond), mean_f1(aggregates, exp, cond)
            if a is None or b is None:
                continue
            ok = abs(a - b) <= WORDING_TOLERANCE
            lines.append(
                f"- {verdict(ok)} - {cond}: mean F1 {b:.3f} worded by `{exp[8:]}`, {a:.3f} by "
                f"`{banks.get('main')}` (|delta| {abs(a - b):.3f}, allowed {WORDING_TOLERANCE})"
            )
    for exp in (e for e in exps if e.startswith("caption_only:")):
        bank = exp.split(":", 1)[1]
        structured = "main" if banks.get("main") == bank else f"wording:{bank}"
        a, b = mean_f1(aggregates, structured, "fsm"), mean_f1(aggregates, exp, "fsm")
        if a is None or b is None:
            continue
        ok = abs(a - b) <= CAPTION_ONLY_TOLERANCE
        lines.append(
            f"- {verdict(ok)} - fsm, captions alone (`{bank}`): mean F1 {b:.3f} against "
            f"{a:.3f} with the structured fields (|delta| {abs(a - b):.3f}, allowed "
            f"{CAPTION_ONLY_TOLERANCE})"
        )
    for exp in exps:
        days = sorted({a["day"] for a in aggregates if a["experiment"] == exp})
        first, last = (_day_f1(aggregates, exp, "fsm", d) for d in (days[0], days[-1]))
        if first is None or last is None or len(days) < 2:
            continue
        lines.append(
            f"- {verdict(last > first)} - fsm learns ({exp}): day-{days[-1]} F1 {last:.3f} "
            f"above day-{days[0]} F1 {first:.3f}"
        )
    return lines


def _perception_md(aggregates: Sequence[dict[str, Any]], config: dict) -> list[str]:
    exps = [e for e in sorted({a["experiment"] for a in aggregates}) if is_perception_variant(e)]
    exps.sort(key=lambda e: (e != "main", e))
    perception = config.get("perception") or {}
    out = ["## Perception", ""]
    for exp in exps:
        p = perception.get(exp) or {}
        how = "structured events" if p.get("structured", True) else "captions alone"
        out.append(f"- `{exp}`: caption bank `{p.get('captions', '?')}`, {how}")
    noise = (perception.get("main") or {}).get("noise") or config.get("noise")
    if noise:
        out.append(f"- perception noise: `{json.dumps(noise, sort_keys=True)}`")
    out.append("")
    if len(exps) < 2:
        return out
    conds = sorted({a["condition"] for a in aggregates if a["experiment"] == "main"})
    out += [
        "Mean F1 on the tasks over the days (each day a mean over seeds), per way of perceiving:",
        "",
        "| condition | " + " | ".join(f"`{e}`" for e in exps) + " |",
        "|---|" + "---|" * len(exps),
    ]
    for cond in conds:
        cells = []
        for e in exps:
            v = mean_f1(aggregates, e, cond)
            cells.append("n/a" if v is None else f"{v:.3f}")
        out.append(f"| {cond} | " + " | ".join(cells) + " |")
    out += ["", "Checks:", "", *perception_checks(aggregates, config), ""]
    return out


# --- open and closed loop ------------------------------------------------------------


def loop_comparison(aggregates: Sequence[dict[str, Any]]) -> list[str]:
    """Open against closed loop, per condition (when the run has both)."""
    from pam.eval.plan import CLOSED_MAIN

    exps = {a["experiment"] for a in aggregates}
    if not {"main", CLOSED_MAIN} <= exps:
        return []
    conds = sorted({a["condition"] for a in aggregates if a["experiment"] == CLOSED_MAIN})
    last = max(a["day"] for a in aggregates if a["experiment"] == CLOSED_MAIN)

    def cell(v: float | None) -> str:
        return "n/a" if v is None else f"{v:.3f}"

    out = [
        "## Open and closed loop",
        "",
        "Open loop (`main`): the days were generated once with nobody helping and every "
        "condition replayed them. Closed loop (`closed:main`): each condition lived its own "
        "days, its decisions carried out by the simulated arm and the person reacting, and "
        "was scored on the labels of those days (a task the robot did stops being due when "
        "the object arrives) and reflected on with the robot's real outcomes. F1 macro over "
        "the tasks, mean over seeds.",
        "",
        f"| condition | mean F1 open | mean F1 closed | day-{last} F1 open | "
        f"day-{last} F1 closed |",
        "|---|---|---|---|---|",
    ]
    for c in conds:
        out.append(
            f"| {c} | {cell(mean_f1(aggregates, 'main', c))} | "
            f"{cell(mean_f1(aggregates, CLOSED_MAIN, c))} | "
            f"{cell(_day_f1(aggregates, 'main', c, last))} | "
            f"{cell(_day_f1(aggregates, CLOSED_MAIN, c, last))} |"
        )
    return [*out, ""]


# --- the report ----------------------------------------------------------------------


def _pairs(aggregates: Sequence[dict[str, Any]]) -> list[tuple[str, str]]:
    return sorted(
        {(a["experiment"], a["scenario"]) for a in aggregates},
        key=lambda p: (p[0] != "main", p[0], p[1]),
    )


def write_report(metrics: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write ``out_dir/report.md`` and its ``*.png`` figures; return the paths written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    records = list(metrics.get("records", []))
    aggregates = list(metrics.get("aggregates", []))
    written: list[Path] = []
    findings = check_findings(aggregates)

    md = ["# PAM evaluation report", ""]
    seeds = sorted({r["seed"] for r in records})
    md.append(
        f"Schema `{metrics.get('schema', '?')}`; {len(records)} records, "
        f"{len(aggregates)} aggregates; seeds {seeds or 'none'}; "
        f"experiments: {', '.join(sorted({a['experiment'] for a in aggregates})) or 'none'}."
    )
    md += ["", "## Run configuration", ""]
    config = metrics.get("config") or {}
    md += ["```json", json.dumps(config, indent=2, sort_keys=True, default=str), "```", ""]
    md += _perception_md(aggregates, config)
    md += loop_comparison(aggregates)
    md += _findings_md(findings)

    transfer_done = False
    for exp, scen in _pairs(aggregates):
        by_cond = plots.select(aggregates, exp, scen)
        if exp.startswith("transfer:") and not transfer_done:
            transfer_done = True
            path = plots.plot_transfer(aggregates, out_dir / "transfer.png")
            written.append(path)
            md += [
                "## Transfer (appendix D.2)",
                "",
                f"![Transfer: P, R, F1 on T1-T6 and first-fire delay]({path.name})",
                "",
            ]
        slug = _slug(f"{exp}_{scen}")
        md += [f"## {exp} / {scen}", ""]
        if change_day(exp) is not None:
            variant = exp.split(":", 1)[1].rsplit("@", 1)[0]
            md += [
                f"The routine changes on day {change_day(exp)}: from then on every day follows "
                f"the variant `{variant}` (paper section 4.4). Days before it are the main "
                "experiment's routine; the memory is never reset.",
                "",
            ]
        days_png = plots.plot_days(aggregates, exp, scen, out_dir / f"days_{slug}.png")
        task_png = plots.plot_per_task(aggregates, exp, scen, out_dir / f"per_task_{slug}.png")
        written += [days_png, task_png]
        md += [
            f"![Per-day P/R/F1 on T1-T6 and NO_ACT, first-fire delay]({days_png.name})",
            "",
            "### Per day (mean ± std over seeds; P/R/F1 macro over T1-T6)",
            "",
            *day_table(by_cond),
            "",
            "### Cost per day (mean over seeds)",
            "",
            "Model calls and tokens count the predictor, the day-1 build from the training "
            "day (on day 1) and the night's reflection.",
            "",
            *cost_table(by_cond),
            "",
        ]
        failures = reflection_failures(records, exp, scen)
        md += ["### Failed reflections", "", *(failures or ["None."]), ""]
        all_days = sorted({a["day"] for rows in by_cond.values() for a in rows})
        if all_days:
            md += [
                f"### Per task, day {all_days[-1]}",
                "",
                *per_task_table(by_cond, all_days[-1]),
                "",
                f"![Per-task P/R/F1, first and last day]({task_png.name})",
                "",
            ]
        mem_md = _memory_md(records, exp, scen)
        if mem_md:
            condition = "source_evolving" if exp.startswith("transfer:") else "fsm"
            mem_png = plots.plot_memory_evolution(
                records,
                out_dir / f"memory_{slug}.png",
                experiment=exp,
                scenario=scen,
                condition=condition,
            )
            written.append(mem_png)
            md += [f"![Memory changes and size per day]({mem_png.name})", "", *mem_md]

    report = out_dir / "report.md"
    report.write_text("\n".join(md).rstrip() + "\n")
    return [report, *written]

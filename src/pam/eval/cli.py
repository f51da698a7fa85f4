"""``pam eval``: the paper's multi-day evaluation with one command."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from pam.cli.main import EXIT_USAGE, CliError, check_output
from pam.datafile import DataFileError
from pam.opengl import HELP as HEADLESS_HELP

CONDITIONS_HELP = (
    "comma-separated subset of zero_shot,event_driven,lit,list,fsm,fsm_frozen (default: all)"
)


# The order a run's generated days play in (--day-order), kept in its --out for resuming.
DAY_ORDER_FILE = "day_order.txt"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "eval",
        help="run the paper's multi-day evaluation and write metrics.json, report.md and plots",
        description="Run days 1..N in order for every condition and seed: predictions per tick, "
        "the memory persisting across days and rewritten by the reflector each night. Writes "
        "DIR/metrics.json (schema pam.metrics/v1), DIR/report.md and DIR/*.png. An interrupted "
        "run resumes where it stopped (same --out). Open loop (the default), the days are "
        "generated once with nobody helping and every condition replays them; --closed-loop "
        "also lets each condition's robot act in days of its own. Generated days are rendered "
        "when a condition needs frames (event_driven, the vlm backend). " + HEADLESS_HELP,
        epilog="example: pam eval --routine scenario_a --days 5 --seeds 3 --out runs/a\n"
        "         pam eval --routine scenario_b --transfer-from scenario_a --out runs/a2b\n"
        "         pam eval --routine scenario_a --days 5 --seeds 1 --closed-loop --out runs/closed\n"
        "         pam eval --routine scenario_a --change-on 3 --variant pill_before_eating --out runs/change\n"
        "         pam eval --days-dir my_days/ --conditions zero_shot,fsm --vlm-url http://gpu:8000/v1 --out runs/real",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--routine",
        help="routine file or shipped name (scenario_a, scenario_b): days are generated per seed",
    )
    src.add_argument(
        "--days-dir",
        type=Path,
        help="a folder of day_NN folders (recorded or generated); day_00 = training day",
    )
    p.add_argument("--days", type=int, default=5, help="evaluation days (default 5)")
    p.add_argument("--seeds", type=int, default=3, help="seeds (default 3; the paper uses 10)")
    p.add_argument(
        "--day-order",
        choices=("listed", "rotated"),  # pam.eval.datasets.DAY_ORDERS
        default="listed",
        help="which of the routine's day variants each generated day plays: 'listed' "
        "(default) the routine's days list as written, for every seed; 'rotated' starts "
        "seed s's days s places into the list, so that over as many seeds as the list is "
        "long every day plays every variant, and the day-by-day curve measures the memory, "
        "not the list's order (the shipped routines go from calm to fast)",
    )
    p.add_argument("--conditions", help=CONDITIONS_HELP)
    p.add_argument(
        "--transfer-from", help="source routine for the transfer experiment (appendix D.2)"
    )
    p.add_argument(
        "--change-on",
        type=int,
        metavar="DAY",
        help="routine change (paper section 4.4): also run the memory conditions on a day "
        "sequence that switches to --variant from this day on, as experiment "
        "'change:<variant>@<DAY>' (generated days only)",
    )
    p.add_argument(
        "--variant",
        help="the routine-change variant for --change-on (one of the routine's variants, "
        "e.g. pill_before_eating)",
    )
    p.add_argument(
        "--closed-loop",
        action="store_true",
        help="also live the main experiment closed loop, as experiment 'closed:main': each "
        "condition's days are simulated tick by tick, every decision is carried out by the "
        "simulated arm (one task at a time; refusals and failures recorded) and the person "
        "reacts, so each condition gets its own days, scored on their own labels (help "
        "done by the robot closes the task) and reflected on with the robot's real outcomes; "
        "days under DIR/days/<routine>/closed/ (generated days only)",
    )
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument(
        "--gate",
        action="store_true",
        help="ask the model only on ticks that bring something new (a new event, a change "
        "of the perceived scene or the FSM phase, a robot outcome) and repeat its last "
        "decision otherwise (pam.predictor.gate); model_calls counts the calls let through. "
        "LIT and event-driven are not gated",
    )
    p.add_argument(
        "--backend",
        choices=("embedded", "vlm"),
        default=None,
        help="System 2 backend (default: embedded, or vlm with --vlm-url)",
    )
    p.add_argument("--vlm-url", help="OpenAI-compatible server, e.g. http://127.0.0.1:8000/v1")
    p.add_argument("--vlm-model", default="Qwen/Qwen3.5-27B-FP8")
    p.add_argument("--vlm-api-key", default="")
    p.add_argument(
        "--memory-addr",
        help="write memories through a running memory service (default: SQLite in --out)",
    )
    p.add_argument(
        "--miss",
        type=float,
        default=None,
        help="perception noise: probability an event is missed (default 0.1)",
    )
    p.add_argument(
        "--late",
        type=float,
        default=None,
        help="probability an event is reported late (default 0.2)",
    )
    p.add_argument(
        "--spurious", type=float, default=None, help="spurious events per minute (default 0.5)"
    )
    p.add_argument(
        "--state-late",
        type=float,
        default=None,
        help="probability the tracker sees a change of place, contact or posture late (default 0.3)",
    )
    p.add_argument(
        "--glitches",
        type=float,
        default=None,
        help="transient tracker errors per minute (default 1.0)",
    )
    p.add_argument(
        "--captions",
        default="default",
        help="caption bank(s) the simulated perception words events with: a shipped name "
        "(default) or a pam.captions/v1 file; a comma-separated list runs every condition "
        "again per further bank, as experiment 'wording:<bank>' (generated days only)",
    )
    p.add_argument(
        "--caption-only",
        action="store_true",
        help="events as a plain captioner reports them: text only, no kind, actor or objects "
        "(generated days only)",
    )
    p.add_argument(
        "--compare-caption-only",
        action="store_true",
        help="also run every bank's days with caption-only events, as experiment "
        "'caption_only:<bank>'; report.md then compares them (generated days only)",
    )
    p.add_argument(
        "--render",
        default=None,
        help="frame size WxH for generated days (default 96x72 when a condition needs frames)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="worker processes (default: the cores, up to 4, for the embedded backend with "
        "several seeds; else 1); the results do not depend on it",
    )
    p.add_argument("--no-report", action="store_true", help="write metrics.json only")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _render(args, needs_frames: bool):
    from pam.sim.generate import RenderConfig

    if args.render:
        try:
            w, h = (int(x) for x in args.render.lower().split("x"))
            return RenderConfig(width=w, height=h)
        except ValueError as exc:
            detail = (
                str(exc)
                if "must be" in str(exc)
                else f"expected WxH like 320x240, got {args.render!r}"
            )
            raise CliError(f"--render: {detail}") from None
    if needs_frames:
        return (
            RenderConfig(width=320, height=240)
            if args.vlm_url
            else RenderConfig(width=96, height=72)
        )
    return None


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from pam.day import DayFormatError
    from pam.eval.conditions import parse_conditions
    from pam.eval.datasets import EVAL_NOISE, folder_chain
    from pam.eval.runner import load_records
    from pam.sim.captions import CaptionBankError
    from pam.sim.routine import RoutineError, load_routine

    if args.days < 1 or args.seeds < 1:
        raise CliError("--days and --seeds must be at least 1")
    if args.jobs is not None and args.jobs < 1:
        raise CliError(f"--jobs: expected at least 1, got {args.jobs}")
    try:
        names = parse_conditions(args.conditions)
    except ValueError as exc:
        raise CliError(f"--conditions: {exc}") from None
    backend = args.backend or ("vlm" if args.vlm_url else "embedded")
    if backend == "vlm" and not args.vlm_url:
        raise CliError("--backend vlm needs --vlm-url")
    given = {
        "miss": args.miss,
        "late": args.late,
        "spurious_per_min": args.spurious,
        "state_late": args.state_late,
        "glitch_per_min": args.glitches,
    }
    try:
        noise = replace(EVAL_NOISE, **{k: v for k, v in given.items() if v is not None})
        variants = perception_variants(
            noise, args.captions, args.caption_only, args.compare_caption_only
        )
    except CaptionBankError as exc:
        raise CliError(f"--captions: {exc}") from None
    except ValueError as exc:
        raise CliError(str(exc)) from None
    needs_frames = backend == "vlm" or "event_driven" in names
    render = _render(args, needs_frames)
    try:
        routine = load_routine(args.routine) if args.routine else None
        source = load_routine(args.transfer_from) if args.transfer_from else None
    except (RoutineError, FileNotFoundError, KeyError) as exc:
        raise CliError(str(exc)) from None

    change = _change(args, routine)
    if args.closed_loop and routine is None:
        raise CliError(
            "--closed-loop needs --routine: closed-loop days are simulated as the robot acts, "
            "recorded days (--days-dir) cannot react to it"
        )
    if routine is None and len(variants) > 1:
        raise CliError("several caption banks, or --compare-caption-only, need --routine")
    recorded = None
    if routine is None:  # read and check every day before anything is written
        try:
            recorded = folder_chain(args.days_dir, args.days)
        except DayFormatError as exc:
            raise CliError(f"--days-dir: {exc}") from None
    out: Path = check_output(args.out, "--out", folder=True)
    try:  # an earlier run's records, which this run resumes from
        resumed = bool(load_records(out / "records.jsonl"))
    except DataFileError as exc:
        raise CliError(f"--out: {exc}") from None
    order_file = out / DAY_ORDER_FILE
    if routine is not None:  # generated days: resume only in the order they were drawn
        # (a run from before the option played the days as listed)
        before = order_file.read_text().strip() if order_file.exists() else None
        before = before or ("listed" if resumed else None)
        if before is not None and before != args.day_order:
            raise CliError(
                f"--day-order: {out} holds a run whose days play in the {before!r} order; "
                f"resume it with --day-order {before}, or choose another --out"
            )
    vlm = {}
    if backend == "vlm":
        from pam.vlm.chat import VlmConfig

        vlm = {"base_url": args.vlm_url, "model": args.vlm_model, "api_key": args.vlm_api_key}
        try:
            VlmConfig(**vlm), VlmConfig.for_reflector(**vlm)
        except ValueError as exc:  # a VLM setting
            raise CliError(f"--vlm-url/--vlm-model: {exc}") from None
    n_seeds = args.seeds if routine is not None or backend == "vlm" else 1
    if routine is None and args.seeds > 1 and backend == "embedded":
        print(
            "pam eval: recorded days and a deterministic backend: one seed is enough",
            file=sys.stderr,
        )
    from pam.eval.plan import EvalPlan, default_jobs, run_plan

    plan = EvalPlan(
        out=out,
        days=args.days,
        seeds=n_seeds,
        backend=backend,
        conditions=tuple(names),
        variants=tuple(variants),
        render=render,
        needs_frames=needs_frames,
        routine=routine,
        source=source,
        change=change,
        recorded=recorded,
        memory_addr=args.memory_addr,
        vlm=vlm,
        closed_loop=args.closed_loop,
        gate=args.gate,
        day_order=args.day_order,
    )
    jobs = args.jobs if args.jobs is not None else default_jobs(plan)
    out.mkdir(parents=True, exist_ok=True)  # inputs all checked: the first write
    if routine is not None:
        order_file.write_text(args.day_order + "\n")
    bar = _progress(plan.total_days(), args.quiet)
    start = time.perf_counter()
    try:
        phases = run_plan(plan, jobs, bar)
    finally:
        bar.close()
    timing = {
        "jobs": jobs,
        "wall_s": round(time.perf_counter() - start, 2),
        "cpu_s": round(_cpu_s(), 2),
        "phases": {name: p.to_json() for name, p in phases.items()},
    }
    return _write(out, args, backend, variants, render, timing)


def _cpu_s() -> float:
    """User plus system CPU seconds of this process and of its finished workers."""
    import resource

    own, workers = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + workers.ru_utime + workers.ru_stime


def _change(args, routine):
    """--change-on/--variant, checked against the routine before anything runs."""
    if args.change_on is None and args.variant is None:
        return None
    if args.change_on is None or args.variant is None:
        raise CliError("--change-on and --variant go together")
    if routine is None:
        raise CliError("--change-on needs --routine (the changed days are generated)")
    if not 2 <= args.change_on <= args.days:
        raise CliError(
            f"--change-on: expected a day in 2..{args.days} (--days), got {args.change_on}"
        )
    if args.variant not in routine.variants:
        from pam.sim.routine import did_you_mean

        raise CliError(
            f"--variant: {routine.name} has no variant {args.variant!r}"
            f"{did_you_mean(args.variant, routine.variants)}"
        )
    from pam.eval.conditions import parse_conditions
    from pam.eval.plan import CHANGE_CONDITIONS

    if not set(CHANGE_CONDITIONS) & set(parse_conditions(args.conditions)):
        raise CliError(
            f"--change-on runs {', '.join(CHANGE_CONDITIONS)}; --conditions has none of them"
        )
    from pam.eval.plan import RoutineChange

    return RoutineChange(args.change_on, args.variant)


def perception_variants(
    noise, captions: str, caption_only: bool, compare: bool
) -> list[tuple[str, object]]:
    """(experiment, Perception) for every way the days are perceived: the first caption
    bank is the main experiment; each further bank is 'wording:<bank>'; with ``compare``,
    each bank again with caption-only events, 'caption_only:<bank>'."""
    from pam.sim.captions import load_caption_bank
    from pam.sim.perception import Perception

    banks = [b.strip() for b in captions.split(",") if b.strip()] or ["default"]
    out: list[tuple[str, object]] = []
    for i, bank in enumerate(banks):
        seen = Perception(noise, bank, structured=not caption_only)
        name = load_caption_bank(bank).name
        out.append(("main" if i == 0 else f"wording:{name}", seen))
    if compare and not caption_only:
        for bank in banks:
            name = load_caption_bank(bank).name
            out.append((f"caption_only:{name}", Perception(noise, bank, structured=False)))
    names = [e for e, _ in out]
    if len(set(names)) != len(names):
        raise ValueError(f"--captions: two banks share a name ({', '.join(names)})")
    return out


class _NoBar:
    def update(self, n: int = 1) -> None: ...
    def set_description(self, text: str) -> None: ...
    def close(self) -> None: ...


def _progress(total: int, quiet: bool):
    if quiet:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit="day", file=sys.stderr, dynamic_ncols=True)


def _write(out: Path, args, backend: str, variants, render, timing: dict) -> int:
    """metrics.json (and the report); ``timing``: the run's jobs, wall and CPU seconds, in
    all and per phase (generate, replay, transfer), kept in the config as ``wall_s``,
    ``cpu_s``, ``jobs`` and ``phases``."""
    from pam.eval.aggregate import metrics_document
    from pam.eval.plan import sort_records
    from pam.eval.runner import load_records

    records = sort_records(load_records(out / "records.jsonl").values())
    config = {
        "routine": args.routine,
        "days_dir": str(args.days_dir) if args.days_dir else None,
        "days": args.days,
        "seeds": args.seeds,
        "conditions": args.conditions,
        "transfer_from": args.transfer_from,
        "change_on": args.change_on,
        "change_variant": args.variant,
        "day_order": args.day_order,
        "closed_loop": args.closed_loop,
        "gate": args.gate,
        "backend": backend,
        "vlm_model": args.vlm_model if backend == "vlm" else None,
        "noise": variants[0][1].noise.to_json(),
        "captions": variants[0][1].to_json()["captions"],
        "caption_only": not variants[0][1].structured,
        "perception": {exp: seen.to_json() for exp, seen in variants},
        "render": None if render is None else f"{render.width}x{render.height}",
        **timing,
    }
    doc = metrics_document(records, config)
    (out / "metrics.json").write_text(json.dumps(doc, indent=1))
    written = [out / "metrics.json"]
    if not args.no_report:
        try:
            from pam.eval.report import write_report
        except ImportError:
            print(
                "pam eval: the report module is not available; wrote metrics.json only",
                file=sys.stderr,
            )
        else:
            written += write_report(doc, out)
    _print_table(doc)
    _print_failed_reflections(records)
    for p in written:
        print(f"wrote {p}")
    return 0


def _print_failed_reflections(records: list[dict]) -> None:
    """One line on stderr when a reflection failed: the count and the first error."""
    n = sum(r.get("reflection_failures") or 0 for r in records)
    first = next((r for r in records if r.get("build_error") or r.get("reflection_error")), None)
    if first is None:
        return
    error = first.get("build_error") or first.get("reflection_error")
    print(
        f"pam eval: {n} reflection(s) failed (see report.md); first: {first['experiment']} "
        f"{first['condition']} seed {first['seed']} day {first['day']}: {error}",
        file=sys.stderr,
    )


def _print_table(doc: dict) -> None:
    rows = [a for a in doc["aggregates"] if not a["experiment"].startswith("source:")]
    if not rows:
        return
    print(f"\n{'experiment':<28} {'condition':<18} day   P     R     F1    NO_ACT-F1  delay_s")
    for a in rows:
        d = a["first_fire_delay_s_mean"]
        print(
            f"{a['experiment'][:28]:<28} {a['condition']:<18} {a['day']:>3}  {a['precision_mean']:.2f}  "
            f"{a['recall_mean']:.2f}  {a['f1_mean']:.2f}  {a['no_act_f1_mean']:.2f}       "
            f"{'-' if d is None else f'{d:.1f}'}"
        )


__all__ = ["EXIT_USAGE", "register", "run"]

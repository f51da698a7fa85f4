"""``pam predict`` and ``pam reflect``: System 2 on one day folder, offline."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pam.cli.errors import EXIT_SERVER, EXIT_USAGE, CliError, check_output


def _vlm_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--backend",
        choices=("embedded", "vlm"),
        default="embedded",
        help="System 2 backend (default: embedded)",
    )
    p.add_argument(
        "--vlm-url",
        default="http://127.0.0.1:8000/v1",
        help="OpenAI-compatible server (backend vlm)",
    )
    p.add_argument(
        "--vlm-model", default="Qwen/Qwen3.5-27B-FP8", help="model name the server serves"
    )
    p.add_argument("--vlm-api-key", default="", help="Bearer token for the server, if it needs one")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "predict",
        help="run the task predictor over every tick of a day folder",
        description="Replay a day (pam.day/v2) tick by tick through System 2 and the hard safety "
        "rules, from what was perceived only (a recorded day needs no truth/ folder); write one "
        "JSON object per tick: t, task_index (-1 = NO_ACT), task, observation, reasoning, error, "
        "dispatched, veto, fsm_state.",
        epilog="example: pam predict --day runs/a/days/scenario_a/seed_0/days/day_01 --memory examples/memories/fsm_day5.yaml --out ticks.jsonl",
    )
    p.add_argument("--day", type=Path, required=True, help="the day folder")
    p.add_argument("--memory", type=Path, help="memory file (.json/.yaml); none = zero-shot")
    p.add_argument(
        "--baseline",
        choices=("zero_shot", "event_driven", "lit"),
        help="a memory-free baseline instead",
    )
    p.add_argument("--out", type=Path, required=True, help="output .jsonl")
    p.add_argument(
        "--gate",
        action="store_true",
        help="ask the model only on ticks that bring something new, repeat its last "
        "decision otherwise (pam.predictor.gate); prints the model calls",
    )
    _vlm_args(p)
    p.set_defaults(func=predict)

    r = sub.add_parser(
        "reflect",
        help="build or update a memory from one day folder",
        description="Build a memory from a day (no --memory) or update one (--memory), following "
        "the reflector's rules; write it as JSON or YAML by --out's extension.",
        epilog="example: pam reflect --day day_01 --kind fsm --out day1.yaml\n"
        '         pam reflect --day day_02 --memory day1.yaml --kind fsm --feedback "don\'t bring me the milk" --out day2.yaml',
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument("--day", type=Path, required=True, help="the day folder")
    r.add_argument("--memory", type=Path, help="the prior memory; absent = build from scratch")
    r.add_argument("--kind", choices=("fsm", "list"), required=True)
    r.add_argument("--feedback", default="", help="the person's feedback (authoritative)")
    r.add_argument("--out", type=Path, required=True, help="output .json/.yaml/.yml")
    _vlm_args(r)
    r.set_defaults(func=reflect)


def _load_day(path: Path, frames: bool):
    from pam.day import DayFormatError, load_day

    try:
        return load_day(path, check_frames=frames)
    except DayFormatError as exc:
        raise CliError(str(exc)) from None


def _load_memory(path: Path | None):
    if path is None:
        return None
    from pam.memory import MemoryFormatError, MemoryValidationError, load

    try:
        return load(path)
    except (MemoryFormatError, MemoryValidationError) as exc:
        raise CliError(str(exc)) from None


def _vlm_config(args, reflector: bool = False):
    from pam.vlm.chat import VlmConfig

    kw = {"base_url": args.vlm_url, "model": args.vlm_model, "api_key": args.vlm_api_key}
    try:
        return VlmConfig.for_reflector(**kw) if reflector else VlmConfig(**kw)
    except ValueError as exc:
        raise CliError(f"--vlm-url/--vlm-model: {exc}") from None


def predict(args: argparse.Namespace) -> int:
    from pam.predictor.factory import make_predictor
    from pam.predictor.gate import GateConfig
    from pam.predictor.replay import replay

    if args.memory and args.baseline:
        raise CliError("--memory and --baseline exclude each other (baselines have no memory)")
    needs_frames = args.backend == "vlm" or args.baseline == "event_driven"
    check_output(args.out, "--out", folder=False)
    vlm = _vlm_config(args) if args.backend == "vlm" else None
    day = _load_day(args.day, needs_frames)
    memory = _load_memory(args.memory)
    if needs_frames and not day.rendered:
        raise CliError(
            f"{args.day}: has no frames; the {args.backend if args.backend == 'vlm' else 'event_driven'} predictor needs them"
        )
    catalog = day.catalog
    predictor = make_predictor(
        catalog,
        memory,
        backend=args.backend,
        baseline=args.baseline,
        vlm=vlm,
        gate=GateConfig() if args.gate else None,
    )
    decisions = replay(predictor, day, frames=needs_frames)
    errors = fired = 0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w") as fh:
        for d in decisions:
            p = d.prediction
            ok = 0 <= p.task_index < len(catalog)
            fh.write(json.dumps({
                "t": d.t,
                "task_index": p.task_index,
                "task": catalog[p.task_index].action if ok else None,
                "observation": p.observation,
                "reasoning": p.reasoning,
                "error": p.error,
                "dispatched": d.dispatch,
                "veto": d.veto,
                "fsm_state": d.fsm_state,
            }) + "\n")  # fmt: skip
            errors += p.error is not None
            fired += d.dispatch
    n = len(decisions)
    calls = f", {predictor.model_calls} model calls" if args.gate else ""
    print(f"{n} ticks{calls}, {fired} dispatched, {errors} errors -> {args.out}")
    if args.backend == "vlm" and errors == n and n:
        print("pam: every tick failed; is the VLM server up?", file=sys.stderr)
        return EXIT_SERVER
    return 0


def reflect(args: argparse.Namespace) -> int:
    from pam.memory import diff, format_of, save
    from pam.reflector.factory import make_reflector
    from pam.vlm.errors import error_kind

    try:
        format_of(args.out)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    check_output(args.out, "--out", folder=False)
    vlm = _vlm_config(args, reflector=True) if args.backend == "vlm" else None
    day = _load_day(args.day, args.backend == "vlm")
    prior = _load_memory(args.memory)
    if args.backend == "vlm" and not day.rendered:
        raise CliError(f"{args.day}: has no frames; the vlm reflector watches the day's video")
    reflector = make_reflector(args.kind, day.catalog, backend=args.backend, vlm=vlm)
    result = reflector.reflect(day.observation(feedback=args.feedback), prior)
    if error_kind(result.error) == "too_large":  # nothing was reflected: write nothing
        detail = result.error.split(":", 1)[1].strip()
        raise CliError(f"the VLM server refused the reflection as too large: {detail}", EXIT_SERVER)
    if result.memory is None:
        raise CliError(f"reflection failed: {result.error}", EXIT_SERVER)
    if result.error:
        print(
            f"pam: reflection failed ({result.error}); writing the prior memory unchanged",
            file=sys.stderr,
        )
    save(result.memory, args.out)
    print(diff(prior, result.memory).format(f"{args.memory or '(none)'} -> {args.out}"))
    return 0 if result.error is None else EXIT_SERVER


__all__ = ["EXIT_USAGE", "register"]

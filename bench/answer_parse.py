"""Answer parser cost: typical model answers and 5 MB runaway ones (p50, max, per call).

``parse_prediction`` reads at most ``MAX_ANSWER_CHARS`` (64 KiB) of an answer, so a
runaway answer costs a bounded parse; the target is 20 ms or less for 5 MB. The figures
are for one core of this machine; nothing here is asserted by the tests.

    .venv/bin/python bench/answer_parse.py --n 200
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from pam.predictor.answer import MAX_ANSWER_CHARS, parse_prediction

N_TASKS = 6
MB = 1_000_000
GOOD = {
    "observation": "The person pours cereal into the bowl and reaches for the spoon.",
    "reasoning": "Milk comes next in the routine, and it is still in storage.",
    "task_index": 1,
}


def answers(size: int) -> dict[str, str]:
    """The answers timed, by label; the large ones are ``size`` characters long."""
    body = json.dumps(GOOD)
    return {
        "bare JSON (typical)": body,
        "fenced, prose around": f"Here is my answer:\n```json\n{json.dumps(GOOD, indent=2)}\n```\nDone.",
        "cut off mid-object": body[: len(body) // 2],
        "nested decoy": json.dumps({"observation": {"task_index": 1}, "reasoning": "y"}),
        "5 MB cut off (one long string)": '{"observation": "' + "x" * size,
        "5 MB valid, padded after": body + " " * (size - len(body)),
        "5 MB valid, padded inside": json.dumps({**GOOD, "observation": "x" * size}),
        "5 MB of '{' (bracket bomb)": "{" * size,
        "5 MB of '[{\"a\": 1}, ' (list)": "[" + '{"a": 1}, ' * (size // 10),
    }


def _timed(text: str, n: int) -> tuple[list[float], str]:
    samples = []
    for _ in range(n):
        t0 = time.perf_counter()
        p = parse_prediction(text, N_TASKS)
        samples.append(time.perf_counter() - t0)
    outcome = f"task {p.task_index}" if p.error is None else p.error.split(":", 1)[0]
    return samples, outcome


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n", type=int, default=50, help="calls per answer (default 50)")
    parser.add_argument(
        "--size-mb", type=float, default=5.0, help="size of the large answers (default 5)"
    )
    args = parser.parse_args(argv)
    size = int(args.size_mb * MB)
    print(f"parse_prediction, {args.n} calls each, at most {MAX_ANSWER_CHARS} characters read")
    for label, text in answers(size).items():
        samples, outcome = _timed(text, args.n)
        ms = [s * 1e3 for s in samples]
        print(
            f"  {label:<34} {len(text):>9} chars   p50 {statistics.median(ms):8.3f} ms"
            f"   max {max(ms):8.3f} ms   -> {outcome}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

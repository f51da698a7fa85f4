"""Bad input files, every command that reads one: exit 2, one line on stderr naming the file
(and the field, where there is one), no traceback, nothing written.

Each case builds its files in a fresh folder and runs the real ``pam`` entry point in
process (``main``), so the whole table takes seconds; a few cases run again in a fresh
interpreter to see the exit status and stderr exactly as a shell does. The memory commands
point at a closed port: a file check that let the file through would reach for the service
and exit 1 instead of 2.
"""

from __future__ import annotations

import copy
import json
import math
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from pam.cli.main import main
from pam.sim.captions import CAPTIONS_DIR
from pam.sim.generate import generate_day
from pam.sim.routine import ROUTINES_DIR, parse_routine
from tests.sim.conftest import TINY_ROUTINE

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "memories"
NOWHERE = ["--addr", "127.0.0.1:1", "--timeout", "1"]  # no service listens there


# --- what a case writes ------------------------------------------------------------------


def deep_block_yaml(levels: int = 400) -> str:
    return "rules:\n" + "".join("  " * i + "-\n" for i in range(1, levels))


def deep_json(levels: int = 50_000) -> str:
    return '{"rules": ' + "[" * levels + "]" * levels + "}"


def memory_with_meta(**meta: object) -> dict:
    rule = {
        "trigger": "Person sits down",
        "action": "Pick up the bowl and place it next to the person.",
    }
    return {"rules": [{**rule, "meta": {"provenance": [{"day": 1}], **meta}}]}


def billion_laughs() -> str:
    lines = ["a: &a [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        prev, name = chr(96 + i), chr(97 + i)
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 10) + "]")
    return "\n".join(lines) + "\nrules: *i\n"


def routine_doc() -> dict:
    return copy.deepcopy(yaml.safe_load((ROUTINES_DIR / "scenario_a.yaml").read_text()))


def bank_doc() -> dict:
    return yaml.safe_load((CAPTIONS_DIR / "default.yaml").read_text())


def nan_at(doc: dict, *path: str | int) -> str:
    """``doc`` as YAML with the value at ``path`` replaced by .nan (PyYAML writes it so)."""
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = float("nan")
    return yaml.safe_dump(doc, sort_keys=False)


def with_line(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


# --- the table ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One bad input: ``build(tmp, day)`` writes the files and returns the argv; the error
    line must contain every string of ``expect`` ({tmp} is replaced by the case's folder)."""

    id: str
    build: Callable[[Path, Path], list[str]]
    expect: tuple[str, ...]


def write(tmp: Path, name: str, content: str | bytes) -> str:
    path = tmp / name
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return str(path)


# Memory files: each runs through `pam memory validate`, `pam memory put`, and the
# `--memory` option of `pam predict` and `pam reflect`.
MEMORY_FILES: dict[str, tuple[Callable[[Path], str], tuple[str, ...]]] = {
    "deep-block-yaml": (
        lambda t: write(t, "m.yaml", deep_block_yaml()),
        ("m.yaml:", "nested deeper than 32 levels"),
    ),
    "deep-flow-yaml": (
        lambda t: write(t, "m.yaml", "rules: " + "[" * 20_000 + "]" * 20_000),
        ("m.yaml:1:", "nested deeper"),
    ),
    "deep-json": (lambda t: write(t, "m.json", deep_json()), ("m.json:", "nested deeper")),
    "undecodable-yaml": (
        lambda t: write(t, "m.yaml", b"rules:\n- trigger: caf\xe9\n"),
        ("m.yaml:2:", "not UTF-8"),
    ),
    "undecodable-json": (
        lambda t: write(t, "m.json", b"\xff\xfe{}"),
        ("m.json:1:", "not UTF-8"),
    ),
    "nan-json": (
        lambda t: write(
            t,
            "m.json",
            json.dumps(memory_with_meta(times_fired=1)).replace('"day": 1', '"day": NaN'),
        ),
        ("m.json:", "rules[0].meta.provenance[0].day: must be a finite number, got nan"),
    ),
    "inf-yaml": (
        lambda t: write(t, "m.yaml", yaml.safe_dump(memory_with_meta(times_fired=float("inf")))),
        ("m.yaml:", "rules[0].meta.times_fired: must be a finite number, got inf"),
    ),
    "overflowing-float-json": (
        lambda t: write(t, "m.json", '{"rules": [], "x": 1e400}'),
        ("m.json:", "x: must be a finite number"),
    ),
    "huge-integer-yaml": (
        lambda t: write(t, "m.yaml", "rules: []\nx: " + "9" * 400 + "\n"),
        ("m.yaml:", "x: must be a finite number, got an integer of 400 digits"),
    ),
    "integer-past-python-limit-json": (
        lambda t: write(t, "m.json", '{"rules": [], "x": ' + "9" * 5000 + "}"),
        ("m.json:", "more than 4300 digits"),
    ),
    "oversized": (
        lambda t: write(t, "m.json", b'{"rules": []}' + b" " * (8 * 2**20)),
        ("m.json:", "larger than the 8 MiB"),
    ),
    "a-directory": (
        lambda t: (t / "m.yaml").mkdir() or str(t / "m.yaml"),
        ("m.yaml:", "is a directory"),
    ),
    "missing": (lambda t: str(t / "absent.yaml"), ("absent.yaml:", "no such file")),
    "wrong-extension": (
        lambda t: write(t, "m.txt", "rules: []\n"),
        ("m.txt:", "use .json, .yaml or .yml"),
    ),
    "yaml-syntax": (
        lambda t: write(t, "m.yaml", "rules:\n  - trigger: [unclosed\n"),
        ("m.yaml:3:", "not valid YAML"),
    ),
    "json-syntax": (
        lambda t: write(t, "m.json", '{"rules": [,]}'),
        ("m.json:1:", "not valid JSON"),
    ),
    "billion-laughs": (
        lambda t: write(t, "m.yaml", billion_laughs()),
        ("m.yaml:", "more than 1000000 values"),
    ),
    "alias-cycle": (lambda t: write(t, "m.yaml", "rules: &r [*r]\n"), ("m.yaml:", "nested deeper")),
    "duplicate-key": (
        lambda t: write(t, "m.yaml", "rules: []\nrules: []\n"),
        ("m.yaml:2:", "duplicate key 'rules'"),
    ),
    "nul-character": (
        lambda t: write(t, "m.yaml", "rules: []\n\x00\n"),
        ("m.yaml:2:", "not valid YAML"),
    ),
    "python-tag": (
        lambda t: write(t, "m.yaml", "rules: !!python/object/apply:os.system [true]\n"),
        ("m.yaml:1:", "not valid YAML"),
    ),
    "two-documents": (
        lambda t: write(t, "m.yaml", "rules: []\n---\nrules: []\n"),
        ("m.yaml:", "not valid YAML"),
    ),
}


def _memory_cases() -> list[Case]:
    cases = []
    for name, (make, expect) in MEMORY_FILES.items():
        cases += [
            Case(
                f"memory-validate:{name}", lambda t, d, m=make: ["memory", "validate", m(t)], expect
            ),
            Case(
                f"memory-put:{name}",
                lambda t, d, m=make: ["memory", *NOWHERE, "put", "u", "m", m(t)],
                expect,
            ),
        ]
    for name in ("deep-json", "nan-json", "undecodable-yaml", "billion-laughs"):
        make, expect = MEMORY_FILES[name]
        cases += [
            Case(
                f"predict-memory:{name}",
                lambda t, d, m=make: [
                    "predict",
                    "--day",
                    str(d),
                    "--memory",
                    m(t),
                    "--out",
                    str(t / "out" / "t.jsonl"),
                ],  # fmt: skip
                expect,
            ),
            Case(
                f"reflect-memory:{name}",
                lambda t, d, m=make: [
                    "reflect",
                    "--day",
                    str(d),
                    "--memory",
                    m(t),
                    "--kind",
                    "fsm",
                    "--out",
                    str(t / "out" / "m.yaml"),
                ],  # fmt: skip
                expect,
            ),
        ]
    return cases


# Routine files: each runs through `pam sim check`, `pam sim generate` and `pam eval`.
def _first_duration(value: str) -> Callable[[Path], str]:
    def make(t: Path) -> str:
        text = (ROUTINES_DIR / "scenario_a.yaml").read_text()
        return write(t, "routine.yaml", with_line(text, "duration: 3}", f"duration: {value}}}"))

    return make


ROUTINE_FILES: dict[str, tuple[Callable[[Path], str], tuple[str, ...]]] = {
    "step-jitter-nan": (
        lambda t: write(
            t, "routine.yaml", nan_at(routine_doc(), "phases", 0, "steps", 0, "jitter")
        ),
        ("routine.yaml:", "phases[0].steps[0].jitter: must be a finite number, got nan"),
    ),
    "duration-inf": (
        _first_duration(".inf"),
        ("routine.yaml:", "phases[0].steps[2].duration: must be a finite number, got inf"),
    ),
    "duration-1e12-is-a-number": (
        _first_duration("1e12"),
        (
            "routine.yaml:",
            "phases[0].steps[2].duration: expected a number <= 3600, got 1000000000000.0",
        ),
    ),
    "duration-huge-integer": (
        _first_duration("9" * 400),
        ("routine.yaml:", "phases[0].steps[2].duration: must be a finite number"),
    ),
    "binary-garbage": (
        lambda t: write(t, "routine.yaml", bytes(range(256)) * 8),
        ("routine.yaml:", "not UTF-8"),
    ),
    "tick-hz-nan": (
        lambda t: write(t, "routine.yaml", nan_at(routine_doc(), "tick_hz")),
        ("routine.yaml:", "tick_hz: must be a finite number"),
    ),
    "top-jitter-inf": (
        lambda t: write(t, "routine.yaml", nan_at(routine_doc(), "jitter").replace(".nan", ".inf")),
        ("routine.yaml:", "jitter: must be a finite number, got inf"),
    ),
    "color-nan": (
        lambda t: write(t, "routine.yaml", nan_at(routine_doc(), "objects", 1, "color", 2)),
        ("routine.yaml:", "objects[1].color[2]: must be a finite number"),
    ),
    "variant-timing-nan": (
        lambda t: write(
            t, "routine.yaml", nan_at(routine_doc(), "variants", "day4", "timing_scale")
        ),
        ("routine.yaml:", "variants.day4.timing_scale: must be a finite number"),
    ),
    "robot-reach-too-long": (
        lambda t: write(
            t, "routine.yaml", yaml.safe_dump({**routine_doc(), "robot": {"reach_s": 1e9}})
        ),
        ("routine.yaml:", "robot.reach_s: expected a number <= 60"),
    ),
    "deep-nesting": (
        lambda t: write(t, "routine.yaml", "format: pam.routine/v1\nname: " + "[" * 5000),
        ("routine.yaml:", "nested deeper"),
    ),
    "duplicate-key": (
        lambda t: write(
            t, "routine.yaml", "jitter: 0.1\n" + (ROUTINES_DIR / "scenario_a.yaml").read_text()
        ),
        ("routine.yaml:", "duplicate key 'jitter'"),
    ),
    "empty-file": (lambda t: write(t, "routine.yaml", ""), ("routine.yaml:", "expected an object")),
    "yaml-syntax": (
        lambda t: write(t, "routine.yaml", "name: [a\nformat: b\n"),
        ("routine.yaml:", "not valid YAML"),
    ),
    "a-directory": (
        lambda t: (t / "routine.yaml").mkdir() or str(t / "routine.yaml"),
        ("routine.yaml:", "is a directory"),
    ),
    "unknown-name": (lambda t: "scenario_z", ("scenario_c", "did you mean 'scenario_")),
}


def _routine_cases() -> list[Case]:
    cases = []
    for name, (make, expect) in ROUTINE_FILES.items():
        cases += [
            Case(f"sim-check:{name}", lambda t, d, m=make: ["sim", "check", m(t)], expect),
            Case(
                f"sim-generate:{name}",
                lambda t, d, m=make: [
                    "sim",
                    "generate",
                    "--routine",
                    m(t),
                    "--days",
                    "1",
                    "--out",
                    str(t / "out"),
                ],  # fmt: skip
                expect,
            ),
        ]
    for name in ("step-jitter-nan", "duration-inf", "binary-garbage"):
        make, expect = ROUTINE_FILES[name]
        cases.append(
            Case(
                f"eval-routine:{name}",
                lambda t, d, m=make: ["eval", "--routine", m(t), "--out", str(t / "out")],
                expect,
            )
        )
    return cases


def _bank(t: Path, **change: object) -> str:
    return write(t, "bank.yaml", yaml.safe_dump({**bank_doc(), **change}, sort_keys=False))


BANK_FILES: dict[str, tuple[Callable[[Path], str], tuple[str, ...]]] = {
    "alias-rate-nan": (
        lambda t: _bank(t, alias_rate=float("nan")),
        ("bank.yaml:", "alias_rate: must be a finite number, got nan"),
    ),
    "undecodable": (
        lambda t: write(t, "bank.yaml", b"format: pam.captions/v1\nname: \xc3\x28\n"),
        ("bank.yaml:", "line 2: not UTF-8"),
    ),
    "format-spec-template": (
        lambda t: _bank(t, kinds={**bank_doc()["kinds"], "enter": ["Person enters{o:>999999999}"]}),
        ("bank.yaml:", "kinds.enter[0]: not a valid template"),
    ),
    "deep-nesting": (
        lambda t: write(t, "bank.yaml", "format: pam.captions/v1\nkinds: " + "{a: " * 100),
        ("bank.yaml:", "nested deeper"),
    ),
}


def _bank_cases() -> list[Case]:
    cases = []
    for name, (make, expect) in BANK_FILES.items():
        cases += [
            Case(f"sim-check-bank:{name}", lambda t, d, m=make: ["sim", "check", m(t)], expect),
            Case(
                f"sim-generate-captions:{name}",
                lambda t, d, m=make: [
                    "sim",
                    "generate",
                    "--routine",
                    "scenario_a",
                    "--captions",
                    m(t),
                    "--days",
                    "1",
                    "--out",
                    str(t / "out"),
                ],  # fmt: skip
                expect,
            ),
        ]
    make, expect = BANK_FILES["alias-rate-nan"]
    cases.append(
        Case(
            "eval-captions:alias-rate-nan",
            lambda t, d: [
                "eval",
                "--routine",
                "scenario_a",
                "--captions",
                make(t),
                "--out",
                str(t / "out"),
            ],
            expect,
        )
    )
    cases.append(
        Case(
            "sim-generate-captions:missing",
            lambda t, d: [
                "sim",
                "generate",
                "--routine",
                "scenario_a",
                "--captions",
                str(t / "none.yaml"),
                "--days",
                "1",
                "--out",
                str(t / "out"),
            ],  # fmt: skip
            ("none.yaml:", "no such file"),
        )
    )
    return cases


# Day folders: a copy of a small valid day, damaged; read by predict, reflect, eval, sim view.
def damage(path: str, how: Callable[[bytes], bytes]) -> Callable[[Path], None]:
    def apply(day: Path) -> None:
        f = day / path
        f.write_bytes(how(f.read_bytes()))

    return apply


def replace_in(path: str, old: str, new: str) -> Callable[[Path], None]:
    def apply(day: Path) -> None:
        f = day / path
        f.write_text(with_line(f.read_text(), old, new))

    return apply


def edit_first_record(path: Path, t_s: float | str) -> None:
    """Set the first record's time.t_s: a float (json writes inf as Infinity) or a literal."""
    first, *rest = path.read_text().splitlines()
    record = json.loads(first)
    record["time"]["t_s"] = t_s if isinstance(t_s, float) else 0.5
    text = json.dumps(record)
    if isinstance(t_s, str):
        text = with_line(text, '"t_s": 0.5', f'"t_s": {t_s}')
    path.write_text("\n".join([text, *rest]) + "\n")


DAY_DAMAGE: dict[str, tuple[Callable[[Path], None], tuple[str, ...]]] = {
    "meta-fps-nan": (
        lambda d: (d / "meta.json").write_text(
            json.dumps({**json.loads((d / "meta.json").read_text()), "fps": 1}).replace(
                '"fps": 1', '"fps": NaN'
            )
        ),
        ("meta.json:", "fps: must be a finite number, got nan"),
    ),
    "meta-undecodable": (damage("meta.json", lambda b: b"\x80" + b), ("meta.json:1:", "not UTF-8")),
    "meta-deep": (
        lambda d: (d / "meta.json").write_text("[" * 100_000 + "]" * 100_000),
        ("meta.json:", "nested deeper"),
    ),
    "meta-a-directory": (
        lambda d: ((d / "meta.json").unlink(), (d / "meta.json").mkdir()),
        ("meta.json:", "is a directory"),
    ),
    "events-infinity": (
        lambda d: edit_first_record(d / "events.jsonl", t_s=float("inf")),  # written Infinity
        ("events.jsonl:1:", "time.t_s: must be a finite number, got inf"),
    ),
    "events-endless-line": (
        damage("events.jsonl", lambda b: b"[" + b"0," * 2**20),
        ("events.jsonl:1:", "a line longer than 1 MiB"),
    ),
    "scene-overflowing-float": (
        lambda d: edit_first_record(d / "scene.jsonl", t_s="1e999"),
        ("scene.jsonl:1:", "time.t_s: must be a finite number, got inf"),
    ),
    "day-missing": (lambda d: shutil.rmtree(d), ("day_01: no such folder",)),
}
# Only the evaluation reads the truth.
TRUTH_DAMAGE: dict[str, tuple[Callable[[Path], None], tuple[str, ...]]] = {
    "labels-t-nan": (
        replace_in("truth/labels.csv", "0,0.000,", "0,nan,"),
        ("labels.csv:2:", "t_s: must be a finite number, got nan"),
    ),
    "labels-huge-field": (
        damage("truth/labels.csv", lambda b: b.replace(b"\n", b'\n"' + b"x" * 200_000 + b'"', 1)),
        ("labels.csv:", "not valid CSV (field larger than field limit"),
    ),
    "annotation-nan": (
        lambda d: (d / "truth/annotation.json").write_text(
            json.dumps({**json.loads((d / "truth/annotation.json").read_text()), "x": math.nan})
        ),
        ("annotation.json:", "x: must be a finite number, got nan"),
    ),
}


def _day_cases() -> list[Case]:
    cases = []

    def day_copy(t: Path, d: Path, how: Callable[[Path], None]) -> Path:
        day = t / "days" / "day_01"
        shutil.copytree(d, day)
        how(day)
        return day

    for name, (how, expect) in DAY_DAMAGE.items():
        cases += [
            Case(
                f"predict-day:{name}",
                lambda t, d, h=how: [
                    "predict",
                    "--day",
                    str(day_copy(t, d, h)),
                    "--out",
                    str(t / "out" / "t.jsonl"),
                ],  # fmt: skip
                expect,
            ),
            Case(
                f"reflect-day:{name}",
                lambda t, d, h=how: [
                    "reflect",
                    "--day",
                    str(day_copy(t, d, h)),
                    "--kind",
                    "list",
                    "--out",
                    str(t / "out" / "m.json"),
                ],  # fmt: skip
                expect,
            ),
            Case(
                f"eval-days-dir:{name}",
                lambda t, d, h=how: [
                    "eval",
                    "--days-dir",
                    str(day_copy(t, d, h).parent),
                    "--out",
                    str(t / "out"),
                ],  # fmt: skip
                expect if name != "day-missing" else ("--days-dir", "no day_NN folders"),
            ),
        ]
    for name, (how, expect) in TRUTH_DAMAGE.items():
        cases.append(
            Case(
                f"eval-days-dir:{name}",
                lambda t, d, h=how: [
                    "eval",
                    "--days-dir",
                    str(day_copy(t, d, h).parent),
                    "--out",
                    str(t / "out"),
                ],  # fmt: skip
                expect,
            )
        )
    how, expect = DAY_DAMAGE["meta-fps-nan"]
    cases.append(
        Case(
            "sim-view:meta-fps-nan",
            lambda t, d: [
                "sim",
                "view",
                str(day_copy(t, d, how)),
                "--out",
                str(t / "out" / "s.png"),
            ],
            expect,
        )
    )
    return cases


# Arguments that name folders and settings: checked before anything is written.
def _argument_cases() -> list[Case]:
    return [
        Case(
            "eval-days-dir:nonexistent",
            lambda t, d: ["eval", "--days-dir", str(t / "nonexistent"), "--out", str(t / "out")],
            ("--days-dir", "nonexistent: no such folder"),
        ),
        Case(
            "eval-days-dir:a-file",
            lambda t, d: ["eval", "--days-dir", write(t, "days.txt", "x"), "--out", str(t / "out")],
            ("--days-dir", "days.txt: not a folder"),
        ),
        Case(
            "eval-days-dir:empty",
            lambda t, d: (
                (t / "days").mkdir()
                or ["eval", "--days-dir", str(t / "days"), "--out", str(t / "out")]
            ),
            ("--days-dir", "no day_NN folders"),
        ),
        Case(
            "eval:render-too-small",
            lambda t, d: [
                "eval",
                "--routine",
                "scenario_a",
                "--render",
                "0x0",
                "--out",
                str(t / "out"),
            ],
            ("--render: width and height must be in 16..4096, got 0x0",),
        ),
        Case(
            "eval:resumed-in-another-day-order",
            lambda t, d: (
                write(t, "out/day_order.txt", "rotated\n")
                and ["eval", "--routine", "scenario_a", "--out", str(t / "out")]
            ),
            ("--day-order:", "'rotated' order", "resume it with --day-order rotated"),
        ),
        Case(
            "eval:vlm-url",
            lambda t, d: [
                "eval",
                "--days-dir",
                str(d.parent),
                "--vlm-url",
                "ftp://gpu:8000",
                "--out",
                str(t / "out"),
            ],  # fmt: skip
            ("--vlm-url/--vlm-model: base_url must start with http://",),
        ),
        Case(
            "eval:out-is-a-file",
            lambda t, d: [
                "eval",
                "--days-dir",
                str(d.parent),
                "--out",
                write(t, "out", "a file"),
            ],  # fmt: skip
            ("--out", "not a folder"),
        ),
        Case(
            "sim-generate:out-is-a-file",
            lambda t, d: [
                "sim",
                "generate",
                "--routine",
                "scenario_a",
                "--days",
                "1",
                "--out",
                write(t, "out", ""),
            ],  # fmt: skip
            ("--out", "not a folder"),
        ),
        Case(
            "predict:out-is-a-folder",
            lambda t, d: (
                (t / "out").mkdir() or ["predict", "--day", str(d), "--out", str(t / "out")]
            ),
            ("--out", "is a folder, not a file"),
        ),
        Case(
            "predict:vlm-url",
            lambda t, d: [
                "predict",
                "--day",
                str(d),
                "--backend",
                "vlm",
                "--vlm-url",
                "gpu:8000",
                "--out",
                str(t / "out" / "t.jsonl"),
            ],  # fmt: skip
            ("--vlm-url", "base_url must start with http://"),
        ),
        Case(
            "eval:earlier-records-garbled",
            lambda t, d: (
                write(t, "out/records.jsonl", '{"experiment": "main"}\n')
                and ["eval", "--days-dir", str(d.parent), "--out", str(t / "out")]
            ),  # fmt: skip
            ("--out", "records.jsonl:1: not a record of pam eval"),
        ),
        Case(
            "serve-robot-sim:zenoh-config",
            lambda t, d: [
                "serve",
                "robot_sim",
                "--zenoh-config",
                write(t, "z.json5", "{mode: "),
                "--days",
                "1",
            ],  # fmt: skip
            ("z.json5:", "not a valid Zenoh config"),
        ),
        Case(
            "serve-camera:catalog",
            lambda t, d: [
                "serve",
                "camera",
                "--catalog",
                write(t, "cat.yaml", "tasks: [{id: T1, action: .nan}]"),
                "--record-dir",
                str(t / "out"),
                "--source",
                f"day:{d}",
            ],  # fmt: skip
            ("cat.yaml:", "tasks[0].action: must be a finite number, got nan"),
        ),
        Case(
            "serve-predictor:vlm-url",
            lambda t, d: [
                "serve",
                "predictor",
                "--backend",
                "vlm",
                "--vlm-url",
                "x",
                "--routine",
                "scenario_a",
            ],  # fmt: skip
            ("serve predictor", "base_url must start with http://"),
        ),
        Case(
            "serve-reflector:vlm-url",
            lambda t, d: [
                "serve",
                "reflector",
                "--backend",
                "vlm",
                "--vlm-url",
                "x",
                "--memory-addr",
                "127.0.0.1:1",
                "--memory-user",
                "u",
            ],  # fmt: skip
            ("serve reflector", "base_url must start with http://"),
        ),
        Case(
            "serve-reflector:serve-empty-user",
            lambda t, d: [
                "serve",
                "reflector",
                "--memory-addr",
                "127.0.0.1:1",
                "--serve",
                "desk1::scenario_a",
            ],  # fmt: skip
            ("serve reflector", "--serve wants ROBOT[:USER[:ROUTINE]], got 'desk1::scenario_a'"),
        ),
        Case(
            "serve-reflector:serve-twice",
            lambda t, d: [
                "serve",
                "reflector",
                "--memory-addr",
                "127.0.0.1:1",
                "--serve",
                "desk1:a",
                "--serve",
                "desk1:b",
            ],  # fmt: skip
            ("serve reflector", "--serve names robot 'desk1' twice"),
        ),
        Case(
            "serve-reflector:serve-unknown-routine",
            lambda t, d: [
                "serve",
                "reflector",
                "--memory-addr",
                "127.0.0.1:1",
                "--serve",
                "desk1:a:no_such",
            ],  # fmt: skip
            ("serve reflector", "no_such"),
        ),
        Case(
            "reflect:out-under-a-file",
            lambda t, d: [
                "reflect",
                "--day",
                str(d),
                "--kind",
                "fsm",
                "--out",
                write(t, "f", "") + "/m.yaml",
            ],  # fmt: skip
            ("--out", "f is not a folder"),
        ),
        Case(
            "reflect:out-is-a-folder",
            lambda t, d: (
                (t / "out.yaml").mkdir()
                or ["reflect", "--day", str(d), "--kind", "fsm", "--out", str(t / "out.yaml")]
            ),
            ("--out", "is a folder, not a file"),
        ),
    ]


CASES = _memory_cases() + _routine_cases() + _bank_cases() + _day_cases() + _argument_cases()


@pytest.fixture(scope="module")
def day(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small valid day folder (the tests' tiny routine, no frames), with its truth."""
    out = tmp_path_factory.mktemp("good")
    generate_day(parse_routine(copy.deepcopy(TINY_ROUTINE), source="tiny.yaml"), 1, 0, out)
    return out / "day_01"


def _files(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_a_bad_input_is_one_line_exit_2_and_writes_nothing(
    case: Case, day: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = case.build(tmp_path, day)
    before = _files(tmp_path)
    status = main(argv)
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert status == 2, err
    assert len(lines) == 1 and lines[0].startswith("pam: error: "), err
    for expected in case.expect:
        assert expected in lines[0], lines[0]
    assert "Traceback" not in err and out == ""
    written = _files(tmp_path) - before
    assert not written, f"wrote {sorted(written)}"


def test_the_table_covers_every_command_that_reads_files() -> None:
    commands = {c.id.split(":")[0] for c in CASES}
    assert commands >= {
        "memory-validate", "memory-put", "predict-memory", "reflect-memory", "sim-check",
        "sim-generate", "eval-routine", "sim-check-bank", "sim-generate-captions",
        "eval-captions", "predict-day", "reflect-day", "eval-days-dir", "sim-view",
    }  # fmt: skip
    assert len({c.id.split(":")[1] for c in CASES}) >= 40  # distinct bad inputs


def test_json_mode_reports_the_error_as_json(tmp_path: Path, capsys) -> None:
    bad = write(tmp_path, "m.json", deep_json())
    for argv in (
        ["memory", "validate", bad, "--json"],
        ["memory", *NOWHERE, "--json", "put", "u", "m", bad],
    ):
        assert main(argv) == 2
        out, err = capsys.readouterr()
        assert out == "" and len(err.splitlines()) == 1
        assert json.loads(err) == {"error": f"{bad}: nested deeper than 32 levels", "exit": 2}


def test_yaml_numbers_in_exponent_form_are_numbers(tmp_path: Path, capsys) -> None:
    text = (ROUTINES_DIR / "scenario_a.yaml").read_text()
    path = write(tmp_path, "r.yaml", with_line(text, "duration: 3}", "duration: 3E0}"))
    assert main(["sim", "check", path]) == 0
    assert capsys.readouterr().out.startswith(f"{path}: ok")


@pytest.mark.parametrize(
    "argv_of",
    [
        lambda t: ["sim", "check", write(t, "garbage.yaml", bytes(range(256)) * 64)],
        lambda t: ["memory", "validate", write(t, "deep.yaml", deep_block_yaml(3000))],
        lambda t: ["sim", "check", ROUTINE_FILES["step-jitter-nan"][0](t)],
    ],
    ids=["sim-check-garbage", "memory-validate-deep", "sim-check-jitter-nan"],
)
def test_in_a_fresh_interpreter(argv_of, tmp_path: Path) -> None:
    r = subprocess.run(
        [sys.executable, "-m", "pam.cli.main", *argv_of(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    assert r.returncode == 2 and r.stdout == "", r.stdout + r.stderr
    assert len(r.stderr.splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr


def test_a_reader_that_leaves_early_gets_no_traceback(tmp_path):
    """`pam sim generate ... | head -1`: the pipe closes; pam stops quietly."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "pam.cli.main", "sim", "generate", "--routine", "scenario_b",
           "--days", "3", "--no-render", "--out", str(tmp_path / "days")]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()  # the reader is gone before pam has written everything
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipeError" not in err
    assert proc.returncode in (0, 141)

"""The validator's compiled yes/no test agrees with its detailed checker, on valid documents
and on thousands of broken ones (a value it accepts is one the checker finds nothing in)."""

from __future__ import annotations

import json
import random

import yaml

from pam.day import format as fmt
from pam.schema import SchemaValidator
from pam.sim.generate import generate_day
from pam.sim.routine import ROUTINES_DIR, SCHEMA_PATH, load_routine


def _mutate(x, rnd: random.Random):
    if isinstance(x, dict) and x:
        k = rnd.choice(list(x))
        y = dict(x)
        r = rnd.random()
        if r < 0.3:
            del y[k]
        elif r < 0.6:
            y[k] = _mutate(y[k], rnd)
        else:
            y[k + "_x"] = 1
        return y
    if isinstance(x, list) and x:
        y = list(x)
        i = rnd.randrange(len(y))
        y[i] = _mutate(y[i], rnd)
        return y
    return rnd.choice([None, "", -1, 1.5, True, "x", [], {}, 10**9, -0.5])


def _agree(v: SchemaValidator, docs, rnd: random.Random, rounds: int) -> tuple[int, int]:
    checked = refused = 0
    for doc in docs:
        for _ in range(rounds):
            cand = doc
            for _ in range(rnd.randrange(4)):
                cand = _mutate(cand, rnd)
            found = []
            v._check(cand, v.schema, "", found)
            assert v._valid(cand) == (not found), (cand, found)
            assert (v.issues(cand) == []) == (not found)
            checked, refused = checked + 1, refused + bool(found)
    return checked, refused


def test_fast_path_agrees_on_routines() -> None:
    v = SchemaValidator(json.loads(SCHEMA_PATH.read_text()))
    docs = [yaml.safe_load(p.read_text()) for p in sorted(ROUTINES_DIR.glob("scenario_*.yaml"))]
    checked, refused = _agree(v, docs, random.Random(0), 700)
    assert refused > checked // 4  # the broken ones were really broken


def test_fast_path_agrees_on_day_files(tmp_path) -> None:
    generate_day(load_routine("scenario_b"), 1, 0, tmp_path)
    day = tmp_path / "day_01"
    rnd = random.Random(1)
    for name, schema in (
        (fmt.EVENTS, fmt.EVENT_SCHEMA),
        (fmt.SCENE, fmt.SCENE_SCHEMA),
        (fmt.ACTIONS, fmt.ACTION_SCHEMA),
    ):
        records = [json.loads(x) for x in (day / name).read_text().splitlines() if x.strip()]
        _agree(SchemaValidator(schema), records[::5], rnd, 8)

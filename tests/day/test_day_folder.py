"""Day folders (pam.day/v2): byte-identical for a seed, the perceived part and the truth kept
apart, loadable without the truth, and precise errors when a file is broken."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from pam.day import DayFormatError, load_day
from pam.sim.generate import generate
from pam.sim.perception import REALISTIC_NOISE, Perception

PERCEIVED = ("meta.json", "events.jsonl", "scene.jsonl", "robot.jsonl")
TRUTH = ("annotation.json", "labels.csv", "actions.jsonl", "state.jsonl", "events.jsonl")


def _bytes(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def two_days(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("days")
    generate("scenario_a", 2, 7, out, perception=Perception(REALISTIC_NOISE))
    return out


def test_same_seed_same_bytes_and_different_seed_different_days(
    two_days: Path, tmp_path: Path
) -> None:
    noisy = Perception(REALISTIC_NOISE)
    generate("scenario_a", 2, 7, tmp_path / "again", perception=noisy)
    generate("scenario_a", 2, 8, tmp_path / "other", perception=noisy)
    for day in ("day_01", "day_02"):
        assert _bytes(two_days / day) == _bytes(tmp_path / "again" / day)
        assert (
            _bytes(two_days / day)["truth/actions.jsonl"]
            != _bytes(tmp_path / "other" / day)["truth/actions.jsonl"]
        )
    assert sorted(p.name for p in two_days.iterdir()) == ["day_01", "day_02"]


def test_the_perceived_part_and_the_truth_are_apart(two_days: Path) -> None:
    folder = two_days / "day_01"
    top = {p.name for p in folder.iterdir() if p.is_file()}
    assert top == set(PERCEIVED)
    assert {p.name for p in (folder / "truth").iterdir()} == set(TRUTH)
    meta = json.loads((folder / "meta.json").read_text())
    # meta.json says how the day was perceived, and nothing of what happened.
    assert meta["perception"]["noise"] == REALISTIC_NOISE.to_json()
    assert meta["perception"]["captions"] == "default" and meta["perception"]["structured"]
    for key in ("variant", "seed", "occurrences", "label_counts", "labels"):
        assert key not in meta


def test_load_day_round_trip(two_days: Path) -> None:
    day = load_day(two_days / "day_01")
    truth = day.truth
    assert day.n_frames == len(truth.labels) == day.meta["frames"] and not day.rendered
    assert truth.annotation["variant"] == "day1" and truth.annotation["seed"] == 7
    assert [t.id for t in day.catalog] == ["T1", "T2", "T3", "T4", "T5", "T6"]
    assert {o.task_id for o in truth.occurrences} == {"T1", "T2", "T3", "T4", "T5", "T6"}
    counts = truth.annotation["label_counts"]
    assert sum(counts.values()) == day.n_frames
    assert counts == {k: sum(1 for fl in truth.labels if fl.label == k) for k in counts}
    states = list(truth.states())
    assert len(states) >= day.n_frames and states[-1]["person"]["posture"] == "absent"
    assert len(day.states) == len(states) and day.states[-1].posture == "absent"
    assert truth.actions[0].kind == "enter" and day.events[0].kind == "enter"
    # The perceived events are the true ones with noise: some missed, some late, some made up.
    true_events = truth.events()
    assert {e.caption for e in day.events} != {e.caption for e in true_events}


def test_a_recorded_day_without_truth_is_a_day(two_days: Path, tmp_path: Path) -> None:
    folder = tmp_path / "recorded"
    shutil.copytree(two_days / "day_01", folder)
    shutil.rmtree(folder / "truth")
    day = load_day(folder)
    assert not day.has_truth and len(day.events) and len(day.states)
    seen = day.observation(feedback="thanks")
    assert seen.events == day.events and seen.feedback == "thanks" and seen.day == 1
    with pytest.raises(DayFormatError, match=r"truth: missing: this day has no ground truth"):
        _ = day.truth


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def test_broken_day_folders_name_file_line_and_field(two_days: Path, tmp_path: Path) -> None:
    day = _copy(two_days / "day_01", tmp_path / "d")
    meta = json.loads((day / "meta.json").read_text())
    meta["fps"] = "fast"
    (day / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(DayFormatError, match=r"meta\.json: fps: expected a number, got 'fast'"):
        load_day(day)
    meta["fps"] = 1.0
    meta["format"] = "pam.day/v1"
    (day / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(DayFormatError, match=r"meta\.json: format: format 'pam.day/v1' is not"):
        load_day(day)
    shutil.copyfile(two_days / "day_01" / "meta.json", day / "meta.json")

    lines = (day / "truth" / "labels.csv").read_text().splitlines()
    lines[5] = lines[5].rsplit(",", 1)[0] + ",T9"
    (day / "truth" / "labels.csv").write_text("\n".join(lines) + "\n")
    d = load_day(day)  # the perceived part is fine; the truth is read when asked for
    with pytest.raises(DayFormatError, match=r"labels\.csv:6: label: unknown label 'T9'"):
        _ = d.truth
    shutil.copyfile(two_days / "day_01" / "truth" / "labels.csv", day / "truth" / "labels.csv")

    events = (day / "events.jsonl").read_text().splitlines()
    bad = json.loads(events[2])
    bad["actor"] = "cat"
    events[2] = json.dumps(bad)
    (day / "events.jsonl").write_text("\n".join(events) + "\n")
    with pytest.raises(
        DayFormatError, match=r"events\.jsonl:3: actor: expected one of 'person', 'robot'"
    ):
        load_day(day)

    (day / "events.jsonl").unlink()
    with pytest.raises(DayFormatError, match=r"events\.jsonl: missing"):
        load_day(day)
    shutil.copyfile(two_days / "day_01" / "events.jsonl", day / "events.jsonl")

    scene = (day / "scene.jsonl").read_bytes()
    (day / "scene.jsonl").write_bytes(scene[: len(scene) // 2])  # truncated mid-line
    n = scene[: len(scene) // 2].count(b"\n") + 1
    with pytest.raises(DayFormatError, match=rf"scene\.jsonl:{n}: not valid JSON"):
        load_day(day)
    (day / "scene.jsonl").write_bytes(b"\xff\xfe garbage \x00\n")
    with pytest.raises(DayFormatError, match=r"scene\.jsonl:1: not UTF-8 text"):
        load_day(day)
    (day / "scene.jsonl").write_bytes(scene)

    (day / "robot.jsonl").write_text(
        json.dumps({"time": {"day": 1, "t_s": 3.0}, "task_index": 9, "outcome": "accepted"}) + "\n"
    )
    with pytest.raises(DayFormatError, match=r"robot\.jsonl:1: task_index: no task 9"):
        load_day(day)

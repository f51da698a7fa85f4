"""Day folders: byte-identical for a seed, loadable, and precise errors when broken; the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pam.cli.main import main
from pam.sim.dataset import DayFormatError, load_day
from pam.sim.generate import generate

FILES = ("meta.json", "labels.csv", "events.jsonl", "actions.jsonl", "state.jsonl")


def _bytes(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def two_days(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("days")
    generate("scenario_a", 2, 7, out)
    return out


def test_same_seed_same_bytes_and_different_seed_different_days(
    two_days: Path, tmp_path: Path
) -> None:
    generate("scenario_a", 2, 7, tmp_path / "again")
    generate("scenario_a", 2, 8, tmp_path / "other")
    for day in ("day_01", "day_02"):
        assert _bytes(two_days / day) == _bytes(tmp_path / "again" / day)
        assert (
            _bytes(two_days / day)["actions.jsonl"]
            != _bytes(tmp_path / "other" / day)["actions.jsonl"]
        )
    assert sorted(p.name for p in two_days.iterdir()) == ["day_01", "day_02"]


def test_load_day_round_trip(two_days: Path) -> None:
    day = load_day(two_days / "day_01")
    assert day.n_frames == len(day.labels) == day.meta["frames"] and not day.rendered
    assert day.meta["variant"] == "day1" and day.meta["seed"] == 7
    assert [t.id for t in day.catalog] == ["T1", "T2", "T3", "T4", "T5", "T6"]
    assert {o.task_id for o in day.occurrences} == {"T1", "T2", "T3", "T4", "T5", "T6"}
    counts = day.meta["label_counts"]
    assert sum(counts.values()) == day.n_frames
    assert counts == {k: sum(1 for fl in day.labels if fl.label == k) for k in counts}
    states = list(day.states())
    assert len(states) >= day.n_frames and states[-1]["person"]["posture"] == "absent"
    assert day.actions[0].kind == "enter" and day.events[0].kind == "enter"


def _copy(src: Path, dst: Path) -> Path:
    dst.mkdir()
    for name in FILES:
        (dst / name).write_bytes((src / name).read_bytes())
    return dst


def test_broken_day_folders_name_file_line_and_field(two_days: Path, tmp_path: Path) -> None:
    day = _copy(two_days / "day_01", tmp_path / "d")
    meta = json.loads((day / "meta.json").read_text())
    meta["fps"] = "fast"
    (day / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(DayFormatError, match=r"meta\.json: fps: expected a number, got 'fast'"):
        load_day(day)
    meta["fps"] = 1.0
    (day / "meta.json").write_text(json.dumps(meta))

    lines = (day / "labels.csv").read_text().splitlines()
    lines[5] = lines[5].rsplit(",", 1)[0] + ",T9"
    (day / "labels.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(DayFormatError, match=r"labels\.csv:6: label: unknown label 'T9'"):
        load_day(day)
    (day / "labels.csv").write_bytes((two_days / "day_01" / "labels.csv").read_bytes())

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


def test_cli_generate_prints_table_2_and_view_writes_a_sheet(tmp_path: Path, capsys) -> None:
    out = tmp_path / "b"
    assert (
        main(
            [
                "sim",
                "generate",
                "--routine",
                "scenario_b",
                "--days",
                "2",
                "--seed",
                "1",
                "--out",
                str(out),
                "--no-render",
                "--quiet",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "NO_ACT" in text and "T6" in text and "Total" in text
    day = load_day(out / "day_02")
    row = next(line for line in text.splitlines() if line.strip().startswith("2 "))
    assert str(day.n_frames) in row.split()
    assert main(["sim", "view", str(out / "day_01"), "--out", str(tmp_path / "sheet.png")]) == 0
    assert (tmp_path / "sheet.png").stat().st_size > 0


def test_cli_reports_a_bad_routine_in_one_line(
    tmp_path: Path, capsys, raw_a, write_routine
) -> None:
    raw_a["objects"][1]["start"] = "fridge"
    path = write_routine(tmp_path, raw_a)
    assert (
        main(
            [
                "sim",
                "generate",
                "--routine",
                str(path),
                "--days",
                "1",
                "--out",
                str(tmp_path / "o"),
                "--no-render",
                "--quiet",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert str(path) in err and "objects[1].start: expected one of 'storage'" in err
    assert not (tmp_path / "o").exists()

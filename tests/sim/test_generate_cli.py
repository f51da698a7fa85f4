"""``pam sim generate`` and ``pam sim view`` from the command line."""

from __future__ import annotations

from pathlib import Path

from pam.cli.main import main
from pam.day import load_day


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

"""``pam dashboard`` refuses bad input with one line and exit 2, before it opens anything."""

from __future__ import annotations

from pathlib import Path

import pytest

from pam.cli.main import main


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--routine", "scenario_z"], "scenario_z"),
        (["--memory", "127.0.0.1:1"], "--memory and --user go together"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, capsys, extra, message) -> None:
    out = tmp_path / "d.rrd"
    assert main(["dashboard", "--save", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "Traceback" not in err and len(err.splitlines()) == 1, err
    assert not out.exists()

"""The thin CLI: commands run, bad input is one line and a non-zero exit."""

from __future__ import annotations

import pytest

from reorient.cli import main


def test_demo_runs_and_compares_simulation_with_closed_form(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "closed form (eq. 7)" in out
    assert (tmp_path / "planar_demo.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv", [["no-such-command"], ["demo", "--bogus-flag"]])
def test_bad_usage_prints_one_line_and_exits_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    assert err.count("\n") == 1
    assert "Traceback" not in err


def test_help_exits_zero(capsys):
    assert main(["--help"]) == 0
    assert "demo" in capsys.readouterr().out

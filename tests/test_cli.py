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


def test_studies_command_writes_tables_and_figures(tmp_path, capsys):
    assert main(["studies", "-s", "4", "--out", str(tmp_path)]) == 0
    assert "peak_torque" in capsys.readouterr().out
    assert (tmp_path / "machairas_study4.csv").exists()
    assert (tmp_path / "machairas_study4.png").exists()


def test_unknown_study_is_one_line(capsys):
    assert main(["studies", "-s", "9"]) == 2
    err = capsys.readouterr().err
    assert err == "error: study = 9 is invalid: must be one of (1, 2, 3, 4, 5)\n"

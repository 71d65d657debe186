"""The thin CLI: commands run, bad input is one line and a non-zero exit."""

from __future__ import annotations

import json

import pytest

from reorient.cli import main


def test_demo_runs_and_compares_simulation_with_closed_form(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "closed form (eq. 7)" in out
    assert "hybrid robot dropped from 1 m" in out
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


def test_design_command_prints_the_report(capsys):
    assert main(["design", "--angle-deg", "10", "--duration", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "min_tail_mass" in out and "gear_ratio" in out


@pytest.mark.parametrize(("argv", "match"), [
    (["design", "--beta", "2"], "error: beta = 2.0 is invalid: must be in [1e-06, 1.0]"),
    (["design", "--angle-deg", "200"], "error: no tail up to mass_max"),
    (["design", "--duration", "-1"], "error: duration = -1.0 is invalid"),
    # a converted option is named as given, with its value as written (not q_max in rad)
    (["design", "--q-max-deg", "1e300"], "error: --q-max-deg = 1e+300 is invalid"),
])
def test_design_bad_input_is_one_line(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(match)
    assert err.count("\n") == 1


def test_compare_command(capsys):
    assert main(["compare"]) == 0
    out = capsys.readouterr().out
    assert "tail" in out and "wheel_com" in out and "legs" in out


def test_biped_command(tmp_path, capsys):
    assert main(["biped", "--flight-time", "0.3", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "combined" in out
    assert (tmp_path / "biped_flight.png").exists()


def test_fall_command_levels_the_hybrid_robot(tmp_path, capsys):
    assert main(["fall", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    hybrid = next(line for line in out.splitlines()
                  if line.startswith("hybrid ") and "dropped" not in line)
    roll, pitch = (float(v) for v in hybrid.split()[1:3])
    assert abs(roll) < 0.5 and abs(pitch) < 0.5  # degrees at touchdown
    assert (tmp_path / "fall.png").exists() and (tmp_path / "fall.csv").exists()


def test_fall_bad_height_is_one_line(capsys):
    assert main(["fall", "--height", "-1"]) == 2
    assert capsys.readouterr().err == "error: height = -1.0 is invalid: must be > 0\n"


def test_no_arguments_prints_the_help_and_exits_zero(capsys):
    assert main([]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("Usage: reorient") and "Commands:" in captured.out
    assert captured.err == ""


def test_help_summaries_are_whole_sentences(capsys):
    """At an 80-column terminal no command summary is cut off with '...'."""
    import click

    from reorient.cli import cli

    width = max(len(name) for name in cli.commands)
    for name, command in cli.commands.items():
        summary = command.get_short_help_str(limit=80 - 6 - width)
        assert not summary.endswith("..."), name
        assert summary.endswith("."), name
    assert main(["--help"]) == 0
    listing = capsys.readouterr().out.split("Commands:")[1]
    assert "..." not in listing and "…" not in listing
    assert isinstance(cli, click.Group)


def _refused_before_work(argv, match, capsys, monkeypatch):
    """``argv`` exits 2 with one line starting ``match``, and no scenario ever ran."""
    import reorient.scenarios
    import reorient.scenarios.demo

    def never(*args, **kwargs):
        raise AssertionError("work started before the arguments were checked")

    monkeypatch.setattr(reorient.scenarios, "run", never)
    monkeypatch.setattr(reorient.scenarios.demo, "planar_demo", never)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(match) and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize(("argv", "match"), [
    (["biped", "--flight-time", "-1"], "error: flight_time = -1.0 is invalid: must be > 0"),
    (["biped", "--flight-time", "100"], "error: the run would take 500,000 integrator steps"),
    (["fall", "--height", "1e6"], "error: the run would take 1,354,803 integrator steps"),
    (["fall", "--height", "-1"], "error: height = -1.0 is invalid"),
])
def test_arguments_are_checked_before_work(argv, match, capsys, monkeypatch):
    _refused_before_work(argv, match, capsys, monkeypatch)


@pytest.mark.parametrize("command", [["demo"], ["studies", "-s", "1"], ["biped"], ["fall"]])
def test_an_output_folder_that_cannot_be_created_is_one_line_exit_2(command, tmp_path, capsys,
                                                                      monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    _refused_before_work([*command, "--out", str(blocker / "sub")],
                         f"error: --out = '{blocker / 'sub'}' is invalid: must be a folder that can be "
                         "created and written", capsys, monkeypatch)
    assert [p.name for p in tmp_path.iterdir()] == ["file"]


def test_every_study_number_is_checked_before_the_first_runs(tmp_path, capsys):
    assert main(["studies", "-s", "4", "-s", "9", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err == "error: study = 9 is invalid: must be one of (1, 2, 3, 4, 5)\n"
    assert list(tmp_path.iterdir()) == []


def test_sweep_output_folder_is_checked_before_work(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('scenario = "demo"\nmethod = "random"\nn = 2\n[parameters]\n'
                    'kp = { low = 1.0, high = 5.0 }\n')
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["sweep", str(spec), "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --out = '{blocker / 'sub'}' is invalid") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "s.toml"]


@pytest.mark.parametrize("argv", [["compare", "--json"], ["fall", "--height", "0.05", "--json"],
                                  ["studies", "-s", "2", "--json"], ["demo", "--json"]])
def test_json_on_commands_that_print_results(argv, capsys, tmp_path):
    assert main([*argv, *(["--out", str(tmp_path)] if argv[0] != "compare" else [])]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["command"] == argv[0]
    if argv[0] == "demo":
        assert abs(data["simulated_rotation"] - data["closed_form_rotation"]) < 1e-8
    elif argv[0] == "studies":
        assert list(data["studies"]) == ["machairas_study2"]
    elif argv[0] == "fall":
        assert len(data["touchdown_error"]) == 3 and set(data["table"]) == {"tail", "wheels", "hybrid"}
    else:
        assert len(data["appendages"]) >= 3

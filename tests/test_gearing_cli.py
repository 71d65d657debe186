"""``reorient gearing FILE``: the gear ratio for the file's motor, as JSON, a table and a figure."""

from __future__ import annotations

import json

import pytest

from reorient.cli import main
from reorient.design.gearing import gearing
from reorient.scenarios.files import load

LIZARD = """name = "lizard"
[robot]
builder = "planar"
[robot.body]
mass = 1.5
inertia = 0.004
[robot.tail]
mass = 0.12
inertia = 2e-5
length = 0.2
hinge_offset = 0.06
[motors.tail]
voltage = 7.4
resistance = 1.1
torque_constant = 0.008
gear_ratio = 100.0
max_current = 6.0
rotor_inertia = 1e-6
[task]
scenario = "planar"
rotation_deg = 60.0
duration = 0.3
"""


def test_gearing_json_is_the_library_study(tmp_path, capsys):
    path = tmp_path / "lizard.toml"
    path.write_text(LIZARD)
    assert main(["gearing", str(path), "--json", "--no-check", "--out", str(tmp_path / "g")]) == 0
    out = json.loads(capsys.readouterr().out)
    o = load(str(path)).options
    s = gearing(o.model, o.motor, o.rotation, o.duration, check=False)
    assert out["optimal_gear_ratio"] == pytest.approx(s.optimal_gear_ratio, rel=1e-12)
    assert out["minimum_time"] == pytest.approx(s.minimum_time, rel=1e-12)
    assert out["feasible_gear_ratios"] == pytest.approx(list(s.feasible_gear_ratios), rel=1e-12)
    assert out["optimal_gear_ratio"] < out["rotorless_optimal_gear_ratio"]  # the rotor's pull
    assert (tmp_path / "g" / "gearing.png").stat().st_size > 0
    assert len((tmp_path / "g" / "gearing.csv").read_text().splitlines()) == 201
    # the same file with the shorter duration the fastest ratio cannot meet has no band
    assert main(["gearing", str(path), "--json", "--no-check", "-s",
                 f"task.duration={0.5 * s.minimum_time}"]) == 0
    assert json.loads(capsys.readouterr().out)["feasible_gear_ratios"] is None


@pytest.mark.parametrize(("argv", "match"), [
    (["gearing", "hybrid-fall"], "must be a planar scenario with a motor"),
    (["gearing", "quadruped-tail", "--ratios", "10", "5", "20"], "--ratios"),
])
def test_gearing_bad_input_is_one_line(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err


def test_gearing_on_the_quadruped_file_prints_the_optimum(capsys):
    """The built-in quadruped's motor is given at the output (gear ratio 1): the sweep is over
    reductions in front of it, the planner checks the optimum."""
    assert main(["gearing", "quadruped-tail"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("gearing: optimal ") and "the planner at" in out

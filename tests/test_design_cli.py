"""`reorient design`: the designer's options, the check by simulation, the files it writes.

Oracles: the written trajectory against the closed form of the planar tail paper, eq. (7) (at
zero momentum the body angle is fixed by the tail angle), the gear ratio, rated power and tail
inertia against their definitions written out here, and the flags against the numbers the
design itself reports.
"""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from reorient.analysis.holonomy import body_rotation
from reorient.cli import main
from reorient.design.sizing import tail_model

# a 2 kg robot asked for a 90 deg turn in 0.3 s: its designed tail halts the body at 87 deg
SHORT = ["design", "--angle-deg", "90", "--duration", "0.3", "--body-mass", "2",
         "--body-inertia", "0.02", "--length", "0.25", "--hinge-offset", "0.1"]


def test_a_design_that_falls_short_is_flagged_first_and_exits_1(tmp_path, capsys):
    out = tmp_path / "design"
    assert main([*SHORT, "--out", str(out)]) == 1
    printed = capsys.readouterr()
    first = printed.out.splitlines()[0]
    assert first.startswith("FLAGGED: the simulation turns the body 87.04 deg of the 90 deg task")
    assert printed.err.count("\n") == 1 and printed.err.startswith("error: the design falls short")
    assert sorted(p.name for p in out.iterdir()) == ["design.csv", "design.png", "motor_use.png",
                                                      "trajectory.csv", "trajectory.parquet"]
    traj = pd.read_parquet(out / "trajectory.parquet")
    pd.testing.assert_frame_equal(traj, pd.read_csv(out / "trajectory.csv"), rtol=1e-12)
    table = pd.read_csv(out / "design.csv").set_index("quantity")["value"]
    # the body angle of the last sample is the flagged rotation, and (zero momentum) the closed
    # form of eq. (7) at the tail's final angle
    assert math.degrees(traj["theta"].iloc[-1]) == pytest.approx(87.04, abs=0.005)
    model = tail_model(table["tail_mass"], 2.0, 0.02, 0.25, 0.1)
    closed = float(body_rotation(model, table["q_start"], traj["q"].iloc[-1]))
    assert traj["theta"].iloc[-1] == pytest.approx(closed, rel=1e-6)
    assert table["simulated_rotation"] == pytest.approx(traj["theta"].iloc[-1], rel=1e-12)
    for png in ("design.png", "motor_use.png"):
        assert (out / png).stat().st_size > 10_000
    # a looser tolerance accepts it
    assert main([*SHORT, "--tolerance", "0.05"]) == 0
    assert capsys.readouterr().out.startswith("design verified")


def test_designer_options_reach_the_design(capsys):
    shaft = 600.0  # rad/s at the motor shaft
    assert main(["design", "--radius-of-gyration", "0.05", "--mass-margin", "1.3",
                 "--motor-no-load-speed", str(shaft), "--hinge-offset", "0.3", "--q-min-deg", "-60",
                 "--q-max-deg", "70", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["verified"] and printed["flags"] == [] and printed["verification"] == "passed"
    d = {k: v["value"] for k, v in printed["design"].items()}
    assert printed["design"]["gear_ratio"]["unit"] == "-"
    # the gear ratio is the shaft speed over the joint's no-load speed; power tau_s w_0 / 4
    assert d["gear_ratio"] == pytest.approx(shaft / d["no_load_speed"], rel=1e-12)
    assert d["rated_power"] == pytest.approx(d["stall_torque"] * d["no_load_speed"] / 4, rel=1e-12)
    assert d["tail_mass"] == pytest.approx(1.3 * d["min_tail_mass"], rel=1e-12)
    assert d["tail_inertia"] == pytest.approx(d["tail_mass"] * 0.05**2, rel=1e-12)
    assert d["hinge_offset"] == 0.3
    assert d["q_start"] == pytest.approx(math.radians(70)) and d["q_end"] > math.radians(-60)
    assert abs(d["simulated_rotation"] - math.radians(10)) < 0.02 * math.radians(10)


@pytest.mark.parametrize(("argv", "match"), [
    (["design", "--duration", "1e-9"], "error: design: the check of the sized tail"),
])
def test_a_run_that_fails_is_one_line_exit_1(argv, match, capsys):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith(match) and err.count("\n") == 1


def test_bad_design_options_are_refused_before_work(tmp_path, capsys, monkeypatch):
    import reorient.design

    def never(*args, **kwargs):
        raise AssertionError("design ran")

    monkeypatch.setattr(reorient.design, "design", never)
    blocker = tmp_path / "file"
    blocker.write_text("")
    for argv, match in ([["design", "--out", str(blocker / "sub")], "error: --out = "],
                        [["design", "--tolerance", "-0.1"], "error: --tolerance = -0.1 is invalid"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(match) and err.count("\n") == 1
    assert [p.name for p in tmp_path.iterdir()] == ["file"]
    monkeypatch.undo()
    assert main(["design", "--mass-margin", "0.5"]) == 2
    assert capsys.readouterr().err.startswith("error: mass_margin = 0.5 is invalid")

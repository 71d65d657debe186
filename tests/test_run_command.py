"""`reorient run`, `validate`, `scenarios`: report folders, JSON, and bad input as one line.

Oracles: the numbers the command prints and writes against the library run directly
(:func:`reorient.scenarios.files.load` + ``run``) and against the trajectory read back from
Parquet (the body angle of the last sample is the final attitude error plus the target).
"""

from __future__ import annotations

import html
import json
import math
import re
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from reorient.cli import main
from reorient.scenarios import DemoOptions
from reorient.scenarios.files import BUILTIN_DIR, builtin, load, loads

QUADRUPED = (BUILTIN_DIR / "quadruped-tail.toml").read_text()


def _one_line_exit_2(argv, capsys) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    return err


def test_run_writes_the_report_folder_and_prints_one_json_object(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["run", "quadruped-tail", "--out", str(out), "--json", "--csv"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["scenario"] == "quadruped-tail" and printed["report"] == str(out / "report.html")
    assert sorted(p.name for p in out.iterdir()) == sorted([
        "report.html", "summary.json", "trajectory.parquet", "trajectory.csv", "quadruped-tail.csv",
        "quadruped-tail.json", "quadruped-tail.png", "motor_use.png", "replay.html"])
    direct = load("quadruped-tail").run()
    assert printed["final_attitude_error"] == pytest.approx([direct.final_error], rel=1e-12)
    traj = pd.read_parquet(out / "trajectory.parquet")
    target = math.radians(10.0)
    assert traj["theta"].iloc[-1] - target == pytest.approx(printed["final_attitude_error"][0], abs=1e-15)
    assert traj["t"].iloc[-1] == pytest.approx(0.35, abs=1e-12) and set(traj["run"]) == {"run"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["final_attitude_error"] == printed["final_attitude_error"]
    assert summary["command"].startswith("reorient run quadruped-tail --out")
    assert summary["status"] == {"run": "COMPLETED"} and summary["flagged"] == {}
    assert summary["mujoco_difference"]["run"] < 1e-10
    page = (out / "report.html").read_text()
    assert html.escape(QUADRUPED.rstrip()) in page  # the scenario as given
    assert "data:image/png;base64," in page and "<script" not in page


def test_a_flagged_run_says_so_at_the_top(tmp_path, capsys):
    """Unitree Go2 from its URDF, every leg joint a group with its URDF motor, its calves
    starting on their stops, at dt = 1 ms given in the file (its default is 0.25 ms, which its
    calves' stops need): the drift is 1.0e-4 of the momentum the legs move, over the fall's
    tolerance: INACCURATE."""
    from importlib.metadata import distribution

    robots = Path(str(distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")))
    legs = [f"{leg}_{j}_joint" for leg in ("FL", "FR", "RL", "RR") for j in ("hip", "thigh", "calf")]
    groups = "".join(f'[[robot.appendages]]\nname = "{j}"\njoints = ["{j}"]\n' for j in legs)
    motors = "".join(f"[motors.{j}]\nfrom_urdf = true\n" for j in legs)
    text = (f'[robot]\nbuilder = "urdf"\nurdf = "{robots}/go2_description/urdf/go2.urdf"\n{groups}'
            f'{motors}[task]\nscenario = "fall"\nconfigurations = ["all"]\n[simulation]\ndt = 0.001\n')
    (tmp_path / "coarse.toml").write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "coarse.toml"), "--out", str(out)]) == 1
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("task MISSED: land level") and "a stop hit (" in printed[0]
    assert printed[1].startswith("FLAGGED all: INACCURATE")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == {"all": "INACCURATE"} and "drift" in summary["flagged"]["all"]
    body = (out / "report.html").read_text().split("<body>")[1]
    assert body.index('id="status"') < body.index("<h2>") and "FLAGGED" in body.split("<h2>")[0]


def test_registered_scenarios_still_run_by_name(tmp_path, capsys):
    assert main(["run", "demo", "-s", "duration=0.2", "--out", str(tmp_path)]) == 0
    assert "report: " in capsys.readouterr().out
    summary = json.loads((tmp_path / "summary.json").read_text())
    sim, closed = (summary["summary"].split("\n")[i].split(":")[1].split()[0] for i in (2, 3))
    assert float(sim) == pytest.approx(float(closed), abs=1e-6)  # eq. (7), degrees
    assert (tmp_path / "demo.csv").exists() and (tmp_path / "report.html").exists()


@pytest.mark.parametrize("name", ["biped-flight-pitch", "tail2-fall", "urdf-fall"])
def test_the_other_builtin_scenarios_run(name, tmp_path, capsys):
    """quadruped-tail and hybrid-fall run above and in the browser test; the biped's flight
    is halved here to keep the suite fast."""
    text = (BUILTIN_DIR / f"{name}.toml").read_text().replace("flight_time = 0.4", "flight_time = 0.2")
    (tmp_path / f"{name}.toml").write_text(text)
    base = {"urdf-fall": BUILTIN_DIR / "hybrid_robot.urdf"}.get(name)
    if base is not None:
        (tmp_path / base.name).write_text(base.read_text())
    assert main(["run", str(tmp_path / f"{name}.toml"), "--out", str(tmp_path / "out"), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["flagged"] == {} and set(printed["status"].values()) == {"COMPLETED"}
    assert len(printed["final_attitude_error"]) == (0 if name.startswith("biped") else 3)
    primary = printed["primary_error"]  # every built-in reports its primary error
    assert primary["unit"] == "rad" and primary["values"]
    if name.startswith("biped"):  # the joints' tracking, not an attitude target
        assert primary["values"] == [pytest.approx(max(
            s.max_tracking_error for s in load(tmp_path / f"{name}.toml").run().strokes), abs=1e-12)]
    else:
        assert primary["values"] == printed["final_attitude_error"]
    assert len(pd.read_parquet(tmp_path / "out" / "trajectory.parquet")) > 100
    # a 3-D robot's report links its replay, which holds every moving link of the robot
    replay = tmp_path / "out" / "replay.html"
    if name.startswith("biped"):
        assert not replay.exists()
    else:
        assert 'href="replay.html"' in (tmp_path / "out" / "report.html").read_text()
        robot = load(tmp_path / f"{name}.toml").options.spec
        page = replay.read_text()
        assert all(f'"{link.name}"' in page for link in robot.links if link.mass > 0.0)
        assert replay.stat().st_mode & 0o044  # readable as the report's other files are


def test_scenarios_json_and_show(capsys):
    assert main(["scenarios", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    names = {item["name"] for item in listing}
    assert set(builtin()) <= names and {"fall", "demo"} <= names
    assert main(["scenarios", "--show", "hybrid-fall"]) == 0
    assert capsys.readouterr().out == (BUILTIN_DIR / "hybrid-fall.toml").read_text()
    assert main(["scenarios", "--show", "demo"]) == 0
    shown = capsys.readouterr().out
    tomllib.loads(shown)
    assert loads(shown).options == DemoOptions()  # the defaults, written out as a file


def test_validate_prints_the_agreement_and_exits_1_when_the_bound_is_missed(tmp_path, capsys):
    assert main(["validate", "quadruped-tail"]) == 0
    out = capsys.readouterr().out
    assert "quadruped-tail: our engine vs MuJoCo" in out and "True" in out
    (tmp_path / "strict.toml").write_text(QUADRUPED.replace("bound_deg = 1e-6", "bound_deg = 1e-30"))
    assert main(["validate", str(tmp_path / "strict.toml"), "--json"]) == 1
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["passed"] is False and data["runs"][0]["difference (deg)"] > 1e-30
    assert captured.err.startswith("error: quadruped-tail: MuJoCo agreement misses the bound")


def test_validate_refuses_a_scenario_without_a_twin(capsys):
    _one_line_exit_2(["validate", "biped-flight-pitch"], capsys)


@pytest.mark.parametrize(("content", "match"), [
    (None, "error: scenario file = "),  # missing file
    ("[task\n", "error: bad.toml: TOML: must be valid TOML"),
    ('[task]\nscenario = "planar"\nrotaton_deg = 5\n', "error: bad.toml: task.rotaton_deg: must be one"),
    ('[task]\nscenario = "planar"\nrotation_deg = 400\n', "error: a body rotation of 400 deg needs"),
    ('[task]\nscenario = "fall"\nheight = 1e6\n', "error: bad.toml: the run would take 1,354,803 "),
    ('[robot]\nbuilder = "hybrid"\n[robot.tail]\nmass = -1.5\n[task]\nscenario = "fall"\n',
     "error: bad.toml: robot.tail.mass: must be > 0, got -1.5"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, content, match):
    path = tmp_path / "bad.toml"
    if content is not None:
        path.write_text(content)
    out = tmp_path / "out"
    err = _one_line_exit_2(["run", str(path), "--out", str(out)], capsys)
    assert err.startswith(match), err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ([] if content is None else ["bad.toml"])


def test_an_output_folder_that_cannot_be_written_is_refused_before_work(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    err = _one_line_exit_2(["run", "quadruped-tail", "--out", str(blocker / "sub")], capsys)
    assert "--out" in err


def test_a_registered_scenario_that_would_run_away_is_refused(tmp_path, capsys):
    err = _one_line_exit_2(["run", "fall", "-s", "height=1e6", "--out", str(tmp_path / "o")], capsys)
    assert "integrator steps, over the limit" in err and not (tmp_path / "o").exists()


def test_unknown_name_lists_the_choices(capsys):
    err = _one_line_exit_2(["run", "nope"], capsys)
    assert "quadruped-tail" in err and "fall" in err


def test_version_and_debug(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("reorient ")
    assert main(["--debug", "run", "nope"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.rstrip().splitlines()[-1].startswith("error: scenario = 'nope'")
    assert main(["run", "nope"]) == 2  # --debug lasted one call
    assert "Traceback" not in capsys.readouterr().err


def test_the_readme_robot_runs_as_written(tmp_path, capsys):
    """README, "Your own robot": the file as printed there, run and validated."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    text = re.search(r"cat > my_robot.toml <<'EOF'\n(.*?)\nEOF\n", readme, re.S).group(1)
    (tmp_path / "my_robot.toml").write_text(text)
    out = tmp_path / "out" / "my_robot"
    assert main(["run", str(tmp_path / "my_robot.toml"), "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["scenario"] == "my-robot" and abs(printed["final_attitude_error"][0]) < math.radians(0.01)
    assert main(["validate", str(tmp_path / "my_robot.toml")]) == 0
    motor = load(tmp_path / "my_robot.toml").options.motor
    # datasheet: stall k V / R times the gear ratio and the gearbox's 0.9, no-load V / k over it
    assert (motor.output_stall_torque, motor.output_no_load_speed) == \
        pytest.approx((0.9 * 1.8, 40.0), rel=1e-14)
    assert load(tmp_path / "my_robot.toml").options.model.limits == \
        pytest.approx((-math.radians(150), math.radians(150)), rel=1e-14)


def test_set_applies_to_a_scenario_file(tmp_path, capsys):
    out = tmp_path / "bb"
    assert main(["run", "quadruped-tail", "-s", "controller.kind=bang-bang", "-s", "task.rotation_deg=12",
                 "-s", "validation.mujoco=false", "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    # the body angle of the last sample read back from Parquet is the target plus the error
    traj = pd.read_parquet(out / "trajectory.parquet")
    assert traj["theta"].iloc[-1] == pytest.approx(math.radians(12) + printed["final_attitude_error"][0],
                                                   abs=1e-12)
    direct = load("quadruped-tail", {"controller.kind": "bang-bang", "task.rotation_deg": "12",
                                     "validation.mujoco": "false"}).run()
    assert direct.options.controller == "bang-bang"
    assert printed["final_attitude_error"][0] == pytest.approx(direct.final_error, abs=1e-12)
    page = html.unescape((out / "report.html").read_text())
    assert "controller.kind = \"bang-bang\"" in page and "bang-bang" in page
    err = _one_line_exit_2(["run", "quadruped-tail", "-s", "robot.tail.mass=-1.5"], capsys)
    assert err == "error: quadruped-tail.toml: robot.tail.mass: must be > 0, got -1.5\n"


def test_run_with_animate_writes_and_embeds_the_gif(tmp_path):
    from PIL import Image

    out = tmp_path / "rep"
    assert main(["run", "quadruped-tail", "--out", str(out), "--animate"]) == 0
    gifs = list(out.glob("*.gif"))
    assert len(gifs) == 1 and Image.open(gifs[0]).n_frames > 10
    assert "data:image/gif;base64," in (out / "report.html").read_text()

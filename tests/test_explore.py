"""``reorient explore``'s session (no browser): the live prediction against an independent
integration of the template, the optimal gear ratio by perturbation, bad values refused with
the reader's error and the last design kept, the saved file running to the same numbers, and
no file written outside the chosen folder.

Oracles: the template integrated through the motor (:func:`run_to_halt` of the beanie that
is exactly the template, event-switched bang-bang) for the time to the rotation; the
prediction at nearby gear ratios for the optimum; ``reorient run`` on the saved file.
"""

from __future__ import annotations

import json
import math
import socket
import tomllib
from pathlib import Path

import numpy as np
import pytest

from reorient.analysis.template_sim import bang_bang, template_model
from reorient.cli import main
from reorient.explore.session import DEFAULT_FILE, Session, predict, toml_text
from reorient.scenarios.files import builtin, load
from reorient.sim.template import run_to_halt

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def session(tmp_path):
    return Session.open(None, tmp_path)


def test_the_default_design_is_the_readme_robot():
    shipped = Path(__file__).resolve().parents[1] / "src" / "reorient" / "explore" / DEFAULT_FILE
    assert tomllib.loads(shipped.read_text()) == tomllib.loads((ROOT / "examples" / DEFAULT_FILE).read_text())


@pytest.mark.parametrize(("key", "value"), [(None, None), ("robot.tail.mass", 0.35),
                                            ("motors.tail.gear_ratio", 55.0), ("task.rotation_deg", -20.0)])
def test_time_to_rotation_is_the_integrated_template(session, key, value):
    if key is not None:
        session.set(key, value)
    p = session.prediction
    motor = session.scenario.options.motor
    direction = math.copysign(1.0, p.rotation)
    traj = run_to_halt(template_model(p.effective_inertia, p.xi),
                       bang_bang(motor, theta_switch=p.theta_switch, direction=direction),
                       np.zeros(4), 3.0 * p.time_to_rotation, direction, dt=1e-4)
    assert traj.t[-1] == pytest.approx(p.time_to_rotation, rel=1e-6)
    assert traj.x[-1, 0] == pytest.approx(p.rotation, rel=1e-6)


def test_optimal_gear_ratio_gives_the_least_time(session):
    p = session.prediction
    at = {f: session.set("motors.tail.gear_ratio", f * p.optimal_gear_ratio).time_to_rotation
          for f in (0.95, 1.0, 1.05)}
    assert at[1.0] == pytest.approx(p.optimal_time, rel=1e-9)
    assert at[0.95] > at[1.0] < at[1.05]


@pytest.mark.parametrize(("key", "value", "message"), [
    ("robot.tail.mass", -1.5, "robot.tail.mass: must be > 0, got -1.5"),
    ("robot.body.inertia", 0.0, "robot.body.inertia: must be > 0, got 0.0"),
    ("motors.tail.resistance", -2.0, "motors.tail.resistance: must be > 0, got -2.0"),
    ("task.duration", 0.0, "task.duration: must be > 0, got 0.0"),
])
def test_a_bad_value_shows_the_readers_error_and_keeps_the_design(session, key, value, message):
    session.set("robot.tail.mass", 0.3)
    before, text = session.prediction, session.text()
    assert session.try_set(key, value) == message
    assert session.prediction == before and session.text() == text


def test_saved_file_runs_to_the_same_numbers(session, tmp_path, capsys):
    session.set("robot.tail.mass", 0.3)
    session.set("motors.tail.gear_ratio", 45.0)
    path = session.save("mine.toml")
    assert path == tmp_path / "mine.toml"
    assert predict(load(path)) == session.prediction
    ran = session.simulate()
    assert main(["run", str(path), "--json", "--out", str(tmp_path / "out")]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["final_attitude_error"] == [pytest.approx(ran.final_error, rel=1e-12, abs=1e-15)]


@pytest.mark.parametrize("name", ["../escape.toml", "sub/x.toml", "x.txt", ".hidden.toml", "/tmp/x.toml"])
def test_save_writes_only_into_its_folder(session, tmp_path, name):
    with pytest.raises(Exception, match="file name"):
        session.save(name)
    assert list(tmp_path.iterdir()) == [] and not (tmp_path.parent / "escape.toml").exists()


@pytest.mark.parametrize("name", sorted(builtin()))
def test_toml_text_reads_back_as_the_file(name):
    data = tomllib.loads(builtin()[name].read_text())
    assert tomllib.loads(toml_text(data, "a header")) == data


def test_a_file_that_is_not_planar_is_refused_before_a_server_starts(capsys):
    assert main(["explore", "hybrid-fall", "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert "takes a planar scenario file" in err and err.count("\n") == 1


def test_a_port_in_use_is_one_line_and_exit_2(capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["explore", "--no-browser", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --port = {port} is invalid: must be a free port") and err.count("\n") == 1


def test_mujoco_check_on_request_agrees(session):
    run = session.simulate(mujoco=True)
    assert run.mujoco_difference is not None and run.mujoco_difference < 1e-9
    assert session.simulate().mujoco_difference is None

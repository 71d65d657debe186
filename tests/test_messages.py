"""Messages a user can act on (issue 26): a typed error is one line naming the key the user
wrote, whatever the value (an array, a 5,000-character string), and no warning is printed
before it; paths that are not text files, IPOPT's and Pinocchio's own failures are typed."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from reorient.cli import main
from reorient.errors import InvalidParameterError, InvalidTypeError, SolverError, quoted
from reorient.models.planar import PlanarTwoBody
from reorient.scenarios.files import BUILTIN_DIR, ScenarioFile

QUADRUPED = BUILTIN_DIR / "quadruped-tail.toml"


def _one_line(argv, capsys, code=2) -> str:
    assert main(argv) == code
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


def test_a_quoted_value_is_one_line_and_bounded():
    err = InvalidParameterError("inertia", np.eye(3) * 1e-3, "symmetric\npositive definite")
    assert str(err) == ("inertia = array([[0.001, 0. , 0. ], [0. , 0.001, 0. ], [0. , 0. , 0.001]]) "
                        "is invalid: must be symmetric positive definite")
    long = quoted("x" * 5000)
    assert len(long) < 250 and "(5002 characters)" in long


def test_an_error_after_warnings_is_the_one_line_printed(tmp_path, capsys, monkeypatch):
    def run(self):
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        raise InvalidParameterError("robot.body.inertia", np.ones((3, 3)), "positive definite")

    monkeypatch.setattr(ScenarioFile, "run", run)
    err = _one_line(["run", str(QUADRUPED), "--out", str(tmp_path / "o")], capsys)
    assert err.startswith("error: robot.body.inertia = array([[1., 1., 1.], [1., 1., 1.], [1., 1., 1.]])")


def test_a_huge_tail_mass_is_a_model_not_an_overflow_blamed_on_another_key():
    """mu = m0 m1 / (m0 + m1) -> m0 as m1 grows: 2 / (1 + 2e-308) = 2 kg, where the product
    form overflowed to inf and the error named hinge_offset."""
    model = PlanarTwoBody(2.0, 0.02, 1e308, 0.0, 0.1, 0.25)
    assert model.mu == 2.0 and model.d00 == pytest.approx(0.02 + 2.0 * 0.01, rel=1e-15)
    small = PlanarTwoBody(2.0, 0.02, 0.2, 0.0, 0.1, 0.25)
    assert small.mu == 2.0 * 0.2 / 2.2  # the ordinary product form, bit for bit
    with pytest.raises(InvalidParameterError, match=r"^appendage_length = "):
        PlanarTwoBody(2.0, 0.02, 1e308, 0.0, 0.1, 1e160)  # mu l^2 overflows: the length named


def test_a_height_whose_step_count_overflows_names_the_key(tmp_path, capsys):
    err = _one_line(["run", "hybrid-fall", "-s", "task.height=1e308", "--out", str(tmp_path / "o")], capsys)
    assert "task.height: must be small enough that the run takes a finite number of steps" in err
    for key in ("height", "task.height"):  # a registered scenario: the same key path
        err = _one_line(["run", "fall", "-s", f"{key}=1e308", "--out", str(tmp_path / "o")], capsys)
        assert err.startswith("error: task.height: must be small enough that the run takes a "
                              "finite number of steps"), err


def test_design_errors_name_angle_deg_in_degrees(capsys):
    err = _one_line(["design", "--angle-deg", "0"], capsys)
    assert err.startswith("error: --angle-deg = 0.0 is invalid")


def test_a_datasheet_motor_out_of_range_names_its_table(tmp_path, capsys):
    """The output line derives from every datasheet value (stall torque k V / R): an error of
    it names the table, not a ``stall_torque`` key the file does not have."""
    text = QUADRUPED.read_text().replace("stall_torque = 30.0   # N m\nno_load_speed = 40.0  # rad/s",
                                         "voltage = 1e300\nresistance = 2.0\ntorque_constant = 0.01\n"
                                         "gear_ratio = 30.0")
    assert "voltage = 1e300" in text
    (tmp_path / "m.toml").write_text(text)
    err = _one_line(["run", str(tmp_path / "m.toml"), "--out", str(tmp_path / "o")], capsys)
    assert ": motors.tail: must be such that rated_power is finite" in err and "voltage = 1e+300" in err


@pytest.mark.parametrize("value, words", [("a\x00b", "NUL byte"), ("x" * 5000, "characters"),
                                          (None, "URDF text"), (b"<robot/>", "URDF text")])
def test_a_urdf_that_is_no_path_is_typed(value, words):
    from reorient.models.multibody import FloatingBaseDynamics
    from reorient.robot.urdf import read_urdf

    for reader in (read_urdf, FloatingBaseDynamics.from_urdf):
        with pytest.raises(InvalidParameterError, match=r"^urdf = ") as exc:
            reader(value)
        assert words in str(exc.value) and "\n" not in str(exc.value)
        if not isinstance(value, str):
            assert isinstance(exc.value, InvalidTypeError)


def test_a_binary_urdf_file_and_a_file_pinocchio_refuses_are_typed(tmp_path):
    from reorient.models.multibody import FloatingBaseDynamics
    from reorient.robot.urdf import read_urdf

    binary = tmp_path / "robot.urdf"
    binary.write_bytes(bytes(range(256)) * 4)
    for reader in (read_urdf, FloatingBaseDynamics.from_urdf):
        with pytest.raises(InvalidParameterError, match="UTF-8"):
            reader(binary)
    with pytest.raises(InvalidParameterError, match="Pinocchio reads"):
        FloatingBaseDynamics.from_urdf('<robot name="r"><link name="a"/><joint name="j" type="revolute">'
                                       '<parent link="a"/><child link="missing"/></joint></robot>')


def test_ipopt_failing_on_its_input_is_a_solver_error():
    from reorient.motor import Motor
    from reorient.plan.planar import _transcription

    tr, _ = _transcription(PlanarTwoBody(10.0, 0.2, 1.0, 0.01, 0.1, 0.3), Motor(0.5, 30.0), 10, "time")
    with pytest.raises(SolverError, match=r"failed in IPOPT: .*Ill-posed") as exc:
        tr.solve(np.ones(tr.n_z), np.array([math.nan, 0.0]), (0.1, math.nan), np.full(4, -np.inf),
                 np.full(4, np.inf), np.zeros(4))
    assert "\n" not in str(exc.value) and json.dumps(str(exc.value))

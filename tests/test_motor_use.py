"""The electrical side of every run with a motor (:func:`reorient.control.motor_use`).

Oracles: the datasheet's own constants (``R``, ``k``, ``G``, ``eta_g`` as given, not as the
motor derives them) applied to the trajectory's torque and speed columns; the energy drawn
against an independent route, ``E = int R i^2 dt + W / eta_g`` with the mechanical work ``W``
the kinetic energy the body + tail gained, ``T = q_dot^T M(q) q_dot / 2`` from the model's
mass matrix (no gravity: the joint torque is the only power in).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from reorient.cli import main
from reorient.control import motor_use
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor
from reorient.scenarios.planar import PlanarOptions, run_planar

V, R, K, G, I_MAX, ETA = 24.0, 0.6, 0.03, 20.0, 35.0, 0.8


@pytest.fixture(scope="module")
def run():
    """The planar tail paper's quadruped turning 10 deg in 0.3 s through a geared datasheet
    motor with a lossy gearbox (quintic, within the band)."""
    motor = Motor.from_datasheet(V, R, K, G, I_MAX, gear_efficiency=ETA)
    model = PlanarTwoBody.point_mass_tail(30.0, 2.0, 1.5, 0.4, 0.4)
    return run_planar(PlanarOptions(model=model, motor=motor, rotation=math.radians(10.0)))


def test_the_columns_are_the_datasheet_equations(run):
    df = run.to_pandas()
    tau, w = df["tau"].to_numpy(), df["q_dot"].to_numpy()
    i = tau / (ETA * G * K)
    np.testing.assert_allclose(df["current"], i, rtol=1e-12)
    np.testing.assert_allclose(df["back_emf"], K * G * w, rtol=1e-12)
    np.testing.assert_allclose(df["terminal_voltage"], R * i + K * G * w, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(df["electrical_power"], (R * i + K * G * w) * i, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(df["copper_loss"], R * i**2, rtol=1e-12)
    np.testing.assert_allclose(df["mechanical_power"], tau * w, rtol=1e-15)
    assert np.max(np.abs(df["terminal_voltage"])) <= V * (1 + 1e-9)  # inside the supply


def _until(traj, n):
    """The first ``n`` samples of ``traj``."""
    return dataclasses.replace(traj, t=traj.t[:n], x=traj.x[:n], u=traj.u[:n],
                               momentum=traj.momentum[:n])


@pytest.mark.parametrize("part", ["accelerating", "whole"])
def test_the_energy_drawn_is_copper_loss_plus_the_work_over_the_efficiency(run, part):
    """Up to the kinetic energy's peak (the motor drives) and over the whole rest-to-rest run
    (it gives most of it back braking, the regenerated energy counted negative)."""
    full = run.trajectory
    M = run.options.model.mass_matrix(full.state("q"))
    v = full.x[:, 2:]
    kinetic = 0.5 * np.einsum("ni,nij,nj->n", v, M, v)
    n = int(np.argmax(kinetic)) + 1 if part == "accelerating" else len(full.t)
    traj = _until(full, n)
    use = motor_use(traj, run.options.motor)
    i = traj.u[:, 0] / (ETA * G * K)
    copper = float(np.sum(R * i[:-1] ** 2 * np.diff(traj.t)))  # the current is held each step
    work = kinetic[n - 1] - kinetic[0]
    assert (work > 1.0) if part == "accelerating" else (abs(work) < 0.1)  # peak 5.06 J
    assert use.copper_energy == pytest.approx(copper, rel=1e-12)
    # the integrator's energy error is the only difference (RK4, dt = 0.5 ms)
    assert use.mechanical_work == pytest.approx(work, abs=1e-9 * np.max(kinetic))
    assert use.energy == pytest.approx(copper + work / ETA, abs=1e-9 * np.max(kinetic) / ETA)
    assert use.peak_current == pytest.approx(np.max(np.abs(i)), rel=1e-12)
    assert use.current_bound == pytest.approx(I_MAX, rel=1e-12)
    peak_v = np.max(np.abs(R * i + K * G * traj.x[:, 3]))
    assert use.peak_voltage == pytest.approx(peak_v, rel=1e-12) and use.peak_voltage <= V * (1 + 1e-9)


def test_the_run_reports_the_electrical_side_and_the_motor_use_figure(tmp_path, capsys):
    text = f"""
[robot]
builder = "planar"
[motors.tail]
voltage = {V}
resistance = {R}
torque_constant = {K}
gear_ratio = {G}
max_current = {I_MAX}
gear_efficiency = {ETA}
[task]
scenario = "planar"
rotation_deg = 10.0
"""
    path = tmp_path / "geared.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    samples = pd.read_parquet(out / "trajectory.parquet")
    assert {"current", "terminal_voltage", "back_emf", "electrical_power", "copper_loss",
            "mechanical_power"} <= set(samples.columns)
    summary = json.loads((out / "summary.json").read_text())
    tail = summary["motor"]["tail"]
    copper = float(np.sum(R * (samples["current"].to_numpy()[:-1]) ** 2 * np.diff(samples["t"])))
    assert tail["copper_energy_J"] == pytest.approx(copper, rel=1e-12)
    assert tail["current_bound_A"] == pytest.approx(I_MAX) and tail["supply_voltage_V"] == V
    assert tail["peak_voltage_V"] == pytest.approx(np.max(np.abs(samples["terminal_voltage"])))
    assert f"electrical energy {tail['energy_J']:.3g} J drawn" in printed
    assert "mechanical power" in printed
    page = (out / "report.html").read_text()
    assert (out / "motor_use.png").stat().st_size > 0 and 'alt="motor use: tail"' in page
    assert 'id="motor-tail"' in page and "peak current" in page
    results = page.split('id="results"')[1].split("</table>")[0]
    assert "energy (J)" in results and "peak_current (A)" in results and "copper_energy (J)" in results
    assert "peak_mechanical_power (W)" in results


def test_a_motor_without_a_voltage_says_so(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "quadruped-tail", "-s", "validation.mujoco=false", "--out", str(out)]) == 0
    assert "electrical side unknown (no supply voltage" in capsys.readouterr().out
    samples = pd.read_parquet(out / "trajectory.parquet")
    assert "mechanical_power" in samples.columns and "current" not in samples.columns
    summary = json.loads((out / "summary.json").read_text())
    assert summary["motor"]["tail"]["electrical"].startswith("unknown: the motor has no supply")
    page = (out / "report.html").read_text()
    assert "the motor has no supply voltage" in page and (out / "motor_use.png").exists()


def test_no_motor_no_electrical_side():
    result = run_planar(PlanarOptions(duration=0.2))
    assert result.motor_use is None and result.motor_runs() == {}
    assert "current" not in result.to_pandas().columns


def test_motor_use_takes_a_motor():
    from reorient.errors import InvalidTypeError

    with pytest.raises(InvalidTypeError, match="motor"):
        motor_use(run_planar(PlanarOptions(duration=0.2)).trajectory, "motor")


def test_a_fall_reports_the_use_of_each_motor_driven_group(tmp_path):
    """The hybrid robot's tail alone: its motor (no voltage) gets the figure and the work
    ``sum tau_k (q[k+1] - q[k])`` of the held torque, read from the trajectory's columns."""
    from reorient.scenarios import run

    result = run("fall", height=0.3, configurations=("tail",))
    runs = result.motor_runs()
    assert set(runs) == {"tail"}
    traj, motor, torque, speed, angle = runs["tail"]
    assert motor == next(g.motor for g in result.robot.appendages if g.name == "tail")
    assert (torque, speed, angle) == ("tau_tail", "tail_dot", "tail")
    use = motor_use(*runs["tail"])
    df = traj.to_pandas()
    work = float(np.sum(df[torque].to_numpy()[:-1] * np.diff(df[angle].to_numpy())))
    assert use.electrical is None and use.mechanical_work == pytest.approx(work, rel=1e-12)
    assert abs(work) > 1e-4


def test_a_fall_with_a_datasheet_motor_has_its_current_column(tmp_path, capsys):
    """The hybrid robot's tail motor given by its datasheet (the output values of the built-in
    file, at 12 V through 10:1): the primary run's trajectory has ``tail.current`` (A), the
    datasheet's ``i = tau / (G k)`` of the tail torque column."""
    from reorient.scenarios.files import BUILTIN_DIR

    text = (BUILTIN_DIR / "hybrid-fall.toml").read_text()
    k, volts, ratio = 0.02, 12.0, 10.0
    stall = 0.6  # N m at the output: k V / R * G
    resistance = k * volts * ratio / stall
    start = text.index("[motors.tail]")
    end = text.index("[", start + 1)
    text = (text[:start] + f"[motors.tail]\nvoltage = {volts}\nresistance = {resistance}\n"
            f"torque_constant = {k}\ngear_ratio = {ratio}\n\n" + text[end:])
    path = tmp_path / "fall.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "-s", "task.configurations=[\"hybrid\"]",
                 "-s", "validation.mujoco=false"]) == 0
    df = pd.read_parquet(out / "trajectory.parquet")
    np.testing.assert_allclose(df["tail.current"], df["tau_tail"] / (ratio * k), rtol=1e-12)
    assert "tail.mechanical_power" in df.columns and "wheel.current" not in df.columns
    summary = json.loads((out / "summary.json").read_text())
    assert summary["motor"]["tail"]["supply_voltage_V"] == volts
    assert summary["motor"]["wheel"]["electrical"].startswith("unknown")

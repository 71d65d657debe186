"""Sizing (seed 001 sec. 4) and the cross-appendage comparison on seed 001's quadruped.

Oracles: the closed form of the minimum mass for a CoM-hinged tail (eq. (8) at h0 = 0),
the connection integrated by quadrature from momentum summed over raw CoM positions, and
simulation of the nonlinear model.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from reorient.analysis import template as tp
from reorient.analysis.template_sim import bang_bang
from reorient.design.compare import compare_appendages, quadruped_appendages
from reorient.design.sizing import (
    design,
    max_rejectable_rate,
    max_rejectable_rate_with_motor,
    min_tail_mass,
    stroke_rotation,
    tail_model,
)
from reorient.errors import InfeasibleError, InvalidParameterError
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.sim.core import joint_limit, simulate
from reorient.sim.template import run_to_halt


def raw_connection(model: PlanarTwoBody, q: float, h: float = 1e-6) -> float:
    """dtheta/dq at zero momentum from the momentum of both CoMs (positions differentiated)."""
    m = np.array([model.body_mass, model.appendage_mass])

    def h_per(theta_dot: float, q_dot: float) -> float:
        p = model.positions(0.0, q)
        pp = model.positions(h * theta_dot, q + h * q_dot)
        pm = model.positions(-h * theta_dot, q - h * q_dot)
        total = model.body_inertia * theta_dot + model.appendage_inertia * (theta_dot + q_dot)
        for k, name in enumerate(("body", "appendage")):
            v = (pp[name] - pm[name]) / (2 * h)
            total += m[k] * (p[name][0] * v[1] - p[name][1] * v[0])
        return total

    return -h_per(0.0, 1.0) / h_per(1.0, 0.0)


def test_min_tail_mass_com_hinge_closed_form() -> None:
    # r = 0, I1 = 0: dtheta = xi dq with xi = mu l^2 / (I0 + mu l^2), so
    # mu = I0 dtheta / (l^2 (dq - dtheta)) and m1 = mu m0 / (m0 - mu)
    m0, I0, l, dq = 30.0, 2.0, 0.4, np.pi
    rot = np.radians(np.array([3.0, 10.0, 30.0]))
    mu = I0 * rot / (l**2 * (dq - rot))
    np.testing.assert_allclose(min_tail_mass(rot, m0, I0, l), mu * m0 / (m0 - mu), rtol=1e-9)


def test_min_tail_mass_offset_hinge_by_quadrature(rng: np.random.Generator) -> None:
    # seed 001 sec. 5.1 body; the rotation of the found tail, integrated from raw momentum
    for rot, k in ((np.radians(3.0), 0.0), (np.radians(10.0), 0.1), (-np.radians(20.0), 0.05)):
        q_min, q_max = -rng.uniform(0.5, 1.5), rng.uniform(0.5, 1.5)
        m1 = float(min_tail_mass(rot, 30.0, 2.0, 0.4, 0.4, q_min, q_max, k))
        model = tail_model(m1, 30.0, 2.0, 0.4, 0.4, k)
        swept, _ = quad(lambda q, mdl=model: raw_connection(mdl, q), q_min, q_max,
                        epsrel=1e-10)
        assert abs(swept) == pytest.approx(abs(rot), rel=1e-7)


def test_stroke_rotation_with_reversing_connection() -> None:
    # r > l: the connection changes sign inside the stroke; best sub-sweep by brute force
    model = PlanarTwoBody.point_mass_tail(10.0, 0.3, 2.0, 0.5, 0.2)
    q = np.linspace(-3.0, 3.0, 20001)
    assert np.any(np.diff(np.sign(model.connection(q))) != 0)
    A = model.connection(q)
    phi = np.concatenate([[0.0], np.cumsum((A[1:] + A[:-1]) / 2 * np.diff(q))])
    assert stroke_rotation(model, -3.0, 3.0) == pytest.approx(np.ptp(phi), rel=1e-7)
    assert stroke_rotation(model, -3.0, 3.0) > abs(phi[-1]) + 1e-3


def test_min_tail_mass_infeasible_names_best_rotation() -> None:
    best = stroke_rotation(tail_model(30.0, 30.0, 2.0, 0.4, 0.4), -np.pi / 2, np.pi / 2)
    with pytest.raises(InfeasibleError, match=f"best achievable rotation is {best:.6g} rad"):
        min_tail_mass(np.radians(170.0), 30.0, 2.0, 0.4, 0.4)


def test_min_tail_mass_bad_input() -> None:
    with pytest.raises(InvalidParameterError, match=r"^q_max "):
        min_tail_mass(0.1, 30.0, 2.0, 0.4, 0.4, q_min=1.0, q_max=0.5)
    with pytest.raises(InvalidParameterError, match=r"^body_inertia "):
        min_tail_mass(0.1, 30.0, -2.0, 0.4)
    with pytest.raises(InvalidParameterError, match=r"^rotation "):
        min_tail_mass(0.0, 30.0, 2.0, 0.4)


def test_max_rejectable_rate_com_hinge_is_xi_stroke_over_window() -> None:
    model = PlanarTwoBody.tail_at_com(30.0, 2.0, 1.5, 0.4)
    assert max_rejectable_rate(model, 0.2, -1.0, 1.0) == pytest.approx(model.xi * 2.0 / 0.2,
                                                                        rel=1e-12)


def test_max_rejectable_rate_offset_tail_by_simulation() -> None:
    # hold the body still with the tail carrying h0; the stop is reached after `window`
    model, window, q_min, q_max = machairas_quadruped(), 0.2, -1.2, 1.4
    w0 = max_rejectable_rate(model, window, q_min, q_max)
    h0 = float(model.locked_inertia(q_min)) * w0

    def hold(t: float, x: np.ndarray) -> float:  # tau giving theta_dd = 0 (seed 001 eq. (2))
        M, c = model.mass_matrix(x[1]), model.bias(x[1], x[2], x[3])
        q_dd = -c[0] / M[0, 1]
        return float(M[1, 1] * q_dd + c[1])

    x0 = [0.0, q_min, 0.0, h0 / float(model.mass_matrix(q_min)[0, 1])]
    traj = simulate(model, hold, x0, 1.0, dt=1e-3, integrator="adaptive",
                    events=(joint_limit(1, q_min - 1e-9, q_max),))
    assert traj.t[-1] == pytest.approx(window, rel=1e-8)
    assert abs(traj.final_state[0]) < 1e-9
    assert traj.momentum[0] == pytest.approx(h0, rel=1e-12)


@pytest.mark.parametrize("stall", (20.0, 200.0))
def test_max_rejectable_rate_with_motor_closed_form(stall: float) -> None:
    # r = 0, current-limited braking at beta tau_s (motor far from its speed limit):
    # q_dot = (w0 - theta_dot)/xi, so the stroke is (w0 W - a w0^2)/xi with a = I0/(2 beta tau_s)
    # -> w0 = (W - sqrt(W^2 - 4 a xi dq)) / (2 a); if the braking time binds (discriminant < 0)
    # w0 = 2 beta tau_s W / (2 I0), loosened by the residual-rate tolerance REJECT_TOL = 1e-3
    model, W, dq, beta = PlanarTwoBody.tail_at_com(30.0, 2.0, 1.5, 0.4), 0.2, 2.0, 0.5
    motor = Motor.from_output(stall, 50 * max_rejectable_rate(model, W, -1, 1) / model.xi, beta)
    a = model.body_inertia / (2 * beta * stall)
    disc = W**2 - 4 * a * model.xi * dq
    ref = (W - np.sqrt(disc)) / (2 * a) if disc >= 0 else W / (2 * a) / (1 - 1e-3)
    assert (disc >= 0) is (stall == 200.0)
    assert max_rejectable_rate_with_motor(model, motor, W, -1, 1) == pytest.approx(ref, rel=1e-3)


def test_design_report_is_simulated_and_tabulated() -> None:
    # seed 001 sec. 5.3/5.4 task: 10 deg in 0.2 s, quadruped body, tail l = r = 0.4 m
    rep = design(np.radians(10.0), 0.2, 30.0, 2.0, 0.4, 0.4, motor_no_load_speed=600.0)
    assert rep.model.appendage_mass == pytest.approx(1.1 * rep.min_tail_mass, rel=1e-12)
    assert rep.simulated_rotation == pytest.approx(rep.rotation, rel=0.01)
    assert rep.simulated_time == pytest.approx(rep.duration, rel=0.01)
    assert -np.pi / 2 <= rep.q_start + rep.simulated_stroke <= np.pi / 2
    # one gear ratio: the report's is its motor's, a real gearbox from the 600 rad/s shaft
    assert rep.gear_ratio == rep.motor.gear_ratio == pytest.approx(600.0 / rep.no_load_speed,
                                                                   rel=1e-12)
    assert rep.motor.no_load_speed == 600.0
    assert rep.motor.output_no_load_speed == pytest.approx(rep.no_load_speed, rel=1e-15)
    assert rep.rated_power == pytest.approx(rep.motor.stall_torque * 600.0 / 4, rel=1e-12)
    assert rep.peak_torque == pytest.approx(4 * rep.rated_power / rep.no_load_speed, rel=1e-12)
    table = rep.to_pandas().set_index("quantity")
    assert table.loc["rated_power", "unit"] == table.loc["peak_power", "unit"] == "W"
    assert table.loc["gear_ratio", "value"] == rep.gear_ratio
    assert table.loc["tail_mass", "value"] == pytest.approx(rep.model.appendage_mass)
    # the peak joint speed the template predicts is reached in the simulation (within 2 %)
    motor = Motor.from_power(rep.rated_power, rep.no_load_speed)
    traj = run_to_halt(rep.model, bang_bang(motor, t_switch=rep.switch_time),
                       np.array([0.0, rep.q_start, 0.0, 0.0]), 1.0, dt=1e-4)
    assert np.max(np.abs(traj.state("q_dot"))) == pytest.approx(rep.peak_speed, rel=0.02)
    # the drawn peak power is |tau q_dot| of the run, from the raw arrays (finer step here),
    # and braking at speed draws more than the rating (up to beta tau_s omega_m = 4 P)
    drawn = np.max(np.abs(traj.u[:, 0] * traj.x[:, 3]))
    assert rep.peak_power == pytest.approx(drawn, rel=0.02)
    assert rep.rated_power < rep.peak_power <= 4 * rep.rated_power * (1 + 1e-12)


def test_design_current_limited_and_reversed() -> None:
    rep = design(-np.radians(10.0), 0.2, 30.0, 2.0, 0.4, 0.4, beta=0.5, verify=True)
    assert rep.peak_torque == pytest.approx(0.5 * rep.stall_torque, rel=1e-12)
    assert rep.simulated_rotation == pytest.approx(rep.rotation, rel=0.02)
    assert rep.q_start == -np.pi / 2
    assert rep.gear_ratio == rep.motor.gear_ratio == 1.0  # joint-side motor: no gearbox given
    with pytest.raises(InvalidParameterError, match=r"^mass_margin "):
        design(0.1, 0.2, 30.0, 2.0, 0.4, mass_margin=0.9)
    with pytest.raises(InvalidParameterError, match=r"^duration "):
        design(0.1, 0.0, 30.0, 2.0, 0.4)


def test_compare_appendages_on_quadruped() -> None:
    # seed 001 sec. 4-5 / its ref. [13]: a tail needs less power and torque than a wheel
    cmp = compare_appendages(np.radians(10.0), 0.2)
    df = cmp.to_pandas()
    assert set(df.index) == {"tail", "wheel_offset", "wheel_com", "legs"}
    assert quadruped_appendages()["tail"] == machairas_quadruped()
    assert (df["appendage_mass"] == 1.5).all()
    assert df["rated_power"].idxmin() == "tail"
    assert df.loc["tail", "peak_torque"] < df.loc["wheel_com", "peak_torque"]
    assert df.loc["tail", "time_at_budget"] == pytest.approx(0.2, rel=1e-12)
    assert (df["time_at_budget"] >= 0.2 - 1e-12).all()
    # the wheel at the CoM is exactly the template: simulate its motor on the beanie
    wheel = quadruped_appendages()["wheel_com"]
    row = df.loc["wheel_com"]
    motor = Motor.from_power(row["rated_power"], row["no_load_speed"])
    g = tp.optimal_gearing()
    traj = run_to_halt(wheel, bang_bang(motor, t_switch=g.switch_fraction * 0.2), np.zeros(4),
                       1.0)
    assert traj.t[-1] == pytest.approx(0.2, rel=1e-8)
    assert traj.final_state[0] == pytest.approx(np.radians(10.0), rel=1e-8)
    assert traj.momentum_drift() < 1e-10


def test_compare_tail_row_holds_on_the_nonlinear_tail() -> None:
    # the tail's motor (stroke-averaged anchor) does the task on the full nonlinear model
    row = compare_appendages(np.radians(10.0), 0.2).to_pandas().loc["tail"]
    motor = Motor.from_power(row["rated_power"], row["no_load_speed"])
    ts = tp.optimal_gearing().switch_fraction * 0.2
    traj = run_to_halt(quadruped_appendages()["tail"], bang_bang(motor, t_switch=ts),
                       np.array([0.0, row["stroke"] / 2, 0.0, 0.0]), 1.0)
    assert traj.t[-1] == pytest.approx(0.2, rel=0.005)
    assert traj.final_state[0] == pytest.approx(np.radians(10.0), rel=0.005)
    assert traj.final_state[1] == pytest.approx(-row["stroke"] / 2, rel=0.01)


def test_compare_rejects_a_zero_rotation():
    from reorient.design import compare_appendages

    with pytest.raises(InvalidParameterError, match=r"rotation = 0\.0 is invalid: must be nonzero"):
        compare_appendages(0.0, 0.2)


def test_design_refuses_a_stroke_through_the_uncoupled_angle():
    """r = l, I1 = 0: M01 vanishes at q = ±pi, where the tail cannot move the body."""
    with pytest.raises(InfeasibleError, match="M01\\(q\\) = 0"):
        design(np.radians(10), 0.2, 30.0, 2.0, 0.4, 0.4, np.radians(-200), np.radians(200))


def test_design_results_are_results_with_text_json_and_figures() -> None:
    # every design result is a Result: the figure draws the motor's own band (its stall torque
    # at zero speed, zero at no-load), the text and JSON carry the measured numbers
    import json

    import matplotlib.pyplot as plt

    from reorient.results import Result

    rep = design(np.radians(10.0), 0.2, 30.0, 2.0, 0.4, 0.4)
    cmp = compare_appendages(np.radians(10.0), 0.2)
    for result in (rep, cmp):
        assert isinstance(result, Result)
        assert json.loads(json.dumps(result.to_dict(), allow_nan=False))["type"] == type(result).__name__
    assert f"rated {rep.rated_power:.3g} W" in rep.summary() and "simulated" in rep.summary()
    assert f"drawing up to {rep.peak_power:.3g} W" in rep.summary()
    assert "least: tail" in cmp.summary()
    ax = rep.plot()
    speed, torque = ax.lines[0].get_data()
    assert torque[0] == pytest.approx(rep.stall_torque, rel=1e-12)
    assert speed[-1] == pytest.approx(rep.no_load_speed, rel=1e-12)
    assert torque[-1] == pytest.approx(0.0, abs=1e-12 * rep.stall_torque)
    axes = cmp.plot()
    heights = [b.get_height() for b in axes[0].patches]
    assert heights == pytest.approx(list(cmp.to_pandas()["rated_power"]), rel=1e-12)
    plt.close("all")


def test_design_keeps_the_margin_inside_the_mass_cap():
    """A cap between the lightest tail and that tail with its margin is refused, with the
    largest margin that fits; a cap above the margined tail is met."""
    task = (np.radians(40.0), 0.3, 2.0, 0.05, 0.3, 0.1)
    m_min = float(min_tail_mass(*task[:1], *task[2:], mass_max=10.0))
    with pytest.raises(InfeasibleError, match=r"mass_margin = 1\.1 .* above mass_max") as info:
        design(*task, mass_max=1.05 * m_min, verify=False)
    assert f"at most {1.05:.4g}" in str(info.value)
    rep = design(*task, mass_max=1.15 * m_min, verify=False)
    assert rep.model.appendage_mass == pytest.approx(1.1 * m_min, rel=1e-9)
    assert rep.model.appendage_mass <= 1.15 * m_min
    assert np.isnan(rep.peak_power) and rep.rated_power > 0

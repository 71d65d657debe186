"""The motor-driven reorientation template (seed 002 sec. I, I-A, II; eqs. (1)-(38)).

Oracles: numeric integration of the dimensionless ODE (4)/(16) written out here, simulation
of the template as a planar beanie through the Motor's torque-speed band, the Lambert-W
solution of (10) = 1, and a sympy stationarity condition for the optimal gearing.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.special import lambertw

from reorient.analysis import template as tp
from reorient.analysis.template_sim import bang_bang, template_model
from reorient.control.switched import saturated_pd
from reorient.errors import InvalidParameterError
from reorient.motor import Motor
from reorient.sim.template import run_to_halt

BETAS = (1.0, 0.75, 0.5, 0.25)


def integrate_dimensionless(w: float, t_switch: float, beta: float) -> tuple[float, float]:
    """Halting time and angle of eq. (16) (eq. (4) at beta = 1) by DOP853 with events."""

    def rhs(t: float, y: np.ndarray, braking: bool) -> list[float]:
        acc = -beta / w if braking else min(beta, 1.0 - y[1] / w) / w
        return [y[1], acc]

    acc = solve_ivp(rhs, (0, t_switch), [0.0, 0.0], args=(False,), method="DOP853",
                    rtol=1e-12, atol=1e-14)
    stop = lambda t, y, braking: y[1]  # noqa: E731
    stop.terminal = True
    brk = solve_ivp(rhs, (t_switch, t_switch + 10 * w * w / beta + 10), acc.y[:, -1],
                    args=(True,), method="DOP853", events=stop, rtol=1e-12, atol=1e-14)
    return float(brk.t_events[0][0]), float(brk.y_events[0][0][0])


# -- flows and halting, dimensionless --------------------------------------------------------
@pytest.mark.parametrize("beta", BETAS)
def test_acceleration_flow_matches_integration(beta: float, rng: np.random.Generator) -> None:
    # eqs. (5)-(6), (17), (20)-(23) against the ODE (16)
    for w in rng.uniform(0.2, 2.0, 3):
        t = np.sort(rng.uniform(0.0, 4.0, 6))
        sol = solve_ivp(lambda _, y, w=w: [y[1], min(beta, 1.0 - y[1] / w) / w], (0, t[-1]),
                        [0.0, 0.0], t_eval=t, method="DOP853", rtol=1e-12, atol=1e-14)
        angle, rate = tp.acceleration_flow(w, t, beta)
        np.testing.assert_allclose(angle, sol.y[0], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(rate, sol.y[1], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("beta", BETAS)
def test_halting_dimensionless_matches_integration(beta: float,
                                                   rng: np.random.Generator) -> None:
    # eqs. (10)-(11) and (27)-(31) (corrected sign), including the symmetric case t_s < t_l
    for w, ts in zip(rng.uniform(0.2, 2.0, 4), rng.uniform(0.05, 3.0, 4), strict=True):
        t_h, th_h = tp.halting_dimensionless(w, ts, beta)
        t_ref, th_ref = integrate_dimensionless(w, ts, beta)
        assert t_h == pytest.approx(t_ref, rel=1e-9)
        assert th_h == pytest.approx(th_ref, rel=1e-9)


def test_eq31_printed_sign_is_wrong() -> None:
    # seed 002 eq. (31) as printed: ... + (beta w^3/2)(1 - exp(2(1-beta)/beta - 2 t_s/w^2))
    w, ts, beta = 0.6, 1.7, 0.5
    E = np.exp((1 - beta) / beta - ts / w**2)
    printed = w * ts + w**3 * (beta - 1) * E + beta * w**3 / 2 * (1 - E**2)
    _, ref = integrate_dimensionless(w, ts, beta)
    assert abs(printed - ref) > 0.05
    assert float(tp.halting_dimensionless(w, ts, beta)[1]) == pytest.approx(ref, rel=1e-10)


def test_critical_switch_time_lambert_w_beta_1() -> None:
    # (10) = 1  <=>  u + exp(-u) = 1 + 2/w^3 with u = 2 t_s / w^2: u = c + W0(-exp(-c))
    w = np.geomspace(0.05, 20.0, 50)
    c = 1.0 + 2.0 / w**3
    ref = w**2 / 2.0 * (c + lambertw(-np.exp(-c)).real)
    np.testing.assert_allclose(tp.critical_switch_time(w), ref, rtol=1e-12)


@pytest.mark.parametrize("beta", (0.75, 0.5, 0.25))
def test_critical_switch_time_halts_at_unit_stroke(beta: float) -> None:
    # integration with t_s = t_c must halt at theta~ = 1, on both sides of condition (32)
    for w in (0.3, 0.7, 1.5 * tp.symmetric_threshold(beta)):
        ts = float(tp.critical_switch_time(w, beta))
        assert integrate_dimensionless(w, ts, beta)[1] == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("beta", (0.75, 0.5, 0.25))
def test_symmetric_condition_eq32(beta: float) -> None:
    # above the threshold of (32) the unit stroke is current-limited throughout: t_h = 2 t_c
    w_star = tp.symmetric_threshold(beta)
    for w, symmetric in ((1.01 * w_star, True), (0.99 * w_star, False)):
        ts = float(tp.critical_switch_time(w, beta))
        t_ref, _ = integrate_dimensionless(w, ts, beta)
        assert (abs(t_ref - 2 * ts) < 1e-9) is symmetric
        assert (ts <= float(tp.limit_time(w, beta))) is symmetric


# -- dimensional forms through the Motor model -----------------------------------------------
@pytest.mark.parametrize("beta", (1.0, 0.5))
def test_halting_dimensional_matches_motor_simulation(beta: float,
                                                      rng: np.random.Generator) -> None:
    # eqs. (12)-(15): the template as a beanie driven at the edge of Motor.torque_bounds
    for _ in range(3):
        I, xi, P = rng.uniform(0.5, 3.0), rng.uniform(0.05, 0.5), rng.uniform(20, 500)
        w_m, ts = rng.uniform(10, 100), rng.uniform(0.02, 0.3)
        traj = run_to_halt(template_model(I, xi), bang_bang(Motor.from_power(P, w_m, beta),
                                                            t_switch=ts), np.zeros(4), 20.0)
        t_h, th_h = tp.halting(I, P, w_m, ts, xi, beta)
        assert traj.t[-1] == pytest.approx(float(t_h), rel=1e-8)
        assert traj.final_state[0] == pytest.approx(float(th_h), rel=1e-8)
        assert traj.momentum_drift() < 1e-10


def test_halting_beta_1_is_printed_eqs_13_15(rng: np.random.Generator) -> None:
    I, xi, P, w_m, ts = (rng.uniform(0.5, 3, 20), rng.uniform(0.05, 0.5, 20),
                         rng.uniform(20, 500, 20), rng.uniform(10, 100, 20),
                         rng.uniform(0.0, 0.3, 20))
    a = 4 * P / (I * xi * w_m**2)
    t13 = ts + (1 - np.exp(-a * ts)) / a
    th15 = xi * w_m * ts - I * xi**2 * w_m**3 / (8 * P) * (1 - np.exp(-2 * a * ts))
    np.testing.assert_allclose(tp.halting_time(I, P, w_m, ts, xi), t13, rtol=1e-12)
    np.testing.assert_allclose(tp.halting_angle(I, P, w_m, ts, xi), th15, rtol=1e-11,
                               atol=1e-15)


def test_halting_broadcasts() -> None:
    t_h, th = tp.halting(np.ones((3, 1)), 100.0, np.linspace(10, 50, 4), 0.1, 0.2, 0.5)
    assert t_h.shape == th.shape == (3, 4)


def test_eq36_band_is_min_not_product() -> None:
    # the acceleration limit of (36) is min(beta, 1 - theta~'/w)/w (what Motor.torque_bounds
    # gives), not the printed beta (1 - theta~'/w)/w
    motor = Motor.from_output(2.0, 1.0, current_limit=0.5)
    speed = np.array([0.1, 0.3, 0.7])
    hi = -motor.torque_bounds(-speed)[0] / motor.output_stall_torque
    np.testing.assert_allclose(hi, np.minimum(0.5, 1 - speed), rtol=1e-15)
    assert not np.allclose(hi, 0.5 * (1 - speed))


# -- optimal gearing -------------------------------------------------------------------------
def test_optimal_gearing_beta_1_seed_values() -> None:
    g = tp.optimal_gearing(1.0)
    # seed 002 sec. II-B: omega~* ~ 0.74, t~_c* ~ 1.63, K~d/K~p ~ 0.26
    assert g.omega_m == pytest.approx(0.74, abs=0.005)
    assert g.t_switch == pytest.approx(1.63, abs=0.005)
    assert g.kd_over_kp == pytest.approx(0.26, abs=0.005)
    # seed 002 sec. II-A prints theta~_s ~ 0.7: (6) gives 0.820; 0.700 is the *rate* (errata)
    assert g.theta_switch == pytest.approx(0.8198, abs=1e-4)
    assert g.rate_switch == pytest.approx(0.6997, abs=1e-4)
    assert g.t_limit == 0.0


def _stationarity_residual(g: tp.OptimalGearing) -> float:
    """Lagrange condition d(t_h, theta_h)/d(w, t_s) singular at a constrained optimum (sympy)."""
    w, ts = sp.symbols("w t_s", positive=True)
    b = sp.Rational(g.beta).limit_denominator(1000)
    tl = (1 - b) / b * w**2
    E = sp.exp(-(ts - tl) / w**2)
    t_h = ts + w**2 / b * (1 - b * E)
    th_h = w * ts + (b - 1) * w**3 * E - b * w**3 / 2 * (1 - E**2)
    J = sp.Matrix([[t_h.diff(w), t_h.diff(ts)], [th_h.diff(w), th_h.diff(ts)]])
    det = sp.lambdify((w, ts), J.det())(g.omega_m, g.t_switch)
    scale = sp.lambdify((w, ts), abs(J[0, 0] * J[1, 1]) + abs(J[0, 1] * J[1, 0]))(
        g.omega_m, g.t_switch)
    return abs(det) / scale


@pytest.mark.parametrize("beta", BETAS)
def test_optimal_gearing_is_stationary_and_minimal(beta: float) -> None:
    g = tp.optimal_gearing(beta)
    assert g.t_switch > g.t_limit  # the optimum uses the voltage-limited phase
    assert _stationarity_residual(g) < 1e-7
    # neighbours, integrated numerically at their own critical switch, are slower
    for f in (0.9, 1.1):
        w = f * g.omega_m
        t_ref, th_ref = integrate_dimensionless(w, float(tp.critical_switch_time(w, beta)), beta)
        assert th_ref == pytest.approx(1.0, rel=1e-9)
        assert t_ref > g.t_halt + 1e-4
    t_opt, _ = integrate_dimensionless(g.omega_m, g.t_switch, beta)
    assert t_opt == pytest.approx(g.t_halt, rel=1e-9)


def test_power_penalty_of_current_limit() -> None:
    # seed 002 sec. I-A: +53 % at beta = 0.5, "nearly triples" at beta = 0.25
    kp1 = tp.optimal_gearing(1.0).k_p
    assert kp1 == pytest.approx(2.4631, abs=1e-4)
    assert tp.optimal_gearing(0.5).k_p / kp1 == pytest.approx(1.532, abs=1e-3)
    assert tp.optimal_gearing(0.25).k_p / kp1 == pytest.approx(2.825, abs=1e-3)
    # "optimal gear ratio only weakly sensitive, < 5 %": k_s from 1.578 (beta=1) to -> 1.5
    ks = [tp.optimal_gearing(b).k_s for b in (1.0, 0.5, 0.25, 0.05)]
    assert max(ks) / min(ks) - 1 < 0.055
    # the gain ratio grows as beta falls (sec. II-B)
    ratios = [tp.optimal_gearing(b).kd_over_kp for b in BETAS]
    assert np.all(np.diff(ratios) > 0)


def test_required_power_simulated(rng: np.random.Generator) -> None:
    # the optimally geared motor from required_power / optimal_no_load_speed does the task
    for beta in (1.0, 0.5, 0.25):
        I, xi, th, tf = rng.uniform(0.5, 3), rng.uniform(0.05, 0.5), rng.uniform(0.05, 1), 0.2
        P = float(tp.required_power(I, th, tf, xi, beta))
        w_m = float(tp.optimal_no_load_speed(th, tf, xi, beta))
        p = tp.plan(I, th, P, w_m, xi, beta)
        assert p.omega_m == pytest.approx(tp.optimal_gearing(beta).omega_m, rel=1e-12)
        motor = Motor.from_power(P, w_m, beta)
        for ctrl in (bang_bang(motor, t_switch=p.t_switch),
                     bang_bang(motor, theta_switch=p.theta_switch)):  # eq. (33)
            traj = run_to_halt(template_model(I, xi), ctrl, np.zeros(4), 1.0)
            assert traj.t[-1] == pytest.approx(tf, rel=1e-8)
            assert traj.final_state[0] == pytest.approx(th, rel=1e-8)
        assert float(tp.minimum_time(I, th, P, xi, beta)) == pytest.approx(tf, rel=1e-12)


def test_required_power_broadcasts_and_scales() -> None:
    P = tp.required_power(np.array([1.0, 2.0])[:, None], 0.3, np.array([0.1, 0.2, 0.4]), 0.2,
                          np.array([1.0, 0.5, 0.25]))
    assert P.shape == (2, 3)
    np.testing.assert_allclose(P[1] / P[0], 2.0, rtol=1e-14)  # linear in I_d
    base = tp.required_power(1.0, 0.3, 0.2, 0.2)
    assert tp.required_power(1.0, -0.6, 0.4, 0.1) == pytest.approx(base * 4 / 8 * 2, rel=1e-14)


@pytest.mark.parametrize("beta", (1.0, 0.5))
def test_pd_gain_ratio_reproduces_switch(beta: float) -> None:
    # eqs. (34)-(38): a saturated PD with K_d/K_p = (K~d/K~p)/gamma switches at t_c, halts at t_f
    # (for beta < 1 the switch state is on the flow (22)-(23), not "(24)-(25)" as printed)
    I, xi, th, tf = 1.5, 0.2, 0.5, 0.25
    P = float(tp.required_power(I, th, tf, xi, beta))
    w_m = float(tp.optimal_no_load_speed(th, tf, xi, beta))
    p = tp.plan(I, th, P, w_m, xi, beta)
    g = tp.optimal_gearing(beta)
    assert p.kd_over_kp == pytest.approx(g.kd_over_kp * tf / g.t_halt, rel=1e-12)
    motor = Motor.from_power(P, w_m, beta)
    kp = 1e4 * motor.output_stall_torque / th
    traj = run_to_halt(template_model(I, xi), saturated_pd(motor, kp, p.kd_over_kp * kp, th),
                       np.zeros(4), 1.0)
    tau = traj.u[:, 0]
    t_flip = traj.t[np.argmax(tau > 0)]  # first braking sample
    assert t_flip == pytest.approx(p.t_switch, abs=2e-3)
    assert traj.final_state[0] == pytest.approx(th, rel=1e-3)
    assert traj.t[-1] == pytest.approx(tf, rel=1e-2)


# -- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("beta", (0.0, -0.2, 1.5, np.nan))
def test_beta_outside_unit_interval(beta: float) -> None:
    with pytest.raises(InvalidParameterError, match="beta"):
        tp.optimal_gearing(beta)
    with pytest.raises(InvalidParameterError, match="beta"):
        tp.required_power(1.0, 0.1, 0.1, 0.5, beta)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"body_inertia": 0.0}, "body_inertia"), ({"body_inertia": -1.0}, "body_inertia"),
    ({"duration": 0.0}, "duration"), ({"duration": np.array([0.1, -0.1])}, "duration"),
    ({"xi": 0.0}, "xi"), ({"angle": 0.0}, "angle")])
def test_required_power_rejects(kwargs: dict, field: str) -> None:
    args = {"body_inertia": 1.0, "angle": 0.2, "duration": 0.2, "xi": 0.2} | kwargs
    with pytest.raises(InvalidParameterError, match=rf"^{field} "):
        tp.required_power(**args)


def test_halting_rejects_nonpositive_power_and_time() -> None:
    with pytest.raises(InvalidParameterError, match=r"^power "):
        tp.halting_time(1.0, 0.0, 10.0, 0.1)
    with pytest.raises(InvalidParameterError, match=r"^t_switch "):
        tp.halting_angle(1.0, 10.0, 10.0, -0.1)
    with pytest.raises(InvalidParameterError, match=r"^no_load_speed "):
        tp.halting_angle(1.0, 10.0, 0.0, 0.1)


@pytest.mark.parametrize("beta", (1.0, 0.5))
def test_switch_angle_for_suboptimal_gearing(beta: float, rng: np.random.Generator) -> None:
    # eq. (33) for any motor: the event-based switch at plan().theta_switch halts at the target,
    # at the planned halting time; the switch angle moves with the gearing
    I, xi, th, P = 1.2, 0.15, 0.4, 150.0
    for w_m in rng.uniform(5.0, 200.0, 3):
        p = tp.plan(I, th, P, w_m, xi, beta)
        traj = run_to_halt(template_model(I, xi),
                           bang_bang(Motor.from_power(P, w_m, beta), theta_switch=p.theta_switch),
                           np.zeros(4), 10.0)
        assert traj.final_state[0] == pytest.approx(th, rel=1e-8)
        assert traj.t[-1] == pytest.approx(p.t_halt, rel=1e-8)
    lo, hi = (tp.switch_state(w, beta)[0] for w in (0.3, 3.0))
    assert lo > 0.9 and hi < 0.6  # fast motors switch late, slow (high-torque) ones early


@settings(max_examples=40, deadline=None)
@given(st.floats(0.05, 10.0), st.sampled_from((1.0, 0.8, 0.5, 0.2, 0.05)), st.floats(0.01, 50.0))
def test_critical_switch_time_solves_eq31(w: float, beta: float, stroke: float) -> None:
    t_c = tp.critical_switch_time(w, beta, stroke)
    assert float(tp.halting_dimensionless(w, t_c, beta)[1]) == pytest.approx(stroke, rel=1e-12)

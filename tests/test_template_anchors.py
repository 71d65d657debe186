"""Template anchors (I_d, xi) for tails, wheels and limbs, and the template vs the nonlinear tail
(seed 002 sec. I, III-IV eqs. (65)-(68), sec. V).

Oracles: the planar forward dynamics at rest (torque -> body acceleration), momentum summed
from raw CoM positions, seed 002's own equations (65) in its coordinates, quadrature.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from reorient.analysis.anchors import anchor, stroke_anchor
from reorient.analysis.holonomy import body_rotation
from reorient.analysis.template_sim import bang_bang, template_model
from reorient.errors import InvalidTypeError, NotApplicableError, UnrealizableError
from reorient.models.limbs import LimbAssemblage
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.scenarios.template_tail import nonlinear_tail_comparison
from reorient.sim.template import run_to_halt


def test_template_model_is_the_template(rng: np.random.Generator) -> None:
    # I_d theta_dd = -tau and theta_dot = -xi q_dot at zero momentum
    I_d, xi = rng.uniform(0.5, 3), rng.uniform(0.05, 0.6)
    m = template_model(I_d, xi)
    x = np.array([0.3, -1.0, 0.7, -0.7 / xi])
    assert float(m.momentum(x)) == pytest.approx(0.0, abs=1e-14)
    assert m.forward_dynamics(x, 2.5)[2] == pytest.approx(-2.5 / I_d, rel=1e-14)


@pytest.mark.parametrize("model", [
    machairas_quadruped(), PlanarTwoBody.offset_wheel(30, 2, 1.5, 0.24, 0.4),
    PlanarTwoBody.beanie(30, 2, 1.5, 0.24), PlanarTwoBody(10, 0.5, 2, 0.01, 0.2, 0.3)])
def test_planar_anchor_from_dynamics(model: PlanarTwoBody) -> None:
    a = anchor(model)
    q = np.pi / 2  # where mu r l cos q = 0
    acc = model.forward_dynamics(np.array([0.0, q, 0.0, 0.0]), 1.0)
    assert -1.0 / acc[2] == pytest.approx(a.effective_inertia, rel=1e-13)
    assert -float(model.body_rate(q, 1.0)) == pytest.approx(a.xi, rel=1e-13)


def test_limb_anchor_from_raw_positions() -> None:
    # in-phase legs at +-0.4 m: criterion (79) holds; H_b from raw kinematics, theta_t fixed
    legs = LimbAssemblage(30, 2, [0.4, 0.4, -0.4, -0.4], [0.2] * 4, [1.0] * 4, [0.375] * 4,
                          [0.005] * 4)
    a = anchor(legs)
    tb, tr, h = 0.3, 1.1, 1e-6
    masses = np.array([30.0, *legs.limb_masses])

    def pos(tb_: float, tr_: float) -> np.ndarray:
        return np.vstack([legs.body_position(tb_, tr_)[None], legs.limb_positions(tb_, tr_)])

    # theta_b_dot = 1, theta_t_dot = 0  =>  theta_r_dot = -1
    v = (pos(tb + h, tr - h) - pos(tb - h, tr + h)) / (2 * h)
    r = pos(tb, tr)
    H_b = 2.0 + float(np.sum(masses * (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0])))
    assert H_b == pytest.approx(a.effective_inertia, rel=1e-8)
    assert -float(legs.connection(0.7)) == pytest.approx(a.xi, rel=1e-12)
    assert a.eta == pytest.approx(0.0, abs=1e-12)


def test_anchor_rejects_unknown_model() -> None:
    with pytest.raises(InvalidTypeError, match=r"model = .* a model with a template anchor"):
        anchor(Motor.from_output(1.0, 1.0))  # type: ignore[arg-type]


def test_stroke_anchor(rng: np.random.Generator) -> None:
    tail = machairas_quadruped()
    # xi is the mean connection: quadrature of the connection over the stroke
    a = stroke_anchor(tail, 1.2, -0.9)
    ref, _ = quad(lambda q: float(tail.connection(q)), -0.9, 1.2)
    assert a.xi == pytest.approx(abs(ref) / 2.1, rel=1e-12)
    # a tiny stroke about q = pi/2 gives the local anchor
    local = stroke_anchor(tail, np.pi / 2 - 1e-4, np.pi / 2 + 1e-4)
    assert local.xi == pytest.approx(anchor(tail).xi, rel=1e-7)
    assert local.effective_inertia == pytest.approx(anchor(tail).effective_inertia, rel=1e-7)
    # a wheel's connection is constant: any stroke gives the plain anchor
    wheel = PlanarTwoBody.offset_wheel(30, 2, 1.5, 0.24, 0.4)
    w = stroke_anchor(wheel, rng.uniform(-5, 5), 7.0)
    assert w.xi == pytest.approx(anchor(wheel).xi, rel=1e-12)
    assert w.effective_inertia == pytest.approx(anchor(wheel).effective_inertia, rel=1e-12)


# -- template vs the full nonlinear tail ------------------------------------------------------
def test_nonlinear_tail_at_eta_zero_is_exact() -> None:
    c = nonlinear_tail_comparison(0.2, 0.0, 1.5)
    assert abs(c.angle_error) < 1e-8
    assert abs(c.time_error) < 1e-8
    assert c.momentum_drift < 1e-10


def test_nonlinear_tail_error_grows_with_eta_and_stroke() -> None:
    # the table for the report: relative body-angle error of the template, xi = 0.2
    etas, strokes = (0.25, 0.5, 1.0), (0.5, 1.5, 3.0)
    runs = [[nonlinear_tail_comparison(0.2, e, s) for s in strokes] for e in etas]
    err = np.array([[abs(c.angle_error) for c in row] for row in runs])
    assert np.all(np.diff(err, axis=0) > 0) and np.all(np.diff(err, axis=1) > 0)
    assert err[0, 0] < 0.01 and err[-1, -1] > 0.1
    assert not any(c.reverses for row in runs for c in row)
    # eta > 1: the connection reverses on a long stroke, the tail turns the body backwards
    bad = nonlinear_tail_comparison(0.2, 1.5, 1.5)
    assert bad.reverses and bad.angle_error == pytest.approx(-1.0, abs=1e-6)
    assert not nonlinear_tail_comparison(0.2, 1.5, 0.5).reverses
    c = nonlinear_tail_comparison(0.2, 1.0, 1.5, beta=0.5, switch="angle")
    assert c.momentum_drift < 1e-10
    assert abs(c.angle_error) < 0.5


def test_nonlinear_tail_matches_seed002_eq65() -> None:
    # the same run integrated in seed 002's coordinates and torque sign, eq. (65)
    xi, eta, stroke = 0.2, 1.0, 1.5
    model = PlanarTwoBody(2.0, (1 - xi) / xi - eta**2, 2.0, 0.0, eta, 1.0)
    from reorient.analysis import template as tp

    theta_f = xi * stroke
    motor = Motor.from_power(float(tp.required_power(model.d00, theta_f, 1.0, xi)),
                             float(tp.optimal_no_load_speed(theta_f, 1.0, xi)))
    ts = tp.optimal_gearing().switch_fraction
    ctrl = bang_bang(motor, t_switch=ts)
    x0 = np.array([0.0, np.pi / 2 + stroke / 2, 0.0, 0.0])
    traj = run_to_halt(model, ctrl, x0, 3.0)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        x = model.from_seed002(y, "br")
        return model.seed002_dynamics(y, -ctrl(t, x)[0], "br")

    stop = lambda t, y: y[2]  # noqa: E731
    stop.terminal, stop.direction = True, -1
    sol = solve_ivp(rhs, (0, ts), model.to_seed002(x0), method="DOP853", rtol=1e-11, atol=1e-12)
    sol2 = solve_ivp(rhs, (ts, 3.0), sol.y[:, -1], method="DOP853", events=stop, rtol=1e-11,
                     atol=1e-12)
    assert sol2.t_events[0][0] == pytest.approx(traj.t[-1], rel=1e-7)
    assert sol2.y_events[0][0][0] == pytest.approx(traj.final_state[0], rel=1e-7)
    # and the holonomic constraint (7): the body angle is fixed by the tail angle alone
    rot = float(body_rotation(model, x0[1], traj.final_state[1]))
    assert rot == pytest.approx(traj.final_state[0], rel=1e-8)


def test_nonlinear_comparison_rejects_unrealizable() -> None:
    with pytest.raises(UnrealizableError, match="eta"):
        nonlinear_tail_comparison(0.2, 2.5, 1.0)


def _integrate_eq67(xi: float, eta: float, stroke: float, printed_sign: bool
                    ) -> tuple[float, float, float]:
    """Seed 002 eqs. (66)-(68) in (theta~, theta_r, theta~', theta_r'), ' = d/dt~, time-switched
    at t~_c*; returns (t~ at halt or at 3 t~_h*, theta~ there, theta~ at the switch)."""
    from reorient.analysis import template as tp

    g = tp.optimal_gearing()
    w, th_f = g.omega_m, xi * stroke
    k_rhs = (1 - xi) / xi

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        th_r, v, vr = y[1], y[2], y[3]
        c = np.cos(th_r)
        M = np.array([[k_rhs + 1 - 2 * eta * c, 1 - eta * c], [1 - eta * c, 1.0]])
        C = eta * th_f * np.sin(th_r) * np.array([2 * v * vr / th_f + (vr / th_f) ** 2, -v**2])
        if t < g.t_switch:  # (68): printed "1 - xi th_r'/(th_f w)"; th_r' < 0 while accelerating
            tau = (1 - xi * vr / (th_f * w)) / w if printed_sign else \
                (1 - xi * abs(vr) / (th_f * w)) / w
        else:  # braking: printed "+1/w", opposing the motion means -1/w
            tau = 1 / w if printed_sign else -1 / w
        a = np.linalg.solve(M, -C + np.array([0.0, -k_rhs * tau]))
        return np.array([v, vr, a[0], th_f * a[1]])

    stop = lambda t, y: y[2]  # noqa: E731
    stop.terminal, stop.direction = True, -1
    y0 = np.array([0.0, np.pi / 2 + stroke / 2 + np.pi, 0.0, 0.0])  # theta_r = q + pi
    acc = solve_ivp(rhs, (0, g.t_switch), y0, method="DOP853", rtol=1e-11, atol=1e-12)
    brk = solve_ivp(rhs, (g.t_switch, 3 * g.t_halt), acc.y[:, -1], method="DOP853",
                    events=stop, rtol=1e-11, atol=1e-12)
    return float(brk.t[-1]), float(brk.y[0, -1]), float(acc.y[0, -1])


def test_seed002_eqs67_68_dimensionless_tail() -> None:
    # (66)-(67) as printed, with the motor law (68) read with |theta_r'| and braking at -1/w,
    # reproduce the dimensional nonlinear run (time scaled by gamma = t~_h*/t_f, angle by th_f)
    from reorient.analysis import template as tp

    xi, eta, stroke = 0.2, 0.5, 1.5
    c = nonlinear_tail_comparison(xi, eta, stroke)
    t_h, th_h, _ = _integrate_eq67(xi, eta, stroke, printed_sign=False)
    assert t_h / tp.optimal_gearing().t_halt == pytest.approx(1 + c.time_error, rel=1e-7)
    assert th_h == pytest.approx(1 + c.angle_error, rel=1e-7)
    # as printed, the back-EMF term raises the torque with speed and braking accelerates
    t_p, th_p, th_sw_p = _integrate_eq67(xi, eta, stroke, printed_sign=True)
    _, _, th_sw = _integrate_eq67(xi, eta, stroke, printed_sign=False)
    assert th_sw_p > 1.3 * th_sw
    assert t_p == pytest.approx(3 * tp.optimal_gearing().t_halt) and th_p > 2.0


def test_stroke_anchoring_trades_angle_for_time_error() -> None:
    # the stroke-averaged anchor predicts the body angle better on a long stroke, the time worse
    local = nonlinear_tail_comparison(0.2, 0.5, 3.0)
    avg = nonlinear_tail_comparison(0.2, 0.5, 3.0, anchoring="stroke")
    assert abs(avg.angle_error) < 0.3 * abs(local.angle_error)
    assert abs(avg.time_error) > abs(local.time_error)
    assert avg.momentum_drift < 1e-10
    with pytest.raises(NotApplicableError, match="reverses"):
        nonlinear_tail_comparison(0.2, 1.5, 1.5, anchoring="stroke")

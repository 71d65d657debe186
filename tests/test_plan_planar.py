"""The planar planner (reorient.plan) against closed forms and second routes: the motor template's
bang-bang for a wheel at the CoM, the template with stroke anchoring for the planar tail paper's
tail, a quintic stroke of the same peak torque, the minimum-energy cubic, a fine re-simulation
through reorient.simulate and a MuJoCo replay."""

from __future__ import annotations

import numpy as np
import pytest

from reorient.analysis.anchors import stroke_anchor
from reorient.analysis.holonomy import body_rotation
from reorient.analysis.template import plan as template_plan
from reorient.analysis.template_sim import bang_bang
from reorient.control.quintic import Quintic
from reorient.errors import InfeasibleError, InvalidParameterError, InvalidTypeError
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.plan import PlanarTracker, minimum_energy, minimum_time, resimulate
from reorient.plan.planar import FEASIBILITY_TOL, copper_loss, motor_band, planar_dynamics
from reorient.sim.template import run_to_halt

pytest.importorskip("casadi")

WHEEL = PlanarTwoBody.beanie(5.0, 0.1, 0.5, 0.01)
TAIL = machairas_quadruped()
TAIL_MOTOR = Motor.from_output(20.0, 30.0)
TAIL_STOPS = (-2.0, 2.0)


def _wheel_motor(beta: float) -> Motor:
    return Motor.from_output(0.5, 40.0, beta)


@pytest.fixture(scope="module")
def tail_plan():
    # a stroke from the lower stop that needs 98 % of what the stops allow
    target = 0.98 * float(body_rotation(TAIL, -2.0, 2.0))
    return target, minimum_time(TAIL, target, TAIL_MOTOR, q0=-2.0, q_limits=TAIL_STOPS)


@pytest.mark.parametrize("model", [WHEEL, TAIL, PlanarTwoBody.offset_wheel(3.0, 0.2, 1.0, 0.05, 0.3),
                                   PlanarTwoBody(2.0, 0.3, 1.0, 0.02, 0.25, 0.5)])
def test_casadi_dynamics_equal_forward_dynamics(model: PlanarTwoBody) -> None:
    rng = np.random.default_rng(3)
    f = planar_dynamics(model)
    for _ in range(20):
        x = rng.normal(size=4) * [1, 3, 2, 10]
        tau = rng.normal()
        np.testing.assert_allclose(np.asarray(f(x, tau)).ravel(), model.forward_dynamics(x, tau),
                                   rtol=1e-12, atol=1e-12)


def test_band_rows_are_the_motor_torque_bounds() -> None:
    motor = Motor(0.05, 600.0, 12.0, 0.6)
    band, lo, hi = motor_band(motor, 3, 4)
    rng = np.random.default_rng(0)
    w = rng.uniform(-2.5, 2.5, 400) * motor.output_no_load_speed
    tau = rng.uniform(-1.5, 1.5, 400) * motor.output_stall_torque
    t_lo, t_hi = motor.torque_bounds(w)
    for wi, ti, a, b in zip(w, tau, t_lo, t_hi, strict=True):
        rows = np.asarray(band(np.array([0, 0, 0, wi]), ti)).ravel()
        assert bool(np.all((rows >= lo) & (rows <= hi))) == bool(a <= ti <= b)


@pytest.mark.parametrize(("beta", "rel"), [(1.0, 2e-5), (0.8, 1e-5), (0.5, 1e-7)])
def test_wheel_at_com_matches_template_bang_bang(beta: float, rel: float) -> None:
    # wheel at the CoM: I_d theta_dd = -tau, q_dot = -theta_dot / xi exactly (the motor template
    # report, sec. I); the minimum time is the template's bang-bang halting time. This motor has
    # omega~ = 1.38: beta = 1 and 0.8 run onto the torque-speed line (0.8: after the current
    # limit, omega~ < symmetric_threshold = 2.71), beta = 0.5 stays current-limited (eq. (32))
    motor = _wheel_motor(beta)
    tp = template_plan(WHEEL.anchor_inertia, 1.0, motor.rated_power, motor.output_no_load_speed,
                       WHEEL.xi, beta)
    p = minimum_time(WHEEL, 1.0, motor, nodes=80)
    assert p.feasible, p.reason
    assert p.duration == pytest.approx(tp.t_halt, rel=rel)
    assert abs(p.u[:, 0]).max() == pytest.approx(beta * motor.output_stall_torque, rel=1e-6)
    df = p.to_pandas()
    assert {"t", "theta", "q", "tau"} <= set(df.columns)
    assert df["theta"].iloc[-1] == pytest.approx(1.0, abs=1e-9)


def test_wheel_plan_holds_between_points_and_resimulates() -> None:
    motor = _wheel_motor(1.0)
    p = minimum_time(WHEEL, 1.0, motor, nodes=80)
    c = resimulate(p, WHEEL, motor)
    assert c.band_excess < 1e-4  # executed (linear) torque within the band between points
    assert c.quadratic_band_excess > 10 * c.band_excess  # the quadratic overshoots at the switch
    assert abs(c.final_error) < 2e-3 and abs(c.final_joint_rate) < 5e-2
    assert c.trajectory.relative_drift() < 1e-9


def test_tail_with_stops_within_template_error_and_beats_quintic(tail_plan) -> None:
    target, p = tail_plan
    assert p.feasible, p.reason
    q = p.state("q")
    assert q.min() >= TAIL_STOPS[0] - FEASIBILITY_TOL and q.max() <= TAIL_STOPS[1] + FEASIBILITY_TOL
    # the template anchored over the stroke the plan made (stroke_anchor, eqs. (7), (11))
    a = stroke_anchor(TAIL, -2.0, q[-1])
    tp = template_plan(a.effective_inertia, target, TAIL_MOTOR.rated_power,
                       TAIL_MOTOR.output_no_load_speed, a.xi)
    # the template's known error on this tail: its own bang-bang run on the nonlinear tail
    run = run_to_halt(TAIL, bang_bang(TAIL_MOTOR, t_switch=tp.t_switch, direction=-1.0),
                      np.array([0.0, -2.0, 0.0, 0.0]), 3 * tp.t_halt, direction=-1.0)
    known = abs(run.t[-1] / tp.t_halt - 1.0)
    assert p.duration <= tp.t_halt * (1.0 + known)
    # a quintic stroke of the same peak torque: tau = D q_dd + C q_dot scales as 1/T^2 (eq. (9))
    s = np.linspace(0.0, 1.0, 2001)
    qq, qd, qdd = Quintic.rest_to_rest(1.0, -2.0, q[-1])(s)
    D, C, _ = TAIL.reduced_tail_dynamics(qq, qd)
    t_quintic = np.sqrt(np.abs(D * qdd + C * qd).max() / np.abs(p.u).max())
    assert p.duration < 0.9 * t_quintic


def test_tail_plan_resimulated_and_replayed_in_mujoco(tail_plan) -> None:
    from reorient.sim.mujoco import planar_rollout

    target, p = tail_plan
    c = resimulate(p, TAIL, TAIL_MOTOR, TAIL_STOPS)
    assert c.band_excess < 1e-3 and c.stop_excess < 1e-6
    assert abs(c.final_error) < 1e-3
    tracker = PlanarTracker(p, TAIL_MOTOR, kp=40.0, kd=2.0)
    _, x = planar_rollout(TAIL, tracker, p.x[0], p.duration + 0.2, dt=5e-4)
    assert abs(x[-1, 0] - target) < 2e-3
    assert abs(x[-1, 2]) < 1e-2


def test_copper_loss_is_r_i_squared_of_the_datasheet() -> None:
    # V = 24 V, R = 0.8 ohm, k = 0.05 N m/A behind a 9:1 gearbox: i = tau / (k G)
    motor = Motor.from_datasheet(24.0, 0.8, 0.05, 9.0)
    tau = np.linspace(-3.0, 3.0, 7)
    np.testing.assert_allclose(copper_loss(motor, tau), 0.8 * (tau / (0.05 * 9.0)) ** 2, rtol=1e-14)


def test_minimum_energy_is_the_cubic_of_a_linear_system() -> None:
    # wheel at the CoM, band inactive: min integral tau^2 with I theta_dd = -tau rest to rest is
    # the cubic theta = Theta (3 s^2 - 2 s^3); integral tau^2 dt = 12 I^2 Theta^2 / T^3
    motor = _wheel_motor(1.0)
    T, Theta = 3.0, 1.0
    p = minimum_energy(WHEEL, Theta, motor, T, nodes=20)
    assert p.feasible, p.reason
    loss = 12 * WHEEL.body_inertia**2 * Theta**2 / T**3 * motor.output_no_load_speed \
        / motor.output_stall_torque
    assert p.energy == pytest.approx(loss, rel=1e-8)
    s = p.t / T
    np.testing.assert_allclose(p.state("theta"), Theta * (3 * s**2 - 2 * s**3), atol=1e-8)
    # shorter than the minimum time: flagged, never a plan that breaks its limits
    t_min = minimum_time(WHEEL, Theta, motor, nodes=40).duration
    bad = minimum_energy(WHEEL, Theta, motor, 0.9 * t_min, nodes=40)
    assert not bad.feasible and "IPOPT" in bad.reason
    near = minimum_energy(WHEEL, Theta, motor, 1.05 * t_min, nodes=40)
    assert near.feasible and near.energy > 12 * WHEEL.body_inertia**2 / (1.05 * t_min) ** 3 \
        * motor.output_no_load_speed / motor.output_stall_torque


def test_warm_start_replan_is_faster() -> None:
    first = minimum_time(TAIL, -0.3, TAIL_MOTOR, q0=-1.0, q_limits=TAIL_STOPS)
    again = minimum_time(TAIL, -0.31, TAIL_MOTOR, q0=-1.0, q_limits=TAIL_STOPS, warm_start=first)
    cold = minimum_time(TAIL, -0.31, TAIL_MOTOR, q0=-1.0, q_limits=TAIL_STOPS)
    assert again.feasible and cold.feasible
    assert again.duration == pytest.approx(cold.duration, rel=1e-6)
    assert again.stats.iterations < cold.stats.iterations
    # the warm solver is built by the first warm re-plan only; the cold NLP is reused
    later = minimum_time(TAIL, -0.32, TAIL_MOTOR, q0=-1.0, q_limits=TAIL_STOPS, warm_start=again)
    assert later.feasible and later.stats.build_time == 0.0 and cold.stats.build_time == 0.0


def test_nonzero_momentum_keeps_the_joint_at_rest_at_both_ends() -> None:
    motor = _wheel_motor(1.0)
    h0 = 0.05
    p = minimum_time(WHEEL, 1.0, motor, h0=h0, nodes=60)
    assert p.feasible, p.reason
    np.testing.assert_allclose(WHEEL.momentum(p.x), h0, atol=1e-6)
    assert p.x[-1, 3] == pytest.approx(0.0, abs=1e-9) and p.x[-1, 0] == pytest.approx(1.0)
    # drifting with the momentum helps: faster than at rest
    assert p.duration < minimum_time(WHEEL, 1.0, motor, nodes=60).duration


def test_bad_input() -> None:
    motor = _wheel_motor(1.0)
    with pytest.raises(InvalidParameterError, match="q_limits"):
        minimum_time(TAIL, 0.1, TAIL_MOTOR, q_limits=(1.0, -1.0))
    with pytest.raises(InvalidParameterError, match="q0"):
        minimum_time(TAIL, 0.1, TAIL_MOTOR, q0=3.0, q_limits=TAIL_STOPS)
    with pytest.raises(InfeasibleError, match=r"best attitude reached is -0\.4899"):
        minimum_time(TAIL, -0.6, TAIL_MOTOR, q0=-2.0, q_limits=TAIL_STOPS)
    with pytest.raises(InvalidTypeError, match="motors"):
        minimum_time(WHEEL, 1.0, 3.0)
    with pytest.raises(InvalidTypeError, match="model"):
        minimum_time("cat", 1.0, motor)
    short = minimum_time(WHEEL, 1.0, motor, nodes=40, max_duration=0.5)
    assert not short.feasible and "duration bound 0.5" in short.reason


def test_plot_draws_the_plan(tail_plan) -> None:
    import matplotlib

    matplotlib.use("Agg")
    _, p = tail_plan
    top, bottom = p.plot()
    theta = top.get_lines()[1].get_ydata()  # the collocation points of theta
    np.testing.assert_allclose(theta, np.degrees(p.state("theta")), rtol=1e-15)
    np.testing.assert_allclose(bottom.get_lines()[1].get_ydata(), p.u[:, 0], rtol=1e-15)
    assert "feasible" in p.summary()

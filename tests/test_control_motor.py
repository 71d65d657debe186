"""Motor-limited control: saturation, peak demands, bang-bang and saturated PD (seed 002 sec. I-II)."""

from __future__ import annotations

import numpy as np
import pytest

from reorient.control import (
    BodyAngleController,
    EventSwitchedBangBang,
    MotorLimited,
    Quintic,
    TimeSwitchedBangBang,
    body_at_rest,
    motor_peaks,
    motor_power,
    saturated_pd,
)
from reorient.errors import InvalidParameterError
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.sim.core import Status, simulate

# tail hinged at the body CoM: I0 theta_dd = -tau (seed 001 eq. (4)), the template of seed 002
M0, I0, M1, L = 30.0, 2.0, 1.5, 0.4
MOTOR = Motor.from_output(stall_torque=20.0, no_load_speed=30.0)


def _within_band(motor: Motor, tau: np.ndarray, speed: np.ndarray) -> bool:
    lo, hi = motor.torque_bounds(speed)
    tol = 1e-12 * motor.output_stall_torque
    return bool(np.all(tau >= lo - tol) and np.all(tau <= hi + tol))


def _template(t_s: float) -> tuple[float, float, float]:
    """Switch angle, halting angle, halting time of the r = 0 tail under bang-bang.

    Derived here from the raw parameters: zero momentum gives q_dot = -theta_dot / xi with
    xi = mu l^2 / (I0 + mu l^2), so the motor line reads theta_dd = a (1 - theta_dot / w),
    a = tau_s / I0, w = xi omega_0; braking at -a. Then theta_dot = w (1 - exp(-a t / w)).
    """
    mu = M0 * M1 / (M0 + M1)
    xi = mu * L**2 / (I0 + mu * L**2)
    a, w = MOTOR.output_stall_torque / I0, xi * MOTOR.output_no_load_speed
    decay = np.exp(-a * t_s / w)
    w_s = w * (1.0 - decay)
    th_s = w * t_s - w**2 / a * (1.0 - decay)
    th_h, t_h = th_s + w_s**2 / (2.0 * a), t_s + w_s / a
    # the same numbers from seed 002 eqs. (13) and (15) with P = tau_s omega_0 / 4, I_b = I0
    P, wm = MOTOR.rated_power, MOTOR.output_no_load_speed
    assert t_h == pytest.approx(t_s + I0 * xi * wm**2 / (4 * P)
                                * (1 - np.exp(-4 * P * t_s / (I0 * xi * wm**2))), rel=1e-12)
    assert th_h == pytest.approx(xi * wm * t_s - I0 * xi**2 * wm**3 / (8 * P)
                                 * (1 - np.exp(-8 * P * t_s / (I0 * xi * wm**2))), rel=1e-12)
    return th_s, th_h, t_h


def test_time_switched_bang_bang_matches_the_template_flow() -> None:
    model = PlanarTwoBody.tail_at_com(M0, I0, M1, L)
    t_s = 0.05
    _, th_h, t_h = _template(t_s)
    # the adaptive integrator resolves the switch (fixed-step RK4 straddles it: O(dt) error)
    traj = simulate(model, TimeSwitchedBangBang(MOTOR, t_s), [0, 0, 0, 0], 1.0, dt=1e-3,
                    integrator="adaptive", events=[body_at_rest()])
    assert traj.status is Status.EVENT
    assert traj.t[-1] == pytest.approx(t_h, rel=1e-8)
    assert traj.state("theta")[-1] == pytest.approx(th_h, rel=1e-8)
    assert _within_band(MOTOR, traj.u[:, 0], traj.state("q_dot"))


def test_event_switch_at_the_template_angle_reproduces_the_time_switch() -> None:
    model = PlanarTwoBody.tail_at_com(M0, I0, M1, L)
    t_s = 0.05
    th_s, th_h, t_h = _template(t_s)
    traj = simulate(model, EventSwitchedBangBang(MOTOR, th_s), [0, 0, 0, 0], 1.0, dt=1e-3,
                    integrator="adaptive", events=[body_at_rest()])
    assert traj.t[-1] == pytest.approx(t_h, rel=1e-8)
    assert traj.state("theta")[-1] == pytest.approx(th_h, rel=1e-8)


def test_bang_bang_in_the_negative_direction_mirrors() -> None:
    model = PlanarTwoBody.tail_at_com(M0, I0, M1, L)
    _, th_h, _ = _template(0.04)
    traj = simulate(model, TimeSwitchedBangBang(MOTOR, 0.04, direction=-1.0), [0, 0, 0, 0], 1.0,
                    dt=1e-3, integrator="adaptive", events=[body_at_rest(-1.0)])
    assert traj.state("theta")[-1] == pytest.approx(-th_h, rel=1e-8)
    assert _within_band(MOTOR, traj.u[:, 0], traj.state("q_dot"))


def test_current_limited_bang_bang_has_three_phases() -> None:
    # seed 002 eqs. (16)-(25), derived here: constant torque beta tau_s until the motor line
    # takes over at theta_dot = (1 - beta) w (eq. 20), then the line, then braking at beta a
    beta, t_s = 0.5, 0.4  # t_l = 0.31 s here
    motor = Motor.from_output(20.0, 30.0, current_limit=beta)
    model = PlanarTwoBody.tail_at_com(M0, I0, M1, L)
    mu = M0 * M1 / (M0 + M1)
    xi = mu * L**2 / (I0 + mu * L**2)
    a, w = motor.output_stall_torque / I0, xi * motor.output_no_load_speed
    t_l = (1.0 - beta) * w / (beta * a)
    assert t_l < t_s
    th_l = 0.5 * beta * a * t_l**2
    decay = np.exp(-a * (t_s - t_l) / w)
    w_s = w * (1.0 - beta * decay)
    th_s = th_l + w * (t_s - t_l) - beta * w**2 / a * (1.0 - decay)
    th_h, t_h = th_s + w_s**2 / (2.0 * beta * a), t_s + w_s / (beta * a)
    traj = simulate(model, TimeSwitchedBangBang(motor, t_s), [0, 0, 0, 0], 1.0, dt=1e-3,
                    integrator="adaptive", events=[body_at_rest()])
    assert traj.t[-1] == pytest.approx(t_h, rel=1e-8)
    assert traj.state("theta")[-1] == pytest.approx(th_h, rel=1e-8)
    tau = traj.u[:, 0]
    assert np.abs(tau).max() == pytest.approx(beta * 20.0, rel=1e-12)
    assert _within_band(motor, tau, traj.state("q_dot"))


def test_saturated_pd_settles_and_reports_saturation() -> None:
    model = machairas_quadruped()
    theta_f = np.radians(10.0)
    ctrl = saturated_pd(MOTOR, kp=2000.0, kd=100.0, theta_final=theta_f)
    traj = simulate(model, ctrl, [0, 0, 0, 0], 1.0, dt=2e-4)
    assert traj.state("theta")[-1] == pytest.approx(theta_f, abs=1e-4)
    report = ctrl.saturation(traj)
    assert report.ever and 0.0 < report.fraction < 0.5
    assert report.peak_excess > 10.0  # the raw PD asks Kp theta_f = 349 N m at t = 0
    assert _within_band(MOTOR, traj.u[:, 0], traj.state("q_dot"))
    np.testing.assert_allclose(report.applied, traj.u[:, 0], atol=1e-12)


def test_motor_limited_tracking_saturates_and_degrades() -> None:
    model = machairas_quadruped()
    ref = Quintic.rest_to_rest(0.15, 0.0, np.radians(3.0))
    inner = BodyAngleController(model, ref, 400.0, 40.0)
    weak = Motor.from_output(stall_torque=12.0, no_load_speed=8.0)  # task needs 13.8 N m, 4.2 rad/s
    ctrl = MotorLimited(inner, weak)
    traj = simulate(model, ctrl, [0, 0, 0, 0], 0.15, dt=5e-4)
    report = ctrl.saturation(traj)
    assert report.ever and report.duration > 0.0
    assert _within_band(weak, traj.u[:, 0], traj.state("q_dot"))
    assert np.abs(traj.state("theta") - ref(traj.t)[0]).max() > 1e-4
    strong = MotorLimited(inner, Motor.from_output(stall_torque=100.0, no_load_speed=100.0))
    free = simulate(model, strong, [0, 0, 0, 0], 0.15, dt=5e-4)
    assert not strong.saturation(free).ever
    unlimited = simulate(model, inner, [0, 0, 0, 0], 0.15, dt=5e-4)
    np.testing.assert_array_equal(free.x, unlimited.x)


def test_motor_power_is_the_rate_of_kinetic_energy_from_raw_kinematics() -> None:
    # independent route: E from the positions of both CoMs (finite-differenced) and the spins
    model = PlanarTwoBody(30.0, 2.0, 1.5, 0.02, 0.3, 0.4)
    ref = Quintic.rest_to_rest(0.15, 0.0, np.radians(3.0))
    traj = simulate(model, BodyAngleController(model, ref, 400.0, 40.0), [0, 0.2, 0, 0], 0.15,
                    dt=1e-4)
    th, q = traj.state("theta"), traj.state("q")
    pos = model.positions(th, q)
    v_b = np.gradient(pos["body"], traj.t, axis=0)
    v_a = np.gradient(pos["appendage"], traj.t, axis=0)
    w_b = traj.state("theta_dot")
    w_a = w_b + traj.state("q_dot")
    E = 0.5 * (30.0 * np.sum(v_b**2, 1) + 1.5 * np.sum(v_a**2, 1) + 2.0 * w_b**2 + 0.02 * w_a**2)
    dE = np.gradient(E, traj.t)
    P = motor_power(traj)
    np.testing.assert_allclose(dE[3:-3], P[3:-3], atol=2e-4 * np.abs(P).max())
    peaks = motor_peaks(traj)
    assert peaks.peak_power == pytest.approx(np.abs(P).max())
    assert peaks.peak_speed == pytest.approx(np.abs(traj.state("q_dot")).max())
    assert peaks.peak_torque == pytest.approx(np.abs(traj.u[:, 0]).max())


def test_invalid_switched_parameters_raise() -> None:
    with pytest.raises(InvalidParameterError, match=r"direction = 0\.5 is invalid: must be"):
        TimeSwitchedBangBang(MOTOR, 0.1, direction=0.5)
    with pytest.raises(InvalidParameterError, match=r"t_switch = -0\.1 is invalid: must be >= 0"):
        TimeSwitchedBangBang(MOTOR, -0.1)
    with pytest.raises(InvalidParameterError, match=r"kd = -1\.0 is invalid"):
        saturated_pd(MOTOR, 1.0, -1.0, 0.1)

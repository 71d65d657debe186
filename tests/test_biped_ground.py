"""The wheeled biped on the ground: rolling-constraint dynamics, LQR linearisation, balance in
MuJoCo with wheel-floor contact against the rolling model, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from reorient.control.balance import (
    BalanceController,
    FlightPostureController,
    KneeStroke,
    lqr_gain,
)
from reorient.errors import InvalidParameterError
from reorient.models.biped import (
    BipedParams,
    FlightModel,
    WheelParams,
    absolute_angles,
    centroidal_momentum_map,
)
from reorient.models.biped_ground import RollingStance, posture_joints, upright_posture
from reorient.scenarios import biped_balance
from reorient.scenarios.biped import default_motors
from reorient.scenarios.biped_ground import BalanceOptions
from reorient.sim.mujoco_ground import GroundChain, ground_mjcf

P, W = BipedParams.default(), WheelParams.default()
MODEL = RollingStance(P, W)
POSTURE = upright_posture(P, 1.0)


def _sympy_stance(params: BipedParams, wheel: WheelParams, g: float):
    """Lagrangian of the constrained robot written from scratch: wheel angle th0 and joints
    th1..3, axle at ``(-r th0, r)``, link ``k`` CoM from the raw chain geometry. Returns
    numeric ``(M(s), h(s, s_dot))`` of ``M s_dd + h = [0, tau]``."""
    s = sp.symbols("s0:4")
    sd = sp.symbols("sd0:4")
    r = wheel.radius
    phi = [s[0] + s[1], s[0] + s[1] + s[2], s[0] + s[1] + s[2] + s[3]]
    e = [sp.Matrix([-sp.sin(p), sp.cos(p)]) for p in phi]
    axle = sp.Matrix([-r * s[0], r])
    knee = axle + params.l1 * e[0]
    hip = knee + params.l2 * e[1]
    coms = [axle + params.x1c * e[0], knee + params.x2c * e[1], hip + params.l3 * e[2]]
    masses = [params.m1, params.m2, params.m3]
    inertias = [params.I1, params.I2, params.I3]

    def rate(expr):
        return sum(sp.diff(expr, s[i]) * sd[i] for i in range(4))

    v_axle = axle.applyfunc(rate)
    T = wheel.mass * (v_axle.T * v_axle)[0] / 2 + wheel.inertia * sd[0] ** 2 / 2
    V = 0
    for m, I, c, p in zip(masses, inertias, coms, phi, strict=True):
        v = c.applyfunc(rate)
        T += m * (v.T * v)[0] / 2 + I * rate(p) ** 2 / 2
        V += m * g * c[1]
    L = T - V
    M = sp.Matrix(4, 4, lambda i, j: sp.diff(L, sd[i], sd[j]))
    dLdv = [sp.diff(L, sd[i]) for i in range(4)]
    h = sp.Matrix([sum(sp.diff(dLdv[i], s[j]) * sd[j] for j in range(4)) - sp.diff(L, s[i])
                   for i in range(4)])
    return sp.lambdify([s, sd], M, "numpy"), sp.lambdify([s, sd], h, "numpy")


def test_rolling_dynamics_match_a_sympy_lagrangian_of_the_constrained_robot():
    M_f, h_f = _sympy_stance(P, W, MODEL.gravity)
    rng = np.random.default_rng(3)
    for _ in range(5):
        s, sd = rng.uniform(-1.5, 1.5, 4), rng.uniform(-4.0, 4.0, 4)
        mass, bias = MODEL.terms(s, sd)
        np.testing.assert_allclose(mass, np.array(M_f(s, sd), dtype=float), rtol=0, atol=1e-12)
        np.testing.assert_allclose(bias, np.array(h_f(s, sd), dtype=float).ravel(), rtol=0,
                                   atol=1e-10)
        np.testing.assert_allclose(MODEL.gravity_force(s), np.array(h_f(s, 0 * sd), float).ravel(),
                                   rtol=0, atol=1e-10)


def test_state_stays_on_the_constraint_and_contact_force_is_newtons_law():
    """x0_dot = -r theta0_dot and y0 = r are kept; (F, N) equal the rate of the robot's linear
    momentum (the centroidal map, differentiated along the flow) plus its weight."""
    rng = np.random.default_rng(5)
    total = W.mass + P.m1 + P.m2 + P.m3
    for _ in range(4):
        x = MODEL.state(rng.uniform(-0.6, 0.6, 4), rng.uniform(-3.0, 3.0, 4))
        u = rng.uniform(-5.0, 5.0, 3)
        xd = MODEL.forward_dynamics(x, u)
        assert xd[1] == 0.0 and xd[7] == 0.0
        assert xd[6] == pytest.approx(-W.radius * xd[8], abs=1e-12)

        def p(z):
            return centroidal_momentum_map(P, W, z[3:6], z[2])[:2] @ z[6:]

        eps = 1e-6
        dp = (p(x + eps * xd) - p(x - eps * xd)) / (2 * eps)
        np.testing.assert_allclose(MODEL.contact_force(x, u), dp + np.array([0.0, total * MODEL.gravity]),
                                   rtol=0, atol=1e-5)


def test_upright_posture_puts_the_com_over_the_axle_and_holds_at_rest():
    for knee, torso in [(1.0, 0.0), (1.6, 0.2), (0.5, -0.1)]:
        phi = upright_posture(P, knee, torso)
        assert phi[1] - phi[0] == pytest.approx(knee) and phi[2] == torso
        s = np.concatenate([[0.3], posture_joints(phi, 0.3)])
        x = MODEL.state(s, np.zeros(4))
        assert MODEL.center_of_mass(x)[0] == pytest.approx(x[0], abs=1e-14)
        acc = MODEL.forward_dynamics(x, MODEL.holding_torque(s))[6:]
        np.testing.assert_allclose(acc, 0.0, atol=1e-12)


@pytest.mark.parametrize("knee", [1.0, 2.0])
def test_linearization_matches_a_numeric_jacobian(knee):
    lin = MODEL.linearize(upright_posture(P, knee))

    def f(z, u):
        xd = MODEL.forward_dynamics(MODEL.state(z[:4], z[4:]), u)
        return np.concatenate([xd[2:6], xd[8:12]])

    z0, eps = np.concatenate([lin.s, np.zeros(4)]), 1e-6
    A = np.column_stack([(f(z0 + eps * e, lin.tau) - f(z0 - eps * e, lin.tau)) / (2 * eps)
                         for e in np.eye(8)])
    B = np.column_stack([(f(z0, lin.tau + eps * e) - f(z0, lin.tau - eps * e)) / (2 * eps)
                         for e in np.eye(3)])
    np.testing.assert_allclose(lin.A, A, rtol=0, atol=1e-6 * np.abs(lin.A).max())
    np.testing.assert_allclose(lin.B, B, rtol=0, atol=1e-6 * np.abs(lin.B).max())
    # an inverted pendulum: open loop unstable, LQR closed loop stable, Riccati residual zero
    assert np.max(np.linalg.eigvals(lin.A).real) > 1.0
    K = lqr_gain(lin)
    assert np.max(np.linalg.eigvals(lin.A - lin.B @ K).real) < 0.0


def test_balance_torques_stay_in_the_motor_bands():
    ctrl = BalanceController(MODEL, POSTURE, default_motors())
    rng = np.random.default_rng(11)
    for _ in range(20):
        x = MODEL.state(ctrl.linearization.s + rng.normal(0, 0.5, 4), rng.normal(0, 20.0, 4))
        tau = ctrl(0.0, x)
        for m, t, w in zip(default_motors(), tau, x[9:12], strict=True):
            lo, hi = m.torque_bounds(w)
            assert min(lo, hi) - 1e-12 <= t <= max(lo, hi) + 1e-12


def test_wheel_speed_command_drives_at_that_speed():
    ctrl = BalanceController(MODEL, POSTURE, default_motors(), speed=0.5)
    from reorient.sim.core import simulate

    traj = simulate(MODEL, ctrl, MODEL.state(ctrl.linearization.s, np.zeros(4)), 4.0, dt=2e-3,
                    control_period=2e-3, drift_tol=math.inf)
    assert traj.x[-1, 6] == pytest.approx(0.5, abs=0.02)
    assert abs(MODEL.torso_pitch(traj.x[-1])) < math.radians(1.0)


def test_knee_stroke_rates_are_the_time_derivatives_of_its_pitches():
    stroke = KneeStroke(2.0, 0.4, 0.2, torso_slope=-0.2)
    for t in (0.05, 0.1, 0.15):
        phi, rate, acc = stroke.pitches(P, t)
        h = 1e-5
        lo, hi = stroke.pitches(P, t - h), stroke.pitches(P, t + h)
        np.testing.assert_allclose(rate, (hi[0] - lo[0]) / (2 * h), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(acc, (hi[1] - lo[1]) / (2 * h), rtol=1e-4, atol=1e-3)
        x = MODEL.state(np.concatenate([[0.0], posture_joints(tuple(phi))]), np.zeros(4))
        assert MODEL.center_of_mass(x)[0] == pytest.approx(0.0, abs=1e-14)


def test_flight_pitch_jacobian_gives_the_link_rates():
    """phi_dot = J q_dot + 1 L / A_0 at random free-flight states (L from the centroidal map)."""
    fm = FlightModel(P, W)
    ctrl = FlightPostureController(fm, POSTURE, default_motors())
    rng = np.random.default_rng(2)
    for _ in range(4):
        x = np.concatenate([[0, 0.3], rng.uniform(-1, 1, 4), rng.uniform(-3, 3, 6)])
        J, phi_dot = ctrl.pitch_jacobian(x)
        row = centroidal_momentum_map(P, W, x[3:6], x[2])[2]
        np.testing.assert_allclose(phi_dot, absolute_angles(x[9:12], x[8]), atol=1e-14)
        np.testing.assert_allclose(J @ x[9:12] + fm.momentum(x) / row[2], phi_dot, atol=1e-12)


# ---------------------------------------------------------------------------------------
# MuJoCo with contact


def test_mujoco_contact_model_has_a_cylinder_wheel_on_a_plane():
    import mujoco

    m = mujoco.MjModel.from_xml_string(ground_mjcf(FlightModel(P, W), friction=0.8))
    types = {m.geom(i).name: int(m.geom_type[i]) for i in range(m.ngeom)}
    assert types == {"floor": int(mujoco.mjtGeom.mjGEOM_PLANE),
                     "wheel_tyre": int(mujoco.mjtGeom.mjGEOM_CYLINDER)}
    assert m.geom("wheel_tyre").size[0] == W.radius
    assert m.geom("floor").friction[0] == 0.8 and int(m.geom("floor").condim[0]) == 3
    # the tyre adds no mass: the wheel body keeps the description's mass and inertia
    assert m.body("wheel").mass[0] == pytest.approx(W.mass, rel=1e-15)


def test_balance_after_a_push_agrees_with_the_rolling_model_within_a_degree():
    """Push 2 rad/s (inside the friction cone: the rolling model never asks |F| > mu N): over
    2 s the torso pitch in MuJoCo with contact stays within 1 deg of the rolling model's, and
    the floor's reaction in MuJoCo carries the weight at the end."""
    res = biped_balance(push=2.0)
    assert res.recovered
    assert res.friction_ratio < 1.0
    assert res.model_agreement < math.radians(1.0)
    assert res.max_pitch_error > math.radians(3.0)  # the push did move the torso
    fm = FlightModel(P, W)
    x, u = res.trajectory.x[-1], res.trajectory.u[-1]
    force = GroundChain(fm).contact_force(x, u)
    assert force[1] == pytest.approx((W.mass + P.m1 + P.m2 + P.m3) * fm.gravity, rel=0.02)
    np.testing.assert_allclose(force, MODEL.contact_force(x, u), atol=0.02 * force[1])


def test_a_large_push_is_not_recovered():
    res = biped_balance(push=15.0, duration=1.0)
    assert not res.recovered


def test_bad_input_names_the_field():
    with pytest.raises(InvalidParameterError) as err:
        WheelParams(mass=0.6, inertia=0.004, radius=0.0)
    assert err.value.field == "radius"
    with pytest.raises(InvalidParameterError) as err:
        BalanceOptions(friction=0.0)
    assert err.value.field == "friction"
    with pytest.raises(InvalidParameterError) as err:
        ground_mjcf(FlightModel(P, W), friction=-1.0)
    assert err.value.field == "friction"
    with pytest.raises(InvalidParameterError) as err:
        biped_balance(knee=3.0)  # beyond the knee range
    assert err.value.field == "posture"
    with pytest.raises(InvalidParameterError) as err:
        MODEL.linearize((0.0, 0.5, 0.0))  # CoM not over the axle
    assert err.value.field == "posture"

"""QP reorientation controller: fast model path, exact 2-variable solver, limits, servo.

Oracles: the model's own numpy kernel (for the fitted fast path), an exhaustive
active-set enumeration written here with numpy, and general QP solvers (DAQP, ProxQP via
qpsolvers) at tight tolerance.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import qpsolvers
from scipy.spatial.transform import Rotation

from reorient.control import qp as qp_module
from reorient.control.motor_limits import torque_band
from reorient.control.qp import (
    RateServo,
    ReorientationQP,
    reference_rate,
    solve_qp2,
)
from reorient.errors import InfeasibleError, InvalidParameterError, SingularityError
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.motor import Motor
from reorient.rotations import euler_to_matrix
from support import physical_moments, random_qp


def _random_params(rng, isotropic_wheels: bool) -> HybridParams:
    Rb = Rotation.random(random_state=rng).as_matrix()
    I_W = physical_moments(rng, 1e-5, 3e-4)
    if isotropic_wheels:  # I_xx = I_zz, and I_yy <= 2 I_xx for a real wheel
        I_W[2] = I_W[0]
        I_W[1] = rng.uniform(0.2, 2.0) * I_W[0]
    return HybridParams(
        body_mass=rng.uniform(0.5, 3.0), body_inertia=Rb @ np.diag(physical_moments(rng, 5e-3, 5e-2))
        @ Rb.T, tail_mass=rng.uniform(0.05, 0.5), wheel_mass=rng.uniform(0.02, 0.2),
        wheel_inertia=I_W, l_B=rng.uniform(0, 0.2), l_T=rng.uniform(0.1, 0.4),
        a=rng.uniform(-0.2, 0.2), b=rng.uniform(-0.2, 0.2), c=rng.uniform(-0.05, 0.05),
        d=rng.uniform(-0.1, 0.1), tail_inertia=np.diag(physical_moments(rng, 0.0, 1e-3)))


@pytest.mark.parametrize("isotropic", [True, False])
def test_fast_path_matches_model_kernel(rng, isotropic):
    # J = -(A Q)^-1 B (seed 000, eq. 13) and c = (A Q)^-1 h^B from the fitted table
    for _ in range(4):
        model = HybridTailWheel(_random_params(rng, isotropic))
        qp = ReorientationQP(model)
        for _ in range(5):
            theta = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
            phi, h = rng.uniform(-3, 3, 2), rng.normal(size=3) * 0.05
            J, c = qp.jacobian(theta, phi, h)
            A, _ = model.momentum_matrices(phi)
            assert np.abs(J - model.jacobian(theta, phi)).max() < 1e-12 * np.abs(J).max()
            c_ref = np.linalg.solve(A @ model.euler_rate_map(theta), h)
            assert np.allclose(c, c_ref, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("isotropic", [True, False])
def test_mass_table_kernel_matches_model_mass_matrix(rng, isotropic):
    # the compiled coef @ basis(phi) against the model's numpy kernel, wheel angles far out too
    iu = np.triu_indices(5)
    for _ in range(4):
        model = HybridTailWheel(_random_params(rng, isotropic))
        qp = ReorientationQP(model)
        for _ in range(10):
            phi = np.array([rng.uniform(-200, 200), rng.uniform(-np.pi, np.pi)])
            ref = model.mass_matrix(phi)[iu]
            got = qp_module._mass_entries(qp._coef, *phi)
            assert np.abs(got - ref).max() < 1e-12 * np.abs(ref).max()


def _rows(qp, theta, phi, phi_dot, ref, h, u_prev, relax):
    """The step's QP from the Python side: assembly kernel on the model's own matrix."""
    M = np.ascontiguousarray(qp.model.mass_matrix(phi))
    status, H, f, lb, ub, G, glo, ghi, _ = qp_module._assemble(
        M, qp._consts, qp._groups, qp_module.EULER, theta[1], theta[2], np.asarray(ref, float),
        np.asarray(h, float), np.asarray(phi, float), np.asarray(phi_dot, float),
        np.asarray(u_prev, float), relax, np.empty(qp_module.work_size(2)[0]))
    assert status == qp_module.STATUS_OK
    return H[0, 0], H[0, 1], H[1, 1], f[0], f[1], qp_module._rows2(lb, ub, G, glo, ghi)


def test_step_kernel_equals_assembly_and_solver_for_any_number_types(rng):
    # solve() is one compiled call (table, assembly, exact solve); it equals the assembly on
    # the model's own numpy mass matrix + solve_qp2, and lists, tuples, arrays, numpy scalars
    # and ints all give the same command
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model)
    n_solved = {False: 0, True: 0}
    for _ in range(50):
        args = (rng.uniform(-1, 1, 3), np.array([rng.uniform(-50, 50), rng.uniform(-1, 1)]),
                rng.uniform(-20, 20, 2), rng.normal(size=3), rng.normal(size=3) * 0.02,
                rng.normal(size=2))
        for relax in (False, True):
            try:
                u = qp.solve(*args, relax_torque=relax)
            except InfeasibleError:
                with pytest.raises(InfeasibleError, match="no common point"):
                    solve_qp2(*_rows(qp, *args, relax))
                continue
            n_solved[relax] += 1
            ref = solve_qp2(*_rows(qp, *args, relax))
            assert np.allclose(u, ref, rtol=0, atol=1e-10 * (1 + np.abs(ref).max()))
            assert qp.solve(*(a.tolist() for a in args), relax_torque=relax) == u
            assert qp.solve(*(tuple(a) for a in args), relax_torque=np.bool_(relax)) == u
    ints = ([0, 0, 0], [0, 0], [0, 0], [0, -1, 1], [0, 0, 0], [0, 0])
    assert qp.solve(*ints) == qp.solve(*([float(v) for v in a] for a in ints))
    assert min(n_solved.values()) >= 40, n_solved  # the comparisons are not all skipped


# --- the 2-variable solver against solver-independent references -----------------------
def _exhaustive(H, f, G, g):
    """Minimum of 1/2 u'Hu + f'u over the feasible candidates of every active set <= 2."""
    best, best_u = np.inf, None
    for size in (0, 1, 2):
        for S in itertools.combinations(range(len(g)), size):
            S = list(S)
            K = np.zeros((2 + size, 2 + size))
            K[:2, :2], K[:2, 2:], K[2:, :2] = H, G[S].T, G[S]
            try:
                sol = np.linalg.solve(K, np.concatenate([-f, g[S]]))
            except np.linalg.LinAlgError:
                continue
            u = sol[:2]
            if np.all(G @ u <= g + 1e-9 * (1 + np.abs(g))):
                val = 0.5 * u @ H @ u + f @ u
                if val < best - 1e-15:
                    best, best_u = val, u
    return best_u


def _n_active(G, g, u):
    """Number of the half-planes ``G u <= g`` on which ``u`` lies."""
    return int(np.sum(np.abs(G @ u - g) < 1e-9 * (1 + np.abs(g))))


def test_solver_matches_exhaustive_enumeration_and_qpsolvers(rng):
    # every instance is feasible by construction; each reference must find an optimum
    counts = {0: 0, 1: 0, 2: 0}
    for _ in range(500):
        H, f, G, g, rows = random_qp(rng)
        u = np.array(solve_qp2(H[0, 0], H[0, 1], H[1, 1], f[0], f[1], rows))
        ref = _exhaustive(H, f, G, g)
        assert ref is not None
        assert np.allclose(u, ref, rtol=0, atol=1e-9 * (1 + np.abs(ref).max()))
        counts[min(_n_active(G, g, u), 2)] += 1
    # DAQP (dual active set, exact) at 1e-9; ProxQP (proximal, iterative) reaches ~1e-7 on the
    # worse-conditioned instances and sometimes gives up (None), so it is a looser third opinion
    daqp_counts, n_prox = {0: 0, 1: 0, 2: 0}, 0
    for _ in range(60):
        H, f, G, g, rows = random_qp(rng)
        u = np.array(solve_qp2(H[0, 0], H[0, 1], H[1, 1], f[0], f[1], rows))
        ref = qpsolvers.solve_qp(H, f, G, g, solver="daqp")
        assert ref is not None
        assert np.allclose(u, ref, rtol=0, atol=1e-9 * (1 + np.abs(ref).max()))
        daqp_counts[min(_n_active(G, g, u), 2)] += 1
        prox = qpsolvers.solve_qp(H, f, G, g, solver="proxqp", eps_abs=1e-13, eps_rel=0.0)
        if prox is not None:
            n_prox += 1
            assert np.allclose(u, prox, rtol=0, atol=1e-6 * (1 + np.abs(ref).max()))
    # the instances exercise every kind of optimum (0, 1 or 2 active bounds) against each reference
    assert min(counts.values()) >= 20, counts
    assert min(daqp_counts.values()) >= 5, daqp_counts
    assert n_prox >= 30


def test_controller_steps_match_daqp(rng):
    # references far from the current rates (the torque rows bind, mostly at a vertex), then
    # near them (tracking: the unconstrained optimum or one active bound)
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model)
    lo, hi = model.params.tail_limits
    counts, n_infeasible = {0: 0, 1: 0, 2: 0}, 0
    for near in [False] * 200 + [True] * 200:
        theta = rng.uniform([-1, -1.2, -1.5], [1, 1.2, 1.5])
        phi = np.array([rng.uniform(-50, 50), rng.uniform(lo * 0.99, hi * 0.99)])
        phi_dot = np.array([rng.uniform(-400, 400), rng.uniform(-15, 15)])
        h = rng.normal(size=3) * 0.02
        if near:  # the Euler rates now (seed 000, eq. 13 with momentum) plus a small change
            ref = (model.euler_rates(theta, phi, phi_dot, euler_to_matrix(theta) @ h)
                   + rng.normal(size=3) * 10 ** rng.uniform(-4, 0))
        else:
            ref = rng.normal(size=3) * rng.choice([0.1, 2.0, 20.0])
        u_prev = phi_dot + rng.normal(size=2)
        M = qp.matrices(theta, phi, phi_dot, ref, h, u_prev)
        u_ref = qpsolvers.solve_qp(M.H, M.f, M.G, M.g, solver="daqp")
        if u_ref is None:  # e.g. a tail too fast to brake before its stop: both must agree
            with pytest.raises(InfeasibleError, match="no common point"):
                qp.solve(theta, phi, phi_dot, ref, h, u_prev)
            n_infeasible += 1
            continue
        u = np.array(qp.solve(theta, phi, phi_dot, ref, h, u_prev))
        assert np.allclose(u, u_ref, rtol=0, atol=1e-9 * (1 + np.abs(u_ref).max()))
        counts[min(_n_active(M.G, M.g, u), 2)] += 1
    # feasible steps with every kind of optimum, and some infeasible ones agreed on
    assert sum(counts.values()) >= 300 and 5 <= n_infeasible < 40, (counts, n_infeasible)
    assert counts[0] >= 50 and counts[1] >= 20 and counts[2] >= 100, counts


# --- constraints and priorities ---------------------------------------------------------
def test_tail_stop_look_ahead_braking_andtorque_band_hold():
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model)
    p = model.params
    hi = p.tail_limits[1]
    gap = 0.002
    phi, phi_dot = np.array([0.0, hi - gap]), np.array([0.0, 0.7])  # moving into the stop
    M_red = model.joint_inertia(phi)
    braking = np.sqrt(2 * 0.5 * p.tail_motor.torque_limit / M_red[1, 1] * gap)
    bound = min(gap / qp.horizon, braking)
    hits = 0
    for roll_rate in (-50.0, 50.0):  # one of the two drives the tail into its stop
        u = qp.solve([0.0, 0.0, 0.0], phi, phi_dot, [0.0, 0.0, roll_rate])
        assert u[1] <= bound + 1e-12
        hits += bool(abs(u[1] - bound) < 1e-12)
        # the torque that reaches u in one period stays within the motors' bands
        tau = M_red @ (np.array(u) - phi_dot) / qp.horizon
        wl, wh = p.wheel_motor.torque_bounds(phi_dot[0])
        tl, th = p.tail_motor.torque_bounds(phi_dot[1])
        assert 4 * wl - 1e-9 <= tau[0] <= 4 * wh + 1e-9 and tl - 1e-9 <= tau[1] <= th + 1e-9
    assert hits == 1


def test_relaxed_torque_rows_restore_feasibility():
    # tail too fast to brake before the stop: infeasible with torque rows, feasible without
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model)
    hi = model.params.tail_limits[1]
    args = ([0.0, 0.0, 0.0], [0.0, hi - 0.01], [0.0, 20.0], [0.0, 0.0, 1.0])
    with pytest.raises(InfeasibleError, match="no common point"):
        qp.solve(*args)
    u = qp.solve(*args, relax_torque=True)
    assert u[1] <= np.sqrt(2 * 0.5 * model.params.tail_motor.torque_limit
                           / model.joint_inertia(args[1])[1, 1] * 0.01) + 1e-12


def test_roll_and_pitch_tracked_exactly_when_yaw_weight_is_zero():
    # two inputs, three axes: with w_yaw = 0 and no active limit, pitch and roll rates are met
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model, weights=(0.0, 1.0, 1.0), regularization=1e-12)
    theta, phi, phi_dot = np.array([0.3, -0.2, 0.4]), np.array([0.0, 0.1]), np.array([0., 0.])
    ref = np.array([0.5, 0.01, -0.02])
    u = qp.solve(theta, phi, phi_dot, ref, u_prev=(0.0, 0.0))
    J = model.jacobian(theta, phi)
    assert np.allclose((J @ u)[1:], ref[1:], rtol=1e-6)
    assert not np.isclose((J @ u)[0], ref[0], rtol=1e-2)  # yaw is given up


def test_locked_joint_variants():
    model = HybridTailWheel(HybridParams.default())
    args = ([0.0, 0.3, -0.5], [0.0, 0.2], [0.0, 0.0], [0.0, -1.0, 1.0])
    assert ReorientationQP(model, actuated=(False, True)).solve(*args)[0] == 0.0
    assert ReorientationQP(model, actuated=(True, False)).solve(*args)[1] == 0.0


def test_reference_rate_is_pd_law():
    r = reference_rate(np.array([0.1, 0.2, 0.3]), np.zeros(3), np.array([1.0, 0, 0]), 5.0)
    assert np.allclose(r, [0.5, -1.0, -1.5])


# --- bad input --------------------------------------------------------------------------
def test_tail_beyond_stop_is_infeasible():
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model)
    hi = model.params.tail_limits[1]
    with pytest.raises(InfeasibleError, match=r"tail angle 2\.1 rad is beyond its stops"):
        qp.solve([0.0, 0.0, 0.0], [0.0, 2.1], [0.0, 0.0], [0.0, 0.0, 1.0])
    assert hi < 2.1


def test_tail_resting_just_past_a_stop_is_commanded_back_inside():
    """Within stop_tolerance past a stop the tail counts as on it: only inward rates."""
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model, stop_tolerance=1e-3)
    lo, hi = model.params.tail_limits
    # the reference asks for the tail to keep going outward (large roll-rate demand)
    for phi_t, sign in ((hi + 5e-4, -1.0), (lo - 5e-4, 1.0)):
        for ref in ([0.0, 0.0, 3.0], [0.0, 0.0, -3.0]):
            _, u_t = qp.solve([0.0, 0.0, 0.0], [0.0, phi_t], [0.0, 0.0], ref)
            assert sign * u_t > 0.0  # back inside, and by at least the overshoot per period
            assert sign * (phi_t + qp.horizon * u_t - (hi if sign < 0 else lo)) >= -1e-12
    with pytest.raises(InfeasibleError, match=r"by more than stop_tolerance = 0\.001 rad"):
        qp.solve([0.0, 0.0, 0.0], [0.0, hi + 2e-3], [0.0, 0.0], [0.0, 0.0, 1.0])
    with pytest.raises(InvalidParameterError, match="stop_tolerance"):
        ReorientationQP(model, stop_tolerance=-1.0)


def test_empty_constraint_set_is_infeasible():
    rows = ((1.0, 0.0, -1.0, 1.0), (0.0, 1.0, -1.0, 1.0), (1.0, 0.0, 2.0, 3.0),
            (0.0, 1.0, -1.0, 1.0))
    with pytest.raises(InfeasibleError, match="no common point"):
        solve_qp2(1.0, 0.0, 1.0, 0.0, 0.0, rows)


def test_singular_pitch_and_bad_construction():
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model)
    with pytest.raises(SingularityError, match=r"theta_2 = 1\.5707963"):
        qp.solve([0.0, np.pi / 2, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="ReducedModel"):
        ReorientationQP(HybridParams.default())
    with pytest.raises(InvalidParameterError, match="actuated"):
        ReorientationQP(model, actuated=(False, False))
    with pytest.raises(InvalidParameterError, match="actuated"):
        ReorientationQP(model, actuated=("fin",))
    with pytest.raises(InvalidParameterError, match="state"):
        qp.solve([0.0, np.nan, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(InvalidParameterError, match=r"weights\[0\] = -1"):
        ReorientationQP(model, weights=(-1.0, 1.0, 1.0))


# --- servo and motor twin ---------------------------------------------------------------
def testtorque_band_twin_equals_motor(rng):
    m = Motor(0.05, 900.0, gear_ratio=3.0, current_limit=0.7)
    for w in rng.uniform(-400, 400, 20):
        lo, hi = m.torque_bounds(w)
        assert np.allclose(torque_band(m.output_stall_torque, m.output_no_load_speed,
                                        m.torque_limit, w), (lo, hi), rtol=1e-15)


def test_rate_servo_saturates_to_motor_band():
    p = HybridParams.default()
    servo = RateServo((p.wheel_motor, p.tail_motor))
    assert np.allclose(servo.torques([5.0, 2.0], [5.0, 2.0], 1.0), 0.0)
    tau = servo.torques([1e4, -1e4], [300.0, 0.0], (1.0, 1.0))
    assert np.isclose(tau[0], p.wheel_motor.torque_bounds(300.0)[1])
    assert np.isclose(tau[1], -p.tail_motor.torque_limit)
    K = np.array([[2.0, 0.5], [0.5, 1.0]])  # a coupled law: tau = K (cmd - rate)
    requested, applied = servo.command([0.01, -0.02], [0.0, 0.0], K)
    np.testing.assert_allclose(requested, K @ [0.01, -0.02])
    np.testing.assert_allclose(applied, requested)
    with pytest.raises(InvalidParameterError, match="gain"):
        servo.torques([0.0, 0.0], [0.0, 0.0], np.ones((3, 3)))


def test_servo_gain_is_the_models_joint_inertia_over_the_period(rng):
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model, horizon=2e-3)
    for _ in range(10):
        phi = rng.uniform(-3, 3, 2)
        np.testing.assert_allclose(qp.joint_inertia(phi), model.joint_inertia(phi), rtol=1e-12)
        np.testing.assert_allclose(qp.servo_gain(phi), model.joint_inertia(phi) / 2e-3, rtol=1e-12)


def test_attitude_of_the_wrong_kind_is_a_typed_error():
    # the pitch and roll go through the same checked conversion as every other argument
    from reorient.errors import InvalidTypeError

    qp = ReorientationQP(HybridTailWheel(HybridParams.default()))
    for bad in (["0", "0.1", "0"], [0.0, 1j, 0.0], None):
        with pytest.raises(InvalidTypeError, match="theta"):
            qp.solve(bad, [0.0, 0.1], [0.0, 0.0], [0.0, 0.0, 0.0])

"""Every branch of the QP controller's compiled step (reorient.control.attitude.control_step)
against an independent route: the step's QP taken as matrices and solved by DAQP (qpsolvers),
relaxed (torque rows dropped) when DAQP finds no point, the servo's coordinate torques
M_red (u - phi_dot) / T from the locked inertia's blocks in numpy, and each joint's share
clipped to its motor's band by Motor.torque_bounds. Counted: relaxed, clipped, beyond stop."""

from __future__ import annotations

import numpy as np
import pytest
from qpsolvers import solve_qp

from reorient.control.attitude import COUNTERS, control_step
from reorient.control.qp import EULER, STATUS_OK
from reorient.models.hybrid import HybridParams
from reorient.scenarios.fall import fall_setup


@pytest.fixture(scope="module")
def controller():
    return fall_setup(HybridParams.default(), configurations=("hybrid",)).controller("hybrid")


def _daqp(m) -> np.ndarray | None:
    return solve_qp(m.H, m.f, m.G, m.g, solver="daqp", primal_tol=1e-12)


def _reference(ctrl, theta, ref, h, phi, phi_dot, rates, u_prev):
    qp, servo = ctrl.qp, ctrl.servo
    lo, hi = np.array(qp.limits).T
    beyond = bool(np.any((phi < lo - qp.stop_tolerance) | (phi > hi + qp.stop_tolerance)))
    u, relaxed = _daqp(qp.matrices(theta, phi, phi_dot, ref, h, u_prev, relax_torque=False)), False
    if u is None:
        relaxed = True
        u = _daqp(qp.matrices(theta, phi, phi_dot, ref, h, u_prev, relax_torque=True))
    M = qp.mass_matrix(phi)
    A, B, C = M[:3, :3], M[:3, 3:], M[3:, 3:]
    tau = (C - B.T @ np.linalg.solve(A, B)) @ (u - phi_dot) / qp.horizon
    requested, applied = np.zeros(servo.n_joints), np.zeros(servo.n_joints)
    for g, (joints, ratios) in enumerate(zip(servo.joints, servo.ratios, strict=True)):
        r = np.asarray(ratios)
        for k, rk in zip(joints, r, strict=True):
            w = rk / (r @ r)
            requested[k] = w * tau[g]
            motor = servo.motors[g]
            if motor is None:
                applied[k] = requested[k]
                continue
            a, b = (w * v for v in motor.torque_bounds(rates[k] / rk))
            applied[k] = np.clip(requested[k], min(a, b), max(a, b))
    clipped = bool(np.any(np.abs(applied - requested) > ctrl.clip))
    return u, applied, {"relaxed": relaxed, "clipped": clipped, "beyond stop": beyond}


def test_every_branch_is_the_independent_step(controller):
    ctrl, rng = controller, np.random.default_rng(11)
    qp, servo = ctrl.qp, ctrl.servo
    lo, hi = np.array(qp.limits).T
    span = np.where(np.isfinite(hi - lo), hi - lo, 2 * np.pi)
    seen = dict.fromkeys(("relaxed", "clipped", "beyond stop"), 0)
    for i in range(300):
        theta = rng.uniform([-np.pi, -1.0, -np.pi], [np.pi, 1.0, np.pi])
        lo_, hi_ = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
        phi = rng.uniform(lo_ - 0.05 * span, hi_ + 0.05 * span)  # a few past a stop
        phi_dot = rng.uniform(-1.6, 1.6, qp.n) * np.array(qp.rate_limits)  # past what brakes
        rates = np.zeros(servo.n_joints)
        for g, (joints, ratios) in enumerate(zip(servo.joints, servo.ratios, strict=True)):
            rates[list(joints)] = np.asarray(ratios) * phi_dot[g]
        ref, h, u_prev = rng.normal(0, 5, 3), rng.normal(0, 0.05, 3), rng.uniform(-10, 10, qp.n)
        want_u, want_applied, want = _reference(ctrl, theta, ref, h, phi, phi_dot, rates, u_prev)
        counts, prev = np.zeros(len(COUNTERS), np.int64), u_prev.copy()
        requested, applied = np.empty(servo.n_joints), np.empty(servo.n_joints)
        work, iwork = qp.workspace()
        status = control_step(qp.mass_matrix(phi), qp._consts, qp._groups, EULER, theta, ref, h,
                              phi, phi_dot, rates, servo.rows, servo.motor_rows, ctrl.clip, prev,
                              counts, requested, applied, np.empty(2 * qp.n), work, iwork)
        assert status == STATUS_OK
        got = dict(zip(COUNTERS, counts.tolist(), strict=True))
        assert {k: bool(got[k]) for k in want} == want, i
        assert got["held"] == 0  # the box alone always has a point (lb <= ub is kept)
        scale = max(1.0, np.abs(want_u).max())
        np.testing.assert_allclose(prev, want_u, rtol=0, atol=1e-8 * scale)  # u_prev is the command
        np.testing.assert_allclose(applied, want_applied, rtol=0,
                                   atol=1e-7 * max(1.0, np.abs(want_applied).max()))
        for k in seen:
            seen[k] += got[k]
    assert all(v > 0 for v in seen.values()), seen

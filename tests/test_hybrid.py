"""Hybrid tail + reaction-wheel robot (seed 000): reduced model checked by independent routes.

Routes: (1) momentum summed over all six bodies from their world positions and orientations,
differentiated numerically (scipy rotations, geometry written out here); (2) Pinocchio's
centroidal momentum map and ABA dynamics of the generated URDF; (3) sympy from the seed's
printed CoM vectors, for the errata.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

from reorient.errors import InvalidParameterError, SingularityError
from reorient.models.hybrid import (
    HybridParams,
    HybridTailWheel,
    body_kinematics,
    locked_inertia,
)
from reorient.models.multibody import FloatingBaseDynamics, ReducedMultibody
from reorient.robot import builders
from reorient.rotations import euler_to_matrix, matrix_to_euler, quat_to_matrix, rot_x
from reorient.sim.core import simulate
from support import physical_moments


def random_params(rng: np.random.Generator) -> HybridParams:
    """Random physically valid robot: full body inertia, anisotropic wheels, tail inertia."""
    Rb = Rotation.random(random_state=rng).as_matrix()
    I_B = Rb @ np.diag(physical_moments(rng, 0.005, 0.05)) @ Rb.T
    Rt = Rotation.random(random_state=rng).as_matrix()
    I_T = Rt @ np.diag(physical_moments(rng, 0.0, 1e-3)) @ Rt.T
    return HybridParams(
        body_mass=rng.uniform(0.5, 3.0), body_inertia=I_B, tail_mass=rng.uniform(0.05, 0.5),
        wheel_mass=rng.uniform(0.02, 0.2), wheel_inertia=physical_moments(rng, 1e-5, 3e-4),
        l_B=rng.uniform(0.0, 0.2), l_T=rng.uniform(0.1, 0.4), a=rng.uniform(-0.2, 0.2),
        b=rng.uniform(-0.2, 0.2), c=rng.uniform(-0.05, 0.05), d=rng.uniform(-0.1, 0.1),
        tail_inertia=I_T)


# --- route (1): raw kinematics of every body -------------------------------------------
def _world_bodies(p: HybridParams, R: np.ndarray, phi: np.ndarray):
    """Masses, world CoMs, world orientations, inertias (own frame) of the six bodies.

    Geometry from seed 000 eqs. (6)-(8): hinge P = [-l_B, 0, 0], tail CoM P + Rot_x [0,0,l_T];
    wheel CoMs S_i + [0, ±c, 0] with S_i = (±a/2, ±b/2, -d); wheels spin about body y.
    """
    wheels = [(+1, +1), (+1, -1), (-1, +1), (-1, -1)]
    Rx = Rotation.from_rotvec([phi[4], 0, 0]).as_matrix()
    out = [(p.body_mass, np.zeros(3), R, p.body_inertia)]
    for i, (sx, sy) in enumerate(wheels):
        pos = np.array([sx * p.a / 2, sy * p.b / 2 + sy * p.c, -p.d])
        Ry = Rotation.from_rotvec([0, phi[i], 0]).as_matrix()
        out.append((p.wheel_mass, R @ pos, R @ Ry, np.diag(p.wheel_inertia)))
    tail = np.array([-p.l_B, 0, 0]) + Rx @ np.array([0, 0, p.l_T])
    out.append((p.tail_mass, R @ tail, R @ Rx, p.tail_inertia))
    return out


def _raw_momentum(p, R0, omega, phi0, phi_dot, h=1e-3):
    """Sum of m (x - x_c) x (v - v_c) + R_k I_k R_k^T w_k with 4th-order central differences."""
    def at(t):
        R = R0 @ Rotation.from_rotvec(t * omega).as_matrix()
        return _world_bodies(p, R, phi0 + t * phi_dot)

    steps = [(-2, 1 / 12), (-1, -8 / 12), (1, 8 / 12), (2, -1 / 12)]
    snaps = {k: at(k * h) for k, _ in steps}
    now = at(0.0)
    masses = np.array([b[0] for b in now])
    x = np.array([b[1] for b in now])
    v = sum(w * np.array([b[1] for b in snaps[k]]) for k, w in steps) / h
    xc, vc = masses @ x / masses.sum(), masses @ v / masses.sum()
    H = np.zeros(3)
    for j, (m, _, Rk, Ik) in enumerate(now):
        Rdot = sum(w * snaps[k][j][2] for k, w in steps) / h
        W = Rdot @ Rk.T
        wk = np.array([W[2, 1], W[0, 2], W[1, 0]])
        H += m * np.cross(x[j] - xc, v[j] - vc) + Rk @ Ik @ Rk.T @ wk
    return H


def test_momentum_matches_raw_kinematics_of_all_bodies(rng):
    # seed 000, eq. (11): H^O = R (A omega + B phi_dot), independent wheels (general case)
    for _ in range(6):
        p = random_params(rng)
        model = HybridTailWheel(p, independent_wheels=True)
        R = Rotation.random(random_state=rng).as_matrix()
        omega, phi, phi_dot = rng.normal(size=3), rng.uniform(-3, 3, 5), rng.normal(size=5) * 5
        H = model.momentum_world(R, phi, omega, phi_dot)
        H_raw = _raw_momentum(p, R, omega, phi, phi_dot)
        assert np.allclose(H, H_raw, rtol=0, atol=1e-9 * np.abs(H_raw).max())


def test_coupled_wheels_are_the_independent_model_restricted(rng):
    p = random_params(rng)
    coupled, indep = HybridTailWheel(p), HybridTailWheel(p, independent_wheels=True)
    phi = np.array([0.4, -0.9])
    A, B = coupled.momentum_matrices(phi)
    Ai, Bi = indep.momentum_matrices([0.4, 0.4, 0.4, 0.4, -0.9])
    assert np.allclose(A, Ai, atol=1e-15)
    assert np.allclose(B, Bi @ coupled.coupling, atol=1e-15)
    assert B.shape == (3, 2) and A.shape == (3, 3)


# --- route (2): Pinocchio -------------------------------------------------------------
def test_matches_pinocchio_centroidal_map(rng):
    # A, B, J from the angular rows of pinocchio.computeCentroidalMap of the generated URDF
    for _ in range(5):
        p = random_params(rng)
        urdf = builders.hybrid(p).to_urdf()
        ours_c, ours_i = HybridTailWheel(p), HybridTailWheel(p, independent_wheels=True)
        pin_c = ReducedMultibody.from_urdf(urdf, [("wheel_1", "wheel_2", "wheel_3", "wheel_4"),
                                                  "tail"])
        pin_i = ReducedMultibody.from_urdf(urdf, ["wheel_1", "wheel_2", "wheel_3", "wheel_4",
                                                  "tail"])
        phi_i = rng.uniform(-3, 3, 5)
        phi_c = rng.uniform(-3, 3, 2)
        theta = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
        for ours, ref, phi in ((ours_c, pin_c, phi_c), (ours_i, pin_i, phi_i)):
            A, B = ours.momentum_matrices(phi)
            Ap, Bp = ref.momentum_matrices(phi)
            assert np.abs(A - Ap).max() < 1e-12 * np.abs(A).max()
            assert np.abs(B - Bp).max() < 1e-12 * np.abs(A).max()
            J = ours.jacobian(theta, phi)
            assert np.abs(J - ref.jacobian(theta, phi)).max() < 1e-12 * max(1, np.abs(J).max())


def test_jacobian_against_pinocchio_dynamics():
    # eq. (13) theta_dot = J phi_dot at zero momentum, vs Euler angles of a Pinocchio ABA run
    p = HybridParams.default()
    model = HybridTailWheel(p)
    sim = FloatingBaseDynamics.from_urdf(builders.hybrid(p).to_urdf())
    quat = np.array([0.9, 0.2, -0.3, 0.1])
    x0 = sim.initial_state(quat, np.zeros(5), np.zeros(5))

    def torques(t, x):
        tw = 0.02 * np.cos(9 * t)
        return np.array([0.05 * np.sin(6 * t), tw, tw, tw, tw])

    traj = simulate(sim, torques, x0, 0.3, dt=1e-3)
    th = matrix_to_euler(quat_to_matrix(traj.x[:, :4]))
    dt = traj.t[1] - traj.t[0]
    for k in (60, 150, 240):
        th_dot = (th[k + 1] - th[k - 1]) / (2 * dt)
        _, angles, omega, rates = sim.split(traj.x[k])
        phi, phi_dot = angles[[1, 0]], rates[[1, 0]]  # [wheel_1, tail]
        pred = model.jacobian(th[k], phi) @ phi_dot
        # body rate integrated from ABA accelerations vs the reduced model (exact up to RK4)
        assert np.allclose(model.euler_rate_map(th[k]) @ pred, omega, rtol=0,
                           atol=1e-9 * np.abs(omega).max())
        # Euler angles differenced in time (O(dt^2) = 1e-5 relative)
        assert np.allclose(th_dot, pred, rtol=0, atol=1e-4 * np.abs(pred).max())


def test_nonzero_momentum_body_rate_reproduces_h(rng):
    # omega = A^-1 (R^T h^O - B phi_dot) gives Pinocchio centroidal momentum h^O
    p = random_params(rng)
    model = HybridTailWheel(p, independent_wheels=True)
    sim = FloatingBaseDynamics.from_urdf(builders.hybrid(p).to_urdf())
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    phi, phi_dot, h = rng.uniform(-1, 1, 5), rng.normal(size=5) * 10, rng.normal(size=3) * 0.1
    omega = model.body_rate(quat_to_matrix(quat), phi, phi_dot, h)
    order = [4, 0, 1, 2, 3]  # pinocchio's joint order: tail, wheel_1..4
    x = np.concatenate([quat, phi[order], omega, phi_dot[order]])
    assert np.allclose(sim.momentum(x), h, atol=1e-13)


def test_momentum_conserved_in_world_frame_over_a_run():
    p = HybridParams.default()
    model = HybridTailWheel(p, independent_wheels=True)
    sim = FloatingBaseDynamics.from_urdf(builders.hybrid(p).to_urdf())
    h0 = np.array([0.02, -0.01, 0.015])
    x0 = sim.initial_state(np.array([1.0, 0, 0, 0]), np.zeros(5), np.zeros(5), h0)

    def torques(t, x):
        return np.array([0.1 * np.sin(8 * t), 0.03, 0.03, -0.02, 0.01 * np.cos(5 * t)])

    traj = simulate(sim, torques, x0, 0.5, dt=1e-3)
    assert traj.momentum_drift() < 1e-9
    order = [1, 2, 3, 4, 0]  # pinocchio order -> ours
    for xk in traj.x[::100]:
        quat, angles, omega, rates = sim.split(xk)
        H = model.momentum_world(quat_to_matrix(quat), angles[order], omega, rates[order])
        assert np.allclose(H, h0, rtol=0, atol=1e-9)


# --- route (3): sympy from the seed's printed CoM vectors (errata) ---------------------
def _seed_symbols():
    return sp.symbols("m_B m_T m_W l_B l_T a b c d phi2", real=True)


def _seed_rhos(mB, mT, mW, lB, lT, a, b, c, d, p2):
    """rho_B, rho_T, rho_W1..4 as printed after seed 000 eq. (10) (OCR fixed, checked here)."""
    mr = mB + mT + 4 * mW
    v = sp.Matrix([lB, lT * sp.sin(p2), -lT * sp.cos(p2)])
    rB = (mT * v + mW * sp.Matrix([0, 0, 4 * d])) / mr
    rT = (mW * sp.Matrix([0, 0, 4 * d]) - (mB + 4 * mW) * v) / mr
    rW = [(mT * v + sp.Matrix([sx * mr * a / 2, sy * mr * (b / 2 + c), -(mB + mT) * d])) / mr
          for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1))]
    return rB, rT, rW


def test_com_positions_equal_seed_eqs_5_to_10(rng):
    syms = _seed_symbols()
    rB, rT, rW = _seed_rhos(*syms)
    p = random_params(rng)
    phi2 = 0.83
    vals = dict(zip(syms, (p.body_mass, p.tail_mass, p.wheel_mass, p.l_B, p.l_T, p.a, p.b,
                           p.c, p.d, phi2), strict=True))
    seed = np.array([np.array(r.subs(vals), dtype=float).ravel() for r in [rB, *rW, rT]])
    k = body_kinematics(p, np.zeros(4), phi2)
    assert np.allclose(k.rho, seed, atol=1e-14)


def test_seed_B_tail_column_errata(rng):
    # seed 000, eq. (11): B's tail column from the seed's own rho's, by sympy
    syms = _seed_symbols()
    mB, mT, mW, lB, lT, _, _, _, d, p2 = syms
    rB, rT, rW = _seed_rhos(*syms)
    col = mB * rB.cross(rB.diff(p2)) + mT * rT.cross(rT.diff(p2))
    for r in rW:
        col += mW * r.cross(r.diff(p2))
    mr = mB + mT + 4 * mW
    derived = sp.Matrix([lT * mT * (lT * mB + 4 * lT * mW + 4 * d * mW * sp.cos(p2)) / mr,
                         -mT * lB * lT * sp.sin(p2) * (mB + 4 * mW) / mr,
                         mT * lB * lT * sp.cos(p2) * (mB + 4 * mW) / mr])
    assert sp.simplify(col - derived) == sp.zeros(3, 1)
    # as printed: "- 4 d m_W cos(phi_2)" in row 1 and no m_T factor in rows 2, 3
    printed = sp.Matrix([lT * mT * (lT * mB + 4 * lT * mW - 4 * d * mW * sp.cos(p2)) / mr,
                         -(lB * lT * sp.sin(p2) * (mB + 4 * mW)) / mr,
                         (lB * lT * sp.cos(p2) * (mB + 4 * mW)) / mr])
    p = HybridParams.default()
    vals = dict(zip(syms, (p.body_mass, p.tail_mass, p.wheel_mass, p.l_B, p.l_T, p.a, p.b,
                           p.c, p.d, 0.6), strict=True))
    _, B = HybridTailWheel(p).momentum_matrices([0.0, 0.6])
    assert np.allclose(B[:, 1], np.array(derived.subs(vals), dtype=float).ravel(), atol=1e-15)
    printed_num = np.array(printed.subs(vals), dtype=float).ravel()
    for row in range(3):  # each of the three printed entries is wrong (sign; missing m_T twice)
        assert not np.isclose(B[row, 1], printed_num[row], rtol=1e-3), row
    # wheel column: 4 (I_W)_yy e_y (printed correctly)
    assert np.allclose(B[:, 0], [0, 4 * p.wheel_inertia[1], 0], atol=1e-18)


def test_A_includes_wheel_inertia_the_seed_drops(rng):
    # seed 000 eq. (11) A = I_B - sum m [rho x]^2 lacks sum R_W I_W R_W^T (wheels share omega)
    p = random_params(rng)
    phi_w, phi_t = rng.uniform(-3, 3, 4), 0.4
    A = locked_inertia(p, phi_w, phi_t)[:3, :3]
    k = body_kinematics(p, phi_w, phi_t)
    seed_A = p.body_inertia.copy()
    for m, r in zip(k.masses, k.rho, strict=True):
        seed_A += m * (r @ r * np.eye(3) - np.outer(r, r))  # -m [r x]^2
    Rt = rot_x(phi_t)
    wheel_terms = A - seed_A - Rt @ p.tail_inertia @ Rt.T
    expected = sum(Rotation.from_rotvec([0, f, 0]).as_matrix() @ np.diag(p.wheel_inertia)
                   @ Rotation.from_rotvec([0, f, 0]).as_matrix().T for f in phi_w)
    assert np.allclose(wheel_terms, expected, atol=1e-16)
    assert np.abs(wheel_terms).max() > 1e-6


# --- API and bad input ------------------------------------------------------------------
def test_euler_rates_with_momentum_equal_J_plus_drift():
    model = HybridTailWheel(HybridParams.default())
    theta, phi, phi_dot = np.array([0.2, -0.5, 0.9]), np.array([1.0, 0.3]), np.array([40., 2.])
    h = np.array([0.01, 0.0, -0.02])
    A, _ = model.momentum_matrices(phi)
    drift = np.linalg.solve(A @ model.euler_rate_map(theta), euler_to_matrix(theta).T @ h)
    assert np.allclose(model.euler_rates(theta, phi, phi_dot, h),
                       model.jacobian(theta, phi) @ phi_dot + drift, atol=1e-12)


def test_jacobian_raises_at_pitch_singularity():
    model = HybridTailWheel(HybridParams.default())
    with pytest.raises(SingularityError, match=r"theta_2 = -1\.570796"):
        model.jacobian([0.0, -np.pi / 2, 0.3], [0.0, 0.2])


@pytest.mark.parametrize(("field", "value", "match"), [
    ("body_inertia", np.diag([1.0, -1.0, 1.0]), "(?s)body_inertia .* positive definite"),
    ("body_mass", 0.0, "body_mass = 0.0 is invalid: must be > 0"),
    ("wheel_inertia", [1e-4, 0.0, 1e-4], "wheel_inertia.yy"),
    ("wheel_inertia", np.ones((3, 3)), "(?s)wheel_inertia .* diagonal"),
    ("tail_inertia", -np.eye(3), "(?s)tail_inertia .* semi-definite"),
    ("body_inertia", np.diag([1.0, 1.0, 2.5]), "(?s)body_inertia .* triangle inequality"),
    ("wheel_inertia", [1e-4, 3e-4, 1e-4], "(?s)wheel_inertia .* triangle inequality"),
    ("tail_limits", (0.1, 1.0), "lower < 0 < upper"),
    ("d", float("nan"), "d = nan is invalid"),
])
def test_invalid_parameters_are_named(field, value, match):
    p = HybridParams.default()
    kwargs = {f: getattr(p, f) for f in p.__dataclass_fields__}
    kwargs[field] = value
    with pytest.raises(InvalidParameterError, match=match):
        HybridParams(**kwargs)


def test_phi_shape_checked():
    with pytest.raises(InvalidParameterError, match=r"phi .* shape \(2,\): wheel, tail"):
        HybridTailWheel(HybridParams.default()).momentum_matrices([0.0, 0.0, 0.0])


def test_simulation_tumbles_through_pitch_singularity():
    # attitude integrated as a quaternion: pitch sweeps through +pi/2 (where Q is singular)
    # without any effect on the integration; momentum and |q| stay put
    p = HybridParams.default()
    sim = FloatingBaseDynamics.from_urdf(builders.hybrid(p).to_urdf())
    A, _ = HybridTailWheel(p).momentum_matrices(np.zeros(2))
    x0 = sim.initial_state(np.array([1.0, 0, 0, 0]), np.zeros(5), np.zeros(5),
                           A @ np.array([0.0, 8.0, 0.0]))
    traj = simulate(sim, lambda t, x: np.zeros(5), x0, 0.4, dt=1e-3)
    pitch = matrix_to_euler(quat_to_matrix(traj.x[:, :4]))[:, 1]
    assert pitch.max() > np.pi / 2 - 0.01  # reached the singular pitch (then comes back down)
    assert traj.momentum_drift() < 1e-9
    assert np.allclose(np.linalg.norm(traj.x[:, :4], axis=1), 1.0, atol=1e-12)
    with pytest.raises(SingularityError, match="pitch"):
        HybridTailWheel(p).jacobian([0.0, np.pi / 2, 0.0], [0.0, 0.0])

"""Planar body + appendage (seed 001 Table 1, eqs. (1)-(6), (9), (11); seed 002 eqs. (52)-(65)).

Oracles: a sympy Lagrangian built from raw positions, momentum summed over both bodies from
their positions and (analytic) velocities, and numeric integration.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from reorient import InvalidParameterError, SingularityError, UnrealizableError, simulate
from reorient.errors import InvalidTypeError
from reorient.models.planar import DimensionlessTail, PlanarTwoBody
from reorient.models.presets import machairas_quadruped


def random_model(rng: np.random.Generator, **fixed: float) -> PlanarTwoBody:
    p = {"body_mass": rng.uniform(1, 40), "body_inertia": rng.uniform(0.05, 3),
         "appendage_mass": rng.uniform(0.1, 5), "appendage_inertia": rng.uniform(0, 0.2),
         "hinge_offset": rng.uniform(0, 0.5), "appendage_length": rng.uniform(0, 0.6)}
    p.update(fixed)
    return PlanarTwoBody(**p)


# --- an independent derivation: Lagrangian from the raw positions of both CoMs ------------------
_th, _q, _wb, _wq, _ab, _aq, _tau = sp.symbols("theta q wb wq ab aq tau", real=True)
_m0, _I0, _m1, _I1, _r, _l = sp.symbols("m0 I0 m1 I1 r l", positive=True)


def _lagrangian_eom() -> tuple[sp.Matrix, sp.Matrix]:
    """Return (M, rhs) with M [ab, aq] = rhs from T = sum 1/2 m v^2 + 1/2 I w^2 (CoM frame)."""
    t = sp.symbols("t")
    th, q = sp.Function("th")(t), sp.Function("qq")(t)
    d = sp.Matrix([_r * sp.cos(th) + _l * sp.cos(th + q), _r * sp.sin(th) + _l * sp.sin(th + q)])
    pb = -_m1 / (_m0 + _m1) * d
    pt = pb + d
    vb, vt = pb.diff(t), pt.diff(t)
    T = (_m0 * vb.dot(vb) + _m1 * vt.dot(vt)) / 2 + _I0 * th.diff(t) ** 2 / 2 \
        + _I1 * (th.diff(t) + q.diff(t)) ** 2 / 2
    eqs = []
    for coord, force in ((th, 0), (q, _tau)):
        e = sp.diff(sp.diff(T, coord.diff(t)), t) - sp.diff(T, coord) - force
        eqs.append(e)
    subs = {th.diff(t, 2): _ab, q.diff(t, 2): _aq}
    eqs = [e.subs(subs) for e in eqs]
    subs = {th.diff(t): _wb, q.diff(t): _wq}
    eqs = [e.subs(subs) for e in eqs]
    eqs = [e.subs({th: _th, q: _q}) for e in eqs]
    M = sp.Matrix([[sp.diff(e, a) for a in (_ab, _aq)] for e in eqs])
    rhs = -sp.Matrix([e.subs({_ab: 0, _aq: 0}) for e in eqs])
    return sp.simplify(M), rhs


_M_SYM, _RHS_SYM = _lagrangian_eom()
_ARGS = (_m0, _I0, _m1, _I1, _r, _l, _th, _q, _wb, _wq, _tau)
_M_NUM = sp.lambdify(_ARGS, _M_SYM, "numpy")
_RHS_NUM = sp.lambdify(_ARGS, _RHS_SYM, "numpy")


def _sym_args(m: PlanarTwoBody, x: np.ndarray, tau: float) -> tuple[float, ...]:
    return (m.body_mass, m.body_inertia, m.appendage_mass, m.appendage_inertia, m.hinge_offset,
            m.appendage_length, *x, tau)


def test_mass_matrix_and_dynamics_match_sympy_lagrangian(rng):
    for _ in range(25):
        m = random_model(rng)
        x = rng.uniform(-4, 4, 4)
        tau = rng.uniform(-5, 5)
        M_ref = np.array(_M_NUM(*_sym_args(m, x, tau)), dtype=float)
        acc_ref = np.linalg.solve(M_ref, np.array(_RHS_NUM(*_sym_args(m, x, tau)),
                                                  dtype=float).ravel())
        np.testing.assert_allclose(m.mass_matrix(x[1]), M_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(m.forward_dynamics(x, tau)[2:], acc_ref, rtol=1e-10,
                                   atol=1e-10)
        # bias = M a - [0, tau] evaluated at a = 0
        c_ref = np.array([0.0, tau]) - np.array(_RHS_NUM(*_sym_args(m, x, tau)),
                                                 dtype=float).ravel()
        np.testing.assert_allclose(m.bias(x[1], x[2], x[3]), c_ref, rtol=1e-12, atol=1e-12)


def _raw_momentum(m: PlanarTwoBody, x: np.ndarray) -> float:
    """Sum of I w + r x m v over both bodies, velocities by complex-step differentiation."""
    h = 1e-30
    theta, q, wb, wq = x
    # complex step: positions are analytic in the angles, so Im(p(x + i h v)) / h = dp/dt
    e = lambda a: np.array([np.cos(a), np.sin(a)])  # noqa: E731
    def p(th: complex, qq: complex) -> tuple[np.ndarray, np.ndarray]:
        d = m.hinge_offset * e(th) + m.appendage_length * e(th + qq)
        pb = -m.appendage_mass / m.total_mass * d
        return pb, pb + d
    pb, pt = p(theta, q)
    vb, vt = (np.imag(v) / h for v in p(theta + 1j * h * wb, q + 1j * h * wq))
    cross = lambda a, b: a[0] * b[1] - a[1] * b[0]  # noqa: E731
    return (m.body_inertia * wb + m.appendage_inertia * (wb + wq)
            + m.body_mass * cross(pb, vb) + m.appendage_mass * cross(pt, vt))


def test_momentum_eq1_matches_raw_kinematics_and_positions(rng):
    for _ in range(50):
        m = random_model(rng)
        x = rng.uniform(-6, 6, 4)
        assert m.momentum(x) == pytest.approx(_raw_momentum(m, x), rel=1e-12, abs=1e-12)
        pos = m.positions(x[0], x[1])
        com = m.body_mass * pos["body"] + m.appendage_mass * pos["appendage"]
        np.testing.assert_allclose(com, 0.0, atol=1e-14)
        assert np.linalg.norm(pos["hinge"] - pos["body"]) == pytest.approx(m.hinge_offset)
        assert np.linalg.norm(pos["appendage"] - pos["hinge"]) == pytest.approx(
            m.appendage_length)
        assert m.locked_inertia(x[1]) == pytest.approx(m.mass_matrix(x[1])[0, 0], rel=1e-14)


def test_effective_mass_and_vectorised_kernels(rng):
    m = random_model(rng)
    assert m.mu == pytest.approx(m.body_mass * m.appendage_mass / (m.body_mass + m.appendage_mass))
    X = rng.uniform(-3, 3, (7, 4))
    tau = rng.uniform(-2, 2, 7)
    batch = m.forward_dynamics(X, tau)
    for k in range(7):
        np.testing.assert_allclose(batch[k], m.forward_dynamics(X[k], tau[k]), rtol=1e-15)
    assert m.mass_matrix(X[:, 1]).shape == (7, 2, 2)
    assert m.momentum(X).shape == (7,)


@pytest.mark.parametrize("case", ["tail_at_com", "offset_wheel", "beanie"])
def test_table1_decoupled_cases(case, rng):
    """Seed 001 eqs. (4)-(6): I0' theta_dd = -tau and (I0' I1'/(I0' + I1')) q_dd = tau."""
    m0, I0, m1, I1, r, l = 30.0, 2.0, 1.5, 0.01, 0.3, 0.4
    if case == "tail_at_com":
        m = PlanarTwoBody.tail_at_com(m0, I0, m1, l)
        body, app = I0, m.mu * l**2
    elif case == "offset_wheel":
        m = PlanarTwoBody.offset_wheel(m0, I0, m1, I1, r)
        body, app = I0 + m.mu * r**2, I1
    else:
        m = PlanarTwoBody.beanie(m0, I0, m1, I1)
        body, app = I0, I1
    for _ in range(10):
        x = rng.uniform(-3, 3, 4)
        tau = rng.uniform(-4, 4)
        acc = m.forward_dynamics(x, tau)
        assert body * acc[2] == pytest.approx(-tau, rel=1e-12, abs=1e-12)
        assert body * app / (body + app) * acc[3] == pytest.approx(tau, rel=1e-12, abs=1e-12)


def test_table1_general_cases_eq2_eq3(rng):
    """Eqs. (2)/(3) as printed, with mu, hold for the general and the point-mass tail."""
    for m in (random_model(rng), PlanarTwoBody.point_mass_tail(30, 2, 1.5, 0.4, 0.4)):
        x = rng.uniform(-3, 3, 4)
        tau = rng.uniform(-4, 4)
        _, q, wb, wq = x
        _, _, ab, aq = m.forward_dynamics(x, tau)
        mu, I0, I1, r, l = (m.mu, m.body_inertia, m.appendage_inertia, m.hinge_offset,
                            m.appendage_length)
        c, s = np.cos(q), np.sin(q)
        row1 = ((I0 + mu * r**2 + I1 + mu * l**2 + 2 * mu * r * l * c) * ab
                + (I1 + mu * l**2 + mu * r * l * c) * aq - mu * r * l * s * (wq**2 + 2 * wq * wb))
        row2 = (I1 + mu * l**2 + mu * r * l * c) * ab + (I1 + mu * l**2) * aq \
            + mu * r * l * s * wb**2
        assert row1 == pytest.approx(0.0, abs=1e-10)
        assert row2 == pytest.approx(tau, rel=1e-10)


def test_reduced_dynamics_eq9_and_eq11_against_full_eom(rng):
    for _ in range(40):
        m = random_model(rng, hinge_offset=rng.uniform(0.05, 0.3),
                         appendage_length=rng.uniform(0.2, 0.6))
        x = rng.uniform(-3, 3, 4)  # any state: its momentum h0 is generally nonzero
        tau = rng.uniform(-5, 5)
        h0 = m.momentum(x)
        _, q, wb, wq = x
        _, _, ab, aq = m.forward_dynamics(x, tau)
        D, C, G = m.reduced_tail_dynamics(q, wq, h0)
        assert D * aq + C * wq + G == pytest.approx(tau, rel=1e-9, abs=1e-9)
        Ds, Cs = m.reduced_body_dynamics(q, wq, wb)
        assert Ds * ab + Cs == pytest.approx(tau, rel=1e-9, abs=1e-9)
        assert m.body_rate(q, wq, h0) == pytest.approx(wb, rel=1e-12, abs=1e-12)


def test_reduced_body_dynamics_singular_where_appendage_cannot_push():
    m = PlanarTwoBody.point_mass_tail(10.0, 1.0, 2.0, 0.5, 0.2)  # mu r l > mu l^2
    q_sing = np.arccos(-m.d11 / m.coupling)
    with pytest.raises(SingularityError, match="D\\*\\(q\\) is singular"):
        m.reduced_body_dynamics(q_sing, 0.0, 0.0)


def test_seed002_forms_give_the_same_motion(rng):
    """Eqs. (63)-(64) and (65) in seed 002's own parameters and torque sign vs seed 001 form."""
    m = random_model(rng, hinge_offset=0.3, appendage_length=0.5)
    x0 = np.array([0.2, 0.7, 1.5, -2.0])
    tau001 = lambda t, x: 0.8 * np.sin(9 * t)  # noqa: E731
    ref = simulate(m, tau001, x0, 0.5, dt=2e-4)

    class Seed002:
        def __init__(self, coords: str) -> None:
            self.coords = coords
            self.state_names, self.input_names = ("a", "b", "a_dot", "b_dot"), ("tau",)

        def forward_dynamics(self, y, u):
            return m.seed002_dynamics(y, -u[0], self.coords)

        def momentum(self, y):
            return m.momentum(m.from_seed002(y, self.coords))

    for coords in ("bt", "br"):
        y0 = m.to_seed002(x0, coords)
        traj = simulate(Seed002(coords), tau001, y0, 0.5, dt=2e-4)
        np.testing.assert_allclose(m.from_seed002(traj.x, coords), ref.x, rtol=0, atol=1e-11)
        np.testing.assert_allclose(m.to_seed002(m.from_seed002(y0, coords), coords), y0,
                                   atol=1e-15)


def test_dimensionless_pair_and_connection(rng):
    for _ in range(30):
        m = random_model(rng, hinge_offset=rng.uniform(0, 0.5),
                         appendage_length=rng.uniform(0.01, 0.6))
        shape = m.dimensionless()  # every physical system is realizable
        q = rng.uniform(-7, 7)
        # seed 002's A(theta_r) is -dtheta_b/dtheta_r, theta_r = q + pi
        assert shape.connection(q + np.pi) == pytest.approx(-m.connection(q), rel=1e-12)
        assert 2 * shape.xi * shape.eta < 1  # eq. (53) follows from (52)


@pytest.mark.parametrize(("xi", "eta", "match"), [
    (0.0, 0.1, "xi"), (1.0, 0.0, "xi"), (0.5, -0.1, "eta = -0.1 is invalid: must be >= 0"),
    (0.2, 2.0, r"sqrt\(\(1 - xi\)/xi\) = 2"), (0.5, 1.0, "eq. \\(52\\)"),
    (float("nan"), 0.1, "finite"),
])
def test_unrealizable_pairs_raise(xi, eta, match):
    with pytest.raises(InvalidParameterError, match=match) as info:
        DimensionlessTail(xi, eta)
    if np.isfinite(xi):
        assert isinstance(info.value, UnrealizableError)


def test_realizable_boundary_is_tight():
    """Just inside the bound of eq. (52) is accepted."""
    xi = 0.3
    DimensionlessTail(xi, np.sqrt((1 - xi) / xi) * (1 - 1e-9))


@pytest.mark.parametrize(("field", "kwargs"), [
    ("body_mass", {"body_mass": 0.0}), ("body_inertia", {"body_inertia": -1.0}),
    ("appendage_mass", {"appendage_mass": float("nan")}),
    ("hinge_offset", {"hinge_offset": -0.1}),
    ("appendage_inertia", {"appendage_inertia": 0.0, "appendage_length": 0.0}),
])
def test_bad_parameters_name_the_field(field, kwargs):
    p = {"body_mass": 30.0, "body_inertia": 2.0, "appendage_mass": 1.5,
         "appendage_inertia": 0.0, "hinge_offset": 0.4, "appendage_length": 0.4}
    p.update(kwargs)
    with pytest.raises(InvalidParameterError, match=f"^{field} = "):
        PlanarTwoBody(**p)


def test_preset_is_seed001_base_case():
    m = machairas_quadruped()
    assert (m.body_mass, m.body_inertia, m.appendage_mass, m.appendage_inertia,
            m.hinge_offset, m.appendage_length) == (30.0, 2.0, 1.5, 0.0, 0.4, 0.4)
    assert m.mu == pytest.approx(30 * 1.5 / 31.5)


def test_uncoupled_angles_are_exactly_where_M01_vanishes(rng):
    for _ in range(20):
        m = random_model(rng, hinge_offset=rng.uniform(0.3, 0.6),
                         appendage_length=rng.uniform(0.05, 0.4), appendage_inertia=0.0)
        q0, q1 = rng.uniform(-12, 12, 2)
        roots = m.uncoupled_angles(q0, q1)
        np.testing.assert_allclose(m.mass_matrix(roots)[..., 0, 1], 0.0, atol=1e-12 * m.d11)
        grid = np.linspace(q0, q1, 200_001)
        m01 = m.mass_matrix(grid)[:, 0, 1]
        assert len(roots) == np.count_nonzero(np.sign(m01[1:]) != np.sign(m01[:-1]))
        assert np.all(np.diff(roots) * np.sign(q1 - q0) > 0)  # ordered along the sweep
    assert machairas_quadruped().uncoupled_angles(-4.0, 4.0) == pytest.approx([-np.pi, np.pi])
    assert PlanarTwoBody.offset_wheel(30, 2, 1, 0.01, 0.4).uncoupled_angles(-10, 10).size == 0


def test_parameters_are_stored_as_validated_floats():
    with pytest.raises(InvalidTypeError, match="body_mass"):
        PlanarTwoBody("30", 2.0, 1.5, 0, 0.4, 0.4)
    m = PlanarTwoBody(np.int64(30), np.float32(2.0), 1.5, 0, 0.4, 0.4)
    assert isinstance(m.body_mass, float) and m.body_mass == 30.0
    assert isinstance(m.appendage_inertia, float)

"""Seed 003 wheeled biped: the model against a sympy Lagrangian, the printed seed entries,
and Pinocchio (prescribed-base inverse/forward dynamics, free-floating dynamics and the
centroidal momentum map)."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from reorient.errors import InvalidParameterError
from reorient.models.biped import (
    G_EARTH,
    BipedParams,
    FlightModel,
    StanceModel,
    WheeledBipedSagittal,
    WheelParams,
    center_of_mass,
    centroidal_momentum_map,
    floating_mass_matrix,
)
from reorient.sim.core import simulate
from support import pinocchio_model

TOL = 1e-10
PARAM_NAMES = ("m1", "m2", "m3", "l1", "l2", "l3", "x1c", "x2c", "I1", "I2", "I3")


def random_params(rng: np.random.Generator) -> BipedParams:
    return BipedParams(**{n: float(rng.uniform(0.05, 2.0)) for n in PARAM_NAMES})


def random_state(rng: np.random.Generator) -> dict[str, np.ndarray | float]:
    return {"q": rng.uniform(-np.pi, np.pi, 3), "q_dot": rng.uniform(-4, 4, 3),
            "q_ddot": rng.uniform(-10, 10, 3), "theta0": float(rng.uniform(-np.pi, np.pi)),
            "theta0_dot": float(rng.uniform(-4, 4)), "a": rng.uniform(-10, 10, 3)}


# ---------------------------------------------------------------------------------------
# sympy: Lagrange's equations from the positions of the three CoMs


@functools.cache
def lagrangian_model() -> dict[str, object]:
    """Lagrange's equations of the chain on a base (x0, y0, theta0) moving as prescribed."""
    t, g = sp.symbols("t g")
    m = sp.symbols("m1:4", positive=True)
    l1, l2, l3, x1c, x2c = sp.symbols("l1 l2 l3 x1c x2c", positive=True)
    inertia = sp.symbols("I1:4", positive=True)
    x0, y0, th0, th1, th2, th3 = (sp.Function(n)(t) for n in ("x0", "y0", "th0", "th1",
                                                               "th2", "th3"))
    phi = [th0 + th1, th0 + th1 + th2, th0 + th1 + th2 + th3]
    knee = (x0 - l1 * sp.sin(phi[0]), y0 + l1 * sp.cos(phi[0]))
    hip = (knee[0] - l2 * sp.sin(phi[1]), knee[1] + l2 * sp.cos(phi[1]))
    coms = [(x0 - x1c * sp.sin(phi[0]), y0 + x1c * sp.cos(phi[0])),
            (knee[0] - x2c * sp.sin(phi[1]), knee[1] + x2c * sp.cos(phi[1])),
            (hip[0] - l3 * sp.sin(phi[2]), hip[1] + l3 * sp.cos(phi[2]))]
    kinetic = sum(m[k] * (coms[k][0].diff(t) ** 2 + coms[k][1].diff(t) ** 2) / 2
                  + inertia[k] * phi[k].diff(t) ** 2 / 2 for k in range(3))
    potential = sum(m[k] * g * coms[k][1] for k in range(3))
    lag = kinetic - potential
    coords = (x0, y0, th0, th1, th2, th3)
    pos = sp.symbols("X0 Y0 T0 T1 T2 T3")
    vel = sp.symbols("Xd Yd T0d T1d T2d T3d")
    acc = sp.symbols("Xdd Ydd T0dd T1dd T2dd T3dd")
    subs = {}
    for c, v_, a_ in zip(coords, vel, acc, strict=True):
        subs[c.diff(t, 2)] = a_
        subs[c.diff(t)] = v_
    eqs = []
    for c in coords[3:]:
        e = sp.diff(sp.diff(lag, c.diff(t)), t) - sp.diff(lag, c)
        e = e.subs(subs).subs(dict(zip(coords, pos, strict=True)))
        eqs.append(sp.expand(e))
    eqs = sp.Matrix(eqs)
    mass = eqs.jacobian(acc[3:])
    base = eqs.jacobian(acc[:3])
    zero_acc = dict.fromkeys(acc, 0)
    bias = eqs.subs(zero_acc).subs(g, 0)
    gravity = eqs.subs(zero_acc).subs(dict.fromkeys(vel, 0))
    return {"mass": mass, "base": base, "bias": bias, "gravity": gravity, "g": g,
            "params": (*m, l1, l2, l3, x1c, x2c, *inertia), "pos": pos, "vel": vel}


def _lambdify(expr: sp.Basic) -> object:
    d = lagrangian_model()
    return sp.lambdify([d["params"], d["pos"], d["vel"]], expr, "numpy")


def _sym_args(p: BipedParams, s: dict) -> tuple:
    params = (p.m1, p.m2, p.m3, p.l1, p.l2, p.l3, p.x1c, p.x2c, p.I1, p.I2, p.I3)
    pos = (0.0, 0.0, s["theta0"], *s["q"])
    vel = (0.0, 0.0, s["theta0_dot"], *s["q_dot"])
    return params, pos, vel


def test_sympy_lagrangian_matches_numeric_model(rng: np.random.Generator) -> None:
    d = lagrangian_model()
    f_mass, f_base, f_bias = (_lambdify(d[k]) for k in ("mass", "base", "bias"))
    worst = 0.0
    for _ in range(20):
        p = random_params(rng)
        s = random_state(rng)
        model = WheeledBipedSagittal(p)
        args = _sym_args(p, s)
        for ours, theirs in [(model.mass_matrix(s["q"], s["theta0"]), f_mass(*args)),
                             (model.base_coupling(s["q"], s["theta0"]), f_base(*args)),
                             (model.bias(s["q"], s["q_dot"], s["theta0"], s["theta0_dot"]),
                              np.ravel(f_bias(*args)))]:
            worst = max(worst, float(np.max(np.abs(np.asarray(theirs, float) - ours))))
    assert worst < TOL


def test_gravity_enters_as_upward_base_acceleration() -> None:
    """The Lagrangian's potential term equals column ``y`` of ``G`` times ``g``: so
    ``a = (x0_dd, y0_dd + g, theta0_dd)``."""
    d = lagrangian_model()
    diff = sp.simplify(d["gravity"] - d["base"][:, 1] * d["g"])
    assert diff == sp.zeros(3, 1)


def test_mass_matrix_does_not_depend_on_theta0() -> None:
    d = lagrangian_model()
    assert d["mass"].diff(d["pos"][2]) == sp.zeros(3, 3)


# ---------------------------------------------------------------------------------------
# the printed seed 003 entries (OCR read as: inertia I_k where the print shows a lone l_k,
# x_3 -> l3, x_2 -> x2c), compared entry by entry with the Lagrangian


def printed_seed_entries() -> dict[str, sp.Matrix]:
    d = lagrangian_model()
    m1, m2, m3, l1, l2, l3, x1c, x2c, I1, I2, I3 = d["params"]
    _, _, t0, t1, t2, t3 = d["pos"]
    s2, s3, s23 = sp.sin(t2), sp.sin(t3), sp.sin(t2 + t3)
    c2, c3, c23 = sp.cos(t2), sp.cos(t3), sp.cos(t2 + t3)
    c01, c012, c0123 = sp.cos(t0 + t1), sp.cos(t0 + t1 + t2), sp.cos(t0 + t1 + t2 + t3)
    s01, s012, s0123 = sp.sin(t0 + t1), sp.sin(t0 + t1 + t2), sp.sin(t0 + t1 + t2 + t3)
    m11 = (I1 + m3 * l3 * l1 * c23 + m2 * x2c * l1 * c2 + m3 * l2 * l1 * c2 + m1 * x1c**2
           + m3 * l1**2 + m2 * l1**2 + I2 + m3 * l3 * l2 * c3 + m2 * x2c**2 + m3 * l2**2
           + m3 * l1 * l2 * c2 + m2 * l1 * x2c * c2 + I3 + m3 * l3**2 + m3 * l2 * l3 * c3
           + m3 * l1 * l3 * c23)
    m12 = (I2 + m3 * l3 * l2 * c3 + m2 * x2c**2 + m3 * l2**2 + m3 * l1 * l2 * c2
           + m2 * l1 * x2c * c2 + I3 + m3 * l3**2 + m3 * l2 * l3 * c3 + m3 * l1 * l3 * c23)
    m13 = I3 + m3 * l3**2 + m3 * l2 * l3 * c3 + m3 * l1 * l3 * c23          # printed l_3 + ...
    m21 = (m3 * l3 * l1 * c23 + m2 * x2c * l1 * c2 + m3 * l2 * l1 * c2 + I2    # x_3, x_2, l_2
           + m3 * l3 * l2 * c3 + m2 * x2c**2 + m3 * l2**2 + I3 + m3 * l3**2 + m3 * l2 * l3 * c3)
    m22 = (I2 + m3 * l3 * l2 * c3 + m2 * x2c**2 + m3 * l2**2 + I3 + m3 * l3**2
           + m3 * l2 * l3 * c3)
    m23 = I3 + m3 * l3**2 + m3 * l2 * l3 * c3
    m31 = m3 * l3 * l1 * c23 + m3 * l3 * l2 * c3 + I3 + m3 * l3**2
    m32 = m3 * l3 * l2 * c3 + I3 + m3 * l3**2
    m33 = I3 + m3 * l3**2
    cmat = sp.Matrix([
        [m3 * l3 * l1 * s23 + m2 * x2c * l1 * s2 + m3 * l2 * l1 * s2,
         m3 * l3 * l2 * s3 - m1 * x1c * l2 * s2 - m2 * l1 * x2c * s2,
         -m3 * l2 * l3 * s3 - m3 * l1 * l3 * s23],
        [m3 * l3 * l1 * s23 + m2 * x2c * l1 * s2 + m3 * l2 * l1 * s2, m3 * l3 * l2 * s3,
         -m3 * l3 * l3 * s3],
        [m3 * l3 * l2 * s3, m3 * l3 * l2 * s3, 0]])
    g1 = [-(m3 * l3 * c0123 + m2 * x2c * c012 + m3 * l2 * c012 + m1 * x1c * c01
            + m3 * l1 * c01 + m2 * l1 * c01),
          -(m3 * l3 * c0123 + m2 * x2c * c012 + m3 * l2 * c012), -m3 * l3 * c0123]
    g2 = [-(m3 * l3 * s0123 + m2 * x2c * s012 + m3 * l2 * s012 + m1 * x1c * s01
            + m3 * l1 * s01 + m2 * l1 * s01),
          -(m3 * l3 * s0123 + m2 * x2c * s012 + m3 * l2 * s012), -m3 * l3 * s0123]
    g3 = [m11, m12, m13]   # printed g_31..g_33 repeat m_11, m_12, m_13 (with l_k read I_k)
    return {"M": sp.Matrix([[m11, m12, m13], [m21, m22, m23], [m31, m32, m33]]),
            "C": cmat, "G": sp.Matrix([g1, g2, g3])}


def _wrong_entries(printed: sp.Matrix, derived: sp.Matrix, rng: np.random.Generator
                   ) -> set[tuple[int, int]]:
    """1-based entries where printed and derived differ at random points."""
    d = lagrangian_model()
    f = sp.lambdify([d["params"], d["pos"]], printed - derived, "numpy")
    wrong: set[tuple[int, int]] = set()
    for _ in range(5):
        diff = np.asarray(f(rng.uniform(0.1, 2.0, 11), rng.uniform(-np.pi, np.pi, 6)), float)
        wrong |= {(i + 1, j + 1) for i, j in zip(*np.nonzero(np.abs(diff) > 1e-9),
                                                 strict=True)}
    return wrong


def test_printed_mass_matrix_is_right_once_read_with_inertias(rng: np.random.Generator
                                                              ) -> None:
    """Seed 003 m_11..m_33: all right once the lone ``l_k`` is read ``I_k``, ``x_3`` as
    ``l3`` and ``x_2`` as ``x2c`` (errata: OCR)."""
    assert _wrong_entries(printed_seed_entries()["M"], lagrangian_model()["mass"], rng) == set()


def test_printed_coriolis_matrix_has_three_wrong_entries(rng: np.random.Generator) -> None:
    """Seed 003 C: c_12, c_23, c_31 are wrong; the corrected ones (docs/errata.md) match."""
    d = lagrangian_model()
    _, m2, m3, l1, l2, l3, _, x2c, *_ = d["params"]
    t2, t3 = d["pos"][4:]
    _, _, w0, w1, w2, w3 = d["vel"]
    printed = printed_seed_entries()["C"]
    # rewrite the derived bias in the absolute rates W_k = phi_k_dot (theta0_dot stays free)
    omegas = sp.symbols("W1:4")
    rates = {w1: omegas[0] - w0, w2: omegas[1] - omegas[0], w3: omegas[2] - omegas[1]}
    regrouped = d["bias"].subs(rates).expand()
    derived = sp.Matrix(3, 3, lambda i, j: regrouped[i].coeff(omegas[j], 2))
    # theta0_dot drops out and no cross terms W_j W_k remain: C = c(q) [W_1^2, W_2^2, W_3^2]
    assert sp.expand(regrouped - derived * sp.Matrix([w**2 for w in omegas])) == sp.zeros(3, 1)
    assert _wrong_entries(printed, derived, rng) == {(1, 2), (2, 3), (3, 1)}
    s2, s3, s23 = sp.sin(t2), sp.sin(t3), sp.sin(t2 + t3)
    corrected = printed.copy()
    corrected[0, 1] = m3 * l3 * l2 * s3 - m3 * l1 * l2 * s2 - m2 * l1 * x2c * s2
    corrected[1, 2] = -m3 * l2 * l3 * s3
    corrected[2, 0] = m3 * l3 * l1 * s23
    assert _wrong_entries(corrected, derived, rng) == set()


def test_printed_G_is_the_transpose_of_the_matrix_multiplying_a(rng: np.random.Generator
                                                                ) -> None:
    """Seed 003 G: printed g_ij is the coefficient of a_i on joint j; read as rows it fails."""
    printed = printed_seed_entries()["G"]
    base = lagrangian_model()["base"]
    assert _wrong_entries(printed.T, base, rng) == set()
    assert _wrong_entries(printed, base, rng) == {(1, 2), (1, 3), (2, 1), (2, 3), (3, 1),
                                                  (3, 2)}


# ---------------------------------------------------------------------------------------
# Pinocchio: the same chain on planar base joints (PX, PY, RZ), links along local +y


def _pin_state(s: dict, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    qf = np.concatenate([rng.uniform(-1, 1, 2), [s["theta0"]], s["q"]])
    vf = np.concatenate([rng.uniform(-2, 2, 2), [s["theta0_dot"]], s["q_dot"]])
    af = np.concatenate([s["a"][:2] - [0.0, G_EARTH], [s["a"][2]], s["q_ddot"]])
    return qf, vf, af


def test_inverse_dynamics_matches_pinocchio_rnea(rng: np.random.Generator) -> None:
    worst = 0.0
    for _ in range(50):
        p = random_params(rng)
        s = random_state(rng)
        model = pinocchio_model(p, None, G_EARTH)
        qf, vf, af = _pin_state(s, rng)
        tau_pin = pin.rnea(model, model.createData(), qf, vf, af)[3:]
        tau = WheeledBipedSagittal(p).inverse_dynamics(**s)
        worst = max(worst, float(np.max(np.abs(tau - tau_pin))))
    assert worst < TOL


def test_forward_dynamics_matches_pinocchio_crba(rng: np.random.Generator) -> None:
    """Prescribed base: ``M_qq q_dd = tau - nle_q - M_qb a_b`` from Pinocchio's CRBA and RNEA."""
    worst = 0.0
    for _ in range(50):
        p = random_params(rng)
        s = random_state(rng)
        tau = rng.uniform(-20, 20, 3)
        model = pinocchio_model(p, None, G_EARTH)
        data = model.createData()
        qf, vf, af = _pin_state(s, rng)
        mm = pin.crba(model, data, qf)
        mm = np.triu(mm) + np.triu(mm, 1).T
        nle = pin.nonLinearEffects(model, data, qf, vf)
        q_ddot_pin = np.linalg.solve(mm[3:, 3:], tau - nle[3:] - mm[3:, :3] @ af[:3])
        ours = WheeledBipedSagittal(p).forward_dynamics(s["q"], s["q_dot"], tau, s["theta0"],
                                                        s["theta0_dot"], s["a"])
        worst = max(worst, float(np.max(np.abs(ours - q_ddot_pin))))
        # the round trip through inverse dynamics
        back = WheeledBipedSagittal(p).inverse_dynamics(s["q"], s["q_dot"], ours, s["theta0"],
                                                        s["theta0_dot"], s["a"])
        worst = max(worst, float(np.max(np.abs(back - tau))))
    assert worst < TOL


def _random_wheel(rng: np.random.Generator) -> WheelParams:
    return WheelParams(float(rng.uniform(0.1, 2.0)), float(rng.uniform(0.001, 0.1)), 0.1)


def test_free_floating_dynamics_matches_pinocchio_aba(rng: np.random.Generator) -> None:
    worst = 0.0
    for _ in range(30):
        p, wheel = random_params(rng), _random_wheel(rng)
        model = pinocchio_model(p, wheel, G_EARTH)
        x = np.concatenate([rng.uniform(-np.pi, np.pi, 6), rng.uniform(-3, 3, 6)])
        tau = rng.uniform(-10, 10, 3)
        acc_pin = pin.aba(model, model.createData(), x[:6], x[6:], np.r_[np.zeros(3), tau])
        acc = FlightModel(p, wheel).forward_dynamics(x, tau)[6:]
        # relative to the acceleration scale: light wheels give |acc| ~ 1e3 rad/s^2
        scale = max(1.0, float(np.max(np.abs(acc_pin))))
        worst = max(worst, float(np.max(np.abs(acc - acc_pin))) / scale)
    assert worst < TOL


def test_centroidal_momentum_map_matches_pinocchio(rng: np.random.Generator) -> None:
    worst = 0.0
    for _ in range(30):
        p, wheel = random_params(rng), _random_wheel(rng)
        model = pinocchio_model(p, wheel, G_EARTH)
        qf = rng.uniform(-np.pi, np.pi, 6)
        ag = pin.computeCentroidalMap(model, model.createData(), qf)[[0, 1, 5]]
        ours = centroidal_momentum_map(p, wheel, qf[3:], qf[2])
        worst = max(worst, float(np.max(np.abs(ours - ag))))
    assert worst < TOL


def test_momentum_map_agrees_with_the_general_reduced_multibody_model(
        rng: np.random.Generator) -> None:
    """The angular row against ``reorient.models.multibody.ReducedMultibody`` on the same
    chain under a free flyer (3-D, pitch about z): ``A_theta0 = A[2, 2]``, ``A_q = B[2]``."""
    from reorient.models import multibody

    for _ in range(5):
        p, wheel = random_params(rng), _random_wheel(rng)
        model = pin.Model()
        root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
        model.appendBodyToJoint(root, pin.Inertia(wheel.mass, np.zeros(3),
                                                  np.diag([1.0, 1.0, wheel.inertia])),
                                pin.SE3.Identity())
        parent, offset = root, 0.0
        for k, (m, c, inertia, length) in enumerate([(p.m1, p.x1c, p.I1, p.l1),
                                                     (p.m2, p.x2c, p.I2, p.l2),
                                                     (p.m3, p.l3, p.I3, 0.0)]):
            parent = model.addJoint(parent, pin.JointModelRZ(),
                                    pin.SE3(np.eye(3), np.array([0.0, offset, 0.0])),
                                    f"j{k + 1}")
            model.appendBodyToJoint(parent, pin.Inertia(m, np.array([0.0, c, 0.0]),
                                                        np.diag([1.0, 1.0, inertia])),
                                    pin.SE3.Identity())
            offset = length
        q = rng.uniform(-np.pi, np.pi, 3)
        a_mat, b_mat = multibody.ReducedMultibody.from_model(
            model, ["j1", "j2", "j3"]).momentum_matrices(q)
        row = centroidal_momentum_map(p, wheel, q, 0.0)[2]
        np.testing.assert_allclose([a_mat[2, 2], *b_mat[2]], row[2:], rtol=0, atol=TOL)


def test_momentum_map_linear_rows_are_mass_times_com_velocity(rng: np.random.Generator
                                                              ) -> None:
    """``p = m d(r_G)/dt``: central differences of :func:`center_of_mass` along a velocity."""
    p, wheel = random_params(rng), _random_wheel(rng)
    x = rng.uniform(-np.pi, np.pi, 6)
    v = rng.uniform(-2, 2, 6)
    h = 1e-6

    def com(s: float) -> np.ndarray:
        y = x + s * v
        return center_of_mass(p, wheel, y[3:], y[2], y[:2])

    total = wheel.mass + p.m1 + p.m2 + p.m3
    fd = total * (com(h) - com(-h)) / (2 * h)
    amap = centroidal_momentum_map(p, wheel, x[3:], x[2])
    np.testing.assert_allclose(amap[:2] @ v, fd, atol=1e-7)
    np.testing.assert_allclose(amap[2, :2], 0.0, atol=1e-14)  # L_G ignores base translation


def test_flight_conserves_momentum_under_arbitrary_torques(rng: np.random.Generator) -> None:
    """Dynamics from the mass matrix, momentum from the kinematic map: ``L_G`` stays put and
    the linear momentum falls at ``m g``."""
    p, wheel = BipedParams.default(), WheelParams.default()
    model = FlightModel(p, wheel)
    x0 = np.concatenate([np.zeros(2), rng.uniform(-1, 1, 4), rng.uniform(-2, 2, 6)])
    freq = rng.uniform(5, 15, 3)

    def torques(t: float, x: np.ndarray) -> np.ndarray:
        return 3.0 * np.sin(freq * t)

    traj = simulate(model, torques, x0, 0.5, dt=0.01, integrator="adaptive")
    assert traj.momentum_drift() < 1e-10
    total = wheel.mass + p.m1 + p.m2 + p.m3
    py = [centroidal_momentum_map(p, wheel, x[3:6], x[2])[1] @ x[6:] for x in traj.x]
    np.testing.assert_allclose(np.array(py) - py[0], -total * G_EARTH * traj.t, atol=1e-9)


def test_chain_on_a_fixed_base_conserves_energy(rng: np.random.Generator) -> None:
    """Base at rest (``a = (0, g, 0)``), no torques: ``1/2 q_d^T M q_d + sum m g y_k`` is
    constant along the forward dynamics (CoM heights written out here from the geometry)."""
    p = random_params(rng)
    model = StanceModel(WheeledBipedSagittal(p), lambda t: (0.0, 0.0, np.array([0.0, G_EARTH, 0.0])))

    def passive(t: float, x: np.ndarray) -> np.ndarray:
        return np.zeros(3)

    def energy(x: np.ndarray) -> float:
        phi = np.cumsum(x[:3])
        heights = np.array([p.x1c * np.cos(phi[0]),
                            p.l1 * np.cos(phi[0]) + p.x2c * np.cos(phi[1]),
                            p.l1 * np.cos(phi[0]) + p.l2 * np.cos(phi[1])
                            + p.l3 * np.cos(phi[2])])
        kinetic = 0.5 * x[3:6] @ model.biped.mass_matrix(x[:3], 0.0) @ x[3:6]
        return float(kinetic + G_EARTH * np.array([p.m1, p.m2, p.m3]) @ heights)

    x0 = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3), [0.0]])
    traj = simulate(model, passive, x0, 1.0, dt=0.01, integrator="adaptive")
    assert np.allclose(traj.state("t"), traj.t, atol=1e-12)  # the clock state is time
    # on a resting base with the chain's weight acting, its momentum about the axle changes
    # only by the gravity torque; at least it is a number everywhere
    assert np.all(np.isfinite(traj.momentum))
    e = np.array([energy(x) for x in traj.x])
    assert np.max(np.abs(e - e[0])) < 1e-9 * max(1.0, abs(e[0]))


def test_floating_mass_matrix_is_symmetric_positive_definite(rng: np.random.Generator) -> None:
    mm = floating_mass_matrix(random_params(rng), rng.uniform(-3, 3, 3), 0.3,
                              _random_wheel(rng))
    np.testing.assert_allclose(mm, mm.T, atol=1e-15)
    assert np.linalg.eigvalsh(mm).min() > 0.0


# ---------------------------------------------------------------------------------------
# parameters


def test_params_validation_names_field_and_bound() -> None:
    good = {n: 1.0 for n in PARAM_NAMES}
    with pytest.raises(InvalidParameterError, match=r"m2 = -1\.0 is invalid: must be > 0"):
        BipedParams(**{**good, "m2": -1.0})
    with pytest.raises(InvalidParameterError, match=r"x1c = -0\.1 is invalid: must be >= 0"):
        BipedParams(**{**good, "x1c": -0.1})
    with pytest.raises(InvalidParameterError, match=r"I3 = nan is invalid: must be a finite"):
        BipedParams(**{**good, "I3": float("nan")})
    with pytest.raises(InvalidParameterError, match=r"inertia = 0\.0 is invalid"):
        WheelParams(1.0, 0.0, 0.1)
    with pytest.raises(InvalidParameterError, match=r"params = .* must be a BipedParams"):
        WheeledBipedSagittal(good)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match=r"q = .* must be 3 finite numbers"):
        WheeledBipedSagittal(BipedParams(**good)).mass_matrix(np.zeros(2), 0.0)
    assert BipedParams(**good).x1c == 1.0


def test_stance_momentum_is_the_chains_angular_momentum_about_the_axle(rng: np.random.Generator
                                                                       ) -> None:
    """``StanceModel.momentum`` against ``sum I_k phi_k_dot + m_k r_k x r_k_dot`` about the axle,
    with the link CoMs written out from the geometry and their velocities by central
    differences (the axle at rest, the base turning at ``theta0_dot``)."""
    p = random_params(rng)
    theta0_dot = rng.uniform(-2.0, 2.0)
    model = StanceModel(WheeledBipedSagittal(p),
                        lambda t: (theta0_dot * t, theta0_dot, np.array([0.0, G_EARTH, 0.0])))
    q, q_dot = rng.uniform(-1.0, 1.0, 3), rng.uniform(-2.0, 2.0, 3)

    def coms(s: float) -> np.ndarray:
        phi = np.cumsum(q + s * q_dot) + theta0_dot * s
        e = np.stack([-np.sin(phi), np.cos(phi)], axis=1)
        return np.array([p.x1c * e[0], p.l1 * e[0] + p.x2c * e[1],
                         p.l1 * e[0] + p.l2 * e[1] + p.l3 * e[2]])

    h = 1e-6
    r, v = coms(0.0), (coms(h) - coms(-h)) / (2 * h)
    phi_dot = np.cumsum(q_dot) + theta0_dot
    masses, inertias = np.array([p.m1, p.m2, p.m3]), np.array([p.I1, p.I2, p.I3])
    raw = inertias @ phi_dot + masses @ (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0])
    assert model.momentum(np.concatenate([q, q_dot, [0.0]])) == pytest.approx(raw, rel=1e-8)

"""Limb assemblage (seed 002 sec. V), each formula checked against raw kinematics.

The reference route builds the world positions of the body CoM, the pivots and the limb CoMs
from the angles alone (no CoM bookkeeping of the module), differentiates them by complex step
(exact to rounding), and sums ``I omega + (r - r_c) x m (v - v_c)`` about the system CoM of an
assemblage that also translates.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from reorient.errors import InvalidParameterError, NotApplicableError
from reorient.models.limbs import LimbAssemblage
from reorient.models.planar import PlanarTwoBody

STEP = 1e-30  # complex step (s)
EXACT = 1e-12  # relative tolerance of exact algebra


# -- reference route: raw kinematics ---------------------------------------------------------
def raw_points(asm: LimbAssemblage, theta_b, theta_t, origin) -> np.ndarray:
    """World positions of body CoM then limb CoMs, ``(N + 1, 2)``; complex inputs allowed."""
    e_b = np.array([np.cos(theta_b), np.sin(theta_b)])
    e_t = np.array([np.cos(theta_t), np.sin(theta_t)])
    pivots = origin + asm.pivot_positions[:, None] * e_b
    limbs = pivots + (asm.phases * asm.limb_lengths)[:, None] * e_t
    return np.vstack([origin[None, :], limbs])


def masses(asm: LimbAssemblage) -> np.ndarray:
    return np.concatenate([[asm.body_mass], asm.limb_masses])


def raw_momentum(asm: LimbAssemblage, theta_b: float, theta_t: float, wb: float, wt: float,
                 origin=(0.3, -0.2), velocity=(1.1, 0.4)) -> tuple[float, float]:
    """Momentum about the moving system CoM, and the scale of its terms (rotation and the
    translation that cancels about the CoM)."""
    t = 1j * STEP
    p = raw_points(asm, theta_b + wb * t, theta_t + wt * t,
                   np.asarray(origin) + np.asarray(velocity) * t)
    r, v = p.real, p.imag / STEP
    m = masses(asm)
    r = r - m @ r / m.sum()
    v = v - m @ v / m.sum()
    h = (asm.body_inertia * wb + asm.limb_inertias.sum() * wt
         + m @ (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0]))
    locked = asm.body_inertia + asm.limb_inertias.sum() + m @ (r**2).sum(axis=1)
    drift = m @ np.hypot(*r.T) * np.hypot(*velocity)
    return float(h), float(locked * (abs(wb) + abs(wt)) + drift)


def raw_coefficients(asm: LimbAssemblage, theta_r: float) -> tuple[float, float]:
    """``(H_b, H_t)`` read off the raw momentum with unit rates."""
    return (raw_momentum(asm, 0.4, 0.4 + theta_r, 1.0, 0.0)[0],
            raw_momentum(asm, 0.4, 0.4 + theta_r, 0.0, 1.0)[0])


# -- assemblages ----------------------------------------------------------------------------
def random_assemblage(rng: np.random.Generator, n: int | None = None, **fields) -> LimbAssemblage:
    n = int(rng.integers(1, 8)) if n is None else n
    kw = dict(body_mass=rng.uniform(1.0, 20.0), body_inertia=rng.uniform(0.01, 2.0),
              pivot_positions=rng.uniform(-0.5, 0.5, n), limb_lengths=rng.uniform(0.0, 0.4, n),
              phases=rng.choice([-1.0, 1.0], n), limb_masses=rng.uniform(0.05, 2.0, n),
              limb_inertias=rng.uniform(0.0, 0.05, n) * (rng.random(n) < 0.7))
    kw.update(fields)
    return LimbAssemblage(**kw)


def balanced_independent(rng: np.random.Generator, n: int) -> LimbAssemblage:
    """(79) with ``sum m_i ell_i = 0``: the first two pivots solve both linear conditions."""
    a = random_assemblage(rng, n)
    m, sl, ell = a.limb_masses, a.phases * a.limb_lengths, a.pivot_positions.copy()
    lhs = np.array([[m[0], m[1]], [m[0] * sl[0], m[1] * sl[1]]])
    rhs = -np.array([m[2:] @ ell[2:], (m * sl)[2:] @ ell[2:]])
    ell[:2] = np.linalg.solve(lhs, rhs)
    return dataclasses.replace(a, pivot_positions=ell)


def offset_independent(rng: np.random.Generator, n: int) -> LimbAssemblage:
    """(79) with ``sum m_i ell_i != 0``: the last limb's length (and phase) solves (79)."""
    a = random_assemblage(rng, n)
    m, ell, s, l = a.limb_masses, a.pivot_positions, a.phases.copy(), a.limb_lengths.copy()
    big_m = a.total_mass
    big_l = m @ ell
    # K = sum m s ell l - L sum m s l / M, linear in l_N: K = K_rest + m_N s_N l_N (ell_N - L/M)
    k_rest = (m * s * l)[:-1] @ (ell[:-1] - big_l / big_m)
    x = -k_rest / (m[-1] * (ell[-1] - big_l / big_m))  # = s_N l_N
    s[-1], l[-1] = np.sign(x), abs(x)
    b = dataclasses.replace(a, phases=s, limb_lengths=l)
    assert abs(b.pivot_moment) > 1e-3
    return b


def rhex(**fields) -> LimbAssemblage:
    """Six identical legs, alternating tripods (illustrative values, not from the seed)."""
    kw = dict(body_mass=7.5, body_inertia=0.08,
              pivot_positions=[0.2, 0.2, 0.0, 0.0, -0.2, -0.2], limb_lengths=[0.08] * 6,
              phases=[1.0, -1.0, -1.0, 1.0, 1.0, -1.0], limb_masses=[0.1] * 6,
              limb_inertias=[2e-4] * 6)
    kw.update(fields)
    return LimbAssemblage(**kw)


# -- kinematics: eqs. (71), (75)-(77) -------------------------------------------------------
def test_positions_eq71_eq75_match_raw_kinematics(rng):
    for _ in range(20):
        a = random_assemblage(rng)
        th_b, th_r = rng.uniform(-np.pi, np.pi, 2)
        p = raw_points(a, th_b, th_b + th_r, np.array([0.7, -1.3]))
        p = p - masses(a) @ p / a.total_mass
        np.testing.assert_allclose(a.body_position(th_b, th_r), p[0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(a.limb_positions(th_b, th_r), p[1:], rtol=0, atol=1e-15)


def test_positions_broadcast_over_angles(rng):
    a = random_assemblage(rng, 3)
    th_b, th_r = rng.uniform(-3, 3, (4, 1)), rng.uniform(-3, 3, 5)
    limbs = a.limb_positions(th_b, th_r)
    assert limbs.shape == (4, 5, 3, 2)
    assert a.body_position(th_b, th_r).shape == (4, 5, 2)
    np.testing.assert_array_equal(limbs[2, 3], a.limb_positions(th_b[2, 0], th_r[3]))


def test_eq76_eq77_printed_forms_when_pivot_moment_vanishes(rng):
    a = balanced_independent(rng, 5)
    th_b, th_r = 0.3, 2.1
    e_rb = np.array([np.cos(th_b), np.sin(th_b)])
    e_rt = np.array([np.cos(th_b + th_r), np.sin(th_b + th_r)])
    c = -(a.limb_masses @ (a.phases * a.limb_lengths)) / a.total_mass  # eq. (76)
    np.testing.assert_allclose(a.body_position(th_b, th_r), c * e_rt, rtol=0, atol=1e-15)
    r_i = a.pivot_positions[:, None] * e_rb + (c + a.phases * a.limb_lengths)[:, None] * e_rt
    np.testing.assert_allclose(a.limb_positions(th_b, th_r), r_i, rtol=0, atol=1e-15)  # (77)


# -- angular momentum: eq. (78) in general --------------------------------------------------
def test_momentum_eq78_matches_raw_kinematics(rng):
    worst = 0.0
    for _ in range(40):
        a = random_assemblage(rng)
        th_b, th_t = rng.uniform(-4, 4, 2)
        wb, wt = rng.normal(0, 5, 2)
        h_ref, scale = raw_momentum(a, th_b, th_t, wb, wt)
        worst = max(worst, abs(a.momentum(wb, wt, th_t - th_b) - h_ref) / scale)
    assert worst < EXACT


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 6), seed=st.integers(0, 2**32 - 1),
       th_b=st.floats(-10, 10), th_t=st.floats(-10, 10),
       wb=st.floats(-50, 50), wt=st.floats(-50, 50))
def test_momentum_property_over_valid_ranges(n, seed, th_b, th_t, wb, wt):
    a = random_assemblage(np.random.default_rng(seed), n)
    h_ref, scale = raw_momentum(a, th_b, th_t, wb, wt)
    assert abs(a.momentum(wb, wt, th_t - th_b) - h_ref) <= EXACT * scale


def test_momentum_broadcasts(rng):
    a = random_assemblage(rng, 4)
    wb, wt, th_r = rng.normal(size=(3, 1)), rng.normal(size=(1, 4)), rng.uniform(-3, 3, 4)
    h = a.momentum(wb, wt, th_r)
    assert h.shape == (3, 4)
    assert h[1, 2] == pytest.approx(a.momentum(wb[1, 0], wt[0, 2], th_r[2]), rel=1e-14)


def test_body_moment_after_eq78_is_mb_c2_theta_t_dot(rng):
    # unnumbered line after (78): r_b x m_b r_b_dot = m_b c^2 theta_t_dot when sum m ell = 0
    a = balanced_independent(rng, 4)
    w_b, w_t = 0.7, -1.9
    p = raw_points(a, 0.2 + w_b * 1j * STEP, 1.2 + w_t * 1j * STEP, np.zeros(2))
    p = p - masses(a) @ p / a.total_mass
    r, v = p[0].real, p[0].imag / STEP
    c = -a.limb_moment / a.total_mass
    assert a.body_mass * (r[0] * v[1] - r[1] * v[0]) == pytest.approx(
        a.body_mass * c**2 * w_t, rel=EXACT)


# -- configuration independence: criterion (79) ---------------------------------------------
def test_criterion_79_is_exactly_theta_r_independence(rng):
    cases = ([balanced_independent(rng, n) for n in (2, 3, 6)]
             + [offset_independent(rng, n) for n in (2, 4, 7)])
    for a in cases:
        assert a.is_configuration_independent()
        h = [raw_coefficients(a, th) for th in (0.0, 1.0, 2.5, -2.0)]
        np.testing.assert_allclose(h, np.broadcast_to(h[0], (4, 2)), rtol=EXACT)
    for _ in range(20):
        a = random_assemblage(rng, int(rng.integers(1, 8)))
        h0, hpi = raw_coefficients(a, 0.0), raw_coefficients(a, np.pi)
        assert not a.is_configuration_independent()
        assert abs(h0[0] - hpi[0]) > 1e-9 * a.body_inertia


def test_criterion_79_printed_sum_equals_the_general_coupling(rng):
    # the printed left side of (79), with c from (76), equals the theta_r-dependent coefficient
    # K of the raw momentum even when sum m_i ell_i != 0
    for a in (random_assemblage(rng, 5), offset_independent(rng, 3), random_assemblage(rng, 1)):
        c = -(a.limb_masses @ (a.phases * a.limb_lengths)) / a.total_mass
        printed = a.limb_masses @ (a.pivot_positions * (c + a.phases * a.limb_lengths))
        h0, hpi = raw_coefficients(a, 0.0), raw_coefficients(a, np.pi)
        k_raw = (h0[0] - hpi[0]) / 2.0
        scale = a.limb_masses @ (np.abs(a.pivot_positions) * a.limb_lengths)
        assert abs(printed - k_raw) < EXACT * scale
        assert abs(a.coupling - k_raw) < EXACT * scale


def test_seed_claim_79_equal_limbs_in_phase_and_symmetric_pivots(rng):
    n = 5
    m = rng.uniform(0.1, 1.0, n)
    ell = rng.uniform(-0.4, 0.4, n)
    ell[-1] = -(m[:-1] @ ell[:-1]) / m[-1]  # sum m_i ell_i = 0
    a = random_assemblage(rng, n, limb_masses=m, pivot_positions=ell,
                          limb_lengths=[0.3] * n, phases=[-1.0] * n)
    assert a.is_configuration_independent()
    h = [raw_coefficients(a, th) for th in (0.0, 2.0)]
    np.testing.assert_allclose(h[0], h[1], rtol=EXACT)


def test_seed_claim_adding_a_limb_at_ell_zero_keeps_79(rng):
    a = balanced_independent(rng, 4)
    grown = LimbAssemblage(
        a.body_mass, a.body_inertia, np.append(a.pivot_positions, 0.0),
        np.append(a.limb_lengths, 0.25), np.append(a.phases, -1.0),
        np.append(a.limb_masses, 0.8), np.append(a.limb_inertias, 0.01))
    assert grown.is_configuration_independent()
    np.testing.assert_allclose(raw_coefficients(grown, 0.0), raw_coefficients(grown, 2.0),
                               rtol=EXACT)


def test_adding_a_limb_at_ell_zero_breaks_79_when_pivot_moment_nonzero(rng):
    # the claim needs sum m_i ell_i = 0: here (79) holds before and fails after
    a = offset_independent(rng, 3)
    grown = LimbAssemblage(
        a.body_mass, a.body_inertia, np.append(a.pivot_positions, 0.0),
        np.append(a.limb_lengths, 0.25), np.append(a.phases, 1.0),
        np.append(a.limb_masses, 0.8), np.append(a.limb_inertias, 0.0))
    assert a.is_configuration_independent()
    assert not grown.is_configuration_independent()
    h0, h2 = raw_coefficients(grown, 0.0), raw_coefficients(grown, 2.0)
    assert abs(h0[0] - h2[0]) > 1e-6


# -- closed forms (80)-(84) ------------------------------------------------------------------
def printed_eq80(a: LimbAssemblage) -> tuple[float, float]:
    """Eq. (80) as printed (derived under sum m_i ell_i = 0)."""
    m, s, l = a.limb_masses, a.phases, a.limb_lengths
    c = -(m @ (s * l)) / a.total_mass
    return (a.body_inertia + m @ a.pivot_positions**2,
            a.body_mass * c**2 + np.sum(a.limb_inertias + m * (s * l - (m @ (s * l))
                                                                / a.total_mass) ** 2))


def test_locked_inertias_eq80_match_raw_kinematics(rng):
    for a in [balanced_independent(rng, n) for n in (2, 3, 5, 7)]:
        for th in rng.uniform(-np.pi, np.pi, 3):
            np.testing.assert_allclose(a.locked_inertias(), raw_coefficients(a, th), rtol=EXACT)
        np.testing.assert_allclose(printed_eq80(a), a.locked_inertias(), rtol=EXACT)


def test_eq80_printed_needs_zero_pivot_moment(rng):
    # (79) holds with sum m_i ell_i != 0: printed (80) overstates H_b by L^2 / m_tot,
    # the generalised form matches the raw momentum
    for a in [offset_independent(rng, n) for n in (2, 3, 6)]:
        raw = raw_coefficients(a, 1.3)
        np.testing.assert_allclose(a.locked_inertias(), raw, rtol=EXACT)
        printed = printed_eq80(a)
        assert printed[1] == pytest.approx(raw[1], rel=EXACT)
        assert printed[0] - raw[0] == pytest.approx(a.pivot_moment**2 / a.total_mass, rel=1e-9)
        assert printed[0] - raw[0] > 1e-6


def test_locked_inertias_not_applicable_when_79_fails(rng):
    a = random_assemblage(rng, 3)
    with pytest.raises(NotApplicableError, match=r"criterion \(79\) fails"):
        a.locked_inertias()


def identical_symmetric(rng: np.random.Generator, phases_per_pair) -> LimbAssemblage:
    """Identical limbs on pivot pairs ``+-d`` sharing a phase (sum ell = sum s ell = 0)."""
    d = rng.uniform(0.05, 0.5, len(phases_per_pair))
    n = 2 * len(d)
    return random_assemblage(
        rng, n, pivot_positions=np.concatenate([d, -d]),
        phases=np.tile(phases_per_pair, 2).astype(float), limb_lengths=[rng.uniform(0.05, 0.4)] * n,
        limb_masses=[rng.uniform(0.1, 2.0)] * n, limb_inertias=[rng.uniform(0.0, 0.02)] * n)


def printed_eq81(a: LimbAssemblage) -> tuple[float, float]:
    n, m_t, l_t, i_t = a.n_limbs, a.limb_masses[0], a.limb_lengths[0], a.limb_inertias[0]
    sig, mt = a.phases.sum(), a.total_mass
    return (a.body_inertia + m_t * np.sum(a.pivot_positions**2),
            n * i_t + m_t * l_t**2 * (a.body_mass * m_t / mt**2 * sig**2
                                      + np.sum((a.phases - m_t * sig / mt) ** 2)))


def test_eq81_identical_limbs_match_raw_and_printed(rng):
    for phases in ([1, 1, -1], [1, -1], [-1, -1, -1, 1], [1]):
        a = identical_symmetric(rng, phases)
        raw = raw_coefficients(a, rng.uniform(-3, 3))
        np.testing.assert_allclose(a.uniform_locked_inertias(), raw, rtol=EXACT)
        np.testing.assert_allclose(printed_eq81(a), raw, rtol=EXACT)
        np.testing.assert_allclose(a.locked_inertias(), raw, rtol=EXACT)


def test_rhex_alternating_tripod_sum_s_zero_gives_eq82():
    a = rhex()
    assert a.phases.sum() == 0.0 and a.is_configuration_independent()
    n, m_t, l_t, i_t = 6, 0.1, 0.08, 2e-4
    eq82 = (a.body_inertia + m_t * np.sum(a.pivot_positions**2), n * (i_t + m_t * l_t**2))
    raw = raw_coefficients(a, 0.9)
    np.testing.assert_allclose(eq82, raw, rtol=EXACT)
    np.testing.assert_allclose(a.uniform_locked_inertias(), raw, rtol=EXACT)
    assert a.xi == pytest.approx(eq82[1] / sum(eq82), rel=EXACT)


def test_xrl_in_phase_sum_s_n_gives_eq83_eq84():
    a = rhex(phases=[1.0] * 6)  # all six legs share the same angle (XRL)
    n, m_t, l_t, i_t, m_b, mt = 6, 0.1, 0.08, 2e-4, a.body_mass, a.total_mass
    h_b = a.body_inertia + m_t * np.sum(a.pivot_positions**2)
    eq83 = n * i_t + m_t * l_t**2 * (m_b * m_t / mt**2 * n**2
                                     + n * ((m_b + n * m_t) / mt - m_t * n / mt) ** 2)
    eq84 = n * i_t + m_t * m_b / mt * l_t**2 * n * (n * m_t + m_b) / mt
    m_rt = m_b * n * m_t / mt  # reduced mass of body and the legs together
    raw = raw_coefficients(a, -2.2)
    for h_t in (eq83, eq84, n * i_t + m_rt * l_t**2):
        np.testing.assert_allclose((h_b, h_t), raw, rtol=EXACT)
    np.testing.assert_allclose(a.uniform_locked_inertias(), raw, rtol=EXACT)


@pytest.mark.parametrize("change, why", [
    (dict(limb_masses=[0.1] * 5 + [0.2]), "unequal masses"),
    (dict(limb_lengths=[0.08] * 5 + [0.07]), "unequal lengths"),
    (dict(limb_inertias=[2e-4] * 5 + [0.0]), "unequal inertias"),
    (dict(pivot_positions=[0.2, 0.2, 0.0, 0.0, -0.2, -0.1]), "sum ell != 0"),
    (dict(phases=[1.0, 1.0, -1.0, 1.0, -1.0, -1.0]), "sum s ell != 0, (79) fails"),
    (dict(pivot_positions=[0.1] * 6), "sum ell != 0 although (79) holds"),
])
def test_uniform_locked_inertias_not_applicable(change, why):
    if "(79) holds" in why:
        assert rhex(**change).is_configuration_independent()
    with pytest.raises(NotApplicableError, match=r"eq\. \(81\) needs identical limbs"):
        rhex(**change).uniform_locked_inertias()


# -- connection, xi, body rotation ----------------------------------------------------------
def test_connection_gives_zero_raw_momentum(rng):
    for _ in range(20):
        a = random_assemblage(rng)
        th_b, th_r, wr = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.normal(0, 4)
        wb = a.connection(th_r) * wr
        h, scale = raw_momentum(a, th_b, th_b + th_r, wb, wb + wr)
        assert abs(h) < EXACT * scale


def test_body_rate_with_momentum_reproduces_raw_momentum(rng):
    for _ in range(20):
        a = random_assemblage(rng)
        th_r, wr, h0 = rng.uniform(-3, 3), rng.normal(0, 4), rng.normal(0, 2)
        wb = a.body_rate(th_r, wr, h0)
        h, scale = raw_momentum(a, 0.5, 0.5 + th_r, wb, wb + wr)
        assert abs(h - h0) < EXACT * (scale + abs(h0))


def test_xi_eta_give_the_seed_tail_connection_form_and_bounds(rng):
    for a in [random_assemblage(rng) for _ in range(20)] + [balanced_independent(rng, 4)]:
        xi, eta = a.xi, a.eta
        th = np.linspace(-np.pi, np.pi, 13)
        seed_form = -xi * (1 - eta * np.cos(th)) / (1 - 2 * xi * eta * np.cos(th))
        np.testing.assert_allclose(a.connection(th), seed_form, rtol=EXACT, atol=1e-15)
        assert 0.0 <= xi < 1.0
        assert 2 * xi * abs(eta) < 1.0  # (53), either sign of eta
        assert eta**2 < (1 - xi) / xi  # (52)
        if a.is_configuration_independent():
            assert eta == 0.0 or abs(eta) < 1e-12
            np.testing.assert_allclose(-a.connection(th), xi, rtol=EXACT)


def test_single_limb_is_seed002_tail_as_in_planar_model():
    m0, i0, m1, i1, r, l = 30.0, 2.0, 1.5, 0.01, 0.4, 0.4
    tail = PlanarTwoBody(m0, i0, m1, i1, r, l)
    limb = LimbAssemblage(m0, i0, [-r], [l], [1.0], [m1], [i1])
    assert limb.xi == pytest.approx(tail.xi, rel=EXACT)
    assert limb.eta == pytest.approx(tail.eta, rel=EXACT)
    th_r = np.linspace(-3, 3, 7)
    np.testing.assert_allclose(limb.connection(th_r), tail.connection(th_r - np.pi), rtol=EXACT)


def raw_stroke(a: LimbAssemblage, th0: float, th1: float) -> float:
    """Body rotation by integrating the zero-momentum condition of the raw kinematics."""

    def rate(th_r, y):
        h_r = raw_momentum(a, y[0], y[0] + th_r, 0.0, 1.0)[0]  # theta_r_dot = 1 alone
        h_locked = raw_momentum(a, y[0], y[0] + th_r, 1.0, 1.0)[0]  # rigid rotation
        return [-h_r / h_locked]

    sol = solve_ivp(rate, (th0, th1), [0.0], method="DOP853", rtol=1e-13, atol=1e-14)
    return float(sol.y[0, -1])


def test_body_rotation_closed_form_when_79_holds(rng):
    a = balanced_independent(rng, 4)
    for th0, th1 in ((0.0, 1.0), (2.0, -5.0), (-1.0, 20.0)):
        assert a.body_rotation(th0, th1) == pytest.approx(raw_stroke(a, th0, th1), rel=1e-11)
    np.testing.assert_allclose(a.body_rotation([0.0, 1.0], 2.0), -a.xi * np.array([2.0, 1.0]),
                               rtol=EXACT)


def unwrapped_eq57(xi: float, eta: float, th0: float, th1: float) -> float:
    """Seed 002 eq. (57) with ``R`` continued across its branch cuts at ``pi + 2 pi k``."""
    g = np.sqrt((1 + 2 * xi * eta) / (1 - 2 * xi * eta))
    th = np.array([th0, th1])
    big_r = np.arctan(g * np.tan(th / 2)) + np.pi * np.round(th / (2 * np.pi))
    return float(-(th1 - th0) / 2 + (1 - 2 * xi) / np.sqrt(1 - (2 * xi * eta) ** 2)
                 * (big_r[1] - big_r[0]))


def test_body_rotation_quadrature_matches_raw_and_seed_eq57(rng):
    a = random_assemblage(rng, 3)
    assert not a.is_configuration_independent() and abs(a.eta) > 0.05
    for th0, th1 in ((-2.5, 2.9), (0.3, 13.0), (4.0, -17.5), (1.0, 1.0)):
        got = a.body_rotation(th0, th1)
        assert got == pytest.approx(raw_stroke(a, th0, th1), rel=1e-11, abs=1e-13)
        assert got == pytest.approx(unwrapped_eq57(a.xi, a.eta, th0, th1), rel=1e-12, abs=1e-14)
    both = a.body_rotation(np.array([0.3, 4.0]), np.array([13.0, -17.5]))
    assert both.shape == (2,)
    assert both[1] == pytest.approx(a.body_rotation(4.0, -17.5), rel=1e-14)


def test_body_rotation_over_hundreds_of_turns(rng):
    # a single adaptive quadrature gives up over ~300 turns; whole turns are counted instead
    for a in (random_assemblage(rng, 2), LimbAssemblage(30.0, 2.0, [-0.4], [0.4], [1.0],
                                                        [1.5], [0.0])):
        assert not a.is_configuration_independent()
        for th0, th1 in ((0.0, 2000.0), (1.7, -1500.3)):
            assert a.body_rotation(th0, th1) == pytest.approx(
                unwrapped_eq57(a.xi, a.eta, th0, th1), rel=1e-12)


# -- bad input -------------------------------------------------------------------------------
GOOD = dict(body_mass=5.0, body_inertia=0.1, pivot_positions=[0.2, -0.1, 0.0],
            limb_lengths=[0.1, 0.2, 0.0], phases=[1.0, -1.0, 1.0], limb_masses=[0.3, 0.2, 0.1],
            limb_inertias=[0.0, 1e-3, 2e-3])


@pytest.mark.parametrize("change, message", [
    (dict(body_mass=0.0), r"body_mass = 0\.0 is invalid: must be > 0"),
    (dict(body_mass=float("nan")), r"body_mass = nan is invalid: must be a finite number"),
    (dict(body_inertia=-1.0), r"body_inertia = -1\.0 is invalid: must be > 0"),
    (dict(pivot_positions=[0.2, np.inf, 0.0]), r"pivot_positions\[1\] = inf .*finite"),
    (dict(pivot_positions=[]), r"pivot_positions = \[\] .*non-empty 1-D"),
    (dict(limb_lengths=[0.1, -0.2, 0.0]), r"limb_lengths\[1\] = -0\.2 .*>= 0"),
    (dict(limb_lengths=[0.1, 0.2]), r"limb_lengths = .*of length 3, as pivot_positions"),
    (dict(phases=[1.0, 0.0, 1.0]), r"phases\[1\] = 0\.0 .*\+1 or -1"),
    (dict(phases=[[1.0, -1.0, 1.0]]), r"phases = .*non-empty 1-D"),
    (dict(limb_masses=["heavy", 0.2, 0.1]), r"limb_masses = .*a sequence of numbers"),
    (dict(limb_masses=[0.3, 0.2, 0.0]), r"limb_masses\[2\] = 0\.0 .*> 0"),
    (dict(limb_masses=[0.3, 0.2, 0.1, 0.4]), r"limb_masses = .*of length 3"),
    (dict(limb_inertias=[0.0, -1e-3, 0.0]), r"limb_inertias\[1\] = -0\.001 .*>= 0"),
    (dict(limb_lengths=[0.0] * 3, limb_inertias=[0.0] * 3),
     r"limb_lengths = .*no angular momentum"),
])
def test_invalid_parameters_name_field_and_bound(change, message):
    with pytest.raises(InvalidParameterError, match=message):
        LimbAssemblage(**{**GOOD, **change})


def test_frozen_with_read_only_arrays():
    a = LimbAssemblage(**GOOD)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.body_mass = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        a.limb_masses[0] = 1.0
    assert a.n_limbs == 3 and a.total_mass == pytest.approx(5.6, rel=1e-15)

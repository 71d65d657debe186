"""Quintic trajectory of seed 001 eq. (13): boundary conditions and the Appendix coefficients."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from reorient.control import Quintic
from reorient.errors import InvalidParameterError


def _random_quintic(rng: np.random.Generator) -> Quintic:
    t_f = float(rng.uniform(0.05, 2.0))
    x0 = tuple(float(v) for v in rng.normal(size=3) * (1.0, 3.0, 10.0))
    xf = tuple(float(v) for v in rng.normal(size=3) * (1.0, 3.0, 10.0))
    return Quintic(t_f, x0, xf)


def test_six_boundary_conditions(rng: np.random.Generator) -> None:
    for _ in range(20):
        traj = _random_quintic(rng)
        start = np.array(traj(0.0))
        end = np.array(traj(traj.t_f * (1.0 - 1e-15)))  # just inside, the polynomial itself
        np.testing.assert_allclose(start, traj.x0, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(end, traj.xf, rtol=1e-9, atol=1e-9)


def test_coefficients_match_sympy_solution_of_the_boundary_conditions(
        rng: np.random.Generator) -> None:
    # independent route: solve the 6 linear conditions symbolically
    t, T = sp.symbols("t T", positive=True)
    p0, v0, c0, pf, vf, cf = sp.symbols("p0 v0 c0 pf vf cf")
    a = sp.symbols("a0:6")
    p = sum(ai * t**i for i, ai in enumerate(a))
    conds = [p.subs(t, 0) - p0, sp.diff(p, t).subs(t, 0) - v0,
             sp.diff(p, t, 2).subs(t, 0) - c0, p.subs(t, T) - pf,
             sp.diff(p, t).subs(t, T) - vf, sp.diff(p, t, 2).subs(t, T) - cf]
    sol = sp.solve(conds, a, dict=True)[0]
    f = sp.lambdify((T, p0, v0, c0, pf, vf, cf), [sol[ai] for ai in a])
    for _ in range(10):
        traj = _random_quintic(rng)
        expected = np.array(f(traj.t_f, *traj.x0, *traj.xf), dtype=float)
        np.testing.assert_allclose(traj.coefficients, expected, rtol=1e-10,
                                   atol=1e-10 * np.abs(expected).max())


def test_velocity_and_acceleration_are_derivatives_of_position(rng: np.random.Generator) -> None:
    traj = _random_quintic(rng)
    t = np.linspace(0.0, traj.t_f, 20001)
    pos, vel, acc = traj(t)
    # second-order central differences on the interior
    np.testing.assert_allclose(np.gradient(pos, t)[1:-1], vel[1:-1], rtol=0,
                               atol=1e-5 * np.abs(vel).max())
    np.testing.assert_allclose(np.gradient(vel, t)[1:-1], acc[1:-1], rtol=0,
                               atol=1e-5 * np.abs(acc).max())


def test_printed_appendix_coefficients_miss_the_final_acceleration() -> None:
    # seed 001 Appendix prints theta0_dd in every acceleration slot of a3, a4, a5:
    # a3 = (20 d - (8 vf + 12 v0) T - (3 c0 - c0) T^2) / (2 T^3), a4 (... (3 c0 - 2 c0) T^2),
    # a5 (... + (c0 - c0) T^2). With c0 = 0 and cf != 0 those cannot reach cf.
    T, d, v0, vf, c0, cf = 0.3, 0.2, 0.0, 0.0, 0.0, 5.0
    printed = np.array([0.0, v0, c0 / 2,
                        (20 * d - (8 * vf + 12 * v0) * T - (3 * c0 - c0) * T**2) / (2 * T**3),
                        (-30 * d + (14 * vf + 16 * v0) * T + (3 * c0 - 2 * c0) * T**2) / (2 * T**4),
                        (12 * d - 6 * (vf + v0) * T + (c0 - c0) * T**2) / (2 * T**5)])
    acc_end = np.polynomial.polynomial.polyval(T, printed[2:] * [2, 6, 12, 20])
    assert acc_end == pytest.approx(0.0, abs=1e-9)  # printed form: final acceleration lost
    corrected = Quintic(T, (0.0, v0, c0), (d, vf, cf))
    assert corrected(T * (1 - 1e-15))[2] == pytest.approx(cf, rel=1e-8)


def test_rest_to_rest_is_symmetric_and_holds_outside_the_interval() -> None:
    traj = Quintic.rest_to_rest(0.15, 0.0, np.radians(3.0))
    t = np.linspace(0.0, 0.15, 301)
    pos, vel, acc = traj(t)
    # the rest-to-rest quintic is 10 s^3 - 15 s^4 + 6 s^5 (s = t/T): point-symmetric about T/2
    s = t / 0.15
    np.testing.assert_allclose(pos, np.radians(3.0) * (10 * s**3 - 15 * s**4 + 6 * s**5),
                               atol=1e-15)
    np.testing.assert_allclose(vel, vel[::-1], atol=1e-12)
    np.testing.assert_allclose(acc, -acc[::-1], atol=1e-9)
    after = np.array(traj(np.array([0.2, 1.0])))
    np.testing.assert_array_equal(after, [[np.radians(3.0)] * 2, [0.0, 0.0], [0.0, 0.0]])
    before = np.array(traj(-0.1))
    np.testing.assert_array_equal(before, [0.0, 0.0, 0.0])


def test_invalid_quintic_raises() -> None:
    with pytest.raises(InvalidParameterError, match=r"t_f = 0\.0 is invalid: must be > 0"):
        Quintic(0.0, (0, 0, 0), (1, 0, 0))
    with pytest.raises(InvalidParameterError, match=r"t_f = 1e\+300 is invalid: must be in \[1e-60, 1e\+60"):
        Quintic(1e300, (0, 0, 0), (1, 0, 0))  # T^5 overflows
    with pytest.raises(InvalidParameterError, match=r"x0 = .* \(position, velocity, acceler"):
        Quintic(1.0, (0, 0), (1, 0, 0))
    with pytest.raises(InvalidParameterError, match=r"xf\[1\] = nan"):
        Quintic(1.0, (0, 0, 0), (1, float("nan"), 0))

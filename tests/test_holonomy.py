"""Closed-form body rotation (seed 001 eqs. (7), (8); seed 002 eq. (57)) and holonomy (sec. 2.3).

Oracle: numeric integration of the momentum constraint (1) (DOP853 at rtol 1e-13) and adaptive
quadrature of the connection.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from reorient import NotApplicableError, simulate
from reorient.analysis.holonomy import body_rotation, classify, is_holonomic
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped


def integrate_constraint(model: PlanarTwoBody, q_of_t, qd_of_t, T: float, h0: float) -> float:
    """theta(T) - theta(0) from theta_dot = (h0 - M01 q_dot) / M00 along a prescribed q(t)."""
    sol = solve_ivp(lambda t, y: [model.body_rate(q_of_t(t), qd_of_t(t), h0)], (0, T), [0.0],
                    method="DOP853", rtol=1e-13, atol=1e-15)
    return float(sol.y[0, -1])


def smooth_sweep(q0: float, q1: float, T: float):
    s = lambda t: 10 * (t / T) ** 3 - 15 * (t / T) ** 4 + 6 * (t / T) ** 5  # noqa: E731
    sd = lambda t: (30 * (t / T) ** 2 - 60 * (t / T) ** 3 + 30 * (t / T) ** 4) / T  # noqa: E731
    return (lambda t: q0 + (q1 - q0) * s(t)), (lambda t: (q1 - q0) * sd(t))


@pytest.mark.parametrize(("q0", "q1"), [(0.0, 0.8), (-1.0, 1.0), (-2.5, 2.9), (0.3, 7.5),
                                        (1.0, -12.0), (3.0, 3.3)])
def test_eq7_matches_integration_of_the_constraint_including_long_sweeps(q0, q1, rng):
    for model in (machairas_quadruped(),
                  PlanarTwoBody(20.0, 1.2, 2.0, 0.03, 0.35, 0.5),
                  PlanarTwoBody(5.0, 0.1, 2.0, 0.0, 0.45, 0.2)):  # mu r l > mu l^2
        q, qd = smooth_sweep(q0, q1, 0.7)
        numeric = integrate_constraint(model, q, qd, 0.7, 0.0)
        assert body_rotation(model, q0, q1) == pytest.approx(numeric, abs=1e-10)
        quadrature = quad(model.connection, q0, q1, epsabs=1e-13, epsrel=1e-13, limit=500)[0]
        assert body_rotation(model, q0, q1) == pytest.approx(quadrature, abs=1e-11)


def test_eq57_equals_eq7_under_the_coordinate_map(rng):
    for _ in range(30):
        model = PlanarTwoBody(rng.uniform(1, 30), rng.uniform(0.05, 2), rng.uniform(0.2, 4),
                              rng.uniform(0, 0.1), rng.uniform(0, 0.5), rng.uniform(0.05, 0.6))
        q0, q1 = rng.uniform(-10, 10, 2)
        stroke = model.dimensionless().body_stroke(q0 + np.pi, q1 + np.pi)
        assert stroke == pytest.approx(body_rotation(model, q0, q1), abs=1e-11)


def test_printed_arctan_form_has_a_branch_cut_that_we_remove():
    """Printed eq. (7) with numpy arctan jumps across q = pi; ours is continuous (errata)."""
    m = machairas_quadruped()
    A = m.d11 - m.d00
    B = m.d00 + m.d11 - 2 * m.coupling
    C = np.sqrt((m.d00 + m.d11) ** 2 - (2 * m.coupling) ** 2)
    printed = lambda q0, q1: (-(q1 - q0) / 2 - A / C * np.arctan(B / C * np.tan(q1 / 2))  # noqa: E731
                              + A / C * np.arctan(B / C * np.tan(q0 / 2)))
    q0, q1 = 2.5, 3.8
    exact = quad(m.connection, q0, q1, epsabs=1e-14)[0]
    assert abs(printed(q0, q1) - exact) > 1.0  # off by pi A / C
    assert printed(q0, q1) - exact == pytest.approx(np.pi * A / C, rel=1e-9)
    assert body_rotation(m, q0, q1) == pytest.approx(exact, abs=1e-12)


def test_wheel_spinning_many_turns_is_linear():
    wheel = PlanarTwoBody.offset_wheel(30.0, 2.0, 0.5, 0.004, 0.2)
    turns = 400 * 2 * np.pi
    expected = -wheel.d11 / (wheel.d00 + wheel.d11) * turns
    assert body_rotation(wheel, 0.0, turns) == pytest.approx(expected, rel=1e-13)
    assert body_rotation(wheel, 0.0, turns) == pytest.approx(-wheel.xi * turns, rel=1e-13)


@pytest.mark.parametrize("model", [PlanarTwoBody.tail_at_com(30.0, 2.0, 1.5, 0.4),
                                   PlanarTwoBody(30.0, 2.0, 1.5, 0.02, 0.0, 0.4),
                                   PlanarTwoBody.offset_wheel(30.0, 2.0, 0.5, 0.004, 0.3)])
def test_eq8_nonzero_momentum_matches_integration(model):
    h0, T = 0.7, 0.6
    q, qd = smooth_sweep(-0.4, 2.2, T)
    numeric = integrate_constraint(model, q, qd, T, h0)
    assert body_rotation(model, -0.4, 2.2, h0=h0, duration=T) == pytest.approx(numeric, abs=1e-10)


def test_eq8_not_applicable_off_com_with_momentum():
    with pytest.raises(NotApplicableError, match="nonholonomic"):
        body_rotation(machairas_quadruped(), 0.0, 1.0, h0=0.1, duration=0.3)
    with pytest.raises(NotApplicableError, match="duration"):
        body_rotation(PlanarTwoBody.tail_at_com(30, 2, 1.5, 0.4), 0.0, 1.0, h0=0.1)


def _final_theta(model: PlanarTwoBody, h0: float, profile: str) -> float:
    """Tail goes 0 -> 1.2 -> 0 rad in 0.5 s along two different time profiles."""
    T = 0.5
    if profile == "sine":
        q = lambda t: 1.2 * np.sin(np.pi * t / T) ** 2  # noqa: E731
        qd = lambda t: 1.2 * np.pi / T * np.sin(2 * np.pi * t / T)  # noqa: E731
    else:
        q = lambda t: 1.2 * np.sin(np.pi * (t / T) ** 2) ** 2  # noqa: E731
        qd = lambda t: 1.2 * np.sin(2 * np.pi * (t / T) ** 2) * 2 * np.pi * t / T**2  # noqa: E731
    return integrate_constraint(model, q, qd, T, h0)


@pytest.mark.parametrize(("model", "h0"), [
    (machairas_quadruped(), 0.0), (machairas_quadruped(), 0.5),
    (PlanarTwoBody.tail_at_com(30.0, 2.0, 1.5, 0.4), 0.5),
    (PlanarTwoBody.offset_wheel(30.0, 2.0, 0.5, 0.004, 0.3), 0.5),
])
def test_is_holonomic_agrees_with_path_dependence(model, h0):
    """Holonomic <=> the same (q, t) end point gives the same theta along different paths."""
    gap = abs(_final_theta(model, h0, "sine") - _final_theta(model, h0, "chirp"))
    if is_holonomic(model, h0):
        assert gap < 1e-10
    else:
        assert gap > 1e-4
    assert classify(model, h0).reason


def test_classification_matches_seed001_conclusions():
    tail = machairas_quadruped()
    assert is_holonomic(tail, 0.0)
    assert not is_holonomic(tail, 1.0)
    assert "tail off the CoM" in classify(tail, 1.0).reason
    assert is_holonomic(PlanarTwoBody.beanie(30, 2, 1, 0.01), 3.0)


def test_simulated_rotation_matches_closed_form():
    """A torque-driven run from rest ends where eq. (7) says, given the final tail angle."""
    model = machairas_quadruped()
    traj = simulate(model, lambda t, x: 2.0 * np.sin(2 * np.pi * t / 0.4), [0, 0, 0, 0], 0.3)
    th, q = traj.state("theta"), traj.state("q")
    assert th[-1] - th[0] == pytest.approx(body_rotation(model, q[0], q[-1]), abs=1e-10)

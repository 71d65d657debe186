"""RK4 is written once for numpy and CasADi (reorient.sim.integrators.rk4_form, behind rk4_step
and the planners' sweeps) and once compiled
(reorient._kernels.scalar.rk4_stage / rk4_combine, which both compiled loops step with): the
two give the same bits on the same right-hand side."""

from __future__ import annotations

import numpy as np

from reorient._kernels.scalar import rk4_combine, rk4_stage
from reorient._numba import numba
from reorient.sim.integrators import rk4_step


def _rhs_numpy(t: float, x: np.ndarray) -> np.ndarray:
    """A forced Duffing oscillator with a polynomial drive (no libm call: both sides exact)."""
    return np.array([x[1], -x[0] - 0.3 * x[1] - 0.8 * x[0] ** 3 + 0.5 * t - 0.25 * t * t])


@numba.njit
def _rhs_compiled(t: float, x: np.ndarray, out: np.ndarray) -> None:
    out[0] = x[1]
    out[1] = -x[0] - 0.3 * x[1] - 0.8 * x[0] ** 3 + 0.5 * t - 0.25 * t * t


@numba.njit
def _rk4_compiled(x0: np.ndarray, times: np.ndarray) -> np.ndarray:
    n = x0.shape[0]
    X = np.empty((times.shape[0], n))
    x, y = x0.copy(), np.empty(n)
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    X[0] = x
    for s in range(times.shape[0] - 1):
        t, h = times[s], times[s + 1] - times[s]
        _rhs_compiled(t, x, k1)
        for a in range(n):
            y[a] = rk4_stage(x[a], h / 2, k1[a])
        _rhs_compiled(t + h / 2, y, k2)
        for a in range(n):
            y[a] = rk4_stage(x[a], h / 2, k2[a])
        _rhs_compiled(t + h / 2, y, k3)
        for a in range(n):
            y[a] = rk4_stage(x[a], h, k3[a])
        _rhs_compiled(t + h, y, k4)
        for a in range(n):
            x[a] = rk4_combine(x[a], h, k1[a], k2[a], k3[a], k4[a])
        X[s + 1] = x
    return X


def test_compiled_rk4_equals_numpy_rk4_bit_for_bit():
    rng = np.random.default_rng(7)
    times = np.cumsum(np.concatenate([[0.0], rng.uniform(1e-3, 2e-2, 400)]))  # uneven steps
    x0 = np.array([1.3, -0.4])
    X = _rk4_compiled(x0, times)
    x = x0.copy()
    for s in range(len(times) - 1):
        x = rk4_step(_rhs_numpy, times[s], x, times[s + 1] - times[s])
        assert np.array_equal(X[s + 1], x), s
    # and RK4 is fourth order on it: halving the step cuts the error ~16x against a fine run
    ref = _rk4_compiled(x0, np.linspace(0.0, 1.0, 4097))[-1]
    e1 = np.abs(_rk4_compiled(x0, np.linspace(0.0, 1.0, 33))[-1] - ref).max()
    e2 = np.abs(_rk4_compiled(x0, np.linspace(0.0, 1.0, 65))[-1] - ref).max()
    assert 12.0 < e1 / e2 < 20.0


def test_the_compiled_floating_offsets_are_the_layouts():
    from reorient._kernels.scalar import floating_starts
    from reorient.models.contracts import StateLayout

    for n in (0, 1, 2, 12):
        layout = StateLayout.floating([f"j{i}" for i in range(n)])
        starts = layout.starts()
        assert np.array_equal(np.array(floating_starts(n)), starts)
        names = layout.names
        assert names[starts[1]:starts[2]] == tuple(f"j{i}" for i in range(n))
        assert names[starts[2]:starts[3]] == ("omega_x", "omega_y", "omega_z")
        assert len(names) == starts[-1]


def test_the_symbolic_rk4_form_is_the_step_for_casadi_and_the_exponential_series_on_a_linear_ode():
    """The planners' attitude sweeps step by :func:`rk4_form` on CasADi expressions: on a
    linear ``x' = A x`` the built step is the degree-4 Taylor polynomial of ``exp(h A)``
    (classical RK4's stability function, an independent closed form), and on the Duffing
    right-hand side it gives :func:`rk4_step`'s numbers."""
    import casadi as ca

    from reorient.sim.integrators import rk4_form

    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    x, h = ca.SX.sym("x", 3), ca.SX.sym("h")
    step = ca.Function("step", [x, h], [rk4_form(lambda _, y: ca.DM(A) @ y, (0, 0, 0), x, h)])
    for dt in (1e-3, 0.1, 0.7):
        x0 = rng.normal(size=3)
        hA = dt * A
        series = sum(np.linalg.matrix_power(hA, k) / f for k, f in enumerate((1, 1, 2, 6, 24)))
        assert np.allclose(np.asarray(step(x0, dt)).ravel(), series @ x0, rtol=1e-13, atol=1e-14)
    t = ca.SX.sym("t")

    def duffing(s, y):
        return ca.vertcat(y[1], -y[0] - 0.3 * y[1] - 0.8 * y[0] ** 3 + 0.5 * s - 0.25 * s * s)

    y = ca.SX.sym("y", 2)
    sym = ca.Function("duffing", [t, y, h], [rk4_form(duffing, (t, t + h / 2, t + h), y, h)])
    for t0, y0, dt in ((0.0, [1.3, -0.4], 0.01), (0.7, [-0.2, 0.9], 0.05)):
        got = np.asarray(sym(t0, y0, dt)).ravel()
        assert np.allclose(got, rk4_step(_rhs_numpy, t0, np.array(y0), dt), rtol=1e-15, atol=1e-16)

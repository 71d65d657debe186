"""The structure-of-arrays lanes of the compiled batch rollouts: their branch-free sin/cos and
its libm fallback.

Oracles: long-double ``numpy.sin`` / ``numpy.cos`` (64-bit significand, an independent libm
path) for the accuracy in ulps, a plain-numpy twin of the kernel's operations for the kernel
itself (bit for bit), libm for non-finite and out-of-range inputs, and :func:`reorient.simulate`
for a rollout whose lane leaves the fast range.
"""

from __future__ import annotations

import math
import re

import numba
import numpy as np
import pytest

from reorient import simulate
from reorient.control.switched import saturated_pd
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.sim import batch_kernels as K
from reorient.sim.batch import rollout_batch, rollout_metrics


@numba.njit
def _sincos_array(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s, c = np.empty_like(x), np.empty_like(x)
    for i in range(x.size):
        s[i], c[i] = K.sincos(x[i])
    return s, c


def _sincos_numpy(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plain-numpy twin of ``batch_kernels._sincos_fast``, operation for operation."""
    fn = (x * K._INV_PIO2 + K._ROUND) - K._ROUND
    a, b = x - fn * K._PIO2_1, fn * K._PIO2_2
    hi = a - b
    bb = hi - a
    lo = (a - (hi - bb)) - (b + bb)
    lo = lo - fn * K._PIO2_2T
    r = hi + lo
    dr = lo - (r - hi)
    z = r * r
    w = z * z
    v = z * r
    ps = K._S2 + z * (K._S3 + z * K._S4) + z * w * (K._S5 + z * K._S6)
    s = r - ((z * (0.5 * dr - v * ps) - dr) - v * K._S1)
    pc = z * (K._C1 + z * (K._C2 + z * K._C3)) + w * w * (K._C4 + z * (K._C5 + z * K._C6))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + (z * pc - r * dr))
    s = np.where(np.abs(x) < K._TINY, x, s)
    n = np.where(np.abs(x) <= K.SINCOS_LIMIT, fn, 0.0).astype(np.int64)
    swap = (n & 1) != 0
    sin_x, cos_x = np.where(swap, c, s), np.where(swap, s, c)
    return np.where((n & 2) != 0, -sin_x, sin_x), np.where(((n + 1) & 2) != 0, -cos_x, cos_x)


def _ulps(value: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """``|value - exact|`` in units of the last place of the double nearest ``exact``."""
    return np.abs((value - exact) / np.spacing(np.abs(exact.astype(float))))


def test_sincos_is_within_one_ulp_over_the_fast_range():
    x = np.random.default_rng(3).uniform(-K.SINCOS_LIMIT, K.SINCOS_LIMIT, 1_000_000)
    x = np.concatenate([x, np.random.default_rng(4).uniform(-4.0, 4.0, 200_000)])
    s, c = _sincos_array(x)
    xl = x.astype(np.longdouble)
    ds, dc = _ulps(s, np.sin(xl)), _ulps(c, np.cos(xl))
    assert ds.max() < 0.8 and dc.max() < 0.8  # measured 0.77, 0.76 (libm: 0.52, 0.52)
    # against the double libm: at most one ulp apart, equal for most arguments
    assert np.all(_ulps(s, np.sin(x)) <= 1.0) and np.all(_ulps(c, np.cos(x)) <= 1.0)
    assert np.mean(s == np.sin(x)) > 0.95 and np.mean(c == np.cos(x)) > 0.95


def test_sincos_at_the_edges():
    k = np.arange(-64, 65, dtype=float)
    edges = np.concatenate([k * (np.pi / 2), k * (np.pi / 4), [np.pi / 4, -np.pi / 4],
                            np.nextafter(np.pi / 4, [0.0, 1.0]), [1e-300, -1e-300, 5e-324, 1e-9,
                            2.0**-27, -(2.0**-27), K.SINCOS_LIMIT, -K.SINCOS_LIMIT]])
    s, c = _sincos_array(edges)
    xl = edges.astype(np.longdouble)
    assert _ulps(s, np.sin(xl)).max() < 1.0 and _ulps(c, np.cos(xl)).max() < 1.0
    for z in (0.0, -0.0):  # sin keeps the sign of zero, as libm's
        sz, cz = K.sincos(z)
        assert math.copysign(1.0, sz) == math.copysign(1.0, z) and sz == 0.0 and cz == 1.0
    for tiny in (1e-300, 5e-324, 1e-20):
        assert K.sincos(tiny) == (tiny, 1.0)
    for bad in (math.inf, -math.inf, math.nan):  # NaN like libm, in the fast kernel too
        assert all(math.isnan(v) for v in K.sincos(bad))
        assert all(math.isnan(v) for v in K._sincos_fast(bad))
    for far in (1.5e5, -1e7, 1e300):  # beyond the fast range: libm itself
        assert K.sincos(far) == (math.sin(far), math.cos(far))


def test_sincos_kernel_equals_its_numpy_twin():
    x = np.concatenate([np.random.default_rng(5).uniform(-K.SINCOS_LIMIT, K.SINCOS_LIMIT, 100_000),
                        np.random.default_rng(6).uniform(-1.0, 1.0, 10_000), [0.0, -0.0, 1e-300]])
    s, c = _sincos_array(x)
    ts, tc = _sincos_numpy(x)
    np.testing.assert_array_equal(s, ts)
    np.testing.assert_array_equal(c, tc)


def test_a_lane_beyond_the_fast_range_is_done_on_libm():
    """One lane at q = 1e7 (where the fast kernel is wrong: it is told to redo) among others:
    every lane, samples and metrics, still equals simulate."""
    assert abs(K._sincos_fast(1e7)[0] - math.sin(1e7)) > 0.1  # the fallback is what keeps this lane right
    model = machairas_quadruped()
    law = saturated_pd(Motor.from_output(6.0, 25.0, current_limit=0.8), 300.0, 20.0, 0.4)
    X0 = np.random.default_rng(7).uniform(-0.3, 0.3, (70, 4))  # two blocks, the second partial
    X0[3, 1], X0[66, 1] = 1e7, -K.SINCOS_LIMIT + 1e-3  # the second crosses the limit in a stage
    X0[66, 3] = -5.0
    batch = rollout_batch(model, law, X0, 0.05)
    m = rollout_metrics(model, law, X0, 0.05)
    for i in (0, 3, 64, 66, 69):
        run = simulate(model, law, X0[i], 0.05, dt=1e-3)
        np.testing.assert_allclose(batch.x[:, i], run.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.u[:, i], run.u, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.momentum[:, i], run.momentum, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(m.final[i], batch.x[-1, i])
        assert m.momentum_drift[i] == pytest.approx(run.relative_drift(), abs=1e-15)


@numba.njit(error_model="numpy")
def _pd_pass(W: np.ndarray, n: int, excess: np.ndarray) -> int:
    """One vectorised pass of the saturated-PD lanes (compiled here, not cached, to inspect)."""
    return K._advance(K.KIND_PD, True, True, W, n, 0, 0.0, 1e-3, True, 1e-3, excess)


def test_the_lane_loop_is_vectorised():
    """The lane loop compiles to vector arithmetic on doubles (4 per AVX2 register here)."""
    W, excess = np.zeros(K._ROWS * K.BLOCK), np.zeros(K.BLOCK)
    W[K._C:K._C + 3 * K.BLOCK] = np.repeat([1.0, 0.5, 0.1], K.BLOCK)  # d00, d11, mu r l
    W[K._M:K._M + 3 * K.BLOCK] = 1.0  # a motor band
    assert _pd_pass(W, K.BLOCK, excess) == 0
    ir = _pd_pass.inspect_llvm(_pd_pass.signatures[0])
    assert len(re.findall(r"fdiv <\d+ x double>", ir)) >= 12  # plant (2) and band (1) per stage
    assert len(re.findall(r"<\d+ x double>", ir)) > 200

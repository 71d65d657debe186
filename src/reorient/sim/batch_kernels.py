"""Compiled fixed-step RK4 of many planar body + appendage systems and their controllers.

The kernels are the numba twins of the Python code they replace, written operation for
operation in the same order so a compiled rollout equals :func:`reorient.simulate` to
round-off (``1e-12``):

* plant: :meth:`reorient.models.planar.PlanarTwoBody.forward_dynamics` (the planar tail
  paper, eq. (2) solved in closed form) and :meth:`~PlanarTwoBody.momentum` (eq. (1));
* step: :func:`reorient.sim.integrators.rk4_step`, on the samples of
  :class:`reorient.sim.schedule.Schedule`, the input evaluated in every stage;
* controllers (:data:`KIND_*`, their parameters in a row of ``P``, layout :data:`P_WIDTH`):
  the body PD of the motor template report, eq. (34) (:class:`~reorient.control.switched.BodyPD`),
  the time- and event-switched bang-bang of eqs. (16), (33), the feedback-linearising tail and
  body laws of the planar tail paper, eqs. (10), (12) tracking a :class:`~reorient.control.Quintic`
  (eq. (13)), each optionally clipped to the motor's torque-speed band
  (:meth:`reorient.motor.Motor.saturate`, the motor template report, eq. (36));
* sin/cos: :func:`sincos`, fdlibm's reduction by pi/2 and kernel polynomials made branch-free
  (within 0.8 ulp for ``|x| <= SINCOS_LIMIT``; libm's are within 0.52).

Layout: one row per system in each parameter array (model constants ``(N, 3)``, controller
``(N, P_WIDTH)``, motor ``(N, 3)``), so a sweep gives every system its own parameters. The
systems are split into blocks of :data:`BLOCK`, one contiguous chunk of blocks per thread
(``prange``; each chunk allocates its work arrays once). A block is kept
as structure-of-arrays lanes: one work array holds a row of ``BLOCK`` values per state,
parameter and running metric at fixed offsets, and each sample advances all the block's
lanes in one loop (:func:`_advance`: sample stage, metrics, the RK4 stages) whose body has no
calls and no data-dependent branches once LLVM has inlined the helpers (``min``/``max`` and
the branches of the laws become selects), so LLVM's loop vectoriser runs it across lanes: 4
doubles per vector on this AVX-512 machine, whose LLVM tuning prefers 256-bit vectors. The
controller kind is a constant of each compiled kernel (:func:`_kernel`, one per kind); the
motor clip is a runtime flag (a select). A lane where the fast sin/cos does not serve a stage
angle (``|x| > SINCOS_LIMIT`` or not finite) is flagged and left untouched by the vectorised
pass, then done again by the same code on libm's ``math.sin`` / ``math.cos``, so the results
do not depend on the angle's size. Per step, all in the vector loop: 4 sin/cos pairs (77
arithmetic operations each) and about 290 other arithmetic operations
(``benchmarks/bench_batch.py``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from reorient._kernels.scalar import horner, rk4_combine, rk4_stage, torque_band
from reorient._numba import numba
from reorient.models.planar import accelerations, body_terms, tail_terms

#: the kernels' helpers: numba functions that LLVM inlines into each kernel (so its constant
#: ``kind`` folds and the lane loop vectorises), with IEEE division (no ZeroDivisionError
#: branch in a lane)
_inline = numba.njit(cache=True, forceinline=True, error_model="numpy")

# the planar model's formulas, compiled into the lanes (one formula for both paths)
_accelerations = _inline(accelerations)
_tail_terms = _inline(tail_terms)
_body_terms = _inline(body_terms)

#: controller kinds (what row ``P[i]`` holds)
KIND_PD, KIND_TIME_BANG, KIND_EVENT_BANG, KIND_TAIL, KIND_BODY = range(5)
#: width of a controller parameter row
P_WIDTH = 32
# offsets in a row: PD [kp, kd, theta_final]; bang-bang [switch, direction];
# tracking [kp, kv, h0, S0, m01, m11, coupling, t_f, x0 (3), xf (3), pos (6), vel (5), acc (4)]
_TF, _X0, _XF, _POS, _VEL, _ACC = 7, 8, 11, 14, 20, 25
#: rows of a model: ``[S0 = d00 + d11, m01, m11, mu r l]`` (:mod:`reorient.models.planar`)
C_WIDTH = 4
#: per-rollout metrics, the columns of the kernel's ``metrics`` output
METRICS = ("theta_final", "q_final", "theta_dot_final", "q_dot_final", "peak_torque",
           "peak_speed", "peak_power", "saturated_time", "momentum_drift", "rest_time",
           "stop_time", "singular", "drift_scale")
#: systems per parallel block, the lanes one thread advances together
BLOCK = 64

# --- sin/cos: fdlibm (e_rem_pio2.c, k_sin.c, k_cos.c), branch-free --------------------------
#: largest |x| the fast :func:`sincos` path serves (beyond it, libm)
SINCOS_LIMIT = 1e5
_INV_PIO2 = 6.36619772367581382433e-01  # 2 / pi
_PIO2_1 = 1.57079632673412561417e+00  # pi/2, first 33 bits
_PIO2_2 = 6.07710050630396597660e-11  # pi/2, next 33 bits
_PIO2_2T = 2.02226624879595063154e-21  # pi/2 - _PIO2_1 - _PIO2_2
_TINY = 2.0**-27  # below it sin x rounds to x
_ROUND = 6755399441055744.0  # 1.5 * 2**52: (y + _ROUND) - _ROUND is y rounded to an integer
# minimax polynomials on [-pi/4, pi/4]: sin r = r + S1 r^3 + ... + S6 r^13,
# cos r = 1 - r^2/2 + C1 r^4 + ... + C6 r^14
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@_inline
def _two_diff(a: float, b: float) -> tuple[float, float]:
    """``(s, e)`` with ``s = fl(a - b)`` and ``a - b = s + e`` exactly (Knuth's two-sum)."""
    s = a - b
    bb = s - a
    return s, (a - (s - bb)) - (b + bb)


@_inline
def _reduce(x: float) -> tuple[float, float, float]:
    """``(n, r, dr)`` with ``x = n pi/2 + r + dr``, ``|r| <~ pi/4``, ``|dr| <= ulp(r) / 2``.

    Cody-Waite with pi/2 in three parts: ``n * _PIO2_1`` and ``n * _PIO2_2`` are exact for
    ``|n| < 2**20`` (33-bit parts), ``x - n * _PIO2_1`` is exact (Sterbenz), the second
    subtraction keeps its rounding error (two-sum) and the third part lands in the tail."""
    fn = (x * _INV_PIO2 + _ROUND) - _ROUND
    hi, lo = _two_diff(x - fn * _PIO2_1, fn * _PIO2_2)
    lo = lo - fn * _PIO2_2T
    r = hi + lo
    return fn, r, lo - (r - hi)


@_inline
def _sincos_fast(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` for ``|x| <= SINCOS_LIMIT`` without branches (NaN for a non-finite
    ``x``, inaccurate beyond the limit): fdlibm's ``__kernel_sin`` / ``__kernel_cos`` of the
    reduced ``r + dr``, then the quadrant ``n mod 4`` by selects."""
    fn, r, dr = _reduce(x)
    z = r * r
    w = z * z
    v = z * r
    ps = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    s = r - ((z * (0.5 * dr - v * ps) - dr) - v * _S1)
    pc = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + (z * pc - r * dr))
    s = x if abs(x) < _TINY else s  # fdlibm: sin x = x there (and the sign of a zero kept)
    n = int(fn if abs(x) <= SINCOS_LIMIT else 0.0)
    swap = (n & 1) != 0  # odd quadrant: sin x = +-cos r, cos x = -+sin r
    sin_x = c if swap else s
    cos_x = s if swap else c
    return (-sin_x if (n & 2) != 0 else sin_x), (-cos_x if ((n + 1) & 2) != 0 else cos_x)


@_inline
def sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)``: the branch-free kernel of the rollouts for ``|x| <= SINCOS_LIMIT``
    (within 1 ulp of libm there), ``math.sin`` / ``math.cos`` beyond it and for non-finite ``x``."""
    if abs(x) <= SINCOS_LIMIT:
        return _sincos_fast(x)
    return math.sin(x), math.cos(x)


@_inline
def _trig(fast: bool, x: float) -> tuple[float, float, int]:
    """``(cos x, sin x, redo)``: the fast kernel, with ``redo = 1`` where it does not serve
    ``x``, when ``fast``; libm otherwise."""
    if fast:
        s, c = _sincos_fast(x)
        return c, s, 0 if abs(x) <= SINCOS_LIMIT else 1
    return math.cos(x), math.sin(x), 0


# --- controllers and plant ---------------------------------------------------------------------
@_inline
def _bounds(m: np.ndarray, speed: float) -> tuple[float, float]:
    """:func:`reorient.control.motor_limits.torque_band` with ``m = [G tau_s, omega_0 / G, beta G tau_s]``."""
    return torque_band(m[0], m[1], m[2], speed)


@_inline
def _saturate(m: np.ndarray, torque: float, speed: float) -> float:
    """:meth:`Motor.saturate`: clip to the band, the voltage-limited torque beyond it."""
    lo, hi = _bounds(m, speed)
    if lo > hi:
        if speed > 0:
            return m[0] * (1.0 - speed / m[1])
        return -m[0] * (1.0 + speed / m[1])
    return min(max(torque, lo), max(hi, lo))


@_inline
def _reference(p: np.ndarray, t: float) -> tuple[float, float, float]:
    """:meth:`Quintic.__call__`: (pos, vel, acc) at ``t``, held at the ends."""
    if t < 0.0:
        return p[_X0], p[_X0 + 1], p[_X0 + 2]
    if t > p[_TF]:
        return p[_XF], p[_XF + 1], p[_XF + 2]
    return horner(p, _POS, 6, t), horner(p, _VEL, 5, t), horner(p, _ACC, 4, t)


@_inline
def control(kind: int, limited: bool, p: np.ndarray, m: np.ndarray, t: float, th: float,
            q: float, wb: float, wq: float, cq: float, sq: float) -> tuple[float, float, bool]:
    """``(requested, applied, singular)`` torque of controller ``kind`` at ``(t, x)`` with
    ``cq, sq = cos q, sin q``; the applied torque is the request clipped to the motor band
    when ``limited``. (``p``, ``m``: a parameter and a motor row, arrays or tuples.)"""
    singular = False
    if kind == KIND_PD:  # the motor template report, eq. (34): tau = -(Kp (th_f - th) - Kd th_dot)
        tau = -(p[0] * (p[2] - th) - p[1] * wb)
    elif kind == KIND_TIME_BANG or kind == KIND_EVENT_BANG:  # eqs. (16), (33)
        d = p[1]
        if kind == KIND_TIME_BANG:
            accelerate = t < p[0]
        else:
            accelerate = d * (th - p[0]) < 0.0
        lo, hi = _bounds(m, wq)
        if accelerate:
            tau = lo if d > 0 else hi
        elif d * wb > 0.0:
            tau = hi if d > 0 else lo
        else:
            tau = 0.0
    else:
        kp, kv, h0, S0, m01, m11, k = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
        d10 = k * cq
        S = S0 + 2.0 * d10
        n = m01 + d10
        s10 = k * sq
        pos, vel, acc = _reference(p, t)
        if kind == KIND_TAIL:  # the planar tail paper, eqs. (9)-(10)
            D, C = _tail_terms(S, n, m11, s10, wq)
            G = s10 * h0**2 / S**2
            v = acc + kv * (vel - wq) + kp * (pos - q)
            tau = D * v + C * wq + G
        else:  # the planar tail paper, eqs. (11)-(12), q_dot from eq. (1)
            singular = abs(n) <= 1e-12 * (m01 + k)
            qd = (h0 - S * wb) / n
            D_star, C_star = _body_terms(S, n, m11, s10, qd, wb)
            v = acc + kv * (vel - wb) + kp * (pos - th)
            tau = D_star * v + C_star
    applied = _saturate(m, tau, wq) if limited else tau
    return tau, applied, singular


@_inline
def _plant(c: np.ndarray, cq: float, sq: float, wb: float, wq: float, tau: float
           ) -> tuple[float, float]:
    """Accelerations of :meth:`PlanarTwoBody.forward_dynamics` (its own formula,
    :func:`~reorient.models.planar.accelerations`), ``c = [S0, m01, m11, mu r l]``, at
    ``cq, sq = cos q, sin q``."""
    return _accelerations(c[0], c[1], c[2], c[3] * cq, c[3] * sq, wb, wq, tau)


@_inline
def _momentum(c: np.ndarray, cq: float, wb: float, wq: float) -> float:
    """Eq. (1): ``M00 theta_dot + M01 q_dot`` (:meth:`PlanarTwoBody.momentum`), ``cq = cos q``."""
    d10 = c[3] * cq
    return (c[0] + 2.0 * d10) * wb + (c[1] + d10) * wq


@_inline
def _gross(c: np.ndarray, cq: float, wb: float, wq: float) -> float:
    """``|M00 theta_dot| + |M01 q_dot|``: the momentum body and tail carry, the drift's scale
    (:func:`reorient.sim.trajectory.momentum_scale`)."""
    d10 = c[3] * cq
    return abs((c[0] + 2.0 * d10) * wb) + abs((c[1] + d10) * wq)


# --- lanes ---------------------------------------------------------------------------------------
# a block's work array: row r (BLOCK lanes) starts at r * BLOCK: the state, model (C_WIDTH rows),
# motor (3), stops, the running metrics, the sample's applied torque and momentum (for the record),
# the redo flag, the drift's scale, then the P_WIDTH controller parameters
(_TH, _Q, _WB, _WQ, _C, _M, _QMIN, _QMAX, _H0, _PEAK_TAU, _PEAK_W, _PEAK_P, _DRIFT, _MAX_REQ,
 _LAST, _STOP, _SING, _FIN, _TAU, _HK, _REDO, _GROSS, _P) = (BLOCK * r for r in (
     0, 1, 2, 3, 4, 8, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27))
_ROWS = 27 + P_WIDTH


@_inline
def _advance(kind: int, limited: bool, fast: bool, W: np.ndarray, n: int, k: int, t: float,
             h: float, advance: bool, rest_rate: float, excess: np.ndarray) -> int:
    """Sample ``k`` (time ``t``) of the ``n`` lanes of a block's work array ``W``: the metrics of
    the sample, then (if ``advance``) the RK4 step to ``t + h``. With ``fast`` (the vectorised
    pass) a lane where the fast sin/cos does not serve a stage angle is only flagged (row
    ``_REDO``), and the count of those is returned; without, the flagged lanes are done on libm."""
    B = BLOCK
    redo_count = 0
    for j in range(n):
        if not fast and W[_REDO + j] == 0:
            continue
        c = (W[_C + j], W[_C + B + j], W[_C + 2 * B + j], W[_C + 3 * B + j])
        m = (W[_M + j], W[_M + B + j], W[_M + 2 * B + j])
        o = _P + j  # the lane's controller row
        p = (W[o], W[o + B], W[o + 2 * B], W[o + 3 * B], W[o + 4 * B], W[o + 5 * B],
             W[o + 6 * B], W[o + 7 * B], W[o + 8 * B], W[o + 9 * B], W[o + 10 * B],
             W[o + 11 * B], W[o + 12 * B], W[o + 13 * B], W[o + 14 * B], W[o + 15 * B],
             W[o + 16 * B], W[o + 17 * B], W[o + 18 * B], W[o + 19 * B], W[o + 20 * B],
             W[o + 21 * B], W[o + 22 * B], W[o + 23 * B], W[o + 24 * B], W[o + 25 * B],
             W[o + 26 * B], W[o + 27 * B], W[o + 28 * B], W[o + 29 * B], W[o + 30 * B],
             W[o + 31 * B])
        th, q, wb, wq = W[_TH + j], W[_Q + j], W[_WB + j], W[_WQ + j]
        cq, sq, redo = _trig(fast, q)
        req, tau, sing = control(kind, limited, p, m, t, th, q, wb, wq, cq, sq)
        hk = _momentum(c, cq, wb, wq)
        gross = _gross(c, cq, wb, wq)
        # rk4_step (rk4_stage / rk4_combine): stages at t, t + h/2, t + h/2, t + h
        half = h / 2
        a1b, a1q = _plant(c, cq, sq, wb, wq, tau)
        k1 = (wb, wq, a1b, a1q)
        y = (rk4_stage(th, half, k1[0]), rk4_stage(q, half, k1[1]), rk4_stage(wb, half, k1[2]),
             rk4_stage(wq, half, k1[3]))
        cq, sq, r2 = _trig(fast, y[1])
        tau2 = control(kind, limited, p, m, t + half, y[0], y[1], y[2], y[3], cq, sq)[1]
        a2b, a2q = _plant(c, cq, sq, y[2], y[3], tau2)
        k2 = (y[2], y[3], a2b, a2q)
        y = (rk4_stage(th, half, k2[0]), rk4_stage(q, half, k2[1]), rk4_stage(wb, half, k2[2]),
             rk4_stage(wq, half, k2[3]))
        cq, sq, r3 = _trig(fast, y[1])
        tau3 = control(kind, limited, p, m, t + half, y[0], y[1], y[2], y[3], cq, sq)[1]
        a3b, a3q = _plant(c, cq, sq, y[2], y[3], tau3)
        k3 = (y[2], y[3], a3b, a3q)
        y = (rk4_stage(th, h, k3[0]), rk4_stage(q, h, k3[1]), rk4_stage(wb, h, k3[2]),
             rk4_stage(wq, h, k3[3]))
        cq, sq, r4 = _trig(fast, y[1])
        tau4 = control(kind, limited, p, m, t + h, y[0], y[1], y[2], y[3], cq, sq)[1]
        a4b, a4q = _plant(c, cq, sq, y[2], y[3], tau4)
        redo = redo | r2 | r3 | r4
        W[_REDO + j] = redo
        redo_count += redo
        if redo == 0:
            # the sample's metrics: peaks (motor_peaks), the excess over the request
            # (saturation), |h - h(0)| (relative_drift), the last sample moving, the first
            # beyond the stops; the sample's input and momentum for the record
            W[_TAU + j], W[_HK + j] = tau, hk
            W[_SING + j] = max(W[_SING + j], 1.0 if sing else 0.0)
            W[_FIN + j] = W[_FIN + j] if abs(hk) < math.inf else 0.0
            W[_DRIFT + j] = max(W[_DRIFT + j], abs(hk - W[_H0 + j]))
            W[_GROSS + j] = max(W[_GROSS + j], gross)
            W[_PEAK_TAU + j] = max(W[_PEAK_TAU + j], abs(tau))
            W[_PEAK_W + j] = max(W[_PEAK_W + j], abs(wq))
            W[_PEAK_P + j] = max(W[_PEAK_P + j], abs(tau * wq))
            W[_MAX_REQ + j] = max(W[_MAX_REQ + j], abs(req))
            excess[k * B + j] = abs(req - tau)
            W[_LAST + j] = k if abs(wb) > rest_rate else W[_LAST + j]
            beyond = (W[_STOP + j] < 0.0) & ((q < W[_QMIN + j]) | (q > W[_QMAX + j]))
            W[_STOP + j] = k if beyond else W[_STOP + j]
            if advance:
                W[_TH + j] = rk4_combine(th, h, k1[0], k2[0], k3[0], y[2])
                W[_Q + j] = rk4_combine(q, h, k1[1], k2[1], k3[1], y[3])
                W[_WB + j] = rk4_combine(wb, h, k1[2], k2[2], k3[2], a4b)
                W[_WQ + j] = rk4_combine(wq, h, k1[3], k2[3], k3[3], a4q)
    return redo_count


@_inline
def _block(kind: int, limited: bool, b: int, C: np.ndarray, P: np.ndarray, M: np.ndarray,
           X0: np.ndarray, times: np.ndarray, stops: np.ndarray, rest_rate: float,
           sat_rtol: float, drift_floor: float, record: bool, X: np.ndarray, U: np.ndarray,
           H: np.ndarray, metrics: np.ndarray, W: np.ndarray, excess: np.ndarray) -> None:
    """The rollouts of block ``b`` (systems ``b BLOCK`` to ``(b + 1) BLOCK``) of :func:`rollout`,
    in the thread's work arrays ``W`` (``_ROWS BLOCK``) and ``excess`` (``T BLOCK``), which it
    initialises."""
    T = times.shape[0]
    i0 = b * BLOCK
    n = min(X0.shape[0], i0 + BLOCK) - i0
    for j in range(n):
        i = i0 + j
        W[_TH + j], W[_Q + j], W[_WB + j], W[_WQ + j] = X0[i, 0], X0[i, 1], X0[i, 2], X0[i, 3]
        for r in range(C_WIDTH):
            W[_C + r * BLOCK + j] = C[i, r]
        for r in range(3):
            W[_M + r * BLOCK + j] = M[i, r]
        for r in range(P_WIDTH):
            W[_P + r * BLOCK + j] = P[i, r]
        W[_QMIN + j], W[_QMAX + j] = stops[i, 0], stops[i, 1]
        W[_H0 + j] = _momentum(C[i], math.cos(X0[i, 1]), X0[i, 2], X0[i, 3])
        W[_PEAK_TAU + j] = W[_PEAK_W + j] = W[_PEAK_P + j] = W[_DRIFT + j] = 0.0
        W[_GROSS + j] = 0.0
        W[_MAX_REQ + j] = W[_SING + j] = 0.0
        W[_LAST + j] = W[_STOP + j] = -1.0
        W[_FIN + j] = 1.0
    for k in range(T):
        t = times[k]
        advance = k < T - 1
        h = times[k + 1] - t if advance else 0.0
        if record:  # the samples, as simulate records them: U[k] is applied from sample k
            for j in range(n):
                X[k, i0 + j, 0], X[k, i0 + j, 1] = W[_TH + j], W[_Q + j]
                X[k, i0 + j, 2], X[k, i0 + j, 3] = W[_WB + j], W[_WQ + j]
        if _advance(kind, limited, True, W, n, k, t, h, advance, rest_rate, excess) > 0:
            # rare: a plain int kind, so one libm pass is compiled for every kernel
            _advance(kind + 0, limited, False, W, n, k, t, h, advance, rest_rate, excess)
        if record:
            for j in range(n):
                U[k, i0 + j], H[k, i0 + j] = W[_TAU + j], W[_HK + j]
    for j in range(n):
        # saturation (MotorLimited.saturation): excess over SATURATION_RTOL of the scale
        scale = max(W[_M + 2 * BLOCK + j], W[_MAX_REQ + j])
        sat = 0.0
        for k in range(T - 1):
            if limited and excess[k * BLOCK + j] > sat_rtol * scale:
                sat += times[k + 1] - times[k]
        h_0, last, stop = W[_H0 + j], int(W[_LAST + j]), int(W[_STOP + j])
        out = metrics[i0 + j]
        out[0], out[1], out[2], out[3] = W[_TH + j], W[_Q + j], W[_WB + j], W[_WQ + j]
        out[4], out[5], out[6] = W[_PEAK_TAU + j], W[_PEAK_W + j], W[_PEAK_P + j]
        out[7] = sat
        ref = max(abs(h_0), W[_GROSS + j], drift_floor)
        drift = W[_DRIFT + j]
        out[8] = (math.nan if W[_FIN + j] <= 0 else drift / ref if ref > 0.0 else
                  0.0 if drift == 0.0 else math.inf)
        out[9] = times[last + 1] if last + 1 < T else math.nan
        out[10] = times[stop] if stop >= 0 else math.nan
        out[11] = W[_SING + j]
        out[12] = ref


@functools.cache
def _kernel(kind: int) -> Callable[..., None]:
    """The parallel kernel of :func:`rollout` for controller ``kind``, compiled on first use
    (the closure's constant folds into the lane loop; numba caches each closure apart). The
    blocks are split into one contiguous chunk per thread, each allocating its work arrays once
    (an allocation per block made the threads contend on fresh pages: 2 threads gave no speed-up
    at N >= 1e4)."""

    @numba.njit(cache=True, parallel=True, error_model="numpy")
    def run(C: np.ndarray, limited: bool, P: np.ndarray, M: np.ndarray, X0: np.ndarray,
            times: np.ndarray, stops: np.ndarray, rest_rate: float, sat_rtol: float,
            drift_floor: float, record: bool, X: np.ndarray, U: np.ndarray, H: np.ndarray,
            metrics: np.ndarray, threads: int) -> None:
        blocks = (X0.shape[0] + BLOCK - 1) // BLOCK
        chunks = max(1, min(blocks, threads))
        for c in numba.prange(chunks):  # one chunk of whole blocks per thread, its arrays once
            W, excess = np.empty(_ROWS * BLOCK), np.empty(times.shape[0] * BLOCK)
            for b in range(c * blocks // chunks, (c + 1) * blocks // chunks):
                _block(kind, limited, b, C, P, M, X0, times, stops, rest_rate, sat_rtol,
                       drift_floor, record, X, U, H, metrics, W, excess)

    return run


def rollout(C: np.ndarray, kind: int, limited: bool, P: np.ndarray, M: np.ndarray,
            X0: np.ndarray, times: np.ndarray, stops: np.ndarray, rest_rate: float,
            sat_rtol: float, drift_floor: float, record: bool,
            X: np.ndarray, U: np.ndarray, H: np.ndarray, metrics: np.ndarray) -> None:
    """RK4 of the ``N`` systems ``C[i]`` from ``X0[i]`` on the samples ``times`` under
    controller ``(kind, limited, P[i], M[i])``; fills ``metrics (N, len(METRICS))`` and, when
    ``record``, ``X (T, N, 4)``, ``U (T, N)``, ``H (T, N)`` (the samples, as a trajectory of
    :func:`reorient.simulate` records them: ``U[k]`` is the input applied from sample ``k``).

    Metrics: the final state; peaks of ``|tau|``, ``|q_dot|``, ``|tau q_dot|`` over the
    samples (:func:`reorient.control.motor_peaks`); the time spent saturated
    (:meth:`MotorLimited.saturation`, each sample over the step that follows it); the relative
    momentum drift (:func:`reorient.sim.trajectory.relative_drift`); the first sample time from
    which ``|theta_dot| <= rest_rate`` holds to the end (NaN if not at rest at the end); the first
    sample time with ``q`` outside ``stops[i] = [q_min, q_max]`` (NaN if none); 1.0 where the
    body law met ``M01 = 0``; the drift's reference ``max(|h_0|, S, drift_floor)``, ``S`` the
    largest ``|M00 theta_dot| + |M01 q_dot|`` (:func:`reorient.sim.trajectory.momentum_scale`).
    Divisions follow IEEE (a row that divides by zero turns
    non-finite, the others go on). One parallel kernel is compiled per ``kind``.
    """
    _kernel(int(kind))(C, bool(limited), P, M, X0, times, stops, rest_rate, sat_rtol,
                       drift_floor, record, X, U, H, metrics, numba.get_num_threads())

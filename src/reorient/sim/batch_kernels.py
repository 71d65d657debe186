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
  (:meth:`reorient.motor.Motor.saturate`, the motor template report, eq. (36)).

Layout: one row per system in each parameter array (model constants ``(N, 3)``, controller
``(N, P_WIDTH)``, motor ``(N, 3)``), so a sweep gives every system its own parameters. The
systems are split into blocks of :data:`BLOCK` run in parallel (``prange``); inside a block
each system is stepped through the whole schedule with its state in registers, and only the
per-rollout metrics (:data:`METRICS`) are kept unless the trajectories are asked for. (A
variant that advanced a block's systems stage by stage over arrays measured no faster on the
2-core machine: without a vector math library the sin/cos calls do not vectorise.) Per step:
8 sin/cos calls and about 220 arithmetic operations (``benchmarks/bench_batch.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: controller kinds (what row ``P[i]`` holds)
KIND_PD, KIND_TIME_BANG, KIND_EVENT_BANG, KIND_TAIL, KIND_BODY = range(5)
#: width of a controller parameter row
P_WIDTH = 32
# offsets in a row: PD [kp, kd, theta_final]; bang-bang [switch, direction];
# tracking [kp, kv, h0, d00, d11, coupling, t_f, x0 (3), xf (3), pos (6), vel (5), acc (4)]
_TF, _X0, _XF, _POS, _VEL, _ACC = 6, 7, 10, 13, 19, 24
#: per-rollout metrics, the columns of the kernel's ``metrics`` output
METRICS = ("theta_final", "q_final", "theta_dot_final", "q_dot_final", "peak_torque",
           "peak_speed", "peak_power", "saturated_time", "momentum_drift", "rest_time",
           "stop_time", "singular")
#: systems per parallel block (one thread steps a block's systems one after the other)
BLOCK = 64


@numba.njit(cache=True, inline="always")
def _bounds(m: np.ndarray, speed: float) -> tuple[float, float]:
    """:meth:`Motor.torque_bounds` with ``m = [G tau_s, omega_0 / G, beta G tau_s]``."""
    w = speed / m[1]
    ts = m[0]
    hi = min(m[2], ts * (1.0 - w))
    lo = max(-m[2], -ts * (1.0 + w))
    return lo, hi


@numba.njit(cache=True, inline="always")
def _saturate(m: np.ndarray, torque: float, speed: float) -> float:
    """:meth:`Motor.saturate`: clip to the band, the voltage-limited torque beyond it."""
    lo, hi = _bounds(m, speed)
    if lo > hi:
        if speed > 0:
            return m[0] * (1.0 - speed / m[1])
        return -m[0] * (1.0 + speed / m[1])
    return min(max(torque, lo), max(hi, lo))


@numba.njit(cache=True, inline="always")
def _horner(p: np.ndarray, start: int, n: int, s: float) -> float:
    """``numpy.polynomial.polynomial.polyval(s, p[start:start + n])`` (Horner, same order)."""
    c = p[start + n - 1]
    for j in range(n - 2, -1, -1):
        c = p[start + j] + c * s
    return c


@numba.njit(cache=True, inline="always")
def _reference(p: np.ndarray, t: float) -> tuple[float, float, float]:
    """:meth:`Quintic.__call__`: (pos, vel, acc) at ``t``, held at the ends."""
    if t < 0.0:
        return p[_X0], p[_X0 + 1], p[_X0 + 2]
    if t > p[_TF]:
        return p[_XF], p[_XF + 1], p[_XF + 2]
    return _horner(p, _POS, 6, t), _horner(p, _VEL, 5, t), _horner(p, _ACC, 4, t)


@numba.njit(cache=True, inline="always")
def control(kind: int, limited: bool, p: np.ndarray, m: np.ndarray, t: float, th: float,
            q: float, wb: float, wq: float, cq: float, sq: float) -> tuple[float, float, bool]:
    """``(requested, applied, singular)`` torque of controller ``kind`` at ``(t, x)`` with
    ``cq, sq = cos q, sin q``; the applied torque is the request clipped to the motor band
    when ``limited``."""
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
        kp, kv, h0, d00, d11, k = p[0], p[1], p[2], p[3], p[4], p[5]
        d10 = k * cq
        S = d00 + d11 + 2.0 * d10
        s10 = k * sq
        pos, vel, acc = _reference(p, t)
        if kind == KIND_TAIL:  # the planar tail paper, eqs. (9)-(10)
            D = (d00 * d11 - d10**2) / S
            C = (d00 + d10) * (d11 + d10) * s10 * wq / S**2
            G = s10 * h0**2 / S**2
            v = acc + kv * (vel - wq) + kp * (pos - q)
            tau = D * v + C * wq + G
        else:  # the planar tail paper, eqs. (11)-(12), q_dot from eq. (1)
            n = d11 + d10
            singular = abs(n) <= 1e-12 * (d11 + k)
            qd = (h0 - S * wb) / n
            D_star = n - d11 * S / n
            C_star = d11 * s10 * (qd**2 + 2.0 * qd * wb) / n + s10 * wb**2
            v = acc + kv * (vel - wb) + kp * (pos - th)
            tau = D_star * v + C_star
    applied = _saturate(m, tau, wq) if limited else tau
    return tau, applied, singular


@numba.njit(cache=True, inline="always")
def _plant(c: np.ndarray, cq: float, sq: float, wb: float, wq: float, tau: float
           ) -> tuple[float, float]:
    """Accelerations of :meth:`PlanarTwoBody.forward_dynamics`, ``c = [d00, d11, mu r l]``,
    at ``cq, sq = cos q, sin q``."""
    d00, d11 = c[0], c[1]
    d10 = c[2] * cq
    s10 = c[2] * sq
    m00 = d00 + d11 + 2.0 * d10
    m01 = d11 + d10
    r0 = s10 * (wq**2 + 2.0 * wq * wb)
    r1 = tau - s10 * wb**2
    det = d00 * d11 - d10**2
    return (d11 * r0 - m01 * r1) / det, (m00 * r1 - m01 * r0) / det


@numba.njit(cache=True, inline="always")
def _momentum(c: np.ndarray, cq: float, wb: float, wq: float) -> float:
    """Eq. (1): ``M00 theta_dot + M01 q_dot`` (:meth:`PlanarTwoBody.momentum`), ``cq = cos q``."""
    d10 = c[2] * cq
    return (c[0] + c[1] + 2.0 * d10) * wb + (c[1] + d10) * wq


@numba.njit(cache=True, parallel=True)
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
    body law met ``M01 = 0``.
    """
    N = X0.shape[0]
    T = times.shape[0]
    n_blocks = (N + BLOCK - 1) // BLOCK
    for b in numba.prange(n_blocks):
        excess = np.empty(T)
        for i in range(b * BLOCK, min(N, (b + 1) * BLOCK)):
            c, p, m = C[i], P[i], M[i]
            th, q, wb, wq = X0[i, 0], X0[i, 1], X0[i, 2], X0[i, 3]
            h_0 = _momentum(c, math.cos(q), wb, wq)
            peak_tau = peak_w = peak_p = drift = max_req = 0.0
            last_moving = -1
            stop_k = -1
            singular = False
            finite = True
            for k in range(T):
                t = times[k]
                cq, sq = math.cos(q), math.sin(q)
                req, tau, sing = control(kind, limited, p, m, t, th, q, wb, wq, cq, sq)
                singular = singular or sing
                # samples: the input applied from sample k (the first stage of step k)
                if record:
                    X[k, i, 0], X[k, i, 1], X[k, i, 2], X[k, i, 3] = th, q, wb, wq
                    U[k, i] = tau
                hk = _momentum(c, cq, wb, wq)
                if record:
                    H[k, i] = hk
                finite = finite and math.isfinite(hk)
                drift = max(drift, abs(hk - h_0))
                peak_tau = max(peak_tau, abs(tau))
                peak_w = max(peak_w, abs(wq))
                peak_p = max(peak_p, abs(tau * wq))
                max_req = max(max_req, abs(req))
                excess[k] = abs(req - tau)
                if abs(wb) > rest_rate:
                    last_moving = k
                if stop_k < 0 and (q < stops[i, 0] or q > stops[i, 1]):
                    stop_k = k
                if k == T - 1:
                    break
                # rk4_step: x + h/6 (k1 + 2 k2 + 2 k3 + k4), stages at t, t + h/2, t + h/2, t + h
                h = times[k + 1] - t
                half = h / 2
                a1b, a1q = _plant(c, cq, sq, wb, wq, tau)
                k1 = (wb, wq, a1b, a1q)
                y = (th + half * k1[0], q + half * k1[1], wb + half * k1[2], wq + half * k1[3])
                cq, sq = math.cos(y[1]), math.sin(y[1])
                tau2 = control(kind, limited, p, m, t + half, y[0], y[1], y[2], y[3], cq, sq)[1]
                a2b, a2q = _plant(c, cq, sq, y[2], y[3], tau2)
                k2 = (y[2], y[3], a2b, a2q)
                y = (th + half * k2[0], q + half * k2[1], wb + half * k2[2], wq + half * k2[3])
                cq, sq = math.cos(y[1]), math.sin(y[1])
                tau3 = control(kind, limited, p, m, t + half, y[0], y[1], y[2], y[3], cq, sq)[1]
                a3b, a3q = _plant(c, cq, sq, y[2], y[3], tau3)
                k3 = (y[2], y[3], a3b, a3q)
                y = (th + h * k3[0], q + h * k3[1], wb + h * k3[2], wq + h * k3[3])
                cq, sq = math.cos(y[1]), math.sin(y[1])
                tau4 = control(kind, limited, p, m, t + h, y[0], y[1], y[2], y[3], cq, sq)[1]
                a4b, a4q = _plant(c, cq, sq, y[2], y[3], tau4)
                sixth = h / 6
                th = th + sixth * (k1[0] + 2 * k2[0] + 2 * k3[0] + y[2])
                q = q + sixth * (k1[1] + 2 * k2[1] + 2 * k3[1] + y[3])
                wb = wb + sixth * (k1[2] + 2 * k2[2] + 2 * k3[2] + a4b)
                wq = wq + sixth * (k1[3] + 2 * k2[3] + 2 * k3[3] + a4q)
            # saturation (MotorLimited.saturation): excess over SATURATION_RTOL of the scale
            scale = max(m[2], max_req)
            sat = 0.0
            for k in range(T - 1):
                if limited and excess[k] > sat_rtol * scale:
                    sat += times[k + 1] - times[k]
            out = metrics[i]
            out[0], out[1], out[2], out[3] = th, q, wb, wq
            out[4], out[5], out[6], out[7] = peak_tau, peak_w, peak_p, sat
            out[8] = drift / max(abs(h_0), drift_floor) if finite else math.nan
            out[9] = times[last_moving + 1] if last_moving + 1 < T else math.nan
            out[10] = times[stop_k] if stop_k >= 0 else math.nan
            out[11] = 1.0 if singular else 0.0


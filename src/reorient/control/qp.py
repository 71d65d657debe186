"""QP reorientation controller for the hybrid tail + wheel robot, and its joint rate servo.

Seed 000 names a QP controller but gives only the model; this is the design.

**Decision variable.** The next appendage rates ``u = phi_dot_cmd = [wheel, tail]`` (rad/s),
held for one control period ``T`` (``horizon``) and tracked by :class:`RateServo`.

**Cost.** The body's Euler rates are affine in ``u`` (seed 000, eqs. 12-13, with momentum):
``theta_dot = J u + c``, ``J = -(A Q)^-1 B``, ``c = (A Q)^-1 h^B``, ``h^B = R^T h^O``.
With ``theta_dot_ref = theta_dot_d + K (theta_d - theta)`` (:func:`reference_rate`), minimise

    1/2 || W^(1/2) (J u + c - theta_dot_ref) ||^2 + 1/2 lambda || u - u_prev ||^2
    = 1/2 u^T H u + f^T u + const,   H = J^T W J + lambda I,
    f = J^T W (c - theta_dot_ref) - lambda u_prev,

with ``W = diag(w_yaw, w_pitch, w_roll)``: two inputs cannot track three axes, so a small
yaw weight puts roll and pitch first.

**Constraints** (all linear in ``u``):

* rate limits ``|u_i| <= u_max_i`` (the motors' no-load speeds by default);
* tail stops, looking one step ahead: ``lo <= phi_T + T u_T <= hi``, and a braking bound
  ``|u_T| <= sqrt(2 alpha_b d)`` with ``d`` the distance to the stop being approached and
  ``alpha_b`` a fraction of the deceleration the tail motor can give;
* torque limits: the joint torques that reach ``u`` in one period, ``M_red (u - phi_dot) / T``,
  must lie in the motors' torque-speed band at the current speed (:class:`~reorient.motor.Motor`),
  where ``M_red = C - B^T A^-1 B`` is the joint inertia with the body free.

**Solver.** A strictly convex QP in two variables with eight half-planes has its optimum at
the unconstrained minimiser, on one constraint line, or at a vertex of two; the first candidate
that satisfies the KKT conditions (feasible, multipliers >= 0) is the optimum. Empty feasible
sets raise :class:`~reorient.errors.InfeasibleError`.

**Kernels.** One step runs as one compiled call (numba, ``cache=True``: compiled once per
machine into ``__pycache__``): the model's matrices from a table fitted once, exactly, to the
model's own kernel (:func:`_mass_table`, :func:`_mass_entries`), ``J``, ``c`` and ``M_red``
(:func:`_terms`), the QP (:func:`_assemble`) and its exact active-set solve (:func:`_qp2`),
chained by :func:`_step`. The kernels take float arrays and scalars and report failures as a
status code; the Python methods turn the codes into the typed errors and their messages.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from reorient._validate import nonnegative, positive
from reorient.errors import InfeasibleError, InvalidParameterError, NotApplicableError, SingularityError
from reorient.models.hybrid import HybridTailWheel
from reorient.motor import Motor
from reorient.rotations import EULER_SINGULAR_COS, euler_rate_map, wrap_angle

#: default weights on (yaw, pitch, roll) rate errors: roll and pitch first
DEFAULT_WEIGHTS = (0.02, 1.0, 1.0)
#: default regularisation toward the previous command (weight relative to W)
DEFAULT_REGULARIZATION = 1e-7
#: default control period / look-ahead (s)
DEFAULT_HORIZON = 2e-3
#: fraction of the tail motor's torque limit assumed available for braking before a stop
BRAKING_FRACTION = 0.5
#: default distance (rad) a tail may be measured past a stop and still count as resting on it:
#: one control period of overshoot (the servo lags the commanded rate) or a stop's compliance
DEFAULT_STOP_TOLERANCE = 2e-3
#: feasibility / multiplier tolerance of the enumeration (relative to unit-normal rows)
KKT_TOL = 1e-11
#: number of configurations used to fit (and then verify) the mass-matrix table
_FIT_POINTS = 16
#: status codes of the step kernels (:func:`_assemble`, :func:`_step`)
_OK, _SINGULAR_PITCH, _TAIL_BEYOND_STOP, _NO_COMMON_POINT = 0, 1, 2, 3

# The kernels below are compiled with numba and cached on disk. Module-level constants are
# frozen into the compiled code, and the cache is invalidated only when this file changes, so
# the kernels read only constants defined here; EULER_SINGULAR_COS (another module) is passed
# in ``consts`` instead.
_jit = numba.njit(cache=True)


def reference_rate(theta: np.ndarray, theta_d: np.ndarray, theta_dot_d: np.ndarray,
                   gain: np.ndarray | float) -> np.ndarray:
    """``theta_dot_ref = theta_dot_d + K wrap(theta_d - theta)`` (ZYX angles, rad and rad/s);
    the error is wrapped to ``[-pi, pi)`` so a yaw crossing ±pi is not a 2 pi error."""
    return (np.asarray(theta_dot_d, dtype=float)
            + np.asarray(gain, dtype=float) * wrap_angle(np.asarray(theta_d, dtype=float) - theta))


# -- the model: mass-matrix table -------------------------------------------------------
@_jit
def _basis(phi_w: float, phi_t: float) -> tuple[float, ...]:
    """``(1, s, c, s^2, s c, cos 2 phi_w, sin 2 phi_w)`` with ``s, c = sin, cos phi_T``."""
    s, c = math.sin(phi_t), math.cos(phi_t)
    return (1.0, s, c, s * s, s * c, math.cos(2.0 * phi_w), math.sin(2.0 * phi_w))


@_jit
def _mass_entries(coef: np.ndarray, phi_w: float, phi_t: float) -> np.ndarray:
    """``coef @ basis(phi)``: the 15 entries ``(A00 A01 A02 Bw0 Bt0 A11 A12 Bw1 Bt1 A22 Bw2
    Bt2 Cww Cwt Ctt)`` of the upper triangle of ``[[A, B], [B^T, C]]`` (:func:`_mass_table`)."""
    b = _basis(phi_w, phi_t)
    out = np.empty(coef.shape[0])
    for k in range(coef.shape[0]):
        acc = 0.0
        for j in range(len(b)):
            acc += coef[k, j] * b[j]
        out[k] = acc
    return out


def _mass_table(model: HybridTailWheel) -> np.ndarray:
    """Table ``coef`` (15 x 7) of :func:`_mass_entries`, fitted to
    :meth:`HybridTailWheel.mass_matrix` and verified.

    Every entry of the coupled model's locked inertia is a quadratic form in
    ``(1, sin phi_T, cos phi_T)`` plus, for wheels with ``(I_W)_xx != (I_W)_zz``, terms in
    ``(cos 2 phi_w, sin 2 phi_w)`` (``Rot_y I_W Rot_y^T``), so a least-squares fit on that
    basis (:func:`_basis`) is exact. Coefficients below ``1e-14`` of the largest (the fit's
    round-off) are set to zero, and the table is checked against the model's kernel at fresh
    configurations to ``1e-12``.
    """
    rng = np.random.default_rng(0)
    pts = rng.uniform(-np.pi, np.pi, (2 * _FIT_POINTS, 2))
    iu = np.triu_indices(5)
    entries = np.array([model.mass_matrix(p)[iu] for p in pts])
    basis = np.array([_basis(*p) for p in pts])
    fit = slice(0, _FIT_POINTS)
    coef = np.linalg.lstsq(basis[fit], entries[fit], rcond=None)[0].T.copy()
    coef[np.abs(coef) <= 1e-14 * np.abs(coef).max()] = 0.0
    got = np.array([_mass_entries(coef, *p) for p in pts[_FIT_POINTS:]])
    err = np.abs(got - entries[_FIT_POINTS:]).max()
    if err > 1e-12 * np.abs(entries).max():
        raise NotApplicableError(f"mass matrix is not in the fitted basis (error {err:.3g})")
    return coef


@_jit
def _terms(coef: np.ndarray, theta_2: float, theta_3: float, phi_w: float, phi_t: float,
           h0: float, h1: float, h2: float) -> tuple[float, ...]:
    """``J[:, 0]``, ``J[:, 1]``, drift ``c`` and ``M_red`` (upper triangle), 12 floats.

    ``J = -(A Q)^-1 B``, ``c = (A Q)^-1 h^B`` (seed 000, eqs. 12-13) and
    ``M_red = C - B^T A^-1 B``, at pitch ``theta_2`` and roll ``theta_3`` (the caller checks
    that ``Q`` is regular) and momentum ``h^B = (h0, h1, h2)`` in body axes.
    """
    e = _mass_entries(coef, phi_w, phi_t)
    a00, a01, a02, bw0, bt0 = e[0], e[1], e[2], e[3], e[4]
    a11, a12, bw1, bt1 = e[5], e[6], e[7], e[8]
    a22, bw2, bt2, cww, cwt, ctt = e[9], e[10], e[11], e[12], e[13], e[14]
    # adjugate of the symmetric A
    i00, i01, i02 = a11 * a22 - a12 * a12, a02 * a12 - a01 * a22, a01 * a12 - a02 * a11
    i11, i12, i22 = a00 * a22 - a02 * a02, a01 * a02 - a00 * a12, a00 * a11 - a01 * a01
    inv = 1.0 / (a00 * i00 + a01 * i01 + a02 * i02)
    # omega per unit rate: -A^-1 B columns; and A^-1 h
    ww0 = -(i00 * bw0 + i01 * bw1 + i02 * bw2) * inv
    ww1 = -(i01 * bw0 + i11 * bw1 + i12 * bw2) * inv
    ww2 = -(i02 * bw0 + i12 * bw1 + i22 * bw2) * inv
    wt0 = -(i00 * bt0 + i01 * bt1 + i02 * bt2) * inv
    wt1 = -(i01 * bt0 + i11 * bt1 + i12 * bt2) * inv
    wt2 = -(i02 * bt0 + i12 * bt1 + i22 * bt2) * inv
    wh0 = (i00 * h0 + i01 * h1 + i02 * h2) * inv
    wh1 = (i01 * h0 + i11 * h1 + i12 * h2) * inv
    wh2 = (i02 * h0 + i12 * h1 + i22 * h2) * inv
    # Q^-1 (inverse of seed 000 eq. 13's Q): t1 = (s3 wy + c3 wz)/c2, t2 = c3 wy - s3 wz,
    # t3 = wx + s2 t1
    s2, c2 = math.sin(theta_2), math.cos(theta_2)
    s3, c3 = math.sin(theta_3), math.cos(theta_3)
    ic2 = 1.0 / c2
    jw0 = (s3 * ww1 + c3 * ww2) * ic2
    jt0 = (s3 * wt1 + c3 * wt2) * ic2
    c0 = (s3 * wh1 + c3 * wh2) * ic2
    return (jw0, c3 * ww1 - s3 * ww2, ww0 + s2 * jw0,
            jt0, c3 * wt1 - s3 * wt2, wt0 + s2 * jt0,
            c0, c3 * wh1 - s3 * wh2, wh0 + s2 * c0,
            # M_red = C - B^T A^-1 B
            cww + bw0 * ww0 + bw1 * ww1 + bw2 * ww2,
            cwt + bw0 * wt0 + bw1 * wt1 + bw2 * wt2,
            ctt + bt0 * wt0 + bt1 * wt1 + bt2 * wt2)


# -- the QP: assembly and exact 2-variable solve ----------------------------------------
@_jit
def _torque_band(stall: float, no_load: float, limit: float, speed: float
                 ) -> tuple[float, float]:
    """:meth:`Motor.torque_bounds` (output side) for one motor, inside the step kernel."""
    w = speed / no_load
    return max(-limit, -stall * (1.0 + w)), min(limit, stall * (1.0 - w))


@_jit
def _assemble(coef: np.ndarray, consts: np.ndarray, theta_2: float, theta_3: float,
              phi_w: float, phi_t: float, rate_w: float, rate_t: float,
              ref0: float, ref1: float, ref2: float, h0: float, h1: float, h2: float,
              prev_w: float, prev_t: float, relax_torque: bool
              ) -> tuple[int, float, float, float, float, float, np.ndarray]:
    """``(status, h11, h12, h22, f1, f2, rows)`` of one step's QP (module docstring).

    ``consts`` is :attr:`ReorientationQP._consts`; ``rows`` (4 x 4) holds the two-sided
    constraints ``(n1, n2, lo, hi)`` of :func:`_qp2`. ``status`` is :data:`_OK`,
    :data:`_SINGULAR_PITCH` or :data:`_TAIL_BEYOND_STOP` (then the other values are zeros).
    """
    (wy, wp, wr, lam, T, rw, rt, lo, hi, sw, nw, lw, st, nt, lt, singular_cos, stop_tol) = (
        consts[0], consts[1], consts[2], consts[3], consts[4], consts[5], consts[6],
        consts[7], consts[8], consts[9], consts[10], consts[11], consts[12], consts[13],
        consts[14], consts[15], consts[16])
    rows = np.zeros((4, 4))
    if abs(math.cos(theta_2)) < singular_cos:
        return _SINGULAR_PITCH, 0.0, 0.0, 0.0, 0.0, 0.0, rows
    if not lo - stop_tol <= phi_t <= hi + stop_tol:
        return _TAIL_BEYOND_STOP, 0.0, 0.0, 0.0, 0.0, 0.0, rows
    (jw0, jw1, jw2, jt0, jt1, jt2, c0, c1, c2,
     mww, mwt, mtt) = _terms(coef, theta_2, theta_3, phi_w, phi_t, h0, h1, h2)
    # H = J^T W J + lambda I, f = J^T W (c - theta_dot_ref) - lambda u_prev
    d0, d1, d2 = c0 - ref0, c1 - ref1, c2 - ref2
    e0, e1, e2 = wy * jw0, wp * jw1, wr * jw2  # W J[:, 0]
    k0, k1, k2 = wy * jt0, wp * jt1, wr * jt2  # W J[:, 1]
    h11 = e0 * jw0 + e1 * jw1 + e2 * jw2 + lam
    h12 = e0 * jt0 + e1 * jt1 + e2 * jt2
    h22 = k0 * jt0 + k1 * jt1 + k2 * jt2 + lam
    f1 = e0 * d0 + e1 * d1 + e2 * d2 - lam * prev_w
    f2 = k0 * d0 + k1 * d1 + k2 * d2 - lam * prev_t
    # boxes: rate limits, tail stops one step ahead, braking before the stop
    brake = 2.0 * BRAKING_FRACTION * lt / mtt
    # (a tail within stop_tol past a stop rests on it: the step bound then points back inside)
    ut_hi = min(rt, (hi - phi_t) / T, math.sqrt(brake * max(hi - phi_t, 0.0)))
    ut_lo = max(-rt, (lo - phi_t) / T, -math.sqrt(brake * max(phi_t - lo, 0.0)))
    # torque band: tau = M_red (u - phi_dot) / T within the motors' band at phi_dot
    tw_lo, tw_hi = _torque_band(sw, nw, lw, rate_w)
    tt_lo, tt_hi = _torque_band(st, nt, lt, rate_t)
    nw_ = math.hypot(mww, mwt)
    nt_ = math.hypot(mwt, mtt)
    gw1, gw2, gt1, gt2 = mww / nw_, mwt / nw_, mwt / nt_, mtt / nt_
    bw = gw1 * rate_w + gw2 * rate_t
    bt = gt1 * rate_w + gt2 * rate_t
    sw_, st_ = T / nw_, T / nt_
    if relax_torque:
        tw_lo = tt_lo = -math.inf
        tw_hi = tt_hi = math.inf
    rows[0, 0], rows[0, 2], rows[0, 3] = 1.0, -rw, rw
    rows[1, 1], rows[1, 2], rows[1, 3] = 1.0, ut_lo, ut_hi
    rows[2, 0], rows[2, 1], rows[2, 2], rows[2, 3] = gw1, gw2, bw + tw_lo * sw_, bw + tw_hi * sw_
    rows[3, 0], rows[3, 1], rows[3, 2], rows[3, 3] = gt1, gt2, bt + tt_lo * st_, bt + tt_hi * st_
    return _OK, h11, h12, h22, f1, f2, rows


@_jit
def _inside(rows: np.ndarray, v1: float, v2: float) -> bool:
    """``lo - t <= n . v <= hi + t`` for every row, ``t`` the relative :data:`KKT_TOL`."""
    t = KKT_TOL * (1.0 + abs(v1) + abs(v2))
    for k in range(rows.shape[0]):
        if not rows[k, 2] - t <= rows[k, 0] * v1 + rows[k, 1] * v2 <= rows[k, 3] + t:
            return False
    return True


@_jit
def _bound(rows: np.ndarray, k: int, side: int) -> tuple[float, float, float]:
    """One bound of row ``k`` as ``p . u <= pb``: ``(n, hi)`` for side 0, ``(-n, -lo)`` for 1."""
    if side == 0:
        return rows[k, 0], rows[k, 1], rows[k, 3]
    return -rows[k, 0], -rows[k, 1], -rows[k, 2]


@_jit
def _corner(h11: float, h12: float, h22: float, f1: float, f2: float, rows: np.ndarray,
            p: tuple[float, float, float], q: tuple[float, float, float]
            ) -> tuple[bool, float, float]:
    """``(ok, v)``: the vertex ``v`` of ``p.u = pb``, ``q.u = qb``, ok if it satisfies KKT."""
    p1, p2, pb = p
    q1, q2, qb = q
    d = p1 * q2 - p2 * q1
    if -1e-12 < d < 1e-12:
        return False, 0.0, 0.0
    v1, v2 = (pb * q2 - p2 * qb) / d, (p1 * qb - pb * q1) / d
    # multipliers: [p q] lam = -(H v + f), both >= 0
    r1, r2 = -(h11 * v1 + h12 * v2 + f1), -(h12 * v1 + h22 * v2 + f2)
    lt = -KKT_TOL * (1.0 + abs(r1) + abs(r2))
    ok = ((r1 * q2 - q1 * r2) / d >= lt and (p1 * r2 - r1 * p2) / d >= lt
          and _inside(rows, v1, v2))
    return ok, v1, v2


@_jit
def _qp2(h11: float, h12: float, h22: float, f1: float, f2: float, rows: np.ndarray
         ) -> tuple[float, float, bool]:
    """``(u1, u2, ok)``: the exact minimiser of :func:`solve_qp2`; ``ok`` False (and ``u``
    NaN) when the constraints have no common point."""
    det = h11 * h22 - h12 * h12
    g11, g12, g22 = h22 / det, -h12 / det, h11 / det  # H^-1
    u1, u2 = -(g11 * f1 + g12 * f2), -(g12 * f1 + g22 * f2)
    if _inside(rows, u1, u2):
        return u1, u2, True
    tol = KKT_TOL * (1.0 + abs(u1) + abs(u2))
    # the bounds u0 violates, in row order: row vk[i], side vs[i] (0 upper, 1 lower)
    vk = np.empty(4, np.int64)
    vs = np.empty(4, np.int64)
    n = 0
    for k in range(4):
        x = rows[k, 0] * u1 + rows[k, 1] * u2
        if x > rows[k, 3] + tol or x < rows[k, 2] - tol:
            vk[n], vs[n] = k, 0 if x > rows[k, 3] + tol else 1
            n += 1
    # any candidate that passes the KKT test is the optimum, so the order is free. First the
    # corners of two rows that u0 violates, with either bound of each (violated bounds first):
    # where both motors saturate, the optimum is a corner of the torque parallelogram
    for i in range(n):
        for m in range(i + 1, n):
            for far_i in range(2):
                for far_m in range(2):
                    ok, v1, v2 = _corner(h11, h12, h22, f1, f2, rows,
                                         _bound(rows, vk[i], vs[i] ^ far_i),
                                         _bound(rows, vk[m], vs[m] ^ far_m))
                    if ok:
                        return v1, v2, True
    for i in range(n):  # lambda = (n.u0 - b) / (n^T H^-1 n) > 0 by construction
        n1, n2, b = _bound(rows, vk[i], vs[i])
        hn1, hn2 = g11 * n1 + g12 * n2, g12 * n1 + g22 * n2
        lam = (n1 * u1 + n2 * u2 - b) / (n1 * hn1 + n2 * hn2)
        v1, v2 = u1 - lam * hn1, u2 - lam * hn2
        if _inside(rows, v1, v2):
            return v1, v2, True
    for i in range(n):
        # partners: either bound of every row u0 satisfies
        for k in range(4):
            if k not in vk[:n]:
                for side in range(2):
                    ok, v1, v2 = _corner(h11, h12, h22, f1, f2, rows, _bound(rows, vk[i], vs[i]),
                                         _bound(rows, k, side))
                    if ok:
                        return v1, v2, True
    return math.nan, math.nan, False


_F8 = numba.float64
_TABLE = numba.types.Array(_F8, 2, "C")
_VECTOR = numba.types.Array(_F8, 1, "C")


# one signature, compiled (or loaded from the cache) at import: numbers of any type are
# converted to it instead of compiling a specialisation per argument type
@numba.njit(numba.types.Tuple((_F8, _F8, numba.int64))(_TABLE, _VECTOR, *[_F8] * 14,
                                                       numba.boolean), cache=True)
def _step(coef: np.ndarray, consts: np.ndarray, theta_2: float, theta_3: float,
          phi_w: float, phi_t: float, rate_w: float, rate_t: float,
          ref0: float, ref1: float, ref2: float, h0: float, h1: float, h2: float,
          prev_w: float, prev_t: float, relax_torque: bool) -> tuple[float, float, int]:
    """``(u_w, u_t, status)``: :func:`_assemble` then :func:`_qp2` (one control step)."""
    status, h11, h12, h22, f1, f2, rows = _assemble(
        coef, consts, theta_2, theta_3, phi_w, phi_t, rate_w, rate_t, ref0, ref1, ref2,
        h0, h1, h2, prev_w, prev_t, relax_torque)
    if status != _OK:
        return math.nan, math.nan, status
    u1, u2, ok = _qp2(h11, h12, h22, f1, f2, rows)
    return u1, u2, _OK if ok else _NO_COMMON_POINT


def _no_common_point(rows: np.ndarray) -> InfeasibleError:
    return InfeasibleError("QP constraints have no common point: " + "; ".join(
        f"{lo:.6g} <= {n1:+.4g} u1 {n2:+.4g} u2 <= {hi:.6g}" for n1, n2, lo, hi in rows.tolist()))


def solve_qp2(h11: float, h12: float, h22: float, f1: float, f2: float,
              rows: Sequence[tuple[float, float, float, float]] | np.ndarray
              ) -> tuple[float, float]:
    """Exact minimiser of ``1/2 u^T H u + f^T u`` s.t. ``lo <= n1 u1 + n2 u2 <= hi``.

    ``rows`` holds four two-sided constraints ``(n1, n2, lo, hi)`` with unit normals; ``H``
    must be positive definite. The optimum is the unconstrained minimiser ``u0``, the
    minimiser on one bound, or a vertex of two bounds, and a candidate that is feasible with
    nonnegative multipliers (KKT) is the unique optimum, so candidates may be tried in any
    order: ``u0``; vertices of two rows that ``u0`` violates (the usual case when both motors
    saturate); one violated bound; a violated bound with either bound of another row. Only a
    bound that ``u0`` violates can be active alone with a positive multiplier, and every
    optimal active set contains such a bound (otherwise ``u0`` would be optimal), which prunes
    the enumeration; no candidate passing means the constraints have no common point.
    The compiled kernel is :func:`_qp2`.
    """
    R = np.asarray(rows, dtype=np.float64)
    if R.shape != (4, 4):
        raise InvalidParameterError("rows", rows, "four rows (n1, n2, lo, hi)")
    # checks in plain floats: this wrapper is also timed against general solvers
    if not (h11 > 0.0 and h11 * h22 - h12 * h12 > 0.0):
        raise InvalidParameterError("H", (h11, h12, h22), "positive definite (h11 > 0, det > 0)")
    if not (math.isfinite(f1) and math.isfinite(f2)):
        raise InvalidParameterError("f", (f1, f2), "finite")
    for n1, n2, lo, hi in R.tolist():
        if not abs(math.hypot(n1, n2) - 1.0) <= 1e-9 or lo != lo or hi != hi:
            raise InvalidParameterError("rows", rows, "unit normals (n1^2 + n2^2 = 1), no NaN")
    u1, u2, ok = _qp2(float(h11), float(h12), float(h22), float(f1), float(f2), R)
    if not ok:
        raise _no_common_point(R)
    return u1, u2


@dataclass(frozen=True)
class QPMatrices:
    """One step's QP in standard form: ``min 1/2 u^T H u + f^T u`` s.t. ``G u <= g``."""

    H: np.ndarray
    f: np.ndarray
    G: np.ndarray
    g: np.ndarray


class ReorientationQP:
    """The QP step of the reorientation controller (module docstring).

    Parameters
    ----------
    model
        :class:`HybridTailWheel` with coupled wheels, ``phi = [wheel, tail]``.
    weights
        ``(w_yaw, w_pitch, w_roll)`` >= 0 on the Euler-rate tracking error.
    regularization
        ``lambda`` > 0, pull toward the previous command (also makes ``H`` definite).
    horizon
        Control period ``T`` (s): the look-ahead of the tail stops and the torque limits.
    rate_limits
        ``(wheel, tail)`` maximum rates (rad/s); the motors' output no-load speeds by default.
    actuated
        ``(wheel, tail)``; a joint that is not actuated is held at zero rate (tail-only and
        wheels-only variants of the same robot).
    stop_tolerance
        How far (rad) the tail may be measured past a stop and still count as resting on it
        (then only rates back inside are allowed); further raises :class:`InfeasibleError`.
    """

    def __init__(self, model: HybridTailWheel, weights: Sequence[float] = DEFAULT_WEIGHTS,
                 regularization: float = DEFAULT_REGULARIZATION,
                 horizon: float = DEFAULT_HORIZON,
                 rate_limits: Sequence[float] | None = None,
                 actuated: tuple[bool, bool] = (True, True),
                 stop_tolerance: float = DEFAULT_STOP_TOLERANCE) -> None:
        if not isinstance(model, HybridTailWheel) or model.n_appendages != 2:
            raise InvalidParameterError("model", model, "a HybridTailWheel with coupled wheels")
        self.model = model
        p = model.params
        if len(weights) != 3:
            raise InvalidParameterError("weights", weights, "three weights (yaw, pitch, roll)")
        self.weights = tuple(nonnegative(f"weights[{i}]", w) for i, w in enumerate(weights))
        self.regularization = positive("regularization", regularization)
        self.horizon = positive("horizon", horizon)
        wm, tm = p.wheel_motor, p.tail_motor
        limits = ((wm.output_no_load_speed, tm.output_no_load_speed) if rate_limits is None
                  else tuple(positive(f"rate_limits[{i}]", r) for i, r in enumerate(rate_limits)))
        self.rate_limits = (limits[0] if actuated[0] else 0.0, limits[1] if actuated[1] else 0.0)
        self.actuated = (bool(actuated[0]), bool(actuated[1]))
        self.tail_limits = p.tail_limits
        self.stop_tolerance = nonnegative("stop_tolerance", stop_tolerance)
        #: the mass-matrix table of :func:`_mass_entries`
        self._coef = _mass_table(model)
        # constants of :func:`_assemble`; the wheel coordinate's torque is 4 wheel motors
        consts = np.array([*self.weights, self.regularization, self.horizon, *self.rate_limits,
                           *self.tail_limits, *self._band(wm, 4.0), *self._band(tm, 1.0),
                           EULER_SINGULAR_COS, self.stop_tolerance])
        # (writable: numba's dispatcher types read-only arrays on a slower path)
        self._consts = consts

    @staticmethod
    def _band(m: Motor, count: float) -> tuple[float, float, float]:
        return (count * m.output_stall_torque, m.output_no_load_speed, count * m.torque_limit)

    def joint_inertia(self, phi: Sequence[float]) -> np.ndarray:
        """``M_red = C - B^T A^-1 B`` (2 x 2: wheel coordinate, tail) at ``phi`` from the step's
        kernel: the joint inertia with the body free that the torque rows use (kg m^2)."""
        t = _terms(self._coef, 0.0, 0.0, *_floats(phi, 2), 0.0, 0.0, 0.0)
        return np.array([[t[9], t[10]], [t[10], t[11]]])

    def servo_gain(self, phi: Sequence[float]) -> np.ndarray:
        """``M_red / T``: the rate-servo law ``tau = M_red (u - phi_dot) / T`` that the torque
        rows assume, so a command the QP accepts needs no clipping (N m s/rad)."""
        return self.joint_inertia(phi) / self.horizon

    def jacobian(self, theta: Sequence[float], phi: Sequence[float],
                 h_body: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """``(J, c)`` of ``theta_dot = J phi_dot + c`` from the step's kernel (for checks)."""
        euler_rate_map(theta)  # raises SingularityError at pitch ±pi/2
        t = _terms(self._coef, *_floats(theta, 3)[1:], *_floats(phi, 2), *_floats(h_body, 3))
        return np.array(t[:6]).reshape(2, 3).T, np.array(t[6:9])

    def _qp_data(self, theta: Sequence[float], phi: Sequence[float],
                 phi_dot: Sequence[float], ref: Sequence[float], h_body: Sequence[float],
                 u_prev: Sequence[float], relax_torque: bool = False
                 ) -> tuple[float, float, float, float, float, np.ndarray]:
        """``(h11, h12, h22, f1, f2, rows)`` of :func:`solve_qp2` (kernel :func:`_assemble`)."""
        status, *qp = _assemble(self._coef, self._consts, *_floats(theta, 3)[1:],
                                *_floats(phi, 2), *_floats(phi_dot, 2), *_floats(ref, 3),
                                *_floats(h_body, 3), *_floats(u_prev, 2), bool(relax_torque))
        if status != _OK:
            self._raise(status, theta, phi)
        return tuple(qp)  # type: ignore[return-value]

    def _raise(self, status: int, theta: Sequence[float], phi: Sequence[float]) -> None:
        """The typed error of a kernel's ``status`` (the kernels return codes, not errors)."""
        if status == _SINGULAR_PITCH:
            euler_rate_map(theta)  # raises SingularityError naming the pitch angle
            raise SingularityError(f"ZYX Euler-rate map Q(theta) is singular at pitch "
                                   f"theta_2 = {float(theta[1]):.12g} rad")
        if status == _TAIL_BEYOND_STOP:
            pt, (lo, hi) = float(phi[1]), self.tail_limits
            raise InfeasibleError(f"tail angle {pt:.6g} rad is beyond its stops [{lo:.6g}, "
                                  f"{hi:.6g}] rad by more than stop_tolerance = "
                                  f"{self.stop_tolerance:g} rad")
        raise AssertionError(f"unknown status {status}")

    def solve(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
              theta_dot_ref: Sequence[float], h_body: Sequence[float] = (0.0, 0.0, 0.0),
              u_prev: Sequence[float] = (0.0, 0.0), relax_torque: bool = False
              ) -> tuple[float, float]:
        """Commanded rates ``(wheel, tail)`` (rad/s) for one control step.

        ``theta`` ZYX angles, ``phi``/``phi_dot`` appendage angles and rates, ``theta_dot_ref``
        the desired Euler rates, ``h_body = R^T h^O`` the momentum in body axes, ``u_prev`` the
        previous command. Raises :class:`InfeasibleError` if the limits leave no command
        (e.g. the tail beyond its stop) and :class:`SingularityError` at pitch ±pi/2.
        ``relax_torque`` drops the torque rows (the servo then saturates): the fallback of a
        closed loop when the tail moves too fast to brake within its torque.
        """
        # the hot path: unpack to floats inline and make one compiled call (_step)
        _, t2, t3 = theta.tolist() if type(theta) is np.ndarray else theta
        pw, pt = phi.tolist() if type(phi) is np.ndarray else phi
        qw, qt = phi_dot.tolist() if type(phi_dot) is np.ndarray else phi_dot
        r0, r1, r2 = theta_dot_ref.tolist() if type(theta_dot_ref) is np.ndarray else theta_dot_ref
        h0, h1, h2 = h_body.tolist() if type(h_body) is np.ndarray else h_body
        v0, v1 = u_prev.tolist() if type(u_prev) is np.ndarray else u_prev
        u1, u2, status = _step(self._coef, self._consts, t2, t3, pw, pt, qw, qt, r0, r1, r2,
                               h0, h1, h2, v0, v1, True if relax_torque else False)
        if status == _OK:
            return u1, u2
        if status == _NO_COMMON_POINT:
            raise _no_common_point(self._qp_data(theta, phi, phi_dot, theta_dot_ref, h_body,
                                                 u_prev, relax_torque)[5])
        self._raise(status, theta, phi)
        raise AssertionError("unreachable")

    def matrices(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
                 theta_dot_ref: Sequence[float], h_body: Sequence[float] = (0.0, 0.0, 0.0),
                 u_prev: Sequence[float] = (0.0, 0.0)) -> QPMatrices:
        """The same step's QP as arrays, for general solvers (tests, benchmark)."""
        h11, h12, h22, f1, f2, R = self._qp_data(theta, phi, phi_dot, theta_dot_ref, h_body,
                                                 u_prev)
        G = np.vstack([R[:, :2], -R[:, :2]])
        return QPMatrices(np.array([[h11, h12], [h12, h22]]), np.array([f1, f2]), G,
                          np.concatenate([R[:, 3], -R[:, 2]]))


def _floats(x: Sequence[float] | np.ndarray, n: int) -> tuple[float, ...]:
    """``n`` Python floats from a sequence or array (the kernels' argument types)."""
    values = tuple(float(v) for v in (x.tolist() if isinstance(x, np.ndarray) else x))
    if len(values) != n:
        raise InvalidParameterError("argument", x, f"{n} numbers")
    return values


@dataclass(frozen=True)
class RateServo:
    """Joint rate servo: ``tau = saturate(K (phi_dot_cmd - phi_dot), phi_dot)`` joint by joint.

    ``K`` (N m s/rad) is given per call: a gain matrix (the coupled law the QP's torque rows
    assume, :meth:`ReorientationQP.servo_gain`) or per-joint gains. The output is clipped to
    each motor's torque-speed band (:meth:`Motor.saturate`).
    """

    motors: tuple[Motor, ...]

    def command(self, rate_cmd: np.ndarray, rate: np.ndarray, gain: np.ndarray | float
                ) -> tuple[np.ndarray, np.ndarray]:
        """``(requested, applied)`` motor torques (N m) for commanded and measured rates."""
        n = len(self.motors)
        K = np.asarray(gain, dtype=float)
        if K.ndim < 2:
            K = np.diag(np.broadcast_to(K, (n,)))
        if K.shape != (n, n) or not np.all(np.isfinite(K)):
            raise InvalidParameterError("gain", K.shape, f"finite per-joint gains or a {n}x{n} matrix")
        rate = np.asarray(rate, dtype=float)
        tau = K @ (np.asarray(rate_cmd, dtype=float) - rate)
        applied = np.array([m.saturate(t, w) for m, t, w in zip(self.motors, tau, rate, strict=True)],
                           dtype=float)
        return tau, applied

    def torques(self, rate_cmd: np.ndarray, rate: np.ndarray, gain: np.ndarray | float
                ) -> np.ndarray:
        """Saturated motor torques (N m); see :meth:`command`."""
        return self.command(rate_cmd, rate, gain)[1]

"""Dense dual active-set QP solver for small problems (a few to a few dozen variables).

Problem::

    minimise 1/2 u^T H u + f^T u   s.t.   lo <= u <= hi,   glo <= G u <= ghi,

``H`` (n x n) symmetric positive definite, ``G`` (m x n) with nonzero rows. Bounds may be
infinite (``lo_i = -inf``: no lower bound) or equal (``lo_i = hi_i``: ``u_i`` fixed, or the row
held as an equality).

**Algorithm.** The dual active-set method of D. Goldfarb and A. Idnani, "A numerically stable
dual method for solving strictly convex quadratic programs", Math. Programming 27 (1983)
1-33: their dual algorithm with its numerically stable factorised implementation (the form
quadprog and QuadProg++ implement). Every
bound is written as ``n^T u >= b`` with a unit normal (``n = +row / |row|, b = lo / |row|`` for a
lower bound, ``n = -row / |row|, b = -hi / |row|`` for an upper one). With ``H = L L^T`` and the
active normals ``N`` (n x q), the method keeps ``J = L^-T Q`` and the upper-triangular ``R`` of
``L^-1 N = Q [R; 0]``, so that, for a new normal ``n_p`` and ``d = J^T n_p = [d1; d2]``:

* primal step direction ``z = J2 d2`` (the part of ``H^-1 n_p`` H-orthogonal to the active
  normals; ``z^T n_p = |d2|^2``);
* dual step direction ``r = R^-1 d1`` (``n_p = N r`` on the active span).

Start from the unconstrained minimiser ``u = -H^-1 f`` and add the equalities; then repeat:
pick the most violated bound ``p`` (largest ``b - n^T u`` over unit normals); step
``t = min(t1, t2)`` with the full step ``t2 = -s_p / z^T n_p`` (``s_p = n_p^T u - b_p``) and the
partial step ``t1 = min_{r_k > 0} u_k / r_k`` over the active inequalities; ``u += t z``,
multipliers ``lam -= t r``, ``lam_p += t``; on a full step add ``p`` (Givens rotations on
``d``), on a partial one drop the blocking bound ``k`` (Givens rotations on ``R``)
and step again toward ``p``. ``n_p`` in the span of the active normals (``z = 0``) gives a
pure dual step, and no positive ``r_k`` then proves the bounds infeasible (Farkas: ``n_p =
N r`` with ``r <= 0``, so ``n_p^T u >= b_p`` contradicts the active bounds with ``r_k < 0``,
which are reported as the conflict). No feasible start is needed, the iterate is always the
minimiser on the current active set, and the active normals stay linearly independent, so
redundant, parallel and dependent bounds never make the factors singular: a bound dependent
on the active set either is already satisfied (never chosen) or replaces one (dual step).

**Tolerances** (all relative to the data; normals are unit):

* :data:`FEAS_TOL`: a bound counts as violated when ``n^T u - b < -FEAS_TOL (|b| + |n|_1
  |u|_inf)``, i.e. beyond a few thousand roundings of the slack itself (the same test finds
  a dependent equality redundant); a pair is an equality when ``hi - lo <= FEAS_TOL (|lo| +
  |hi|)``, held at ``(lo + hi) / 2``;
* :data:`DEP_TOL`: ``n_p`` is dependent on the active normals when ``|d2| <= DEP_TOL |d|``
  (the sine of its ``H^-1``-metric angle to their span); multipliers' rates ``r_k`` below
  ``DEP_TOL max|r|`` count as zero;
* :data:`CHOL_TOL`: ``H`` is rejected as not positive definite when a Cholesky pivot falls
  below ``CHOL_TOL`` times its diagonal entry.

**Kernel.** :func:`solve_qp` (numba, ``cache=True``) takes every array preallocated (work
sizes :func:`work_sizes`) and allocates nothing; it returns a status code and can be called
from other compiled functions. Each iteration costs ``O(n (n + m))``. :func:`solve_box_qp`
is the validated Python front door, returning a :class:`QPSolution` or raising typed errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reorient._numba import numba
from reorient.errors import InfeasibleError, InvalidParameterError, ReorientError

#: status codes of :func:`solve_qp`
OK, INFEASIBLE, MAX_ITER, NOT_CONVEX = 0, 1, 2, 3
#: codes of the ``active`` output, per bound (the ``n`` boxes, then the ``m`` rows)
INACTIVE, AT_LOWER, AT_UPPER, FIXED = 0, -1, 1, 2
#: relative feasibility tolerance (module docstring, "Tolerances")
FEAS_TOL = 1e-12
#: relative linear-dependence tolerance of a new normal on the active ones
DEP_TOL = 1e-10
#: smallest Cholesky pivot, relative to its diagonal entry of ``H``
CHOL_TOL = 1e-14
#: :func:`solve_box_qp`'s iteration limit is this many steps per bound, plus the same again
#: (each bound is typically added once; drops and degenerate steps take the rest)
ITER_PER_BOUND = 5

# Module-level constants are frozen into the cached compiled code (cache keyed on this file).
# The kernels allocate nothing, so they are compiled without numba's reference counting
# (``_nrt=False``): its atomic increments and decrements on every array argument and view
# cost ~0.4 us per call, more than a whole n = 2 solve. ``reassoc`` / ``contract`` let LLVM
# vectorise the short dot products and fuse multiply-adds; inf and NaN keep IEEE semantics.
_jit = numba.njit(cache=True, _nrt=False, fastmath={"reassoc", "contract"})


@_jit
def work_sizes(n: int, m: int) -> tuple[int, int]:
    """``(float64, int64)`` lengths of :func:`solve_qp`'s ``work`` and ``iwork``."""
    return 2 * n * n + 4 * n + 2 + m + 3 * (n + m), 2 * n + 2 + n + m


@_jit
def _row_value(G: np.ndarray, inv: np.ndarray, n: int, c: int, x: np.ndarray) -> float:
    """``row_c . x`` for the unit row ``c`` (boxes ``c < n``, else ``G[c - n] / |G[c - n]|``)."""
    if c < n:
        return x[c]
    k = c - n
    a = 0.0
    for j in range(n):
        a += G[k, j] * x[j]
    return a * inv[k]


@_jit
def _jt_row(Jt: np.ndarray, G: np.ndarray, inv: np.ndarray, n: int, c: int, sign: float,
            d: np.ndarray) -> None:
    """``d = J^T n_p`` for the normal ``n_p = sign * row_c`` (unit row)."""
    if c < n:
        for j in range(n):
            d[j] = sign * Jt[j, c]
        return
    k = c - n
    w = sign * inv[k]
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += Jt[j, i] * G[k, i]
        d[j] = acc * w


@_jit
def _directions(Jt: np.ndarray, R: np.ndarray, d: np.ndarray, q: int, n: int,
                z: np.ndarray, r: np.ndarray) -> tuple[float, float, bool]:
    """``z = J2 d2`` and ``r = R^-1 d1`` (module docstring); returns ``(|d2|^2, max|r|,
    dependent)``, ``dependent`` when ``|d2| <= DEP_TOL |d|`` (then ``z`` is left unset)."""
    d1 = 0.0
    for j in range(q):
        d1 += d[j] * d[j]
    d2 = 0.0
    for j in range(q, n):
        d2 += d[j] * d[j]
    dependent = d2 <= DEP_TOL * DEP_TOL * (d1 + d2)
    if not dependent:
        z[:] = 0.0
        for j in range(q, n):
            dj = d[j]
            for i in range(n):
                z[i] += Jt[j, i] * dj
    rmax = 0.0
    for i in range(q - 1, -1, -1):  # back substitution R r = d1
        acc = d[i]
        for j in range(i + 1, q):
            acc -= R[i, j] * r[j]
        r[i] = acc / R[i, i]
        rmax = max(rmax, abs(r[i]))
    return d2, rmax, dependent


@_jit
def _reflect(M: np.ndarray, a: int, b: int, cc: float, ss: float, xny: float, start: int) -> None:
    """Rows ``(M[a], M[b]) <- (cc M[a] + ss M[b], ss M[a] - cc M[b])`` from column ``start``
    on (a Givens reflection; ``xny = ss / (1 + cc)`` gives the second row in Goldfarb &
    Idnani's stable form). Rows are indexed, not sliced: a view costs a reference count."""
    for k in range(start, M.shape[1]):
        t1, t2 = M[a, k], M[b, k]
        M[a, k] = t1 * cc + t2 * ss
        M[b, k] = xny * (t1 + M[a, k]) - t2


@_jit
def _givens(x: float, y: float) -> tuple[float, float, float, float]:
    """``(h, cc, ss, xny)``: the reflection taking ``(x, y)`` to ``(h, 0)``, ``cc >= 0``."""
    h = math.sqrt(x * x + y * y)  # (not hypot: a libm call; |x|, |y| are far from overflow)
    cc, ss = x / h, y / h
    if cc < 0.0:
        cc, ss, h = -cc, -ss, -h
    return h, cc, ss, ss / (1.0 + cc)


@_jit
def _add(Jt: np.ndarray, R: np.ndarray, d: np.ndarray, q: int, n: int) -> None:
    """Append column ``d = J^T n_p`` to the factorisation (``q`` active before): Givens
    reflections zero ``d[q+1:]`` into ``d[q]`` and rotate the same columns of ``J`` (rows of
    ``Jt``)."""
    for j in range(n - 1, q, -1):
        if d[j] == 0.0:
            continue
        h, cc, ss, xny = _givens(d[j - 1], d[j])
        d[j - 1], d[j] = h, 0.0
        _reflect(Jt, j - 1, j, cc, ss, xny, 0)
    for i in range(q + 1):
        R[i, q] = d[i]


@_jit
def _drop(Jt: np.ndarray, R: np.ndarray, A: np.ndarray, S: np.ndarray, u: np.ndarray,
          q: int, pos: int) -> None:
    """Remove active bound ``pos`` of ``q``: shift ``A, S, u`` (``u[q]``, the entering bound's
    multiplier, moves to ``u[q - 1]``) and ``R``'s columns, then restore ``R``'s triangle with
    Givens reflections on its rows and the same columns of ``J`` (rows of ``Jt``)."""
    for i in range(pos, q - 1):
        A[i], S[i] = A[i + 1], S[i + 1]
        for j in range(i + 2):
            R[j, i] = R[j, i + 1]
    for i in range(pos, q):
        u[i] = u[i + 1]
    u[q] = 0.0
    for j in range(q):
        R[j, q - 1] = 0.0
    for j in range(pos, q - 1):
        if R[j + 1, j] == 0.0:
            continue
        h, cc, ss, xny = _givens(R[j, j], R[j + 1, j])
        R[j, j], R[j + 1, j] = h, 0.0
        _reflect(R, j, j + 1, cc, ss, xny, j + 1)
        _reflect(Jt, j, j + 1, cc, ss, xny, 0)


@_jit
def _finish(A: np.ndarray, S: np.ndarray, u: np.ndarray, q: int, n: int, inv: np.ndarray,
            lam: np.ndarray, active: np.ndarray) -> None:
    """Multipliers of ``H x + f + lam_box + G^T lam_row = 0`` (``lam > 0`` at an upper bound,
    ``< 0`` at a lower one) and the active codes, from the GI multipliers ``u >= 0`` of the
    unit normals ``n = -row / |row|`` (upper) or ``+row / |row|`` (lower, fixed)."""
    lam[:] = 0.0
    active[:] = INACTIVE
    for i in range(q):
        c = A[i]
        w = u[i] if c < n else u[i] * inv[c - n]
        lam[c] = w if S[i] == AT_UPPER else -w
        active[c] = S[i]


@_jit
def _conflict(A: np.ndarray, S: np.ndarray, r: np.ndarray, q: int, rmax: float, c: int,
              side: int, active: np.ndarray) -> None:
    """``active`` := the infeasible subset: bound ``(c, side)`` and the active bounds it
    depends on (``n_p = N r``, ``|r_k| > DEP_TOL max|r|``)."""
    active[:] = INACTIVE
    for i in range(q):
        if abs(r[i]) > DEP_TOL * rmax:
            active[A[i]] = S[i]
    active[c] = side


@_jit
def solve_qp(H: np.ndarray, f: np.ndarray, lo: np.ndarray, hi: np.ndarray, G: np.ndarray,
             glo: np.ndarray, ghi: np.ndarray, max_iter: int, x: np.ndarray, lam: np.ndarray,
             active: np.ndarray, work: np.ndarray, iwork: np.ndarray) -> tuple[int, int]:
    """``(status, iterations)`` of ``min 1/2 x^T H x + f^T x`` s.t. ``lo <= x <= hi``,
    ``glo <= G x <= ghi`` by the dual active-set method of Goldfarb & Idnani (1983); see the
    module docstring for the steps and tolerances.

    Inputs: ``H`` (n x n, SPD; its lower triangle is read), ``f``, ``lo``, ``hi`` (n), ``G``
    (m x n, nonzero rows, ``m = 0`` allowed), ``glo``, ``ghi`` (m); bounds may be ``-inf`` /
    ``+inf`` and equal; no NaN (unchecked here: :func:`solve_box_qp` validates). Outputs,
    preallocated: ``x`` (n), ``lam`` (n + m: multipliers of ``H x + f + lam[:n] + G^T lam[n:]
    = 0``, positive at an upper bound), ``active`` (n + m ``int64``: :data:`INACTIVE`,
    :data:`AT_LOWER`, :data:`AT_UPPER`, :data:`FIXED`); scratch ``work`` (float64) and
    ``iwork`` (int64) of at least :func:`work_sizes` ``(n, m)``.

    ``status``: :data:`OK` (``x`` optimal); :data:`INFEASIBLE` (``active`` then marks an
    infeasible subset of the bounds, the rest of the outputs is undefined); :data:`MAX_ITER`
    (``x`` is the minimiser on the last active set, not yet feasible); :data:`NOT_CONVEX`
    (``H`` failed the Cholesky test). One iteration is one added or dropped bound.
    """
    n = f.shape[0]
    m = G.shape[0]
    p = n + m
    nn = n * n
    Jt = work[:nn].reshape((n, n))  # J^T, so that J's columns are contiguous rows
    R = work[nn:2 * nn].reshape((n, n))
    o = 2 * nn
    d = work[o:o + n]
    z = work[o + n:o + 2 * n]
    r = work[o + 2 * n:o + 3 * n + 1]
    u = work[o + 3 * n + 1:o + 4 * n + 2]
    o += 4 * n + 2
    inv = work[o:o + m]  # 1 / |G_k|
    bl = work[o + m:o + m + p]  # bounds on the unit rows
    bu = work[o + m + p:o + m + 2 * p]
    l1 = work[o + m + 2 * p:o + m + 3 * p]  # |unit row|_1
    A = iwork[:n + 1]
    S = iwork[n + 1:2 * n + 2]
    equal = iwork[2 * n + 2:2 * n + 2 + p]
    # H = L L^T (L in R's storage), then Jt = L^-1 row by row: L^-1[i] = (e_i - sum_k<i L[i, k]
    # L^-1[k]) / L[i, i]
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= R[j, k] * R[j, k]
        if not s > CHOL_TOL * abs(H[j, j]):
            return NOT_CONVEX, 0
        ljj = math.sqrt(s)
        R[j, j] = ljj
        for i in range(j + 1, n):
            s = H[i, j]
            for k in range(j):
                s -= R[i, k] * R[j, k]
            R[i, j] = s / ljj
    work[:nn] = 0.0  # (1-D fill: a 2-D slice assignment costs ~50 ns more)
    for i in range(n):
        Jt[i, i] = 1.0
        for k in range(i):
            w = R[i, k]
            for j in range(k + 1):
                Jt[i, j] -= w * Jt[k, j]
        w = 1.0 / R[i, i]
        for j in range(i + 1):
            Jt[i, j] *= w
    work[nn:2 * nn] = 0.0
    # unconstrained minimiser x = -H^-1 f = -J (J^T f)
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += Jt[j, i] * f[i]
        d[j] = acc
    x[:] = 0.0
    for j in range(n):
        w = d[j]
        for i in range(j + 1):
            x[i] -= w * Jt[j, i]
    for c in range(p):
        if c < n:
            bl[c], bu[c], l1[c] = lo[c], hi[c], 1.0
        else:
            k = c - n
            s = 0.0
            a = 0.0
            for j in range(n):
                s += G[k, j] * G[k, j]
                a += abs(G[k, j])
            inv[k] = 1.0 / math.sqrt(s)
            bl[c], bu[c], l1[c] = glo[k] * inv[k], ghi[k] * inv[k], a * inv[k]
        equal[c] = (math.isfinite(bl[c]) and math.isfinite(bu[c])
                    and bu[c] - bl[c] <= FEAS_TOL * (abs(bl[c]) + abs(bu[c])))
    u[:] = 0.0
    active[:] = INACTIVE
    q = 0
    it = 0
    # equalities first (never dropped; multiplier of either sign, kept with S = FIXED)
    for c in range(p):
        if not equal[c]:
            continue
        b = 0.5 * (bl[c] + bu[c])
        a = _row_value(G, inv, n, c, x)
        _jt_row(Jt, G, inv, n, c, 1.0, d)
        d2, rmax, dependent = _directions(Jt, R, d, q, n, z, r)
        if dependent:  # implied by the equalities held: redundant if consistent
            if abs(a - b) <= FEAS_TOL * (abs(b) + l1[c] * _amax(x)):
                continue
            _conflict(A, S, r, q, rmax, c, FIXED, active)
            return INFEASIBLE, it
        t = (b - a) / d2
        _axpy(x, z, t)
        for i in range(q):
            u[i] -= t * r[i]
        u[q] = t
        _add(Jt, R, d, q, n)
        A[q], S[q] = c, FIXED
        active[c] = FIXED
        q += 1
        it += 1
    while True:
        # step 1: the most violated bound (largest violation on a unit normal), violated
        # meaning beyond FEAS_TOL (|b| + |row|_1 |x|_inf), a bound on the slack's round-off
        pc, side, worst = -1, 0, 0.0
        xmax = _amax(x)
        for c in range(p):
            if active[c] != INACTIVE or equal[c]:
                continue  # active, or a redundant equality (skipped above)
            a = _row_value(G, inv, n, c, x)
            if bl[c] - a > max(worst, FEAS_TOL * (abs(bl[c]) + l1[c] * xmax)):
                pc, side, worst = c, AT_LOWER, bl[c] - a
            if a - bu[c] > max(worst, FEAS_TOL * (abs(bu[c]) + l1[c] * xmax)):
                pc, side, worst = c, AT_UPPER, a - bu[c]
        if pc < 0:
            _finish(A, S, u, q, n, inv, lam, active)
            return OK, it
        sign = -1.0 if side == AT_UPPER else 1.0
        u[q] = 0.0
        while True:  # step 2: move toward bound pc until it is added
            if it >= max_iter:
                _finish(A, S, u, q, n, inv, lam, active)
                return MAX_ITER, it
            it += 1
            _jt_row(Jt, G, inv, n, pc, sign, d)
            d2, rmax, dependent = _directions(Jt, R, d, q, n, z, r)
            # partial step t1: the first active inequality whose multiplier reaches zero
            t1, drop = math.inf, -1
            for i in range(q):
                if S[i] != FIXED and r[i] > DEP_TOL * rmax and u[i] / r[i] < t1:
                    t1, drop = u[i] / r[i], i
            if drop < 0 and dependent:  # no step in primal or dual space: infeasible
                _conflict(A, S, r, q, rmax, pc, side, active)
                return INFEASIBLE, it
            # full step t2 = -s_p / z^T n_p, s_p = n_p . x - b_p < 0 the slack
            t2 = math.inf
            if not dependent:
                a = _row_value(G, inv, n, pc, x)
                t2 = max((a - bu[pc]) if side == AT_UPPER else (bl[pc] - a), 0.0) / d2
            t = min(t1, t2)
            if not dependent:
                _axpy(x, z, t)
            for i in range(q):
                u[i] -= t * r[i]
                if S[i] != FIXED and u[i] < 0.0:
                    u[i] = 0.0  # round-off of a multiplier with r below DEP_TOL
            u[q] += t
            if t2 <= t1:  # full step: bound pc joins the active set
                _add(Jt, R, d, q, n)
                A[q], S[q] = pc, side
                active[pc] = side
                q += 1
                break
            active[A[drop]] = INACTIVE
            u[drop] = 0.0
            _drop(Jt, R, A, S, u, q, drop)
            q -= 1


@_jit
def _axpy(y: np.ndarray, x: np.ndarray, a: float) -> None:
    """``y += a x``."""
    for i in range(y.shape[0]):
        y[i] += a * x[i]


@_jit
def _amax(x: np.ndarray) -> float:
    """``max_i |x_i|``."""
    s = 0.0
    for v in x:
        s = max(s, abs(v))
    return s


@dataclass(frozen=True)
class QPSolution:
    """Minimiser of :func:`solve_box_qp` with its multipliers and active set.

    ``H u + f + lam_bounds + G^T lam_rows = 0``; a multiplier is positive at an upper bound,
    negative at a lower one and zero off the active set. ``active_bounds`` / ``active_rows``
    hold :data:`INACTIVE`, :data:`AT_LOWER`, :data:`AT_UPPER` or :data:`FIXED` (``lo == hi``).
    """

    u: np.ndarray
    lam_bounds: np.ndarray
    lam_rows: np.ndarray
    active_bounds: np.ndarray
    active_rows: np.ndarray
    #: added plus dropped bounds
    iterations: int


def _vector(field: str, value: object, n: int) -> np.ndarray:
    a = np.array(value, dtype=np.float64)
    if a.shape != (n,):
        raise InvalidParameterError(field, value, f"a vector of length {n}")
    return a


def _interval(names: tuple[str, str], lo: np.ndarray, hi: np.ndarray) -> None:
    """``lo <= hi``, ``lo < +inf``, ``hi > -inf``, no NaN, element-wise (one test on the
    common path), naming the first bad entry."""
    if ((lo <= hi) & (lo < np.inf) & (hi > -np.inf)).all():
        return
    for name, v in zip(names, (lo, hi), strict=True):
        if np.isnan(v).any():
            raise InvalidParameterError(name, v, "free of NaN")
    for name, v, bad, bound in ((names[0], lo, lo == np.inf, "< +inf"),
                                (names[1], hi, hi == -np.inf, "> -inf")):
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidParameterError(f"{name}[{i}]", float(v[i]), bound)
    i = int(np.argmax(~(lo <= hi)))
    raise InvalidParameterError(f"{names[0]}[{i}]", float(lo[i]),
                                f"<= {names[1]}[{i}] = {float(hi[i])!r}")


def _describe(k: int, code: int, n: int, lo: np.ndarray, hi: np.ndarray, glo: np.ndarray,
              ghi: np.ndarray) -> str:
    """One bound of the conflict, e.g. ``u[0] <= hi[0] = 1`` or ``G[1] u >= glo[1] = 2``."""
    if k < n:
        term, low, up, i = f"u[{k}]", lo, hi, k
        names = ("lo", "hi")
    else:
        term, low, up, i = f"G[{k - n}] u", glo, ghi, k - n
        names = ("glo", "ghi")
    if code == FIXED:
        return f"{term} == {names[0]}[{i}] = {low[i]:.6g}"
    if code == AT_LOWER:
        return f"{term} >= {names[0]}[{i}] = {low[i]:.6g}"
    return f"{term} <= {names[1]}[{i}] = {up[i]:.6g}"


def solve_box_qp(H: object, f: object, lo: object, hi: object, G: object | None = None,
                 glo: object | None = None, ghi: object | None = None,
                 max_iter: int | None = None) -> QPSolution:
    """Minimise ``1/2 u^T H u + f^T u`` s.t. ``lo <= u <= hi`` and ``glo <= G u <= ghi``.

    ``H`` symmetric positive definite (n x n), ``f``, ``lo``, ``hi`` of length ``n``; ``G``
    (m x n, nonzero rows) with ``glo`` / ``ghi`` (default ``-inf`` / ``+inf``). Bounds may be
    infinite and equal (a fixed variable or an equality row). Solved by :func:`solve_qp`
    (Goldfarb & Idnani 1983) with at most ``max_iter`` steps (default :data:`ITER_PER_BOUND`
    per bound plus as many again).

    Raises :class:`InvalidParameterError` naming the argument (shape, NaN, ``lo > hi``,
    asymmetric or indefinite ``H``, a zero row of ``G``), :class:`InfeasibleError` naming a
    subset of the bounds with no common point, and :class:`ReorientError` if the iteration
    limit is reached.
    """
    fv = np.array(f, dtype=np.float64)
    if fv.ndim != 1 or fv.size == 0:
        raise InvalidParameterError("f", f, "a nonempty vector")
    if not np.isfinite(fv).all():
        raise InvalidParameterError("f", f, "finite")
    n = fv.size
    Hm = np.array(H, dtype=np.float64)
    if Hm.shape != (n, n):
        raise InvalidParameterError("H", H, f"a {n}x{n} matrix (f has length {n})")
    if not np.isfinite(Hm).all():
        raise InvalidParameterError("H", H, "finite")
    if np.abs(Hm - Hm.T).max() > 1e-12 * np.abs(Hm).max():
        raise InvalidParameterError("H", H, "symmetric (to 1e-12 of its largest entry)")
    lov, hiv = _vector("lo", lo, n), _vector("hi", hi, n)
    _interval(("lo", "hi"), lov, hiv)
    if G is None:
        if glo is not None or ghi is not None:
            raise InvalidParameterError("G", G, "given when glo or ghi is")
        Gm = np.zeros((0, n))
    else:
        Gm = np.array(G, dtype=np.float64)
        if Gm.ndim != 2 or Gm.shape[1] != n:
            raise InvalidParameterError("G", G, f"an m x {n} matrix")
        if not np.isfinite(Gm).all():
            raise InvalidParameterError("G", G, "finite")
        if Gm.shape[0] and not (np.abs(Gm).max(axis=1) > 0.0).all():
            raise InvalidParameterError("G", G, "free of zero rows")
    m = Gm.shape[0]
    glov = np.full(m, -np.inf) if glo is None else _vector("glo", glo, m)
    ghiv = np.full(m, np.inf) if ghi is None else _vector("ghi", ghi, m)
    _interval(("glo", "ghi"), glov, ghiv)
    limit = ITER_PER_BOUND * (n + m) + ITER_PER_BOUND if max_iter is None else int(max_iter)
    nw, niw = work_sizes(n, m)
    x, lam = np.empty(n), np.empty(n + m)
    active = np.empty(n + m, dtype=np.int64)
    status, iterations = solve_qp(Hm, fv, lov, hiv, np.ascontiguousarray(Gm), glov, ghiv, limit,
                                  x, lam, active, np.empty(nw), np.empty(niw, dtype=np.int64))
    if status == NOT_CONVEX:
        raise InvalidParameterError("H", H, "positive definite")
    if status == INFEASIBLE:
        parts = [_describe(k, int(active[k]), n, lov, hiv, glov, ghiv)
                 for k in np.flatnonzero(active)]
        raise InfeasibleError("QP bounds have no common point: " + " and ".join(parts))
    if status == MAX_ITER:
        raise ReorientError(f"QP solver reached its iteration limit max_iter = {limit}")
    for a in (x, lam, active):
        a.setflags(write=False)
    return QPSolution(x, lam[:n], lam[n:], active[:n], active[n:], int(iterations))

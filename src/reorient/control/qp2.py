"""The exact two-variable QP (the QP step's solver for two appendage coordinates, e.g. the
hybrid robot's tail and wheels): :func:`_qp2` enumerates the KKT candidates of
``min 1/2 u^T H u + f^T u`` under four two-sided rows with unit normals
(:func:`reorient.control.qp.solve_qp2` is its checked Python entry and documents the method).
"""

from __future__ import annotations

import math

import numpy as np

from reorient._numba import numba

#: feasibility / multiplier tolerance of the enumeration (relative to unit-normal rows)
KKT_TOL = 1e-11

_jit = numba.njit(cache=True)


@_jit
def _rows2(lb: np.ndarray, ub: np.ndarray, G: np.ndarray, glo: np.ndarray, ghi: np.ndarray
           ) -> np.ndarray:
    """The four two-sided rows ``(n1, n2, lo, hi)`` of :func:`_qp2` for ``n = 2``."""
    rows = np.zeros((4, 4))
    rows[0, 0], rows[0, 2], rows[0, 3] = 1.0, lb[0], ub[0]
    rows[1, 1], rows[1, 2], rows[1, 3] = 1.0, lb[1], ub[1]
    for k in range(2):
        rows[2 + k, 0], rows[2 + k, 1], rows[2 + k, 2], rows[2 + k, 3] = (
            G[k, 0], G[k, 1], glo[k], ghi[k])
    return rows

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

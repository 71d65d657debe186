"""Dense dual active-set QP solver (``reorient.control.qpsolve``).

Oracles: instances built from a chosen optimum, active set and multipliers (so the optimum
is known by construction, KKT), an exhaustive enumeration of active sets written here with
numpy (each bound inactive / at lower / at upper, the KKT system of each combination; the
feasible one with multipliers of the right sign is the unique optimum), DAQP, the exact
2-variable kernel ``solve_qp2``, and LP feasibility (scipy) for infeasible instances.
"""

from __future__ import annotations

import itertools

import daqp
import numba
import numpy as np
import pytest
from scipy.optimize import linprog

from reorient.control import qpsolve
from reorient.control.qp import solve_qp2
from reorient.control.qpsolve import (
    AT_LOWER,
    AT_UPPER,
    FIXED,
    INACTIVE,
    solve_box_qp,
    solve_qp,
    work_sizes,
)
from reorient.errors import InfeasibleError, InvalidParameterError, ReorientError
from support import random_qp

#: feasibility / sign tolerance of the enumeration (relative to the data)
ENUM_TOL = 1e-9


def _spd(rng: np.random.Generator, n: int, cond: float = 1e3) -> np.ndarray:
    """Random SPD matrix with eigenvalues log-uniform in ``[1, cond]``."""
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    return (Q * np.exp(rng.uniform(0.0, np.log(cond), n))) @ Q.T


def _stack(n: int, G: np.ndarray) -> np.ndarray:
    return np.vstack([np.eye(n), G])


def _enumerate(H, f, lo, hi, G, glo, ghi) -> list[np.ndarray]:
    """Every KKT point over active sets of independent bounds (at most n of them).

    Each bound pair is inactive, at lower (multiplier <= 0) or at upper (>= 0), or, when
    ``lo == hi``, held with a multiplier of either sign; convention ``H x + f + A^T lam = 0``.
    Every point found is feasible (all bounds, active or not, checked).
    """
    n = len(f)
    A = _stack(n, G)
    blo, bhi = np.r_[lo, glo], np.r_[hi, ghi]
    choices = [(k, FIXED) if blo[k] == bhi[k] else (k, s) for k in range(len(blo))
               for s, b in ((AT_LOWER, blo[k]), (AT_UPPER, bhi[k]))
               if np.isfinite(b) and (blo[k] != bhi[k] or s == AT_LOWER)]
    finite = np.r_[blo, bhi][np.isfinite(np.r_[blo, bhi])]
    scale = 1.0 + np.abs(f).max() + np.abs(finite).max(initial=0.0)
    found = []
    for size in range(n + 1):
        for combo in itertools.combinations(choices, size):
            rows = [k for k, _ in combo]
            if len(set(rows)) < len(rows):
                continue
            Aa = A[rows]
            b = np.array([bhi[k] if s == AT_UPPER else blo[k] for k, s in combo])
            q = len(rows)
            K = np.block([[H, Aa.T], [Aa, np.zeros((q, q))]])
            if np.linalg.matrix_rank(K) < n + q:
                continue
            sol = np.linalg.solve(K, np.r_[-f, b])
            x, lam = sol[:n], sol[n:]
            ax = A @ x
            tol = ENUM_TOL * scale
            if np.any(ax < blo - tol) or np.any(ax > bhi + tol):
                continue
            signs = np.array([0 if s == FIXED else s for _, s in combo])
            if np.any(lam * signs < -tol):
                continue
            found.append(x)
    return found


def _constructed(rng: np.random.Generator, n: int, m: int, k: int, n_fixed: int):
    """Instance whose optimum ``x*`` has ``k`` active bounds (``n_fixed`` of them fixed
    variables ``lo == hi``), strictly positive multipliers, and some infinite row bounds.

    Returns ``(H, f, lo, hi, G, glo, ghi, x*, lam*, codes)``."""
    H = _spd(rng, n, 1e2)
    G = rng.normal(size=(m, n)) * rng.uniform(0.3, 3.0, (m, 1))  # rows of any norm
    x = rng.uniform(-1, 1, n)
    A = _stack(n, G)
    ax = A @ x
    p = n + m
    which = rng.choice(n, size=n_fixed, replace=False) if n_fixed else np.array([], int)
    others = rng.permutation(np.setdiff1d(np.arange(p), which))[: k - n_fixed]
    codes = np.zeros(p, int)
    codes[which] = FIXED
    codes[others] = rng.choice([AT_LOWER, AT_UPPER], size=len(others))
    lam = np.zeros(p)
    mag = rng.uniform(0.3, 2.0, p)
    lam[codes == AT_UPPER] = mag[codes == AT_UPPER]
    lam[codes == AT_LOWER] = -mag[codes == AT_LOWER]
    lam[codes == FIXED] = mag[codes == FIXED] * rng.choice([-1.0, 1.0], size=(codes == FIXED).sum())
    gap_lo, gap_hi = rng.uniform(0.05, 1.0, p), rng.uniform(0.05, 1.0, p)
    blo, bhi = ax - gap_lo, ax + gap_hi
    blo[codes == AT_LOWER] = ax[codes == AT_LOWER]
    bhi[codes == AT_UPPER] = ax[codes == AT_UPPER]
    blo[codes == FIXED] = bhi[codes == FIXED] = ax[codes == FIXED]
    # infinite row bounds on the inactive sides (sometimes both: an unbounded row)
    rows = np.arange(n, p)
    blo[rows[(codes[rows] != AT_LOWER) & (codes[rows] != FIXED) & (rng.uniform(size=m) < 0.35)]] = -np.inf
    bhi[rows[(codes[rows] != AT_UPPER) & (codes[rows] != FIXED) & (rng.uniform(size=m) < 0.35)]] = np.inf
    f = -(H @ x + A.T @ lam)
    return H, f, blo[:n], bhi[:n], G, blo[n:], bhi[n:], x, lam, codes


def _same(u, ref, tol=1e-9) -> bool:
    return bool(np.allclose(u, ref, rtol=0, atol=tol * (1 + np.abs(ref).max())))


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_matches_enumeration_for_each_number_of_active_bounds(rng, n):
    # for k = 0..n active bounds at x* (with and without fixed variables), the solver, the
    # construction and the enumeration agree on x*, its multipliers and active set
    for k in range(n + 1):
        for rep in range(3):
            m = int(rng.integers(0, n + 1)) if n < 4 else int(rng.integers(0, 4))
            n_fixed = int(rng.integers(0, min(k, n) + 1)) if rep else 0
            H, f, lo, hi, G, glo, ghi, x, lam, codes = _constructed(rng, n, m, k, n_fixed)
            found = _enumerate(H, f, lo, hi, G, glo, ghi)
            assert len(found) == 1 and _same(found[0], x)
            sol = solve_box_qp(H, f, lo, hi, G, glo, ghi)
            assert _same(sol.u, x)
            assert np.array_equal(np.r_[sol.active_bounds, sol.active_rows], codes)
            assert _same(np.r_[sol.lam_bounds, sol.lam_rows], lam)
            assert sol.iterations >= k


def test_degenerate_and_redundant_bounds(rng):
    # more bounds through x* than its multipliers need (dependent active set, zero
    # multipliers), duplicated and parallel rows, and a row repeating a fixed variable
    n_checked = 0
    for _ in range(20):
        n = int(rng.integers(2, 5))
        k = int(rng.integers(1, n + 1))
        H, f, lo, hi, G, glo, ghi, x, _, codes = _constructed(rng, n, int(rng.integers(1, 3)), k,
                                                              int(rng.integers(0, 2)))
        A = _stack(n, G)
        act = np.flatnonzero(codes)
        w = rng.uniform(0.5, 2.0, len(act))
        extra = [w @ A[act]]  # a combination of the active normals, through x*
        extra.append(A[act[0]] * rng.uniform(0.5, 3.0))  # a parallel copy of an active row
        extra.append(-A[act[-1]])  # an antiparallel copy (with an upper bound: an equality)
        Ge = np.vstack([G, *extra])
        v = np.array(extra) @ x
        slack = rng.uniform(0.1, 1.0, 3)
        # bounds through x* on the side where the copies are active (or both), else slack
        gl = np.r_[glo, v[0] - slack[0] * rng.integers(0, 2), v[1] - slack[1], -np.inf]
        gh = np.r_[ghi, v[0] + slack[0] * rng.integers(0, 2), v[1] + slack[1], v[2]]
        if codes[act[0]] == AT_UPPER:
            gh[-2] = v[1]
        elif codes[act[0]] == AT_LOWER:
            gl[-2] = v[1]
        else:
            gl[-2] = gh[-2] = v[1]
        found = _enumerate(H, f, lo, hi, Ge, gl, gh)
        assert found and all(_same(y, x) for y in found)
        sol = solve_box_qp(H, f, lo, hi, Ge, gl, gh)
        assert _same(sol.u, x)
        resid = H @ sol.u + f + sol.lam_bounds + Ge.T @ sol.lam_rows
        assert np.abs(resid).max() < 1e-9 * (1 + np.abs(f).max())
        n_checked += len(found) > 1
    assert n_checked >= 8  # most instances have several optimal active sets


def _inertia_instance(rng: np.random.Generator, n: int, two_blocks: bool):
    """Random instance of the controller's shape: ``G`` one or two joint-space inertias
    (SPD, unit-norm rows), boxes around a feasible point, some fixed variables and
    infinite row bounds, a large linear term (many bounds active)."""
    H = _spd(rng, n, 1e4)
    Ms = [_spd(rng, n, 1e2) for _ in range(2 if two_blocks else 1)]
    G = np.vstack(Ms)
    if rng.uniform() < 0.7:
        G = G / np.linalg.norm(G, axis=1, keepdims=True)
    xf = rng.uniform(-1, 1, n)
    lo, hi = xf - rng.uniform(0, 2, n), xf + rng.uniform(0, 2, n)
    fixed = rng.uniform(size=n) < 0.15
    lo[fixed] = hi[fixed] = xf[fixed]
    gx = G @ xf
    glo, ghi = gx - rng.uniform(0, 2, len(gx)), gx + rng.uniform(0, 2, len(gx))
    glo[rng.uniform(size=len(gx)) < 0.2] = -np.inf
    ghi[rng.uniform(size=len(gx)) < 0.2] = np.inf
    f = rng.normal(size=n) * rng.choice([1.0, 30.0, 1e3])
    return H, f, lo, hi, G, glo, ghi


def _daqp(H, f, lo, hi, G, glo, ghi):
    n = len(f)
    blo, bhi = np.r_[lo, glo], np.r_[hi, ghi]
    sense = np.where(blo == bhi, 5, 0).astype(np.int32)  # 5: equality
    x, _, flag, info = daqp.solve(H, f, G, bhi, blo, sense, primal_tol=1e-12)
    assert flag == 1
    return x, info["lam"][:n], info["lam"][n:]


def test_matches_daqp_up_to_12_variables(rng):
    n_active = []
    for n in (2, 5, 8, 12):
        for i in range(30):
            H, f, lo, hi, G, glo, ghi = _inertia_instance(rng, n, two_blocks=bool(i % 2))
            sol = solve_box_qp(H, f, lo, hi, G, glo, ghi)
            x, lb, lr = _daqp(H, f, lo, hi, G, glo, ghi)
            assert _same(sol.u, x)
            # multipliers too, where the active set is nondegenerate (DAQP's are unique then)
            assert _same(np.r_[sol.lam_bounds, sol.lam_rows], np.r_[lb, lr], 1e-7)
            n_active.append(np.count_nonzero(sol.active_bounds) + np.count_nonzero(sol.active_rows))
    assert np.mean(np.array(n_active) > 0) > 0.8 and max(n_active) >= 8, n_active


def test_matches_exact_two_variable_kernel(rng):
    # solve_qp2's rows: four two-sided constraints with unit normals, rows 0 and 1 the boxes
    for _ in range(300):
        H, f, _, _, rows = random_qp(rng)
        R = np.array(rows)
        assert np.array_equal(R[:2, :2], np.eye(2))
        ref = np.array(solve_qp2(H[0, 0], H[0, 1], H[1, 1], f[0], f[1], rows))
        sol = solve_box_qp(H, f, R[:2, 2], R[:2, 3], R[2:, :2], R[2:, 2], R[2:, 3])
        assert _same(sol.u, ref)


def _lp_feasible(A: np.ndarray, blo: np.ndarray, bhi: np.ndarray) -> bool:
    """Whether ``blo <= A x <= bhi`` has a point (scipy HiGHS, zero objective)."""
    ub = np.r_[bhi, -blo]
    Aub = np.vstack([A, -A])
    keep = np.isfinite(ub)
    res = linprog(np.zeros(A.shape[1]), A_ub=Aub[keep], b_ub=ub[keep], bounds=(None, None),
                  method="highs")
    return res.status == 0


def test_infeasible_names_the_conflicting_bounds():
    H, f = np.eye(2), np.zeros(2)
    with pytest.raises(InfeasibleError, match=r"u\[0\] <= hi\[0\] = 1 and u\[1\] <= hi\[1\] = 1 "
                                              r"and G\[0\] u >= glo\[0\] = 5"):
        solve_box_qp(H, f, [-1, -1], [1, 1], [[1.0, 1.0]], [5.0], [np.inf])
    # a fixed variable against an equality row
    with pytest.raises(InfeasibleError, match=r"u\[0\] == lo\[0\] = 1 and G\[1\] u == glo\[1\] = 3"):
        solve_box_qp(H, f, [1, -1], [1, 1], [[1.0, 1.0], [2.0, 0.0]], [-9, 3.0], [9, 3.0])


def test_infeasible_instances_and_their_conflict_sets(rng):
    # rows a_i . x >= b_i and (sum c_i a_i) . x <= sum c_i b_i - delta, c_i > 0: no common
    # point; the reported subset must itself be infeasible (LP), and the whole problem too
    for _ in range(40):
        n = int(rng.integers(1, 7))
        k = int(rng.integers(1, n + 1))
        H = _spd(rng, n)
        Ga = rng.normal(size=(k, n))
        b = rng.normal(size=k)
        c = rng.uniform(0.2, 2.0, k)
        Gp = c @ Ga
        G = np.vstack([Ga, Gp, rng.normal(size=(2, n))])
        glo = np.r_[b, -np.inf, -1e3, -1e3]
        ghi = np.r_[np.full(k, np.inf), c @ b - rng.uniform(0.01, 1.0), 1e3, 1e3]
        lo, hi = np.full(n, -1e3), np.full(n, 1e3)
        f = rng.normal(size=n) * 10
        A = _stack(n, G)
        assert not _lp_feasible(A, np.r_[lo, glo], np.r_[hi, ghi])
        with pytest.raises(InfeasibleError, match="no common point"):
            solve_box_qp(H, f, lo, hi, G, glo, ghi)
        # kernel: the conflict subset marked in ``active``
        x, lam, active, work, iwork = _buffers(n, len(G))
        status, _ = solve_qp(H, f, lo, hi, G, glo, ghi, 100, x, lam, active, work, iwork)
        assert status == qpsolve.INFEASIBLE
        sub = np.flatnonzero(active)
        sl = np.where(active[sub] == AT_UPPER, -np.inf, np.r_[lo, glo][sub])
        sh = np.where(active[sub] == AT_LOWER, np.inf, np.r_[hi, ghi][sub])
        assert not _lp_feasible(A[sub], sl, sh)


def _buffers(n: int, m: int):
    nw, niw = work_sizes(n, m)
    return (np.empty(n), np.empty(n + m), np.empty(n + m, np.int64), np.empty(nw),
            np.empty(niw, np.int64))


@numba.njit  # (not cached: a cached caller would keep a stale copy of solve_qp)
def _solve_many(H, F, lo, hi, G, glo, ghi, X, max_iter):
    """Solve for every row of ``F`` from compiled code, reusing one workspace (``max_iter``
    an argument, not a literal: a literal would compile another specialisation)."""
    n, m = F.shape[1], G.shape[0]
    nw, niw = work_sizes(n, m)
    work, iwork = np.empty(nw), np.empty(niw, np.int64)
    lam, active = np.empty(n + m), np.empty(n + m, np.int64)
    worst = 0
    for i in range(F.shape[0]):
        status, _ = solve_qp(H, F[i], lo, hi, G, glo, ghi, max_iter, X[i], lam, active, work, iwork)
        worst = max(worst, status)
    return worst


def test_callable_from_compiled_code_with_a_reused_workspace(rng):
    H, f, lo, hi, G, glo, ghi = _inertia_instance(rng, 12, two_blocks=True)
    F = f + rng.normal(size=(20, 12)) * 30
    X = np.empty_like(F)
    assert _solve_many(H, F, lo, hi, G, glo, ghi, X, 200) == qpsolve.OK
    for fi, xi in zip(F, X, strict=True):
        assert _same(xi, _daqp(H, fi, lo, hi, G, glo, ghi)[0])


def test_free_and_one_variable_problems():
    # no bounds at all: the unconstrained minimiser -H^-1 f
    H = np.array([[2.0, 0.5], [0.5, 1.0]])
    f = np.array([1.0, -2.0])
    sol = solve_box_qp(H, f, [-np.inf] * 2, [np.inf] * 2)
    assert np.allclose(sol.u, -np.linalg.solve(H, f), rtol=1e-14)
    assert sol.iterations == 0 and not sol.active_bounds.any() and sol.lam_rows.shape == (0,)
    # one variable: clip of -f/h
    for fv, lo, hi in ((3.0, -1.0, 1.0), (-3.0, -1.0, 1.0), (0.5, -1.0, 1.0), (1.0, 2.0, 2.0)):
        u = solve_box_qp([[2.0]], [fv], [lo], [hi]).u[0]
        assert u == pytest.approx(min(max(-fv / 2.0, lo), hi), abs=1e-15)


def test_iteration_limit():
    H, f = np.eye(3), np.array([10.0, 10.0, 10.0])
    with pytest.raises(ReorientError, match="iteration limit"):
        solve_box_qp(H, f, [-1] * 3, [1] * 3, max_iter=2)
    assert solve_box_qp(H, f, [-1] * 3, [1] * 3, max_iter=3).iterations == 3


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"H": [[1.0, 0.0], [0.0, np.nan]]}, "H"),
    ({"H": [[1.0, 0.0], [0.0, -1.0]]}, "H"),  # indefinite
    ({"H": [[1.0, 0.5], [0.0, 1.0]]}, "H"),  # asymmetric
    ({"H": np.eye(3)}, "H"),
    ({"f": [0.0, np.inf]}, "f"),
    ({"lo": [0.0, np.nan]}, "lo"),
    ({"lo": [2.0, 0.0]}, "lo[0]"),  # lo > hi
    ({"lo": [np.inf, 0.0], "hi": [np.inf, 1.0]}, "lo[0]"),
    ({"hi": [1.0]}, "hi"),
    ({"G": [[0.0, 0.0]], "glo": [0.0], "ghi": [1.0]}, "G"),  # zero row
    ({"G": [[1.0, 0.0, 0.0]]}, "G"),
    ({"G": [[1.0, 1.0]], "glo": [2.0], "ghi": [1.0]}, "glo[0]"),
    ({"glo": [0.0]}, "G"),  # bounds without rows
])
def test_invalid_arguments_are_named(kwargs, field):
    args = {"H": np.eye(2), "f": [1.0, 1.0], "lo": [-1.0, -1.0], "hi": [1.0, 1.0]} | kwargs
    with pytest.raises(InvalidParameterError) as err:
        solve_box_qp(**args)
    assert err.value.field == field


def test_inactive_code_and_read_only_result(rng):
    H, f, lo, hi, G, glo, ghi = _inertia_instance(rng, 4, two_blocks=False)
    sol = solve_box_qp(H, f, lo, hi, G, glo, ghi)
    off = np.r_[sol.active_bounds, sol.active_rows] == INACTIVE
    assert np.all(np.r_[sol.lam_bounds, sol.lam_rows][off] == 0.0)
    with pytest.raises(ValueError):
        sol.u[0] = 0.0

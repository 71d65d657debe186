"""Dense dual active-set QP (``reorient.control.qpsolve``) vs DAQP, n = 2, 4, 12.

Instances of the reorientation controller's shape: ``H`` SPD, box bounds (some variables
fixed), rows ``G`` = the joint-space inertia (unit-norm rows, two-sided bounds), a linear
term large enough that about a third to a half of the bounds are active at the optimum.
Timed, in the same run: ``solve_qp`` in a compiled loop (the controller's use), the kernel
called from Python with preallocated buffers (one dispatch), the validated wrapper
``solve_box_qp``, and ``daqp.solve`` from Python (and its own reported setup + solve time).

Run: ``.venv/bin/python -m benchmarks qpsolve``.
"""

from __future__ import annotations

import time

import daqp
import numba
import numpy as np

from reorient.control.qpsolve import OK, solve_box_qp, solve_qp, work_sizes

SIZES = (2, 4, 12)
N_INSTANCES = 40
INNER = 200
REPEATS = 5
MAX_ITER = 500


def _instance(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    H = (Q * np.exp(rng.uniform(0, np.log(1e3), n))) @ Q.T
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    M = (Q * rng.uniform(0.1, 2.0, n)) @ Q.T  # joint-space inertia
    G = M / np.linalg.norm(M, axis=1, keepdims=True)
    lim = rng.uniform(0.5, 2.0, n)
    lo, hi = -lim, lim.copy()
    if n > 2:
        lo[0] = hi[0] = 0.0  # an appendage switched off
    glim = rng.uniform(0.3, 1.5, n)
    f = rng.normal(size=n) * 20.0
    return H, f, lo, hi, G, -glim, glim


@numba.njit  # (not cached: a cached caller would keep a stale copy of solve_qp)
def _loop(H, f, lo, hi, G, glo, ghi, max_iter, x, lam, active, work, iwork, repeats):
    status = OK
    for _ in range(repeats):
        status, _ = solve_qp(H, f, lo, hi, G, glo, ghi, max_iter, x, lam, active, work, iwork)
    return status


def _buffers(n: int, m: int) -> tuple[np.ndarray, ...]:
    nw, niw = work_sizes(n, m)
    return (np.empty(n), np.empty(n + m), np.empty(n + m, np.int64), np.empty(nw),
            np.empty(niw, np.int64))


def _per_call_us(fn, inner: int) -> float:
    t0 = time.perf_counter_ns()
    for _ in range(inner):
        fn()
    return (time.perf_counter_ns() - t0) / inner / 1e3


def _daqp_args(inst: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    H, f, lo, hi, G, glo, ghi = inst
    blo, bhi = np.r_[lo, glo], np.r_[hi, ghi]
    return H, f, G, bhi, blo, np.where(blo == bhi, 5, 0).astype(np.int32)


def main() -> None:
    rng = np.random.default_rng(3)
    print(f"{'n':>3} {'active':>7} {'iters':>6} {'numba loop':>11} {'kernel/Py':>10} "
          f"{'wrapper':>8} {'DAQP Py':>8} {'DAQP C':>7} {'DAQP Py / loop':>15}  (us, medians)")
    for n in SIZES:
        insts = [_instance(rng, n) for _ in range(N_INSTANCES)]
        bufs = [_buffers(n, n) for _ in insts]
        sols = [solve_box_qp(*inst) for inst in insts]
        for inst, s in zip(insts, sols, strict=True):  # same minimiser as DAQP
            x = daqp.solve(*_daqp_args(inst), primal_tol=1e-12)[0]
            assert np.abs(x - s.u).max() < 1e-9 * (1 + np.abs(x).max())
        n_act = [int(np.count_nonzero(s.active_bounds) + np.count_nonzero(s.active_rows))
                 for s in sols]
        iters = [s.iterations for s in sols]
        times: dict[str, list[float]] = {k: [] for k in ("loop", "kernel", "wrapper", "daqp", "daqpc")}
        for _ in range(REPEATS):  # interleaved rounds: every case sees the same machine load
            for inst, b in zip(insts, bufs, strict=True):
                _loop(*inst, MAX_ITER, *b, 1)
                t0 = time.perf_counter_ns()
                _loop(*inst, MAX_ITER, *b, INNER)
                times["loop"].append((time.perf_counter_ns() - t0) / INNER / 1e3)
                times["kernel"].append(_per_call_us(lambda i=inst, b=b: solve_qp(
                    i[0], i[1], i[2], i[3], i[4], i[5], i[6], MAX_ITER, *b), 50))
                times["wrapper"].append(_per_call_us(lambda i=inst: solve_box_qp(*i), 20))
                args = _daqp_args(inst)
                times["daqp"].append(_per_call_us(lambda a=args: daqp.solve(*a), 50))
                info = daqp.solve(*args)[3]
                times["daqpc"].append(1e6 * (info["setup_time"] + info["solve_time"]))
        med = {k: float(np.median(v)) for k, v in times.items()}
        print(f"{n:3d} {np.median(n_act):7.1f} {np.median(iters):6.1f} {med['loop']:11.2f} "
              f"{med['kernel']:10.2f} {med['wrapper']:8.2f} {med['daqp']:8.2f} {med['daqpc']:7.2f} "
              f"{med['daqp'] / med['loop']:15.1f}")
    print("active: bounds active at the optimum (of n boxes + n rows); DAQP C: its own reported "
          "setup_time + solve_time (inside the C call)")


if __name__ == "__main__":
    main()

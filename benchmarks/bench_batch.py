"""Compiled batch rollouts vs today's numpy rollout_batch, MuJoCo rollout and a solve_ivp loop.

Model: the quadruped of the planar tail paper, 0.2 s at dt = 1 ms (200 RK4 steps), closed loop
under the motor-limited body PD of the motor template report, eq. (34)
(``saturated_pd``). Rates are system-steps per second (systems x steps / wall time), medians
of repeated rounds; every ratio is between rates measured in this run. MuJoCo's threaded
``rollout`` runs open loop (it has no controller callback) and the ``solve_ivp`` loop is
adaptive RK45 (rtol 1e-9), counted at the same 200 steps per system; both are measured at
small N (their rate does not depend on N) and set against ours at every N.
"""

from __future__ import annotations

import os
import time

import numba
import numpy as np
from scipy.integrate import solve_ivp

from benchmarks._timing import median_time
from reorient.control.switched import saturated_pd
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.sim.batch import (
    _constants,
    _run_compiled,
    compile_controller,
    rollout_batch,
    rollout_metrics,
)
from reorient.sim.mujoco import planar_open_loop_batch

T, DT = 0.2, 1e-3
STEPS = round(T / DT)
SIZES = (100, 1_000, 10_000, 100_000)
#: arithmetic operations of one system-step of the saturated PD kernel, counted by hand in
#: batch_kernels._advance (vectorised across lanes): per stage the plant 24, the PD 5, the motor
#: band 21 and a sin/cos pair 77 (batch_kernels._sincos_fast: reduction 17, the two polynomials
#: 41, the tiny / quadrant / range selects 19); the stage states 3 x 8; the RK4 combination 30;
#: the per-sample metrics and redo flags 32. No libm call is left in the lanes.
SINCOS_OPS = 17 + 41 + 19
FLOPS_PER_STEP = 4 * (24 + 5 + 21 + SINCOS_OPS) + 3 * 8 + 30 + 32
#: libm sin/cos pairs per system-step of the scalar kernel this one replaced (its floor)
SCALAR_TRIG_PAIRS = 4


@numba.njit(cache=True)
def _trig_loop(x: np.ndarray) -> float:
    s = 0.0
    for v in x:
        s += np.sin(v) + np.cos(v)
    return s


def _machine_rates() -> tuple[float, float]:
    """(sin+cos pairs per second on one core, BLAS flop/s on all cores)."""
    x = np.random.default_rng(0).uniform(-1, 1, 2_000_000)
    _trig_loop(x[:10])
    trig = len(x) / median_time(lambda: _trig_loop(x), repeats=5)
    a = np.random.default_rng(1).random((1500, 1500))
    flops = 2 * 1500**3 / median_time(lambda: a @ a, repeats=5)
    return trig, flops


def main() -> None:
    model = machairas_quadruped()
    law = saturated_pd(Motor.from_output(6.0, 25.0, current_limit=0.8), 300.0, 20.0, 0.4)
    numpy_law = lambda t, X: law(t, X)  # noqa: E731  (a plain function: the numpy path)
    rng = np.random.default_rng(0)
    load = os.getloadavg()
    print(f"machine load (1, 5, 15 min) before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; "
          f"{numba.config.NUMBA_NUM_THREADS} numba threads available")
    rollout_metrics(model, law, rng.uniform(-0.3, 0.3, (4, 4)), T, DT)  # compile

    # peers at small N (rates independent of N)
    X_small = rng.uniform(-0.3, 0.3, (100, 4))
    U = np.tile(2.0 * np.sin(15 * np.arange(STEPS) * DT), (100, 1))
    mj = {th: 100 * STEPS / median_time(lambda th=th: planar_open_loop_batch(model, X_small, U, DT,
                                                                          nthread=th), repeats=3)
          for th in (1, 2)}
    n_ivp = 10
    ivp = n_ivp * STEPS / median_time(lambda: [solve_ivp(
        lambda t, x: model.forward_dynamics(x, law(t, x)), (0, T), X_small[i], rtol=1e-9,
        atol=1e-12) for i in range(n_ivp)], repeats=3)
    print(f"peers: MuJoCo rollout (open loop) 1 thread {mj[1] / 1e6:.3f} M, 2 threads "
          f"{mj[2] / 1e6:.3f} M; solve_ivp loop {ivp / 1e6:.3f} M system-steps/s")

    print(f"{'N':>7} | ours 1 thr | ours 2 thr | kernel 2 thr | ours+record | today | x today | "
          "x MuJoCo(2) | x solve_ivp   (M system-steps/s)")
    for n in SIZES:
        X0 = rng.uniform(-0.3, 0.3, (n, 4))
        reps = 5 if n <= 10_000 else 3
        ours = {}
        for th in (1, 2):
            numba.set_num_threads(th)
            ours[th] = n * STEPS / median_time(lambda X0=X0: rollout_metrics(model, law, X0, T, DT),
                                               repeats=reps)
        # the kernel alone: without rollout_metrics' per-system Python preparation of its inputs
        C, compiled = _constants(model, n), compile_controller(law, n)
        kernel = n * STEPS / median_time(lambda X0=X0, C=C, c=compiled: _run_compiled(
            C, c, X0, T, DT, None, np.inf, record=False), repeats=reps)
        rec = n * STEPS / median_time(lambda X0=X0: rollout_batch(model, law, X0, T, DT),
                                      repeats=reps)
        today = n * STEPS / median_time(lambda X0=X0: rollout_batch(model, numpy_law, X0, T, DT),
                                        repeats=3 if n <= 10_000 else 1, warmup=0 if n > 10_000
                                        else 1)
        best = max(ours.values())
        print(f"{n:>7} | {ours[1] / 1e6:10.2f} | {ours[2] / 1e6:10.2f} | {kernel / 1e6:12.2f} | "
              f"{rec / 1e6:11.2f} | "
              f"{today / 1e6:5.2f} | {best / today:7.1f} | {best / mj[2]:11.0f} | "
              f"{best / ivp:9.0f}")
    trig, flops = _machine_rates()
    scalar_floor = trig / SCALAR_TRIG_PAIRS  # one core: the old kernel's libm sin/cos alone
    print(f"per system-step: {FLOPS_PER_STEP} arithmetic operations ({4 * SINCOS_OPS} of them the "
          f"4 vectorised sin/cos pairs); this machine: {flops / 1e9:.1f} GFLOP/s BLAS (2 cores), "
          f"arithmetic floor {flops / FLOPS_PER_STEP / 1e6:.0f} M system-steps/s; "
          f"{trig / 1e6:.1f} M libm sin+cos pairs/s on one core, the scalar kernel's floor "
          f"{scalar_floor / 1e6:.1f} M system-steps/s per core")
    numba.set_num_threads(1)
    X0 = rng.uniform(-0.3, 0.3, (10_000, 4))
    C, compiled = _constants(model, len(X0)), compile_controller(law, len(X0))
    one = 10_000 * STEPS / median_time(lambda: _run_compiled(C, compiled, X0, T, DT, None, np.inf,
                                                             record=False), repeats=5)
    print(f"  kernel, one thread at N = 1e4: {one / 1e6:.2f} M = {one * FLOPS_PER_STEP / 1e9:.1f} "
          f"G operations/s = {2 * one * FLOPS_PER_STEP / flops:.0%} of half the BLAS rate, "
          f"{one / scalar_floor:.1f}x the scalar kernel's libm floor")
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    load = os.getloadavg()
    print(f"machine load after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
          f"({time.strftime('%H:%M:%S')})")


if __name__ == "__main__":
    main()

"""Planar rollouts: reorient RK4 vs scipy solve_ivp vs MuJoCo, single and batched.

Model: the quadruped of the planar tail paper, 0.5 s at dt = 1 ms, a feedback torque law.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from benchmarks._timing import median_time
from reorient import simulate
from reorient.models.presets import machairas_quadruped
from reorient.sim.batch import rollout_batch
from reorient.sim.mujoco import planar_open_loop_batch, planar_rollout

T, DT, N_BATCH = 0.5, 1e-3, 1000


def main() -> None:
    model = machairas_quadruped()
    x0 = np.array([0.0, 0.2, 0.5, -1.0])
    ctrl = lambda t, x: 2.0 * np.sin(15 * t) - 0.3 * x[..., 3]  # noqa: E731

    ours = median_time(lambda: simulate(model, ctrl, x0, T, dt=DT))
    ivp = median_time(lambda: solve_ivp(lambda t, x: model.forward_dynamics(x, ctrl(t, x)),
                                        (0, T), x0, rtol=1e-9, atol=1e-12))
    mj = median_time(lambda: planar_rollout(model, ctrl, x0, T, DT))
    print(f"single rollout ({T} s): reorient.simulate rk4 {ours * 1e3:.2f} ms | "
          f"scipy solve_ivp RK45 {ivp * 1e3:.2f} ms | MuJoCo mj_step loop {mj * 1e3:.2f} ms")
    print(f"  ratios: solve_ivp / reorient = {ivp / ours:.2f}x, MuJoCo / reorient = {mj / ours:.2f}x")

    rng = np.random.default_rng(0)
    X0 = rng.uniform(-1, 1, (N_BATCH, 4))
    batch = median_time(lambda: rollout_batch(model, ctrl, X0, T, DT), repeats=5)
    n_loop = 20
    loop = median_time(lambda: [simulate(model, ctrl, X0[i], T, dt=DT) for i in range(n_loop)],
                       repeats=3) * N_BATCH / n_loop
    U = np.tile(2.0 * np.sin(15 * np.arange(int(T / DT)) * DT), (N_BATCH, 1))
    mj_batch = median_time(lambda: planar_open_loop_batch(model, X0, U, DT, nthread=2), repeats=5)
    print(f"batch of {N_BATCH} rollouts: rollout_batch {batch:.3f} s | loop of simulate "
          f"{loop:.2f} s (extrapolated from {n_loop}) | MuJoCo rollout, 2 threads, open loop "
          f"{mj_batch:.3f} s")
    print(f"  ratios: loop / batch = {loop / batch:.1f}x, MuJoCo / batch = {mj_batch / batch:.2f}x; "
          f"batch throughput {N_BATCH * T / DT / batch:.3g} system-steps/s")

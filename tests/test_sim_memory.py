"""A run's memory is its samples (issue 26): the drive loop stores them in preallocated
arrays, so the peak of ``simulate`` (numpy's allocations, traced by ``tracemalloc``) is a small
multiple of the samples' own bytes, whatever the number of steps; with per-step Python lists it
was 9.3x. ``benchmarks/bench_memory.py`` measures the resident set of 10^6 steps."""

from __future__ import annotations

import tracemalloc

import numpy as np

from reorient import simulate
from reorient.models.presets import machairas_quadruped

#: peak traced bytes of a run over its samples' bytes (measured 1.72 at 5,000 and 20,000 steps)
PEAK_OVER_SAMPLES = 2.5


def test_the_peak_of_a_run_is_a_small_multiple_of_its_samples():
    model = machairas_quadruped()

    def ctrl(t, x):
        return 2.0 * np.sin(15 * t) - 0.3 * x[3]

    x0 = np.array([0.0, 0.2, 0.5, -1.0])
    simulate(model, ctrl, x0, 0.01)  # first-call caches out of the count
    tracemalloc.start()
    try:
        traj = simulate(model, ctrl, x0, 5.0, dt=1e-3, drift_tol=np.inf)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(traj.t) == 5001 and traj.status.name == "COMPLETED"
    samples = sum(a.nbytes for a in (traj.t, traj.x, traj.u, traj.momentum))
    assert samples == 5001 * 8 * (1 + 4 + 1 + traj.momentum[0].size)
    assert peak < PEAK_OVER_SAMPLES * samples, f"peak {peak / samples:.2f}x the samples"
    # the samples are the same run as a short one's (storage changed, not the numbers)
    short = simulate(model, ctrl, x0, 0.5, dt=1e-3, drift_tol=np.inf)
    np.testing.assert_array_equal(traj.x[:501], short.x)
    np.testing.assert_array_equal(traj.u[:500], short.u[:500])

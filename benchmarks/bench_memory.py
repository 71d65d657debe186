"""Peak memory of one long run: 10^6 RK4 steps of ``simulate`` (issue 26).

Model: the quadruped of the planar tail paper (4 states, 1 input), 1000 s at dt = 1 ms under a
feedback torque law, in a fresh interpreter so the peak resident set (``ru_maxrss``) is the
run's. Peer in the same run: the same interpreter importing everything and running 10 steps
(the baseline the run adds to), and the raw size of the samples (``t``, ``x``, ``u``, the
momentum, float64). Bound: 400 MB (issue 26; :data:`reorient.sim.schedule.MAX_STEPS` documents
the samples' size).
"""

from __future__ import annotations

import subprocess
import sys

STEPS = 10**6
BOUND_MB = 400.0

_CHILD = """
import resource, sys, time
import numpy as np
from reorient import simulate
from reorient.models.presets import machairas_quadruped
steps = int(sys.argv[1])
model = machairas_quadruped()
ctrl = lambda t, x: 2.0 * np.sin(15 * t) - 0.3 * x[3]
t0 = time.perf_counter()
traj = simulate(model, ctrl, np.array([0.0, 0.2, 0.5, -1.0]), steps * 1e-3, dt=1e-3, drift_tol=np.inf)
seconds = time.perf_counter() - t0
raw = sum(a.nbytes for a in (traj.t, traj.x, traj.u, traj.momentum))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, raw / 2**20, seconds, len(traj.t) - 1,
      traj.status.name)
"""


def _run(steps: int) -> tuple[float, float, float, int, str]:
    out = subprocess.run([sys.executable, "-c", _CHILD, str(steps)], check=True, capture_output=True,
                         text=True).stdout.split()
    return float(out[0]), float(out[1]), float(out[2]), int(out[3]), out[4]


def main() -> None:
    base, _, _, _, _ = _run(10)
    peak, raw, seconds, n, status = _run(STEPS)
    print(f"simulate, {n} RK4 steps ({status}, {seconds:.1f} s): peak RSS {peak:.0f} MB | "
          f"10 steps {base:.0f} MB | samples {raw:.0f} MB")
    print(f"  run adds {peak - base:.0f} MB = {(peak - base) / raw:.2f}x its samples; "
          f"bound {BOUND_MB:.0f} MB: {'met' if peak < BOUND_MB else 'MISSED'}")


if __name__ == "__main__":
    main()

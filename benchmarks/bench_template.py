"""Template closed forms at scale: 10^6 design points of halting time and angle (the motor template report
eqs. (12)-(15), (27)-(31)), vectorised vs plain Python loops over the same closed forms.

Peers measured in the same run: (a) a loop calling :func:`reorient.analysis.template.halting`
point by point (same code, numpy scalars), (b) a loop over the formulas written with
``math`` (the fastest pure-Python form). Loops run on a subset and are scaled per point.
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks._timing import median_time
from reorient.analysis.template import halting

N_POINTS = 1_000_000
N_LOOP = 20_000
N_LIBRARY_LOOP = 1_000


def scalar_halting(I: float, P: float, w_m: float, ts: float, xi: float, beta: float
                   ) -> tuple[float, float]:
    """Peer (b): the closed forms of ``halting`` with ``math`` on one point."""
    g = (4.0 * P * xi / I) ** (1.0 / 3.0)
    w = xi * w_m / g
    t = g * ts
    w2 = w * w
    tl = (1.0 - beta) / beta * w2
    if t <= tl:
        return 2.0 * t / g, beta * t * t / w
    E = math.exp(-(t - tl) / w2)
    return ((t + w2 * (1.0 / beta - E)) / g,
            w * t + (beta - 1.0) * w2 * w * E - 0.5 * beta * w2 * w * (1.0 - E * E))


def main() -> None:
    rng = np.random.default_rng(0)
    I = rng.uniform(0.5, 3.0, N_POINTS)
    P = rng.uniform(20.0, 500.0, N_POINTS)
    w_m = rng.uniform(10.0, 100.0, N_POINTS)
    ts = rng.uniform(0.0, 0.3, N_POINTS)
    xi = rng.uniform(0.05, 0.5, N_POINTS)
    cols = [a[:N_LOOP].tolist() for a in (I, P, w_m, ts, xi)]  # Python floats: fastest loop
    for beta in (1.0, 0.5):
        vec = median_time(lambda b=beta: halting(I, P, w_m, ts, xi, b), repeats=5)
        loop = median_time(lambda b=beta: [scalar_halting(*p, b) for p in zip(*cols, strict=True)],
                           repeats=3) / N_LOOP
        lib = median_time(lambda b=beta: [halting(I[i], P[i], w_m[i], ts[i], xi[i], b)
                                          for i in range(N_LIBRARY_LOOP)],
                          repeats=3) / N_LIBRARY_LOOP
        t_h, th_h = halting(I[:N_LOOP], P[:N_LOOP], w_m[:N_LOOP], ts[:N_LOOP], xi[:N_LOOP], beta)
        ref = np.array([scalar_halting(*p, beta) for p in zip(*cols, strict=True)])
        err = max(np.max(np.abs(t_h / ref[:, 0] - 1)),
                  np.max(np.abs(th_h - ref[:, 1]) / np.abs(ref[:, 1]).max()))
        rate = N_POINTS / vec
        print(f"beta = {beta}: vectorised halting(time, angle) on {N_POINTS:.0e} points "
              f"{vec * 1e3:.1f} ms = {rate:.3g} points/s | math loop {1 / loop:.3g} points/s "
              f"| library scalar loop {1 / lib:.3g} points/s")
        print(f"  ratios: vectorised / math loop = {loop * rate:.0f}x, "
              f"vectorised / library loop = {lib * rate:.0f}x; max rel. difference {err:.1e}")


if __name__ == "__main__":
    main()

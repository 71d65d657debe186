"""Sweep throughput: points/s against the number of points, Dask 2 workers vs 1, falls/s.

The sweep points run the ``demo`` scenario (the planar tail paper quadruped's tail stroke, 0.2 s
at dt = 0.5 ms, one ``simulate`` per point); the falls are scenario ``fall`` of the hybrid
robot, configuration ``hybrid`` (plant + QP + servo), at Monte-Carlo releases
(:func:`reorient.sweep.montecarlo.fall_releases`), compiled (the default engine) against the
Python engine (``reorient.simulate`` with Pinocchio's ABA) measured in the same run. Executor
rates exclude the start of the pool / cluster, which is printed apart.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from reorient.scenarios import scenario
from reorient.sweep import SweepSpec, evaluate_chunk, run_sweep
from reorient.sweep.executors import executor
from reorient.sweep.montecarlo import fall_releases


def _demo(n: int, chunk: int = 4) -> SweepSpec:
    return SweepSpec.from_mapping({"scenario": "demo", "method": "sobol", "n": n, "seed": 0,
                                   "chunk": chunk, "fixed": {"settle": 0.0},
                                   "parameters": {"duration": {"low": 0.15, "high": 0.25}}})


def _mapped_rate(spec: SweepSpec, name: str, workers: int) -> tuple[float, float]:
    """(points/s of the chunks mapped on the executor, its start-up seconds)."""
    payload, tasks = spec.to_dict(), [(spec.to_dict(), k) for k in range(spec.n_chunks())]
    t0 = time.perf_counter()
    with executor(name, workers) as mapper:
        started = time.perf_counter() - t0
        # warm every worker (imports, compiled-kernel caches): one task each, at once
        list(mapper(evaluate_chunk, [(payload, 0)] * workers))
        t1 = time.perf_counter()
        n = sum(len(rows) for _, rows in mapper(evaluate_chunk, tasks))
        return n / (time.perf_counter() - t1), started


def main() -> None:
    load = os.getloadavg()
    print(f"machine load (1, 5, 15 min) before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        run_sweep(_demo(2), Path(tmp) / "warm", figure=False)  # imports and caches, not timed
        rates = []
        for n in (8, 16, 32):
            r = run_sweep(_demo(n), Path(tmp) / f"d{n}", figure=False)
            rates.append(r.points_per_second)
            print(f"demo sweep, in-process, {n:>3} points: {r.seconds:.2f} s, "
                  f"{r.points_per_second:.1f} points/s")
        print(f"  linear in points: rate at 32 / rate at 8 = {rates[-1] / rates[0]:.2f} (1 = linear)")
    spec = _demo(32, chunk=2)
    one, s1 = _mapped_rate(spec, "dask", 1)
    two, s2 = _mapped_rate(spec, "dask", 2)
    proc, s3 = _mapped_rate(spec, "processes", 2)
    print(f"Dask LocalCluster: 1 worker {one:.1f} points/s (start {s1:.1f} s), 2 workers "
          f"{two:.1f} points/s (start {s2:.1f} s): 2 vs 1 = {two / one:.2f}x (target >= 1.6x); "
          f"processes, 2 workers {proc:.1f} points/s (start {s3:.1f} s)")
    fall = scenario("fall")
    loops = {}
    for engine, n_loop in (("python", 4), ("compiled", 40)):
        opts = fall.options(configurations=("hybrid",), engine=engine)
        fall.run(opts)
        t0 = time.perf_counter()
        for _ in range(n_loop):
            fall.run(opts)
        loops[engine] = n_loop / (time.perf_counter() - t0)
    mc = fall_releases(256, seed=0, chunk=16)
    inproc, _ = _mapped_rate(mc, "inprocess", 1)
    dask1, _ = _mapped_rate(mc, "dask", 1)
    dask2, _ = _mapped_rate(mc, "dask", 2)
    proc2, _ = _mapped_rate(mc, "processes", 2)
    print(f"falls/s: loop of falling, Python engine {loops['python']:.1f}, compiled "
          f"{loops['compiled']:.1f} ({loops['compiled'] / loops['python']:.0f}x); Monte-Carlo "
          f"sweep (256 releases, chunks of 16) in-process {inproc:.1f}, Dask 1 worker {dask1:.1f}, "
          f"Dask 2 workers {dask2:.1f} ({dask2 / dask1:.2f}x), processes 2 workers {proc2:.1f} "
          f"(target >= 100 falls/s on 2 cores)")
    load = os.getloadavg()
    print(f"machine load after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()

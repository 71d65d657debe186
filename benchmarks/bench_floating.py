"""The compiled floating-base dynamics (``reorient.models.floating_kernel``) vs the Pinocchio plant.

Robots: the hybrid tail + four-wheel robot (5 driven joints, 6 bodies) and Solo12 with its 12
leg joints driven (13 bodies). Ours: ``state_derivative`` in a compiled loop (what a compiled
fall pays per RK4 stage) and called from Python (one dispatch per call). Peer, in the same run:
``FloatingBaseDynamics.forward_dynamics`` (Pinocchio ABA, base velocity from the centroidal
map), from Python. Medians over blocks of calls at random states and torques.

Run: ``.venv/bin/python -m benchmarks floating``.
"""

from __future__ import annotations

import statistics
import sys
import time
from importlib.metadata import distribution
from pathlib import Path

import numba
import numpy as np
import pinocchio as pin

from reorient.models.floating_kernel import plant_arrays, state_derivative, workspace
from reorient.models.hybrid import HybridParams
from reorient.models.multibody import FloatingBaseDynamics
from reorient.models.tree_kernel import TreeArrays
from reorient.robot import builders

CALLS = 20_000
PEER_CALLS = 2_000
BLOCK = 100
SOLO12 = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/solo_description/robots/solo12.urdf")))


@numba.njit(cache=False)
def _loop(tree: TreeArrays, xs: np.ndarray, taus: np.ndarray, work: np.ndarray, out: np.ndarray) -> float:
    """``state_derivative`` at each row of ``xs``, ``taus`` (a compiled caller)."""
    acc = 0.0
    for k in range(xs.shape[0]):
        state_derivative(tree, xs[k], taus[k], work, out)
        acc += out[-1]
    return acc


def _per_call(run, xs: np.ndarray, taus: np.ndarray) -> float:
    """Median seconds per call over blocks of ``BLOCK`` calls of ``run(xs_block, taus_block)``."""
    samples = []
    for start in range(0, len(xs), BLOCK):
        t0 = time.perf_counter()
        run(xs[start:start + BLOCK], taus[start:start + BLOCK])
        samples.append((time.perf_counter() - t0) / len(xs[start:start + BLOCK]))
    return statistics.median(samples)


def main() -> None:
    solo = FloatingBaseDynamics(pin.buildModelFromUrdf(str(SOLO12), pin.JointModelFreeFlyer()))
    cases = [("hybrid (5 joints)", builders.hybrid(HybridParams.default()).plant()),
             ("solo12 (12 joints)", solo)]
    rng = np.random.default_rng(0)
    print(f"{'robot':20s} {'kernel, numba loop':>19s} {'kernel, Python':>15s} "
          f"{'Pinocchio plant':>16s} {'ratio':>7s}")
    for name, plant in cases:
        tree = plant_arrays(plant)
        n = len(plant.joint_names)
        xs = np.hstack([rng.normal(size=(CALLS, 4)), rng.uniform(-np.pi, np.pi, (CALLS, n)),
                        rng.normal(size=(CALLS, 3 + n))])
        taus = rng.normal(size=(CALLS, n))
        work, out = workspace(tree), np.empty(7 + 2 * n)
        _loop(tree, xs[:2], taus[:2], work, out)  # compile

        def compiled(x, u, tree=tree, work=work, out=out):
            _loop(tree, x, u, work, out)

        def python(x, u, tree=tree, work=work, out=out):
            for xk, uk in zip(x, u, strict=True):
                state_derivative(tree, xk, uk, work, out)

        def peer(x, u, plant=plant):
            for xk, uk in zip(x, u, strict=True):
                plant.forward_dynamics(xk, uk)

        inside = _per_call(compiled, xs, taus)
        outside = _per_call(python, xs, taus)
        pinocchio = _per_call(peer, xs[:PEER_CALLS], taus[:PEER_CALLS])
        print(f"{name:20s} {inside * 1e6:16.2f} us {outside * 1e6:12.2f} us {pinocchio * 1e6:13.2f} us "
              f"{pinocchio / inside:6.0f}x")
    sys.stdout.flush()


if __name__ == "__main__":
    main()

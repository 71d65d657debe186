"""The compiled locked inertia (``reorient.models.tree_kernel``) vs Pinocchio's route.

Robots: Solo12 with twelve single-joint groups and with four legs of three joints, and the
hybrid tail + wheel robot (wheels coupled). Ours: ``locked_inertia`` called from Python (one
dispatch per call), ``locked_inertia_into`` in a compiled loop (what a compiled QP step pays),
and ``ReducedMultibody.mass_matrix`` (validation + kernel). Peer, in the same run: Pinocchio's
CRBA restricted by the centroidal map to zero linear momentum (the route ``mass_matrix`` took
before the kernel; ``tests/test_tree_kernel.py::pinocchio_locked_inertia``). Medians over
``CALLS`` calls at random ``phi``.

Run: ``.venv/bin/python -m benchmarks tree_kernel``.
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

from reorient.models.hybrid import HybridParams
from reorient.models.multibody import ReducedMultibody
from reorient.models.tree_kernel import TreeArrays, locked_inertia, locked_inertia_into
from reorient.robot import builders

CALLS = 10_000
PEER_CALLS = 2_000
SOLO12 = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/solo_description/robots/solo12.urdf")))
LEGS = [tuple(f"{leg}_{j}" for j in ("HAA", "HFE", "KFE")) for leg in ("FL", "FR", "HL", "HR")]


@numba.njit(cache=False)
def _loop(tree: TreeArrays, phis: np.ndarray, out: np.ndarray) -> float:
    """``locked_inertia_into`` at each row of ``phis`` (a compiled caller)."""
    acc = 0.0
    for k in range(phis.shape[0]):
        locked_inertia_into(tree, phis[k], out)
        acc += out[0, 0]
    return acc


def _median_per_call(fn, phis: np.ndarray, block: int = 100) -> float:
    """Median over blocks of ``block`` calls (one call alone is too short for the clock)."""
    samples = []
    for start in range(0, len(phis), block):
        chunk = phis[start:start + block]
        t0 = time.perf_counter()
        for phi in chunk:
            fn(phi)
        samples.append((time.perf_counter() - t0) / len(chunk))
    return statistics.median(samples)


def _compiled_per_call(tree: TreeArrays, phis: np.ndarray, block: int = 100) -> float:
    out = np.empty((3 + phis.shape[1],) * 2)
    _loop(tree, phis[:2], out)  # compile
    samples = []
    for start in range(0, len(phis), block):
        chunk = phis[start:start + block]
        t0 = time.perf_counter()
        _loop(tree, chunk, out)
        samples.append((time.perf_counter() - t0) / len(chunk))
    return statistics.median(samples)


def _pinocchio_route(red: ReducedMultibody, S: np.ndarray):
    data = red.model.createData()
    n = S.shape[1]

    def run(phi: np.ndarray) -> np.ndarray:
        q = red.configuration(phi)
        M = pin.crba(red.model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        Ag = pin.computeCentroidalMap(red.model, data, q)
        rest = np.zeros((red.model.nv - 3, 3 + n))
        rest[:3, :3] = np.eye(3)
        rest[3:, 3:] = S[6:]
        T = np.vstack([-np.linalg.solve(Ag[:3, :3], Ag[:3, 3:] @ rest), rest])
        return T.T @ M @ T
    return run


def _selection(model: pin.Model, groups, ratios) -> np.ndarray:
    S = np.zeros((model.nv, len(groups)))
    for g, (names, rs) in enumerate(zip(groups, ratios, strict=True)):
        for name, r in zip(names, rs, strict=True):
            S[model.joints[model.getJointId(name)].idx_v, g] = r
    return S


def main() -> None:
    solo = pin.buildModelFromUrdf(str(SOLO12), pin.JointModelFreeFlyer())
    hybrid = builders.hybrid(HybridParams.default())
    cases = [("solo12, 12 groups of 1", ReducedMultibody(solo, [n for leg in LEGS for n in leg]),
              [(n,) for leg in LEGS for n in leg], [(1.0,)] * 12),
             ("solo12, 4 groups of 3", ReducedMultibody(solo, LEGS), LEGS, [(1.0,) * 3] * 4)]
    red_h = hybrid.reduced()
    cases.append(("hybrid (wheels coupled)", red_h, [g.joints for g in hybrid.appendages],
                  [g.ratios for g in hybrid.appendages]))
    rng = np.random.default_rng(0)
    print(f"{'robot':26s} {'kernel, numba loop':>19s} {'kernel, Python':>15s} "
          f"{'mass_matrix':>12s} {'Pinocchio route':>16s} {'ratio':>7s}")
    for name, red, groups, ratios in cases:
        phis = rng.uniform(-1.0, 1.0, (CALLS, red.n_appendages))
        locked_inertia(red.tree, phis[0])  # compile / load the cache
        inside = _compiled_per_call(red.tree, phis)
        python = _median_per_call(lambda p, t=red.tree: locked_inertia(t, p), phis)
        method = _median_per_call(red.mass_matrix, phis)
        peer = _median_per_call(_pinocchio_route(red, _selection(red.model, groups, ratios)),
                                phis[:PEER_CALLS])
        print(f"{name:26s} {inside * 1e6:16.2f} us {python * 1e6:12.2f} us {method * 1e6:9.2f} us "
              f"{peer * 1e6:13.2f} us {peer / inside:6.0f}x")
    sys.stdout.flush()


if __name__ == "__main__":
    main()

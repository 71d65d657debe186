"""One control step of the QP reorientation controller vs the same QP through qpsolvers.

Instances: every control step of the default hybrid fall (the realistic mix), and random
states with large demands (all with active limits).
Ours: ``ReorientationQP.solve`` = fast J / drift / joint inertia from the fitted table +
assembly + exact 2-variable active-set enumeration, one compiled (numba) call; "QP only" is
``solve_qp2`` on the assembled ``(H, f, rows)``.
Peers, in the same run: the same step with the QP handed to qpsolvers (DAQP, ProxQP, OSQP),
i.e. ``ReorientationQP.matrices`` (same J and assembly, as arrays) + ``qpsolvers.solve_qp``;
and the QP alone (prebuilt matrices) for each. Also the numpy route to J
(``HybridTailWheel.jacobian``: 3x3 solve) for scale.

Run: ``.venv/bin/python -m benchmarks qp``.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable

import numpy as np
import qpsolvers

from reorient.control import qp as qp_module
from reorient.control.qp import ReorientationQP, solve_qp2
from reorient.errors import InfeasibleError
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.scenarios import falling

N_INSTANCES = 60
REPEATS = 7
SOLVERS = ("daqp", "proxqp", "osqp")
SOLVER_OPTIONS: dict[str, dict[str, float]] = {
    "daqp": {}, "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0},
    "osqp": {"eps_abs": 1e-9, "eps_rel": 1e-9, "verbose": False},
}


def _fall_instances() -> list[tuple]:
    """Every QP step of the default hybrid fall (``reorient.scenarios.falling``), as the
    arguments of :meth:`ReorientationQP.solve` (the fall's Euler-mode ticks, torque rows on)."""
    log: list[tuple] = []
    tick = ReorientationQP.tick

    def logged(self: ReorientationQP, *args: object, **kw: object) -> object:
        if not kw.get("relax_torque") and kw.get("mode", qp_module.EULER) == qp_module.EULER:
            log.append(tuple(np.zeros(self.n).tolist() if a is None else
                             np.asarray(a, dtype=float).tolist() for a in args[:6]))
        return tick(self, *args, **kw)

    ReorientationQP.tick = logged  # type: ignore[method-assign]
    try:
        falling(configurations=("hybrid",))
    finally:
        ReorientationQP.tick = tick  # type: ignore[method-assign]
    return log


def _qp_data(qp: ReorientationQP, args: tuple) -> tuple:
    """``(h11, h12, h22, f1, f2, rows)`` of :func:`solve_qp2` for one step (the assembly
    kernel on the step's mass matrix)."""
    theta, phi, phi_dot, ref, h, prev = (np.asarray(a, dtype=float) for a in args)
    _status, H, f, lb, ub, G, glo, ghi, _ = qp_module._assemble(
        qp.mass_matrix(phi), qp._consts, qp._groups, qp_module.EULER, theta[1], theta[2], ref, h,
        phi, phi_dot, prev, False, np.empty(qp_module.work_size(2)[0]))
    return H[0, 0], H[0, 1], H[1, 1], f[0], f[1], qp_module._rows2(lb, ub, G, glo, ghi)


def _random_instances(qp: ReorientationQP, model: HybridTailWheel, rng: np.random.Generator
                      ) -> list[tuple]:
    """Random states with large demands: every instance has active limits (stress case)."""
    lo, hi = model.params.tail_limits
    out: list[tuple] = []
    while len(out) < N_INSTANCES:
        args = (rng.uniform([-1, -1.2, -1.5], [1, 1.2, 1.5]).tolist(),
                [float(rng.uniform(-50, 50)), float(rng.uniform(0.9 * lo, 0.9 * hi))],
                [float(rng.uniform(-300, 300)), float(rng.uniform(-8, 8))],
                (rng.normal(size=3) * rng.choice([0.2, 5.0])).tolist(),
                (rng.normal(size=3) * 0.02).tolist(), [0.0, 0.0])
        try:
            qp.solve(*args)
        except InfeasibleError:
            continue
        out.append(args)
    return out


def _round_us(fn: Callable[[tuple], object], items: list, inner: int) -> float:
    """Median over instances of the per-call time (us) in one round."""
    samples = []
    for it in items:
        t0 = time.perf_counter_ns()
        for _ in range(inner):
            fn(it)
        samples.append((time.perf_counter_ns() - t0) / inner / 1e3)
    return float(np.median(samples))


def _interleaved(cases: dict[str, tuple[Callable, list, int]]) -> dict[str, list[float]]:
    """Per-round medians of every case, rounds interleaved so all see the same machine load."""
    out: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(REPEATS):
        for name, (fn, items, inner) in cases.items():
            out[name].append(_round_us(fn, items, inner))
    return out


def _compare(title: str, qp: ReorientationQP, model: HybridTailWheel, items: list) -> None:
    mats = [qp.matrices(*a) for a in items]
    assembled = [_qp_data(qp, a) for a in items]
    diffs, active = [], 0
    for a, M in zip(items, mats, strict=True):
        u = np.array(qp.solve(*a))
        ref = qpsolvers.solve_qp(M.H, M.f, M.G, M.g, solver="daqp")
        diffs.append(np.abs(u - ref).max() / (1 + np.abs(ref).max()))
        active += bool(np.any(np.abs(M.G @ u - M.g) < 1e-9 * (1 + np.abs(M.g))))
    print(f"-- {title}: {len(items)} steps, {active} with an active limit; "
          f"max relative difference to DAQP {max(diffs):.1e}")
    cases: dict[str, tuple[Callable, list, int]] = {
        "ours step": (lambda a: qp.solve(*a), items, 50),
        "ours QP": (lambda t: solve_qp2(*t), assembled, 50),
        "numpy J": (lambda a: model.jacobian(np.array(a[0]), np.array(a[1])), items[:20], 5),
    }
    for s in SOLVERS:
        opts, inner = SOLVER_OPTIONS[s], (1 if s == "osqp" else 10)
        sub = items if s != "osqp" else items[:20]
        cases[f"{s} step"] = (lambda a, s=s, o=opts: (lambda M: qpsolvers.solve_qp(
            M.H, M.f, M.G, M.g, solver=s, **o))(qp.matrices(*a)), sub, inner)
        cases[f"{s} QP"] = (lambda M, s=s, o=opts: qpsolvers.solve_qp(
            M.H, M.f, M.G, M.g, solver=s, **o), mats if s != "osqp" else mats[:20], inner)
    t = _interleaved(cases)
    med = {k: float(np.median(v)) for k, v in t.items()}

    def ratio(a: str, b: str) -> float:
        return float(np.median(np.array(t[a]) / np.array(t[b])))

    print(f"numpy J = -(A Q)^-1 B (model kernel): {med['numpy J']:8.2f} us")
    print(f"ours   step (J + QP): {med['ours step']:8.2f} us   QP only: {med['ours QP']:8.2f} us")
    for s in SOLVERS:
        print(f"{s:6s} step (J + QP): {med[s + ' step']:8.2f} us   QP only: "
              f"{med[s + ' QP']:8.2f} us   ratio step {ratio(s + ' step', 'ours step'):6.1f}x"
              f"   ratio QP {ratio(s + ' QP', 'ours QP'):6.1f}x")


def main() -> None:
    warnings.filterwarnings("ignore")  # qpsolvers' sparse-conversion notices for OSQP
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model)
    _compare("default hybrid fall (every control step)", qp, model, _fall_instances())
    _compare("stress: random states, large demands", qp, model,
             _random_instances(qp, model, np.random.default_rng(7)))


if __name__ == "__main__":
    main()

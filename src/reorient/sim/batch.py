"""Batch rollouts: many initial states (or parameter draws) stepped together.

The model kernels broadcast over leading axes, so one RK4 step advances ``N`` systems at
the cost of a few numpy calls; this is the engine behind sweeps. It is the drive loop of
:func:`reorient.simulate` (:func:`reorient.sim.loop.run`) on a batch of states: the same
schedule (a run ends at ``t_final``), the same :class:`~reorient.sim.integrators.RK4` step
and the same input rule.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from reorient._validate import positive, real_array
from reorient.errors import InvalidParameterError
from reorient.models.contracts import Plant
from reorient.sim.hold import AppliedInput
from reorient.sim.loop import PlantEngine, run
from reorient.sim.schedule import DEFAULT_DT, Schedule, hold_period
from reorient.sim.trajectory import relative_drift

BatchController = Callable[[float, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BatchRollout:
    """``t`` (n_steps + 1,), ``x`` (n_steps + 1, N, nx), ``u`` (n_steps + 1, N, nu),
    ``momentum`` (n_steps + 1, N) or (n_steps + 1, N, 3)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    momentum: np.ndarray

    @property
    def final_states(self) -> np.ndarray:
        return self.x[-1]

    def relative_drift(self) -> np.ndarray:
        """Each row's :func:`~reorient.sim.trajectory.relative_drift` (N,): NaN for a row
        that diverged. Compare with :data:`~reorient.sim.trajectory.DRIFT_TOL`."""
        return np.array([relative_drift(self.momentum[:, i]) for i in range(self.x.shape[1])])


def rollout_batch(model: Plant, controller: BatchController, x0: np.ndarray, t_final: float,
                  dt: float = DEFAULT_DT, control_period: float | None = None) -> BatchRollout:
    """Fixed-step RK4 of ``N`` copies of ``model`` from the rows of ``x0`` (shape ``(N, nx)``).

    ``controller(t, X)`` receives the ``(N, nx)`` states and returns ``(N,)`` or ``(N, nu)``
    inputs (a scalar is broadcast); it is evaluated in every stage (a continuous control law),
    or sampled every ``control_period`` and held. The model's ``forward_dynamics`` and
    ``momentum`` must broadcast over the leading axis (the planar model's do); a
    ``normalize_state`` is applied to every row after every step, as in ``simulate``. A row
    that diverges turns non-finite and the others go on.
    """
    t_final = positive("t_final", t_final)
    dt = positive("dt", dt)
    X = real_array("x0", x0)
    nx, nu = len(model.state_names), len(model.input_names)
    if X.ndim != 2 or X.shape[1] != nx or not np.all(np.isfinite(X)):
        raise InvalidParameterError("x0", X.shape, f"a finite (N, {nx}) array")
    inputs = AppliedInput(controller, (len(X), nu), hold_period(control_period, dt))
    r = run(PlantEngine(model, finite_inputs=False), inputs, X, Schedule.uniform(t_final, dt),
            stop_on_nonfinite=False)
    return BatchRollout(r.t, r.x, r.u, r.momentum)

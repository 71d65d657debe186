"""Batch rollouts: many initial states (or parameter draws) stepped together.

The model kernels broadcast over leading axes, so one RK4 step advances ``N`` systems at
the cost of a few numpy calls; this is the engine behind sweeps. The step is the same
:func:`reorient.sim.core.rk4_step` that :func:`reorient.simulate` uses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from reorient._validate import positive
from reorient.errors import InvalidParameterError
from reorient.sim.core import DEFAULT_DT, Model, rk4_step

BatchController = Callable[[float, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BatchRollout:
    """``t`` (n_steps + 1,), ``x`` (n_steps + 1, N, nx), ``u`` (n_steps + 1, N, nu)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray

    @property
    def final_states(self) -> np.ndarray:
        return self.x[-1]


def rollout_batch(model: Model, controller: BatchController, x0: np.ndarray, t_final: float,
                  dt: float = DEFAULT_DT) -> BatchRollout:
    """Fixed-step RK4 of ``N`` copies of ``model`` from the rows of ``x0`` (shape ``(N, nx)``).

    ``controller(t, X)`` receives the ``(N, nx)`` states and returns ``(N,)`` or ``(N, nu)``
    inputs (a scalar is broadcast); it is evaluated in every stage (a continuous control law).
    The model's ``forward_dynamics`` must broadcast over the leading axis (the planar model
    does); a ``normalize_state`` is applied to every row after every step, as in ``simulate``.
    """
    t_final = positive("t_final", t_final)
    dt = positive("dt", dt)
    X = np.array(x0, dtype=float)
    nx, nu = len(model.state_names), len(model.input_names)
    if X.ndim != 2 or X.shape[1] != nx or not np.all(np.isfinite(X)):
        raise InvalidParameterError("x0", X.shape, f"a finite (N, {nx}) array")
    n_steps = int(np.ceil(t_final / dt - 1e-9))

    def inputs(t: float, Xk: np.ndarray) -> np.ndarray:
        u = np.asarray(controller(t, Xk), dtype=float)
        if u.size == 1 or u.shape in ((len(Xk),), (len(Xk), nu)):
            return np.broadcast_to(u.reshape(-1, nu) if u.size > 1 else u, (len(Xk), nu))
        raise InvalidParameterError("controller output", u.shape,
                                    f"shape ({len(Xk)},) or ({len(Xk)}, {nu}) or a scalar")

    def rhs(t: float, Xk: np.ndarray) -> np.ndarray:
        return model.forward_dynamics(Xk, inputs(t, Xk))

    normalize = getattr(model, "normalize_state", None)

    ts = np.minimum(np.arange(n_steps + 1) * dt, t_final)
    xs = np.empty((n_steps + 1, *X.shape))
    xs[0] = X
    for k in range(n_steps):
        xs[k + 1] = rk4_step(rhs, ts[k], xs[k], ts[k + 1] - ts[k])
        if normalize is not None:  # e.g. a quaternion back on the unit sphere, row by row
            xs[k + 1] = np.array([normalize(row) for row in xs[k + 1]])
    us = np.stack([inputs(tk, xk) for tk, xk in zip(ts, xs, strict=True)])
    return BatchRollout(ts, xs, us)

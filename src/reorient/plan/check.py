"""A plan checked off its collocation points: its own interpolants against the limits on a fine
grid, and its torque re-simulated through the motor by :func:`reorient.simulate`.

Collocation enforces the limits at the ``2N + 1`` points only; between them the Hermite-Simpson
interpolants (cubic state, quadratic torque) may leave the torque-speed band or pass a stop,
and the interpolated state is not exactly the solution of the dynamics. :func:`resimulate`
measures both: the band and stop excess on the interpolants every ``h / steps``, and the
open-loop run of the planned Hermite-Simpson torque (clipped by :meth:`Motor.saturate`, as the real
motor would, which removes its overshoot at a switch) with RK4 at ``h / steps``: where that run
ends against the target.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from reorient._validate import finite, finite_array, instance, nonnegative
from reorient.control._planar import Q_DOT, THETA, Q
from reorient.errors import InvalidParameterError
from reorient.motor import Motor
from reorient.plan.result import Plan
from reorient.results import Result
from reorient.sim.core import Trajectory, simulate

if TYPE_CHECKING:
    import pandas as pd

    from reorient.models.planar import PlanarTwoBody

#: re-simulation steps per collocation interval
STEPS = 16


def band_excess(motor: Motor, tau: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """How far ``tau`` lies outside :meth:`Motor.torque_bounds` at ``speed``, over the output
    stall torque (0 inside the band)."""
    instance("motor", motor, Motor)
    tau, speed = finite_array("tau", tau), finite_array("speed", speed)
    if tau.shape != speed.shape:
        raise InvalidParameterError("speed", speed.shape, f"the shape of tau {tau.shape}")
    lo, hi = motor.torque_bounds(speed)
    return np.maximum(np.maximum(tau - hi, lo - tau), 0.0) / motor.output_stall_torque


@dataclass(frozen=True)
class PlanCheck(Result):
    """What :func:`resimulate` measured.

    Attributes
    ----------
    band_excess
        Largest excess of the executed (piecewise-linear) torque over the band at the
        interpolated joint speed, over stall torque (-).
    quadratic_band_excess
        The same for the Hermite-Simpson quadratic torque (it overshoots next to a switch).
    stop_excess
        Largest excursion (rad) of the interpolated joint angle past ``q_limits`` (0 if none).
    simulated_band_excess
        The band excess of the executed torque against the re-simulated joint speed (-).
    final_error
        Re-simulated ``theta(T) - target`` (rad).
    final_joint_rate
        Re-simulated ``q_dot(T)`` (rad/s).
    trajectory
        The re-simulation.
    """

    band_excess: float
    quadratic_band_excess: float
    stop_excess: float
    simulated_band_excess: float
    final_error: float
    final_joint_rate: float
    trajectory: Trajectory = field(repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("band_excess", "quadratic_band_excess", "stop_excess", "simulated_band_excess"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name)))
        for name in ("final_error", "final_joint_rate"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))

    def to_pandas(self) -> pd.DataFrame:
        return self.trajectory.to_pandas()

    def summary(self) -> str:
        return (f"between the points: band excess {self.band_excess:.2e} of stall torque "
                f"({self.quadratic_band_excess:.2e} with the quadratic torque), stop "
                f"excess {self.stop_excess:.2e} rad; re-simulated: final error "
                f"{self.final_error:.2e} rad, joint rate {self.final_joint_rate:.2e} rad/s, band "
                f"excess {self.simulated_band_excess:.2e}")


def resimulate(plan: Plan, model: PlanarTwoBody, motor: Motor,
               q_limits: tuple[float, float] | None = None, steps: int = STEPS) -> PlanCheck:
    """Check a planar ``plan`` of ``model`` with ``motor`` between its points (module docstring),
    ``steps`` (>= 1) sub-steps per collocation interval."""
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise InvalidParameterError("steps", steps, "an integer >= 1")
    dt = plan.duration / (plan.nodes * steps)
    s = np.linspace(0.0, plan.duration, plan.nodes * steps + 1)
    xs, us = plan.sample(s)
    quadratic = plan.sample(s, "quadratic")[1][:, 0]
    lo, hi = (-np.inf, np.inf) if q_limits is None else q_limits
    stop = float(np.max(np.maximum(np.maximum(xs[:, Q] - hi, lo - xs[:, Q]), 0.0)))

    def feedforward(t: float, x: np.ndarray) -> np.ndarray:
        return motor.saturate(plan.sample(t, "quadratic")[1][0], x[Q_DOT])

    traj = simulate(model, feedforward, plan.x[0], plan.duration, dt=dt)
    planned = plan.sample(traj.t)[1][:, 0]
    return PlanCheck(float(np.max(band_excess(motor, us[:, 0], xs[:, Q_DOT]))),
                     float(np.max(band_excess(motor, quadratic, xs[:, Q_DOT]))), stop,
                     float(np.max(band_excess(motor, planned, traj.x[:, Q_DOT]))),
                     float(traj.final_state[THETA] - plan.target),
                     float(traj.final_state[Q_DOT]), traj)

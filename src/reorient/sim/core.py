"""Simulation core: one front door, :func:`simulate`, over integrators found by name.

A *model* is any object with

* ``state_names`` / ``input_names`` (tuples of str) fixing ``len(x)`` and ``len(u)``,
* ``forward_dynamics(x, u) -> x_dot`` (a pure kernel),
* ``momentum(x)`` returning the conserved angular momentum (scalar in the plane,
  a 3-vector in space), recorded along the run so drift can be measured,
* optionally ``normalize_state(x) -> x`` applied after every step (e.g. to keep a
  quaternion on the unit sphere).

A *controller* is a callable ``u = controller(t, x)``. By default it is evaluated
inside every integrator stage (a continuous-time control law). With
``control_period`` set it is sampled at that period and held (zero-order hold),
which is what a digital controller with internal state (a QP warm start) needs.
Either way the recorded input is the one the integrator applied (:mod:`reorient.sim.hold`).

*Events* are :class:`Event` objects whose function ``g(t, x)`` is >= 0 in the
allowed region; a crossing is located to ~1e-12 of a step and recorded, and a
terminal event ends the run at the crossing, so a joint never passes through
its mechanical stop silently.

:func:`simulate` is :func:`reorient.sim.loop.drive` on a
:class:`~reorient.sim.loop.PlantEngine` (the model and an integrator of
:data:`~reorient.sim.integrators.INTEGRATORS`): the loop every engine, MuJoCo included, runs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from reorient.errors import InvalidParameterError
from reorient.models.contracts import Plant
from reorient.sim.events import EVENT_ITERATIONS, Event, joint_limit
from reorient.sim.hold import Controller, SampleHold
from reorient.sim.integrators import (
    ADAPTIVE_ATOL,
    ADAPTIVE_RTOL,
    INTEGRATORS,
    RK4,
    Adaptive,
    Integrator,
    rk4_step,
)
from reorient.sim.loop import PlantEngine, drive
from reorient.sim.schedule import DEFAULT_DT, sample_times, step_lengths
from reorient.sim.trajectory import EventRecord, Status, Trajectory

__all__ = ["ADAPTIVE_ATOL", "ADAPTIVE_RTOL", "DEFAULT_DT", "EVENT_ITERATIONS", "INTEGRATORS",
           "RK4", "Adaptive", "Controller", "Event", "EventRecord", "Integrator", "Plant",
           "SampleHold", "Status", "Trajectory", "joint_limit", "rk4_step", "sample_times",
           "simulate", "step_lengths"]


def _integrator(integrator: str | Integrator, rtol: float, atol: float) -> Integrator:
    """An :class:`Integrator` from a name of :data:`INTEGRATORS` (given ``rtol`` and ``atol``
    if its class has those fields) or an instance as it is."""
    if isinstance(integrator, Integrator):
        return integrator
    cls = INTEGRATORS.get(integrator) if isinstance(integrator, str) else None
    if cls is None:
        raise InvalidParameterError("integrator", integrator,
                                    f"one of {tuple(INTEGRATORS)} or an Integrator")
    tolerances = {"rtol": rtol, "atol": atol}
    names = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    return cls(**{k: v for k, v in tolerances.items() if k in names})


def simulate(model: Plant, controller: Controller, x0: Sequence[float] | np.ndarray,
             t_final: float, dt: float = DEFAULT_DT, integrator: str | Integrator = "rk4",
             events: Sequence[Event] = (), control_period: float | None = None,
             rtol: float = ADAPTIVE_RTOL, atol: float = ADAPTIVE_ATOL) -> Trajectory:
    """Integrate ``x_dot = model.forward_dynamics(x, controller(t, x))`` from ``x0``.

    Parameters
    ----------
    model, controller
        See the module docstring.
    x0
        Initial state, ordered as ``model.state_names``.
    t_final
        Duration (s), > 0; the last sample is at ``t_final`` exactly.
    dt
        RK4 step, and the output sample spacing of the adaptive integrator (s).
    integrator
        ``"rk4"`` (fixed step, default), ``"adaptive"`` (scipy DOP853, restarted at every
        sample), or an :class:`~reorient.sim.integrators.Integrator` instance.
    events
        :class:`Event` guards; a terminal one stops the run at its crossing.
    control_period
        If given, the controller is sampled at this period and held (s); a whole number of
        steps ``dt``.
    rtol, atol
        Tolerances of an integrator that has them (the adaptive one).
    """
    engine = PlantEngine(model, _integrator(integrator, rtol, atol))
    return drive(engine, controller, x0, t_final, dt, control_period, events)

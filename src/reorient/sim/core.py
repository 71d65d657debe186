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

**The drift guard.** Every run measures its own momentum drift
(:func:`~reorient.trajectory.relative_drift`: ``max |H_k - H_0|`` over
``max(|H_0|, 1 kg m^2/s)``) and is held to ``drift_tol`` (default 1e-9): a run over it ends
:attr:`Status.INACCURATE` with the drift and a step that would meet it, or raises
:class:`~reorient.errors.DriftError` with ``on_drift="raise"``.

**The default step.** With ``dt=None`` (the default) a fixed-step run starts at
:data:`DEFAULT_DT`; if its drift is over the tolerance it is run again from the start at the
step the guard estimates from the method's order (``dt / k``, an integer ``k``, so a
``control_period`` stays a whole number of steps), at most :data:`AUTO_RETRIES` times and
never beyond :data:`AUTO_WORK` times the steps of the first run; the last run is returned,
flagged if it still misses. A run that meets the tolerance at 1 ms costs nothing more than
its drift (one pass over the recorded momenta); one that misses costs the re-runs (at most
``1 + AUTO_RETRIES * AUTO_WORK`` times the first). The controller is called again from
``t = 0`` in a re-run: a controller that keeps internal state across calls (counters, warm
starts that change its output) should be given with an explicit ``dt``, which is never
re-run, only flagged.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from reorient._validate import positive
from reorient.errors import DriftError, InvalidParameterError, InvalidTypeError, ReorientError
from reorient.events import EVENT_ITERATIONS, Event, joint_limit
from reorient.models.contracts import Plant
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
from reorient.sim.loop import PlantEngine, drift_action, drift_tolerance, drive, initial_state
from reorient.sim.schedule import DEFAULT_DT, n_steps, sample_times, step_lengths
from reorient.trajectory import DRIFT_TOL, EventRecord, Status, Trajectory

#: re-runs of a default-step run that missed its drift tolerance
AUTO_RETRIES = 2
#: a re-run takes at most this many times the steps of the run at :data:`DEFAULT_DT`
AUTO_WORK = 32

__all__ = ["ADAPTIVE_ATOL", "ADAPTIVE_RTOL", "AUTO_RETRIES", "AUTO_WORK", "DEFAULT_DT", "DRIFT_TOL",
           "EVENT_ITERATIONS", "INTEGRATORS",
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
    for k, v in tolerances.items():  # checked even where the method does not use them
        positive(k, v)
    return cls(**{k: v for k, v in tolerances.items() if k in names})


def _integrable(model: Plant, given: object, x0: np.ndarray) -> None:
    """Refuse an ``x0`` at which the model's own dynamics (at zero input) are not finite: a
    state so large it overflows the model would only give a run FAILED at t = 0."""
    try:
        with np.errstate(all="ignore"):
            x_dot = np.asarray(model.forward_dynamics(x0, np.zeros(len(model.input_names))),
                               dtype=float)
    except ReorientError:
        return  # the run reports it (a singular configuration, a stop, ...)
    except (ArithmeticError, ValueError):
        x_dot = np.array([np.nan])
    if not np.all(np.isfinite(x_dot)):
        raise InvalidParameterError("x0", given, "a state whose dynamics are finite (x_dot at "
                                    "x0 overflows: the state is too large for the model)")


def simulate(model: Plant, controller: Controller, x0: Sequence[float] | np.ndarray,
             t_final: float, dt: float | None = None, integrator: str | Integrator = "rk4",
             events: Sequence[Event] = (), control_period: float | None = None,
             rtol: float = ADAPTIVE_RTOL, atol: float = ADAPTIVE_ATOL,
             drift_tol: float = DRIFT_TOL, on_drift: str = "flag") -> Trajectory:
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
        RK4 step, and the output sample spacing of the adaptive integrator (s). None (the
        default): :data:`DEFAULT_DT`, refined until the drift meets ``drift_tol`` where the
        method has an order (module docstring: the default step, and its cost).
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
    drift_tol
        Tolerance of the relative momentum drift (> 0; ``math.inf`` switches the guard off).
    on_drift
        ``"flag"`` (default): a run over ``drift_tol`` ends :attr:`Status.INACCURATE`;
        ``"raise"``: :class:`~reorient.errors.DriftError` (after the default step's re-runs).
    """
    if not (isinstance(model, Plant) or callable(getattr(model, "forward_dynamics", None))):
        raise InvalidTypeError("model", model, "a plant with state_names, input_names, "
                               "forward_dynamics(x, u) and momentum(x)")
    if not callable(controller):
        raise InvalidTypeError("controller", controller, "a callable controller(t, x) -> u")
    engine = PlantEngine(model, _integrator(integrator, rtol, atol))
    _integrable(model, x0, initial_state(x0, engine.state_names))
    if dt is not None:
        return drive(engine, controller, x0, t_final, dt, control_period, events, drift_tol,
                     on_drift)
    on_drift = drift_action(on_drift)
    traj = drive(engine, controller, x0, t_final, DEFAULT_DT, control_period, events,
                 drift_tolerance(drift_tol), "flag")
    t_final = positive("t_final", t_final)
    budget = AUTO_WORK * n_steps(t_final, DEFAULT_DT)
    for _ in range(AUTO_RETRIES):
        finer = traj.suggested_dt
        if traj.status is not Status.INACCURATE or finer is None or t_final / finer > budget:
            break
        traj = drive(engine, controller, x0, t_final, finer, control_period, events, drift_tol,
                     "flag")
    if on_drift == "raise" and traj.status is Status.INACCURATE:
        raise DriftError(traj.message, traj)
    return traj

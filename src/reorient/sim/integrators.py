"""Integrators of a native plant, one step of the schedule at a time, found by name.

Contract (what a new method implements, as scipy's ``OdeSolver`` asks ``_step_impl``):
subclass :class:`Integrator`, implement :meth:`Integrator.step`, and register the class in
:data:`INTEGRATORS` under its name. ``step(rhs, t, x, h, events, normalize)`` must

1. advance ``x_dot = rhs(t, x)`` from the sample ``(t, x)`` to ``t + h`` and return the state,
   passed through ``normalize``, as :class:`~reorient.sim.engine.Step` ``(x)``;
2. make its first evaluation ``rhs(t, x)`` at the sample itself: the drive loop records the
   input that evaluation applied (with a continuous controller the two share one call);
3. locate every ``events`` crossing inside the step, in time order up to the first terminal
   one, and stop there (``Step(x_crossing, records, stopped=True)``);
4. report a failure of the method in ``Step.failure`` rather than raise; exceptions raised by
   ``rhs`` propagate (the loop ends the run as failed on a floating-point error).

Tolerances: a method that has them declares fields ``rtol`` and ``atol``, which
:func:`reorient.simulate` fills from its own arguments.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from reorient._validate import positive, real, real_array
from reorient.errors import InvalidTypeError
from reorient.sim.engine import Step
from reorient.sim.events import Event, crossings
from reorient.sim.trajectory import EventRecord

RHS = Callable[[float, np.ndarray], np.ndarray]
Normalize = Callable[[np.ndarray], np.ndarray]

#: relative / absolute tolerance of the adaptive integrator (DOP853)
ADAPTIVE_RTOL = 1e-11
ADAPTIVE_ATOL = 1e-12


def _identity(x: np.ndarray) -> np.ndarray:
    return x


def rk4_step(rhs: RHS, t: float, x: np.ndarray, h: float) -> np.ndarray:
    """One classical Runge-Kutta step of ``x_dot = rhs(t, x)`` (``x`` may carry batch axes):
    ``x + h/6 (k1 + 2 k2 + 2 k3 + k4)``. ``t`` and ``h`` real numbers, ``x`` a real array
    (NaN propagates, as in any kernel); a wrong kind raises naming the argument."""
    if not callable(rhs):
        raise InvalidTypeError("rhs", rhs, f"a function rhs(t, x), not {type(rhs).__name__}")
    return _rk4(rhs, real("t", t), real_array("x", x), real("h", h))


def rk4_form(rhs: Callable, points: tuple, x: object, h: object) -> object:
    """The classical Runge-Kutta step ``x + h/6 (k1 + 2 k2 + 2 k3 + k4)`` of
    ``x_dot = rhs(p, x)``: ``k1 = rhs(p0, x)``, ``k2 = rhs(p1, x + h/2 k1)``,
    ``k3 = rhs(p1, x + h/2 k2)``, ``k4 = rhs(p2, x + h k3)``, ``points = (p0, p1, p2)`` what
    ``rhs`` reads at the step's start, middle and end (the times, for :func:`rk4_step`; the
    samples of an interpolated input there, for the planners' attitude sweeps). Arithmetic
    only, so ``x`` and ``h`` may be numpy arrays or CasADi expressions: RK4 written once outside
    compiled code (the compiled form is :func:`reorient._kernels.scalar.rk4_combine`)."""
    p0, p1, p2 = points
    k1 = rhs(p0, x)
    k2 = rhs(p1, x + h / 2 * k1)
    k3 = rhs(p1, x + h / 2 * k2)
    k4 = rhs(p2, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _rk4(rhs: RHS, t: float, x: np.ndarray, h: float) -> np.ndarray:
    """:func:`rk4_step` of checked arguments (the integrator's hot path)."""
    return rk4_form(rhs, (t, t + h / 2, t + h), x, h)


class Integrator(abc.ABC):
    """A method that advances a native plant over one step (module docstring: the contract).

    ``ORDER`` is the method's global order at a fixed step (the drift guard's estimate of a
    step that meets its tolerance, :func:`reorient.sim.trajectory.step_for_drift`), None for
    a method that controls its own error.
    """

    ORDER: ClassVar[int | None] = None

    @abc.abstractmethod
    def step(self, rhs: RHS, t: float, x: np.ndarray, h: float, events: Sequence[Event] = (),
             normalize: Normalize = _identity) -> Step:
        """Advance from the sample ``(t, x)`` over ``h`` (the contract, points 1-4)."""


@dataclass(frozen=True)
class RK4(Integrator):
    """Classical fourth-order Runge-Kutta at the schedule's step (:func:`rk4_step`); events
    are located by re-running the step over a shorter length (Illinois, to ~1e-13 of a step)."""

    ORDER: ClassVar[int | None] = 4

    def step(self, rhs: RHS, t: float, x: np.ndarray, h: float, events: Sequence[Event] = (),
             normalize: Normalize = _identity) -> Step:
        def advance(c: float) -> np.ndarray:
            return normalize(_rk4(rhs, t, x, c))

        x1 = advance(h)
        records, stop = crossings(events, advance, t, x, h, x1)
        if stop is not None:
            return Step(records[-1].x, records, stopped=True)
        return Step(x1, records)


@dataclass(frozen=True)
class Adaptive(Integrator):
    """scipy's DOP853 (Dormand & Prince, order 8 with error control at ``rtol``, ``atol``),
    restarted at every sample of the schedule.

    Each step of the schedule is one ``solve_ivp`` segment from the sample, its first trial
    step the whole segment, so the first stage is evaluated at the sample (the input recorded
    there is the input applied) and a held input never changes inside a segment. Events are
    located by scipy inside the segment.
    """

    rtol: float = ADAPTIVE_RTOL
    atol: float = ADAPTIVE_ATOL
    #: the scipy method (explicit Runge-Kutta: its first stage is ``rhs(t, x)``)
    METHOD: ClassVar[str] = "DOP853"

    def __post_init__(self) -> None:
        object.__setattr__(self, "rtol", positive("rtol", self.rtol))
        object.__setattr__(self, "atol", positive("atol", self.atol))

    def step(self, rhs: RHS, t: float, x: np.ndarray, h: float, events: Sequence[Event] = (),
             normalize: Normalize = _identity) -> Step:
        t1 = t + h
        from scipy.integrate import solve_ivp  # (0.4 s to import: only when used)

        sol = solve_ivp(rhs, (t, t1), x, method=self.METHOD, rtol=self.rtol, atol=self.atol,
                        first_step=t1 - t, events=[_scipy_event(ev) for ev in events] or None)
        if sol.status < 0:
            return Step(x, failure=sol.message)
        found = sorted(((ev, float(te), normalize(ye)) for ev, ts, ys in
                        zip(events, sol.t_events or (), sol.y_events or (), strict=True)
                        for te, ye in zip(ts, ys, strict=True)),
                       key=lambda item: (item[1], item[0].terminal))  # a tie: terminal last
        if sol.status == 1:  # a terminal event: scipy stopped at its (earliest) crossing
            stop = max(te for ev, te, _ in found if ev.terminal)
            records = tuple(EventRecord(ev.name, te, xe) for ev, te, xe in found if te <= stop)
            return Step(records[-1].x, records, stopped=True)
        return Step(normalize(sol.y[:, -1]), tuple(EventRecord(ev.name, te, xe)
                                                   for ev, te, xe in found))


def _scipy_event(event: Event) -> Callable[[float, np.ndarray], float]:
    """``event`` in scipy's event protocol (attributes on a function)."""
    def fn(t: float, x: np.ndarray) -> float:
        return event.function(t, x)
    fn.terminal = event.terminal  # type: ignore[attr-defined]
    fn.direction = event.direction  # type: ignore[attr-defined]
    return fn


#: integrators by name (:func:`reorient.simulate`'s ``integrator`` argument)
INTEGRATORS: dict[str, type[Integrator]] = {"rk4": RK4, "adaptive": Adaptive}

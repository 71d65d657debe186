"""The contract between the drive loop and whatever advances a state: an *engine*.

An engine is a native plant with an integrator (:class:`reorient.sim.loop.PlantEngine`) or
a MuJoCo model stepped by ``mj_step`` (:mod:`reorient.sim.mujoco`). The one loop,
:func:`reorient.sim.loop.drive`, owns the step schedule, the input rule (sample and hold),
the recording, failure handling and how a run ends; an engine only

* ``start(x0) -> x``: takes the initial state (and returns it as the engine holds it, e.g.
  with its quaternion normalised),
* ``step(t, x, h, inputs, events) -> Step``: advances from the sample ``(t, x)`` over ``h``,
  applying ``inputs(t', x')`` (an :class:`~reorient.sim.hold.AppliedInput`) at its stages
  or once at the start, and locates the ``events`` crossed inside the step,
* ``momentum(x)``: the conserved angular momentum at a sample it has just returned (a number
  in the plane, a 3-vector in space).

Optionally an engine declares ``order`` (the global order of its method at a fixed step, for
the drift guard's step estimate) and ``momentum_conserved = False`` when external torques act
on it (its momentum is then recorded but not held to a drift tolerance). A native plant
declares the latter as a class attribute ``momentum_conserved = False``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from reorient._validate import real_array
from reorient.errors import InvalidTypeError
from reorient.events import Event
from reorient.sim.hold import InputFunction
from reorient.trajectory import EventRecord


@dataclass(frozen=True)
class Step:
    """What one step produced.

    ``x`` is the state at the step's end: at ``t + h``, or at the terminal crossing when
    ``stopped``. ``events`` are the crossings located inside the step, in time order (the
    terminal one last when ``stopped``). A non-empty ``failure`` says why the method failed
    (e.g. scipy's message, a MuJoCo instability warning); ``x`` is then not a state.
    """

    x: np.ndarray
    events: tuple[EventRecord, ...] = ()
    stopped: bool = False
    failure: str = ""

    def __post_init__(self) -> None:
        # cheap checks (one a step): the kinds an engine must return
        if not (isinstance(self.x, np.ndarray) and self.x.dtype.kind == "f"):
            object.__setattr__(self, "x", real_array("x", self.x))
        if not isinstance(self.events, tuple) or not all(isinstance(e, EventRecord) for e in self.events):
            raise InvalidTypeError("events", self.events, "a tuple of EventRecord")
        if not isinstance(self.stopped, bool | np.bool_):
            raise InvalidTypeError("stopped", self.stopped, "True or False")
        if not isinstance(self.failure, str):
            raise InvalidTypeError("failure", self.failure, "a string (empty: the step succeeded)")


class Engine(Protocol):
    """What :func:`~reorient.sim.loop.drive` needs of an engine (module docstring)."""

    @property
    def state_names(self) -> tuple[str, ...]: ...

    @property
    def input_names(self) -> tuple[str, ...]: ...

    @property
    def default_dt(self) -> float:
        """The step :func:`~reorient.sim.loop.drive` takes when none is given (s)."""
        ...

    def start(self, x0: np.ndarray) -> np.ndarray: ...

    def step(self, t: float, x: np.ndarray, h: float, inputs: InputFunction,
             events: Sequence[Event]) -> Step: ...

    def momentum(self, x: np.ndarray) -> Any: ...

"""Events: guards ``g(t, x) >= 0`` on the allowed region, and their location inside a step.

A crossing over a step is found by comparing the guard at the step's ends (scipy's rule) and
located by Illinois root finding on the step length, re-running the step from its start with
a shorter length. Any engine whose step can be re-run from its start (the native RK4, a
MuJoCo model restored to its snapshot) locates events with :func:`crossings`; the adaptive
integrator lets scipy locate them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from reorient._validate import label, real
from reorient.errors import InfeasibleError, InvalidParameterError, InvalidTypeError
from reorient.trajectory import EventRecord

#: iterations of the Illinois root finder that locates an event inside a step
EVENT_ITERATIONS = 60
#: the root finder stops when its bracket is this fraction of the step
EVENT_BRACKET = 1e-13


@dataclass(frozen=True)
class Event:
    """A guard ``g(t, x)``, >= 0 where motion is allowed.

    ``direction`` selects crossings: -1 only downward (leaving the allowed
    region), +1 only upward, 0 both. A ``terminal`` event ends the run. ``index``, if set,
    is the state coordinate the guard reads (checked against the state when a run starts).
    """

    name: str
    function: Callable[[float, np.ndarray], float]
    terminal: bool = True
    direction: float = -1.0
    index: int | None = None

    def __post_init__(self) -> None:
        label("Event.name", self.name)
        if not callable(self.function):
            raise InvalidTypeError("Event.function", self.function, "a callable g(t, x)")
        if not isinstance(self.terminal, bool | np.bool_):
            raise InvalidTypeError("Event.terminal", self.terminal, "True or False")
        direction = real("Event.direction", self.direction)
        if direction not in (-1.0, 0.0, 1.0):
            raise InvalidParameterError("Event.direction", self.direction, "-1, 0 or +1")
        if self.index is not None:
            _index("Event.index", self.index)
        object.__setattr__(self, "terminal", bool(self.terminal))
        object.__setattr__(self, "direction", direction)


def _index(field: str, index: object) -> int:
    """A state coordinate: an int >= 0 (a negative one would count from the end: a rate)."""
    if isinstance(index, bool | np.bool_) or not isinstance(index, int | np.integer):
        raise InvalidTypeError(field, index, "an int")
    if index < 0:
        raise InvalidParameterError(field, index, ">= 0")
    return int(index)


def joint_limit(index: int, lower: float, upper: float, name: str | None = None,
                terminal: bool = True) -> Event:
    """Event for a mechanical stop: coordinate ``x[index]`` (an int >= 0, below the state
    size of the run) must stay in ``[lower, upper]`` (real, not NaN, ``lower < upper``; an
    infinite bound is a one-sided stop)."""
    index = _index("joint_limit.index", index)
    lower, upper = real("joint_limit.lower", lower), real("joint_limit.upper", upper)
    if not lower < upper:  # NaN fails too
        raise InvalidParameterError("joint_limit.lower", lower, f"< upper = {upper}")
    if name is not None and not isinstance(name, str):
        raise InvalidTypeError("joint_limit.name", name, "a str or None")
    if not isinstance(terminal, bool | np.bool_):
        raise InvalidTypeError("joint_limit.terminal", terminal, "True or False")

    def margin(t: float, x: np.ndarray) -> float:
        return float(min(x[index] - lower, upper - x[index]))

    return Event(name or f"joint {index} limit [{lower:g}, {upper:g}]", margin, terminal, -1.0,
                 index)


def check_initial(events: Sequence[Event], x0: np.ndarray) -> None:
    """Refuse an event that is not an :class:`Event` or reads a coordinate past the state,
    and a start already past a terminal stop (``g(0, x0) < 0`` on a downward guard)."""
    for ev in events:
        if not isinstance(ev, Event):
            raise InvalidTypeError("events", ev, "a sequence of Event")
        if ev.index is not None and ev.index >= len(x0):
            raise InvalidParameterError(f"{ev.name!r}.index", ev.index,
                                        f"< the state size {len(x0)}")
        if ev.terminal and ev.direction < 0 and ev.function(0.0, x0) < 0.0:
            raise InfeasibleError(f"initial state already violates {ev.name!r} "
                                  f"(guard = {ev.function(0.0, x0):.6g} < 0)")


def _crosses(g0: float, g1: float, direction: float) -> bool:
    """A crossing over a step (scipy's rule: a guard that starts at 0 and leaves counts)."""
    down = g0 >= 0.0 > g1
    up = g0 <= 0.0 < g1
    if direction < 0:
        return down
    if direction > 0:
        return up
    return down or up


def _locate(event: Event, advance: Callable[[float], np.ndarray], t0: float, h: float,
            g0: float, g1: float) -> tuple[float, np.ndarray]:
    """Illinois root finding on the step length; returns the crossing's ``(length, x)``."""
    a, b, ga, gb = 0.0, h, g0, g1
    side = 0
    for _ in range(EVENT_ITERATIONS):
        c = b - gb * (b - a) / (gb - ga)
        gc = event.function(t0 + c, advance(c))
        if gc == 0.0 or abs(b - a) < EVENT_BRACKET * h:
            a = b = c
            break
        if np.sign(gc) == np.sign(gb):
            b, gb = c, gc
            if side == -1:
                ga /= 2
            side = -1
        else:
            a, ga = c, gc
            if side == 1:
                gb /= 2
            side = 1
    # finish on the near side of the guard (never report a state past the stop)
    hc = a if np.sign(ga) == np.sign(g0) else b
    return hc, advance(hc)


def crossings(events: Sequence[Event], advance: Callable[[float], np.ndarray], t: float,
              x: np.ndarray, h: float, x1: np.ndarray
              ) -> tuple[tuple[EventRecord, ...], float | None]:
    """The crossings of a step from ``(t, x)`` to ``(t + h, x1)``, in time order up to the first
    terminal one, and that terminal crossing's step length (None if none).

    ``advance(c)`` re-runs the step from ``(t, x)`` over a length ``c <= h``; its last call is
    not necessarily the terminal crossing (an engine with internal state re-advances to it).
    """
    if not events or not np.all(np.isfinite(x1)):
        return (), None
    hits = []
    for ev in events:
        g0, g1 = ev.function(t, x), ev.function(t + h, x1)
        if _crosses(g0, g1, ev.direction):
            hits.append((ev, *_locate(ev, advance, t, h, g0, g1)))
    hits.sort(key=lambda item: item[1])
    records = []
    for ev, hc, xc in hits:
        records.append(EventRecord(ev.name, t + hc, xc))
        if ev.terminal:
            return tuple(records), hc
    return tuple(records), None

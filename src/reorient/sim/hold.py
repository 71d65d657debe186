"""How a controller's output reaches an engine: sampled and held, or evaluated continuously.

A *controller* is a callable ``u = controller(t, x)`` returning an array or a number.
:class:`AppliedInput` is the one rule every engine uses. With a ``period`` the controller is
sampled on the grid ``t = k * period`` and held (a :class:`SampleHold`, what a digital
controller with internal state needs). Without one it is a continuous law: an engine that
evaluates the input inside its stages (native RK4, the adaptive integrator) calls it in
every stage, and an engine that holds the input over a step (MuJoCo's ``mj_step``) calls it
once at the step start. In both cases the input recorded at a sample is the value the step's
first stage applied: one controller call, never a second one after the fact.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from reorient._validate import REAL_KINDS, finite_array, integer, positive, sequence_items
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.trajectory import Controller


def reset_controller(controller: Controller) -> None:
    """A controller that keeps state across calls (a QP's previous command, its counters) has
    a ``reset()`` method; every run calls it before its first sample (:class:`AppliedInput`
    is where a run starts), so a run, a re-run and a replay all start from the same state."""
    if not callable(controller):
        raise InvalidTypeError("controller", controller, f"a callable u = controller(t, x), not "
                               f"{type(controller).__name__}")
    reset = getattr(controller, "reset", None)
    if callable(reset):
        reset()


#: the input an engine applies at a stage: ``u = inputs(t, x)``
InputFunction = Callable[[float, np.ndarray], np.ndarray]
#: a sample is due when ``t`` is within this fraction of a period of its grid point
SAMPLE_MATCH = 1e-9


def as_input(u: np.ndarray | float, shape: tuple[int, ...]) -> np.ndarray:
    """A controller's output as the input array of ``shape``: ``(nu,)`` for one system (a
    number is accepted when ``nu = 1``), ``(N, nu)`` for a batch of ``N`` (a number is
    broadcast to every input of every system, and ``(N,)`` is a column when ``nu = 1``).
    Complex, boolean and non-numeric output raises :class:`~reorient.errors.InvalidTypeError`."""
    if shape == (1,) and isinstance(u, float | int) and not isinstance(u, bool):  # fast path
        return np.array((float(u),))
    if not (isinstance(shape, tuple) and len(shape) in (1, 2) and all(
            isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in shape)):
        raise InvalidTypeError("shape", shape, "(nu,) or (N, nu), positive integers")
    if isinstance(u, bool | np.bool_):
        raise InvalidTypeError("controller output", u, "real numbers, not a bool")
    try:
        arr = np.asarray(u)
    except (ValueError, TypeError):  # ragged nesting
        raise InvalidTypeError("controller output", u, "a rectangular array of real numbers") from None
    if arr.dtype.kind not in REAL_KINDS:  # complex is refused, never truncated
        raise InvalidTypeError("controller output", u, f"real numbers, not {arr.dtype}")
    arr = arr.astype(float, copy=False)
    if len(shape) == 1:
        arr = np.atleast_1d(arr)
        if arr.shape == shape:
            return arr
        raise InvalidParameterError("controller output", arr.shape, f"shape {shape}")
    n, nu = shape
    if arr.shape == shape:
        return arr
    if arr.size == 1:
        return np.broadcast_to(arr.reshape(()), shape)
    if nu == 1 and arr.shape == (n,):
        return arr.reshape(n, 1)
    raise InvalidParameterError("controller output", arr.shape,
                                f"shape ({n},) or ({n}, {nu}) or a scalar")


class SampleHold:
    """Zero-order hold of ``controller`` sampled on the grid ``t = k * period``: calling it
    samples when a grid point is due (to :data:`SAMPLE_MATCH` of a period) and returns the
    held input. Every engine's sampled control goes through this one rule."""

    def __init__(self, controller: Controller, period: float, shape: tuple[int, ...] | int
                 ) -> None:
        if not callable(controller):
            raise InvalidTypeError("controller", controller, "a callable u = controller(t, x)")
        self.controller, self.period = controller, positive("period", period)
        if isinstance(shape, int) and not isinstance(shape, bool):
            shape = (shape,)
        if not (isinstance(shape, tuple) and shape and all(
                isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in shape)):
            raise InvalidTypeError("shape", shape, "a number of inputs or a shape of positive integers")
        self.shape = shape
        self.held: np.ndarray | None = None
        self._next_k = 0

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if self.held is None or _due(t, self._next_k, self.period):
            self.held = as_input(self.controller(t, x), self.shape)
            self._next_k = _next_sample(t, self.period)
        return self.held


def _due(t: float, next_k: int, period: float) -> bool:
    """Whether a sample at ``t`` is due when grid point ``next_k`` (of ``t = k * period``) is
    the next one: ``t`` within :data:`SAMPLE_MATCH` of a period before it, or past it."""
    return t >= (next_k - SAMPLE_MATCH) * period


def _next_sample(t: float, period: float) -> int:
    """The grid point after a sample taken at ``t``."""
    return math.floor(t / period + SAMPLE_MATCH) + 1


def sample_times(times: Sequence[float], period: float | None) -> np.ndarray:
    """Which of a run's sample ``times`` a :class:`SampleHold` of ``period`` samples at (the
    first always; every one without a period), as booleans."""
    grid = finite_array("times", times, (None,))
    if period is None:
        return np.ones(len(grid), dtype=np.bool_)
    period = positive("period", period)
    if len(grid) and not math.isfinite(float(np.max(np.abs(grid))) / period):
        raise InvalidParameterError("times", times, f"a finite number of periods {period:g} s")
    out = np.zeros(len(grid), dtype=np.bool_)
    next_k = None
    for k, t in enumerate(grid.tolist()):
        if next_k is None or _due(t, next_k, period):
            out[k] = True
            next_k = _next_sample(t, period)
    return out


class AppliedInput:
    """The input rule of a run (module docstring): :meth:`sample` gives the input applied
    from a sample ``(t, x)`` on, which the run records; calling the object gives the input
    at a stage.

    A continuous controller is called once per point: an evaluation at the ``(t, x)`` of the
    previous one (the same array or an equal copy) reuses it. So the first stage of a step
    shares the sample's call, and a sample shares the end-of-step evaluation of a method
    that makes one there (DOP853's last stage): the recorded input is the very value the
    next step's first stage applies.
    """

    def __init__(self, controller: Controller, shape: tuple[int, ...],
                 period: float | None = None) -> None:
        if not callable(controller):
            raise InvalidTypeError("controller", controller, f"a control law u(t, x), not "
                                   f"{type(controller).__name__}")
        if not (isinstance(shape, tuple) and len(shape) in (1, 2) and all(
                isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in shape)):
            raise InvalidTypeError("shape", shape, "(nu,) or (N, nu), positive integers")
        period = None if period is None else positive("period", period)
        reset_controller(controller)
        self.controller, self.shape = controller, shape
        self._hold = SampleHold(controller, period, shape) if period is not None else None
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None

    def sample(self, t: float, x: np.ndarray) -> np.ndarray:
        """The input applied from ``(t, x)`` on (sampling first if a hold sample is due)."""
        if self._hold is not None:
            return self._hold(t, x)
        return self(t, x)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if self._hold is not None:
            assert self._hold.held is not None, "sample() precedes the first stage"
            return self._hold.held
        last = self._last
        if last is not None and last[0] == t and (last[1] is x or _equal(last[1], x)):
            return last[2]
        u = as_input(self.controller(t, x), self.shape)
        self._last = (t, x, u)
        return u


def _equal(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool((a == b).all())


class RecordedInput:
    """A recorded run's inputs as a controller: the zero-order hold ``u(t) = u[k]`` for
    ``t_k <= t < t_{k+1}`` (the input each step of the run applied from its start, as a
    :class:`~reorient.trajectory.Trajectory` records it), and ``u[-1]`` from the last
    sample on. ``columns`` picks and orders the recorded inputs. Replay it where the input is
    held over each step (a MuJoCo engine, or ``control_period`` equal to the recorded step):
    a native stage at a step's end time would already read the next sample."""

    def __init__(self, times: np.ndarray, inputs: np.ndarray, columns: Sequence[int]) -> None:
        self.times = finite_array("times", times, (None,))
        if len(self.times) == 0 or np.any(np.diff(self.times) < 0.0):
            raise InvalidParameterError("times", times, "at least one sample, non-decreasing")
        recorded = finite_array("inputs", inputs, (len(self.times), None))
        cols = [integer(f"columns[{i}]", c) for i, c in enumerate(sequence_items("columns", columns))]
        for i, c in enumerate(cols):
            if not 0 <= c < recorded.shape[1]:
                raise InvalidParameterError(f"columns[{i}]", c,
                                            f"an input column in [0, {recorded.shape[1]})")
        self.inputs = recorded[:, cols]

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        return self.inputs[max(k, 0)]

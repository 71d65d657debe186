"""The run contracts, below both :mod:`reorient.control` and :mod:`reorient.sim`: what a
controller is (:data:`Controller`, ``u = controller(t, x)``) and what a run returns:
:class:`Trajectory` (samples of time, state, input and momentum), how it ended
(:class:`Status`) and the event crossings it met (:class:`EventRecord`).

**Momentum drift** (the guard of :func:`reorient.sim.loop.drive`). A run records the engine's
angular momentum ``H_k`` at every sample (a number in the plane, a 3-vector in space); its
drift is the largest change from the start relative to a reference,

    drift = max_k |H_k - H_0| / max(|H_0|, S)        (|.| the Euclidean norm)

with ``S`` the momentum the run's parts move (:func:`momentum_scale`): the largest, over the
samples, of ``sum_j |H(x_k with every velocity but v_j zeroed)|``, what each velocity coordinate
carries alone (a zero-momentum run's tail and body carry equal and opposite momenta; ``S`` is
their sum). So a run with momentum is judged against what it carries, a zero-momentum run
against what it exchanges inside, and both are scale-free: scaling every mass (or every rate)
of a run scales ``H`` and ``S`` alike, and the same relative error gets the same verdict at
1 kg and at 1e-6 kg. ``S`` is at least what each velocity coordinate carries alone at
:data:`RATE_FLOOR` (1 mrad/s or 1 mm/s) in the first state: a run whose parts barely move (a
robot held at rest) is judged against the momentum of that slowest motion, not against the
round-off of its own rates (which made a motionless run's drift about 1). A run over its
tolerance ends with :attr:`Status.INACCURATE`.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import finite, integer, label, nonnegative, positive, real, real_array, sequence_of
from reorient.errors import InvalidParameterError, UnknownNameError
from reorient.results import Result

if TYPE_CHECKING:
    import pandas as pd


#: a controller: ``u = controller(t, x)``, the input (a number or an array) at time ``t`` (s)
#: and state ``x``
Controller = Callable[[float, np.ndarray], np.ndarray | float]

#: default tolerance of the drift guard (relative, module docstring)
DRIFT_TOL = 1e-9
#: reference (kg m^2/s) of the batch kernels' planar drift metric
#: (:func:`reorient.sim.batch.rollout_metrics`); a run's guard uses :func:`momentum_scale`
DRIFT_FLOOR = 1.0
#: the slowest rate (rad/s, or m/s) a run's momentum scale assumes its parts move at
#: (:func:`momentum_scale`): below it, motion is round-off, not what the guard judges
RATE_FLOOR = 1e-3
#: samples of a run :func:`momentum_scale` reads at most (evenly spaced, the ends included)
SCALE_SAMPLES = 257
#: rows of a run :func:`momentum_scale` evaluates at once (its memory stays a few chunks)
SCALE_CHUNK = 512
#: margin of :func:`step_for_drift` over its order estimate
DRIFT_SAFETY = 0.8


class Status(enum.Enum):
    """How a run ended. ``INACCURATE``: it ran to its end (``t_final`` or a terminal event,
    see :attr:`Trajectory.events`) but its momentum drift is over its tolerance."""

    COMPLETED = "reached t_final"
    EVENT = "stopped by a terminal event"
    FAILED = "integrator failed"
    INACCURATE = "momentum drift over tolerance"


def relative_drift(momentum: np.ndarray, floor: float = DRIFT_FLOOR) -> float:
    """``max_k |H_k - H_0| / max(|H_0|, floor)`` of samples ``momentum`` (``(T,)`` or
    ``(T, 3)``; module docstring; ``floor`` default :data:`DRIFT_FLOOR`, or a scale of the
    momentum the run moves, e.g. a fall's appendages' ``|B phi_dot|``). NaN if any sample is
    not finite."""
    h = real_array("momentum", momentum)
    if h.ndim not in (1, 2) or len(h) == 0:
        raise InvalidParameterError("momentum", h.shape, "samples of shape (T,) or (T, 3), T >= 1")
    floor = nonnegative("floor", floor)
    h = h.reshape(len(h), -1)
    if not np.all(np.isfinite(h)):
        return math.nan
    change = float(np.max(np.linalg.norm(h - h[0], axis=1)))
    reference = max(float(np.linalg.norm(h[0])), floor)
    if reference == 0.0:  # nothing moves: no drift, or an infinite one
        return 0.0 if change == 0.0 else math.inf
    return change / reference


def velocity_columns(state_names: Sequence[str]) -> list[int]:
    """The state columns that are velocities: ``*_dot`` and the body rates ``omega_*``."""
    names = sequence_of("state_names", state_names, str)
    if not names:
        raise InvalidParameterError("state_names", state_names, "at least one state name")
    return [i for i, n in enumerate(names) if n.endswith("_dot") or n.startswith("omega_")]


def momentum_scale(momentum: Callable[[np.ndarray], Any], x: np.ndarray,
                   state_names: Sequence[str], samples: int = SCALE_SAMPLES) -> float:
    """``S = max_k sum_j |H(x_k with only velocity j)|`` (kg m^2/s, module docstring) over the
    states ``x`` (``(T, nx)``), ``momentum`` the engine's ``H(x)`` (linear in the velocities,
    :func:`velocity_columns`): over every sample when ``momentum`` takes the whole ``(T, nx)``
    array at once (a vectorised model), else over ``samples`` evenly spaced ones (the ends
    included), and at least each velocity's momentum alone at :data:`RATE_FLOOR` in the first
    state (module docstring); the largest ``|H(x_k)|`` for a state with no velocity named; NaN
    if not finite."""
    x = real_array("x", x)
    if x.ndim != 2 or len(x) == 0 or x.shape[1] != len(state_names):
        raise InvalidParameterError("x", x.shape, f"samples of shape (T, {len(state_names)})")
    columns = velocity_columns(state_names)
    samples = integer("samples", samples)

    def alone(j: int | None, rows: np.ndarray) -> np.ndarray:
        """The states ``x[rows]`` with every velocity but column ``j`` zeroed (one copy)."""
        a = x[rows]  # fancy indexing: a copy
        if j is not None:
            a[:, columns] = 0.0
            a[:, j] = x[rows, j]
        return a

    def norm_at(state: np.ndarray) -> float:
        return float(np.linalg.norm(np.asarray(momentum(state), dtype=float)))

    parts = []
    for start in range(0, len(x), SCALE_CHUNK):  # a chunk of rows at a time: memory bounded
        part = _norms_at_once(momentum, alone, columns or [None],
                              np.arange(start, min(start + SCALE_CHUNK, len(x))))
        if part is None:
            break
        parts.append(part)
    total = np.concatenate(parts) if len(parts) * SCALE_CHUNK >= len(x) else None
    if total is None:
        picks = np.unique(np.linspace(0, len(x) - 1, min(len(x), samples)).round().astype(int))
        total = np.zeros(len(picks))
        for j in columns or [None]:
            a = alone(j, picks)
            total += [norm_at(row) for row in a]
    if not np.all(np.isfinite(total)):
        return math.nan
    unit = 0.0  # what each velocity carries alone at RATE_FLOOR, at the first sample
    for j in columns:
        a = alone(j, np.zeros(1, dtype=int))
        a[0, j] = RATE_FLOOR
        unit += norm_at(a[0])
    return max(float(total.max()), unit) if math.isfinite(unit) else math.nan


def _norms_at_once(momentum: Callable[[np.ndarray], Any],
                   alone: Callable[[int | None, Any], np.ndarray], columns: list[int | None],
                   rows: np.ndarray) -> np.ndarray | None:
    """``sum_j |H(alone(j))|`` at every sample by one call per column (one state copy alive at
    a time), or None if ``momentum`` does not take a batch of states (its value at the last
    row differs from the batch's)."""
    total = None
    for j in columns:
        a = alone(j, rows)
        try:
            with np.errstate(all="ignore"):
                h = np.asarray(momentum(a), dtype=float)
        except Exception:
            return None
        if h.ndim == 0 or h.shape[0] != len(a) or h.ndim > 2:
            return None
        last = np.asarray(momentum(a[-1]), dtype=float).reshape(-1)
        if not np.allclose(h[-1].reshape(-1), last, rtol=1e-12, atol=0.0, equal_nan=True):
            return None
        norms = np.linalg.norm(h.reshape(len(a), -1), axis=1)
        total = norms if total is None else total + norms
        del a, h
    return total


def step_for_drift(dt: float, drift: float, tol: float, order: int | None) -> float | None:
    """A step that would bring ``drift`` (measured at step ``dt``) under ``tol`` for a method
    of global ``order`` (``drift ~ dt^order``): ``dt / k`` with the integer
    ``k = ceil((drift / tol)^(1/order) / DRIFT_SAFETY)`` (a whole fraction of ``dt``, so a
    control period that is a multiple of ``dt`` stays one). None if the method has no order
    or the drift is not finite."""
    dt, drift, tol = positive("dt", dt), real("drift", drift), positive("tol", tol)
    if order is not None and integer("order", order) < 1:
        raise InvalidParameterError("order", order, "an integer >= 1 or None")
    if order is None or not math.isfinite(drift) or drift <= tol:
        return None
    return dt / math.ceil((drift / tol) ** (1.0 / order) / DRIFT_SAFETY)



@dataclass(frozen=True)
class EventRecord:
    """One located event crossing."""

    name: str
    t: float
    x: np.ndarray

    def __post_init__(self) -> None:
        label("name", self.name)
        object.__setattr__(self, "t", finite("t", self.t))
        object.__setattr__(self, "x", real_array("x", self.x, (None,)))


@dataclass(frozen=True)
class Trajectory(Result):
    """What every engine's run returns (:func:`reorient.sim.loop.drive`): samples of time,
    state, input and momentum.

    ``t`` is the grid of :mod:`reorient.sim.schedule` (ending at ``t_final``, or at the
    crossing of the terminal event that stopped the run). ``u[k]`` is the input applied from
    ``t[k]`` on: the held sample, or the controller's output at ``(t[k], x[k])``, which is the
    very value the step's first stage used; the last row is the input due at the final state.
    ``momentum[k]`` is the engine's own angular momentum at ``x[k]``; ``drift_tol`` the
    tolerance the run's :meth:`relative_drift` was held to (module docstring) and, when that
    failed (``status`` is :attr:`Status.INACCURATE`), ``suggested_dt`` a step that would meet
    it by the method's order (None if the method has none, e.g. the adaptive one: tighten
    ``rtol``/``atol`` instead).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    momentum: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    status: Status = Status.COMPLETED
    events: tuple[EventRecord, ...] = field(default_factory=tuple)
    message: str = ""
    drift_tol: float = DRIFT_TOL
    suggested_dt: float | None = None
    drift_floor: float = DRIFT_FLOOR
    """The momentum (kg m^2/s) a drift is measured against when ``|H_0|`` is smaller: the
    run's :func:`momentum_scale` when the guard of :func:`reorient.sim.loop.drive` made it."""

    def __post_init__(self) -> None:
        super().__post_init__()
        n = len(self.t)
        if self.t.ndim != 1 or n == 0:
            raise InvalidParameterError("t", self.t.shape, "a 1-D grid of at least one time")
        for name, width in (("x", len(self.state_names)), ("u", len(self.input_names))):
            a = getattr(self, name)
            if a.ndim < 2 or a.shape[0] != n or a.shape[-1] != width:
                raise InvalidParameterError(name, a.shape, f"samples of shape ({n}, ..., {width})")
        if self.momentum.ndim < 1 or self.momentum.shape[0] != n:
            raise InvalidParameterError("momentum", self.momentum.shape, f"{n} samples")

    @property
    def final_state(self) -> np.ndarray:
        return self.x[-1]

    def state(self, name: str) -> np.ndarray:
        """The time series of the state called ``name``."""
        if not isinstance(name, str) or name not in self.state_names:
            raise UnknownNameError("state", name, f"one of the states {self.state_names}")
        return self.x[:, self.state_names.index(name)]

    def check(self, what: str) -> Trajectory:
        """``self``, or :class:`~reorient.errors.SimulationFailedError` naming ``what`` if the run
        failed: the guard of every result built from a run (an inaccurate run is returned, its
        status says so first in its summary)."""
        if self.status is Status.FAILED:
            from reorient.errors import SimulationFailedError

            raise SimulationFailedError(f"{what}: the run failed at t = {self.t[-1]:.6g} s "
                                        f"({self.message})", self)
        return self

    def momentum_drift(self) -> float:
        """Largest change of momentum from its initial value (norm for a vector)."""
        h = self.momentum.reshape(len(self.t), -1)
        return float(np.max(np.linalg.norm(h - h[0], axis=1)))

    def relative_drift(self) -> float:
        """:func:`relative_drift` of the run against its :attr:`drift_floor`."""
        return relative_drift(self.momentum, self.drift_floor)

    @property
    def accurate(self) -> bool:
        """Whether the run's momentum drift is within ``drift_tol`` (False if not finite)."""
        return self.relative_drift() <= self.drift_tol

    def to_pandas(self) -> pd.DataFrame:
        import pandas as pd

        cols: dict[str, np.ndarray] = {"t": self.t}
        cols.update({n: self.x[:, i] for i, n in enumerate(self.state_names)})
        cols.update({n: self.u[:, i] for i, n in enumerate(self.input_names)})
        h = self.momentum.reshape(len(self.t), -1)
        if h.shape[1] == 1:
            cols["momentum"] = h[:, 0]
        else:
            cols.update({f"momentum_{k}": h[:, k] for k in range(h.shape[1])})
        return pd.DataFrame(cols)

    def plot(self, names: Sequence[str] | None = None, ax: Any = None) -> Any:
        from reorient.plot import plot_trajectory

        return plot_trajectory(self, names=names, ax=ax)

    def summary(self) -> str:
        """One line; an inaccurate run says so first, with its drift and the step to take."""
        text = (f"{len(self.t)} samples to t = {self.t[-1]:.6g} s, momentum drift "
                f"{self.momentum_drift():.3g} kg m^2/s")
        if self.status is Status.INACCURATE:
            return f"INACCURATE: {self.message}; {text}"
        return f"{self.status.name.lower()}: {text}; {self.message}"


def drift_text(drift: float, drift_tol: float, suggested_dt: float | None) -> str:
    """What an inaccurate run reports: its relative ``drift``, the tolerance and the step that
    would meet it (or what to change when there is none)."""
    drift, drift_tol = real("drift", drift), positive("drift_tol", drift_tol)
    suggested_dt = None if suggested_dt is None else positive("suggested_dt", suggested_dt)
    fix = (f"dt <= {suggested_dt:.3g} s would meet it" if suggested_dt is not None
           else "a smaller step or tighter tolerances")
    return f"relative drift {drift:.3g} > drift_tol {drift_tol:.3g}; {fix}"

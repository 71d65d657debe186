"""Simulation core: one front door, :func:`simulate`, over named integrators.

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

*Events* are :class:`Event` objects whose function ``g(t, x)`` is >= 0 in the
allowed region; a crossing is located to ~1e-12 of a step and recorded, and a
terminal event ends the run at the crossing, so a joint never passes through
its mechanical stop silently.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from scipy.integrate import solve_ivp

from reorient._validate import positive
from reorient.errors import InfeasibleError, InvalidParameterError

if TYPE_CHECKING:
    import pandas as pd

Controller = Callable[[float, np.ndarray], np.ndarray | float]

#: default fixed step of the RK4 integrator (s)
DEFAULT_DT = 1e-3
#: relative / absolute tolerance of the adaptive integrator (DOP853)
ADAPTIVE_RTOL = 1e-11
ADAPTIVE_ATOL = 1e-12
#: iterations of the Illinois root finder that locates an event inside a step
EVENT_ITERATIONS = 60


class Model(Protocol):
    """What :func:`simulate` needs of a model (see the module docstring)."""

    state_names: tuple[str, ...]
    input_names: tuple[str, ...]

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def momentum(self, x: np.ndarray) -> Any: ...


class Status(enum.Enum):
    """How a run ended."""

    COMPLETED = "reached t_final"
    EVENT = "stopped by a terminal event"
    FAILED = "integrator failed"


@dataclass(frozen=True)
class Event:
    """A guard ``g(t, x)``, >= 0 where motion is allowed.

    ``direction`` selects crossings: -1 only downward (leaving the allowed
    region), +1 only upward, 0 both. A ``terminal`` event ends the run.
    """

    name: str
    function: Callable[[float, np.ndarray], float]
    terminal: bool = True
    direction: float = -1.0


@dataclass(frozen=True)
class EventRecord:
    """One located event crossing."""

    name: str
    t: float
    x: np.ndarray


def joint_limit(index: int, lower: float, upper: float, name: str | None = None,
                terminal: bool = True) -> Event:
    """Event for a mechanical stop: coordinate ``x[index]`` must stay in ``[lower, upper]``."""
    if not lower < upper:
        raise InvalidParameterError("joint_limit.lower", lower, f"< upper = {upper}")

    def margin(t: float, x: np.ndarray) -> float:
        return float(min(x[index] - lower, upper - x[index]))

    return Event(name or f"joint {index} limit [{lower:g}, {upper:g}]", margin, terminal, -1.0)


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`simulate`: samples of time, state, input and momentum."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    momentum: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    status: Status = Status.COMPLETED
    events: tuple[EventRecord, ...] = field(default_factory=tuple)
    message: str = ""

    @property
    def final_state(self) -> np.ndarray:
        return self.x[-1]

    def state(self, name: str) -> np.ndarray:
        """The time series of the state called ``name``."""
        try:
            return self.x[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {self.state_names}") from None

    def momentum_drift(self) -> float:
        """Largest change of momentum from its initial value (norm for a vector)."""
        h = self.momentum.reshape(len(self.t), -1)
        return float(np.max(np.linalg.norm(h - h[0], axis=1)))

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


def _as_input(u: np.ndarray | float, nu: int) -> np.ndarray:
    if nu == 1 and isinstance(u, float | int):  # fast path for scalar controllers
        return np.array((float(u),))
    arr = np.atleast_1d(np.asarray(u, dtype=float))
    if arr.shape != (nu,):
        raise InvalidParameterError("controller output", arr.shape, f"shape ({nu},)")
    return arr


class SampleHold:
    """Zero-order hold of ``controller`` sampled on the grid ``t = k * period``: calling it
    samples when a grid point is due (to 1e-9 of a period) and returns the held input.
    :func:`simulate` and the MuJoCo replays (``reorient.sim.mujoco``) share this rule."""

    def __init__(self, controller: Controller, period: float, nu: int) -> None:
        self.controller, self.period, self.nu = controller, period, nu
        self.held: np.ndarray | None = None
        self._next_k = 0

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if self.held is None or t >= (self._next_k - 1e-9) * self.period:
            self.held = _as_input(self.controller(t, x), self.nu)
            self._next_k = int(np.floor(t / self.period + 1e-9)) + 1
        return self.held


def step_lengths(t_final: float, dt: float) -> list[float]:
    """The RK4 steps of :func:`simulate`: ``dt`` each, the last one shortened to end at
    ``t_final``."""
    n = _n_steps(t_final, dt)
    return [dt] * (n - 1) + [t_final - (n - 1) * dt]


class _Plant:
    """Model + controller with the sample-and-hold bookkeeping.

    Sampled control: a :class:`SampleHold` on ``t = k * period`` (:func:`simulate` makes
    ``period`` a whole number of steps). Continuous control: the input of the last
    evaluation is remembered, so recording the input at a step start and the step's first
    stage share one controller call.
    """

    def __init__(self, model: Model, controller: Controller, period: float | None) -> None:
        self.model = model
        self.controller = controller
        self.nu = len(model.input_names)
        self.period = period
        self._hold = SampleHold(controller, period, self.nu) if period is not None else None
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None
        self._normalize = getattr(model, "normalize_state", None)

    def sample(self, t: float, x: np.ndarray) -> None:
        """Sample the controller if a hold period is set and a sample is due at ``t``."""
        if self._hold is not None:
            self._hold(t, x)

    def input(self, t: float, x: np.ndarray) -> np.ndarray:
        if self._hold is not None:
            assert self._hold.held is not None
            return self._hold.held
        if self._last is not None and self._last[0] == t and self._last[1] is x:
            return self._last[2]
        u = _as_input(self.controller(t, x), self.nu)
        self._last = (t, x, u)
        return u

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.model.forward_dynamics(x, self.input(t, x)), dtype=float)

    def normalize(self, x: np.ndarray) -> np.ndarray:
        return self._normalize(x) if self._normalize is not None else x

    def record(self, t: float, x: np.ndarray) -> np.ndarray:
        """The input applied from ``(t, x)`` on (sampling first if a sample is due)."""
        self.sample(t, x)
        return self.input(t, x)


def rk4_step(rhs: Callable[[float, np.ndarray], np.ndarray], t: float, x: np.ndarray,
             h: float) -> np.ndarray:
    """One classical Runge-Kutta step of ``x_dot = rhs(t, x)`` (``x`` may carry batch axes)."""
    k1 = rhs(t, x)
    k2 = rhs(t + h / 2, x + h / 2 * k1)
    k3 = rhs(t + h / 2, x + h / 2 * k2)
    k4 = rhs(t + h, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _rk4_step(plant: _Plant, t: float, x: np.ndarray, h: float) -> np.ndarray:
    return plant.normalize(rk4_step(plant.rhs, t, x, h))


def _crosses(g0: float, g1: float, direction: float) -> bool:
    """A crossing over a step (scipy's rule: a guard that starts at 0 and leaves counts)."""
    down = g0 >= 0.0 > g1
    up = g0 <= 0.0 < g1
    if direction < 0:
        return down
    if direction > 0:
        return up
    return down or up


#: float failures inside a step that end a run as FAILED (math.* raises ValueError on a domain
#: error); anything else, including typed errors, is the caller's to see
_FLOAT_FAILURES = (OverflowError, ZeroDivisionError, FloatingPointError)


def _locate(event: Event, plant: _Plant, t0: float, x0: np.ndarray, h: float,
            g0: float, g1: float) -> tuple[float, np.ndarray]:
    """Illinois root finding on the step length; returns the crossing (t, x)."""
    a, b, ga, gb = 0.0, h, g0, g1
    side = 0
    for _ in range(EVENT_ITERATIONS):
        c = b - gb * (b - a) / (gb - ga)
        gc = event.function(t0 + c, _rk4_step(plant, t0, x0, c))
        if gc == 0.0 or abs(b - a) < 1e-13 * h:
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
    return t0 + hc, _rk4_step(plant, t0, x0, hc)


def _run_rk4(plant: _Plant, x0: np.ndarray, t_final: float, dt: float,
             events: Sequence[Event]) -> tuple[list[float], list[np.ndarray], list[np.ndarray],
                                                Status, list[EventRecord], str]:
    """Fixed-step run; returns samples (t, x, applied u), status, events and a failure detail."""
    ts, xs, us = [0.0], [x0], []
    records: list[EventRecord] = []
    t, x = 0.0, x0
    g = [ev.function(t, x) for ev in events]
    for h in step_lengths(t_final, dt):
        us.append(plant.record(t, x))
        try:
            x1 = _rk4_step(plant, t, x, h)
        except (*_FLOAT_FAILURES, ValueError) as exc:
            if isinstance(exc, ValueError) and str(exc) != "math domain error":
                raise
            return ts, xs, us, Status.FAILED, records, f"{type(exc).__name__}: {exc}"
        if not np.all(np.isfinite(x1)):
            return ts, xs, us, Status.FAILED, records, f"non-finite state at t = {t + h:.6g} s"
        g1 = [ev.function(t + h, x1) for ev in events]
        hits = []
        for ev, ga, gb in zip(events, g, g1, strict=True):
            if _crosses(ga, gb, ev.direction):
                hits.append((ev, *_locate(ev, plant, t, x, h, ga, gb)))
        if hits:
            hits.sort(key=lambda item: item[1])
            for ev, te, xe in hits:
                records.append(EventRecord(ev.name, te, xe))
                if ev.terminal:
                    ts.append(te)
                    xs.append(xe)
                    us.append(plant.record(te, xe))
                    return ts, xs, us, Status.EVENT, records, ""
        t, x, g = t + h, x1, g1
        ts.append(t)
        xs.append(x)
    us.append(plant.record(t, x))
    return ts, xs, us, Status.COMPLETED, records, ""


def _n_steps(t_final: float, dt: float) -> int:
    """Steps of ``dt`` covering ``t_final`` (the last one may be shorter)."""
    return int(np.ceil(t_final / dt - 1e-9))


def _run_adaptive(plant: _Plant, x0: np.ndarray, t_final: float, dt: float,
                  events: Sequence[Event], rtol: float, atol: float
                  ) -> tuple[list[float], list[np.ndarray], list[np.ndarray], Status,
                             list[EventRecord], str]:
    if plant.period is not None:
        raise InvalidParameterError("control_period", plant.period,
                                    "None with the adaptive integrator (use rk4 for sampled control)")
    wrapped = []
    for ev in events:
        def fn(t: float, x: np.ndarray, ev: Event = ev) -> float:
            return ev.function(t, x)
        fn.terminal = ev.terminal  # type: ignore[attr-defined]  # scipy's event protocol
        fn.direction = ev.direction  # type: ignore[attr-defined]
        wrapped.append(fn)
    t_eval = np.minimum(np.arange(_n_steps(t_final, dt) + 1) * dt, t_final)
    sol = solve_ivp(plant.rhs, (0.0, t_final), x0, method="DOP853", t_eval=t_eval,
                    events=wrapped or None, rtol=rtol, atol=atol, dense_output=False)
    ts = list(sol.t)
    xs = [plant.normalize(col) for col in sol.y.T]
    records = []
    if events:
        for ev, te, ye in zip(events, sol.t_events, sol.y_events, strict=True):
            records.extend(EventRecord(ev.name, float(tt), yy) for tt, yy in zip(te, ye, strict=True))
    status = Status.COMPLETED
    if sol.status == 1:
        status = Status.EVENT
        rec = min((r for r in records if any(e.terminal and e.name == r.name for e in events)),
                  key=lambda r: r.t)
        if not ts or ts[-1] < rec.t:
            ts.append(rec.t)
            xs.append(rec.x)
    elif sol.status < 0:
        status = Status.FAILED
    # recorded input: the (continuous) controller at each sample
    us = [plant.input(tk, xk) for tk, xk in zip(ts, xs, strict=True)]
    return ts, xs, us, status, records, sol.message if status is Status.FAILED else ""


INTEGRATORS = ("rk4", "adaptive")


def simulate(model: Model, controller: Controller, x0: Sequence[float] | np.ndarray,
             t_final: float, dt: float = DEFAULT_DT, integrator: str = "rk4",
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
        Duration (s), > 0.
    dt
        RK4 step, and the output sample spacing of the adaptive integrator (s).
    integrator
        ``"rk4"`` (fixed step, default) or ``"adaptive"`` (scipy DOP853).
    events
        :class:`Event` guards; a terminal one stops the run at its crossing.
    control_period
        If given, the controller is sampled at this period and held (s).
    """
    t_final = positive("t_final", t_final)
    dt = positive("dt", dt)
    if integrator not in INTEGRATORS:
        raise InvalidParameterError("integrator", integrator, f"one of {INTEGRATORS}")
    x = np.array(x0, dtype=float)
    nx = len(model.state_names)
    if x.shape != (nx,) or not np.all(np.isfinite(x)):
        raise InvalidParameterError("x0", x0, f"{nx} finite numbers ({', '.join(model.state_names)})")
    if control_period is not None:
        control_period = positive("control_period", control_period)
        steps = control_period / dt
        if abs(steps - round(steps)) > 1e-9 * steps or round(steps) < 1:
            raise InvalidParameterError("control_period", control_period,
                                        f"a whole multiple of dt = {dt:g} s")
    for ev in events:
        if ev.terminal and ev.direction < 0 and ev.function(0.0, x) < 0.0:
            raise InfeasibleError(f"initial state already violates {ev.name!r} "
                                  f"(guard = {ev.function(0.0, x):.6g} < 0)")
    plant = _Plant(model, controller, control_period)
    x = plant.normalize(x)
    run = _run_rk4(plant, x, t_final, dt, events) if integrator == "rk4" else \
        _run_adaptive(plant, x, t_final, dt, events, rtol, atol)
    ts, xs, us, status, records, detail = run
    X = np.array(xs)
    H = np.array([np.asarray(model.momentum(xk), dtype=float) for xk in X])
    message = status.value + (f" ({detail})" if detail else "") + "".join(
        f"; {r.name} at t = {r.t:.6g} s" for r in records)
    return Trajectory(np.array(ts), X, np.array(us), H, tuple(model.state_names),
                      tuple(model.input_names), status, tuple(records), message)

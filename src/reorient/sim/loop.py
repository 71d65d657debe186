"""The one drive loop: every engine on the same schedule with the same sample-and-hold.

:func:`drive` runs any :class:`~reorient.sim.engine.Engine` from ``x0`` for ``t_final``:
steps and samples of :meth:`Schedule.uniform <reorient.sim.schedule.Schedule.uniform>`,
inputs by :class:`~reorient.sim.hold.AppliedInput`
(held every ``control_period``, or continuous), events located inside the step by the
engine, and one :class:`~reorient.trajectory.Trajectory` back. :func:`reorient.simulate`
is ``drive(PlantEngine(model, integrator), ...)``; :func:`reorient.sim.batch.rollout_batch`
and the MuJoCo engines (:mod:`reorient.sim.mujoco`) go through the same :func:`run`.

Every run of :func:`drive` is held to its momentum drift (:mod:`reorient.trajectory`):
over ``drift_tol`` it ends :attr:`~reorient.trajectory.Status.INACCURATE` with the step
that would meet the tolerance by the engine's ``order`` (if it declares one), or raises
:class:`~reorient.errors.DriftError` when ``on_drift="raise"``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from reorient._validate import flag, positive, real, real_array
from reorient.errors import DriftError, InvalidParameterError, InvalidTypeError
from reorient.events import Event, check_initial
from reorient.models.contracts import Plant
from reorient.models.stops import EVENT_TOL, MAX_EVENTS
from reorient.sim.engine import Engine, Step
from reorient.sim.hold import AppliedInput, Controller, InputFunction, reset_controller, sample_times
from reorient.sim.integrators import RK4, Integrator
from reorient.sim.schedule import DEFAULT_DT, Schedule, hold_period
from reorient.trajectory import (
    DRIFT_FLOOR,
    DRIFT_TOL,
    EventRecord,
    Status,
    Trajectory,
    drift_text,
    momentum_scale,
    relative_drift,
    step_for_drift,
)

#: float failures inside a step that end a run as FAILED (math.* raises ValueError on a domain
#: error); anything else, including typed errors, is the caller's to see
_FLOAT_FAILURES = (OverflowError, ZeroDivisionError, FloatingPointError)
#: what :func:`drive` does with a run over its drift tolerance
ON_DRIFT = ("flag", "raise")


class PlantEngine:
    """A native :class:`~reorient.models.contracts.Plant` advanced by an :class:`Integrator`.

    The stage input is ``inputs(t, x)`` inside ``x_dot = model.forward_dynamics(x, u)``;
    ``normalize_state`` (if the model has one) is applied to every state the integrator
    returns, row by row for a batch of states ``(N, nx)``. With ``finite_inputs`` a non-finite
    stage input raises ``FloatingPointError`` (the run then ends FAILED, saying so); a batch,
    whose rows are independent, turns it off.
    """

    default_dt = DEFAULT_DT

    def __init__(self, model: Plant, integrator: Integrator | None = None,
                 finite_inputs: bool = True) -> None:
        if not (isinstance(model, Plant) or callable(getattr(model, "forward_dynamics", None))):
            raise InvalidTypeError("model", model, "a plant with state_names, input_names, "
                                   "forward_dynamics(x, u) and momentum(x)")
        if integrator is not None and not isinstance(integrator, Integrator):
            raise InvalidTypeError("integrator", integrator, f"an Integrator (RK4, Adaptive), not "
                                   f"{type(integrator).__name__}")
        self.model = model
        self.integrator = RK4() if integrator is None else integrator
        self.finite_inputs = flag("finite_inputs", finite_inputs)
        self._normalize = getattr(model, "normalize_state", None)

    @property
    def momentum_conserved(self) -> bool:
        """False if the model says its ``momentum`` is not conserved (an external torque acts,
        e.g. gravity about a ground contact): the drift guard then does not apply."""
        return bool(getattr(self.model, "momentum_conserved", True))

    @property
    def order(self) -> int | None:
        """The global order of the integrator at a fixed step (None if error-controlled)."""
        return self.integrator.ORDER

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(self.model.state_names)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(self.model.input_names)

    def normalize(self, x: np.ndarray) -> np.ndarray:
        if self._normalize is None:
            return x
        if x.ndim == 1:
            return self._normalize(x)
        return np.array([self._normalize(row) for row in x])

    def start(self, x0: np.ndarray) -> np.ndarray:
        return self.normalize(np.asarray(x0, dtype=float))

    def step(self, t: float, x: np.ndarray, h: float, inputs: InputFunction,
             events: Sequence[Event]) -> Step:
        model, check = self.model, self.finite_inputs

        def on(modes: np.ndarray | None) -> Callable[[float, np.ndarray], np.ndarray]:
            def rhs(s: float, y: np.ndarray) -> np.ndarray:
                u = inputs(s, y)
                if check and not np.all(np.isfinite(u)):
                    raise FloatingPointError(f"non-finite controller output {u} at t = {s:.6g} s")
                if modes is None:
                    return np.asarray(model.forward_dynamics(y, u), dtype=float)
                return np.asarray(model.forward_dynamics(y, u, modes), dtype=float)
            return rhs

        modes_of = getattr(model, "contact_modes", None)
        if modes_of is None or x.ndim != 1:
            return self.integrator.step(on(None), t, x, h, events, self.normalize)
        return self._cut_at_contact(modes_of, on, t, x, h, events)

    def _cut_at_contact(self, modes_of: Callable[[np.ndarray], np.ndarray],
                        on: Callable[[np.ndarray], Callable[[float, np.ndarray], np.ndarray]],
                        t: float, x: np.ndarray, h: float, events: Sequence[Event]) -> Step:
        """One step of a plant with contact branches (``contact_modes(x)`` and
        ``forward_dynamics(x, u, modes)``, as :class:`~reorient.models.stops.JointStops`): the
        integrator on the branches of the step's start, the step cut where its end is on other
        ones, at the change located by bisection to :data:`~reorient.models.stops.EVENT_TOL` of
        the step left, up to :data:`~reorient.models.stops.MAX_EVENTS` times
        (:mod:`reorient.models.stops`, "Steps cut at contact"; the compiled fall does the same)."""
        records: list[EventRecord] = []
        left = h
        for event in range(MAX_EVENTS + 1):
            modes = modes_of(x)
            rhs = on(modes)
            step = self.integrator.step(rhs, t, x, left, events, self.normalize)
            if (step.failure or step.stopped or event == MAX_EVENTS
                    or np.array_equal(modes_of(step.x), modes)):
                return replace(step, events=(*records, *step.events))
            lo, hi = 0.0, 1.0  # on the start's branches at lo * left, off them at hi * left
            while hi - lo > EVENT_TOL:
                mid = 0.5 * (lo + hi)
                trial = self.integrator.step(rhs, t, x, mid * left, (), self.normalize)
                if trial.failure:
                    return trial
                if np.array_equal(modes_of(trial.x), modes):
                    lo = mid
                else:
                    hi = mid
            part = self.integrator.step(rhs, t, x, hi * left, events, self.normalize)
            records.extend(part.events)
            if part.failure or part.stopped:
                return replace(part, events=tuple(records))
            x, t, left = part.x, t + hi * left, left - hi * left
            if left <= 0.0:
                break
        return Step(x, tuple(records))

    def momentum(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.model.momentum(x), dtype=float)


@dataclass(frozen=True)
class Run:
    """The samples of one run of :func:`run` (any state shape: ``(nx,)`` or a batch)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    momentum: np.ndarray
    status: Status
    events: tuple[EventRecord, ...]
    detail: str

    @property
    def message(self) -> str:
        """How the run ended, the failure detail and every event crossing, in one line."""
        return self.status.value + (f" ({self.detail})" if self.detail else "") + "".join(
            f"; {r.name} at t = {r.t:.6g} s" for r in self.events)

    def trajectory(self, engine: Engine, drift_tol: float = DRIFT_TOL,
                   suggested_dt: float | None = None,
                   drift_floor: float = DRIFT_FLOOR) -> Trajectory:
        """The run as the :class:`Trajectory` of ``engine``'s states and inputs."""
        return Trajectory(self.t, self.x, self.u, self.momentum, tuple(engine.state_names),
                          tuple(engine.input_names), self.status, self.events, self.message,
                          drift_tol, suggested_dt, drift_floor)


def run(engine: Engine, inputs: AppliedInput, x0: np.ndarray, schedule: Schedule,
        events: Sequence[Event] = (), stop_on_nonfinite: bool = True) -> Run:
    """The loop itself (arguments already validated): from ``x0``, for each step of
    ``schedule`` record ``u_k = inputs.sample(t_k, x_k)``, let the engine step, and record the
    state and momentum it reaches; stop at a terminal event or a failure. The last sample's
    input is the one due at the final state (a failed run has none).

    A non-finite state is a failure unless ``stop_on_nonfinite`` is False (a
    batch, whose rows are independent: a row that diverges stays non-finite and the others go
    on).
    """
    times = schedule.times
    steps = np.diff(times)
    x = engine.start(x0)
    n = len(steps) + 1  # the most samples the run can record
    ts, xs, us, hs = _Rows(n), _Rows(n), _Rows(n), _Rows(n)
    ts.add(times[0])
    xs.add(x)
    hs.add(engine.momentum(x))
    records: list[EventRecord] = []
    status, detail = Status.COMPLETED, ""
    t_end = float(times[0])
    for k in range(n - 1):
        t, h = float(times[k]), float(steps[k])
        us.add(inputs.sample(t, x))
        try:
            step = engine.step(t, x, h, inputs, events)
        except (*_FLOAT_FAILURES, ValueError) as exc:
            if isinstance(exc, ValueError) and str(exc) != "math domain error":
                raise
            status, detail = Status.FAILED, f"{type(exc).__name__}: {exc}"
            break
        if step.failure or (stop_on_nonfinite and not np.all(np.isfinite(step.x))):
            status = Status.FAILED
            detail = step.failure or f"non-finite state at t = {t + h:.6g} s"
            break
        records.extend(step.events)
        x = step.x
        t_end = step.events[-1].t if step.stopped else float(times[k + 1])
        ts.add(t_end)
        xs.add(x)
        hs.add(engine.momentum(x))
        if step.stopped:
            status = Status.EVENT
            break
    if status is not Status.FAILED:
        us.add(inputs.sample(t_end, x))
    return Run(ts.array(), xs.array(), us.array(), hs.array(), status, tuple(records), detail)


class _Rows:
    """The samples of one quantity in one array preallocated for ``n`` rows, allocated at the
    first row (whose shape every row has): a run of ``n`` steps holds ``4 n`` arrays' worth of
    numbers, not ``4 n`` Python objects (issue 26: 10^6 RK4 steps 619 MB peak before)."""

    def __init__(self, n: int) -> None:
        self.n, self.k = n, 0
        self.buf: np.ndarray | None = None

    def add(self, row: object) -> None:
        a = np.asarray(row)
        if self.buf is None:
            self.buf = np.empty((self.n, *a.shape), dtype=np.result_type(a.dtype, np.float64))
        elif a.shape != self.buf.shape[1:]:  # never broadcast a row into shape
            raise ValueError(f"a sample of shape {a.shape} among samples of {self.buf.shape[1:]}")
        self.buf[self.k] = a
        self.k += 1

    def array(self) -> np.ndarray:
        """The rows added (a copy when fewer than ``n``, so a short run keeps no spare rows)."""
        if self.buf is None:
            return np.empty(0)
        return self.buf if self.k == self.n else self.buf[:self.k].copy()


def drift_tolerance(drift_tol: float) -> float:
    """``drift_tol`` validated: a real number > 0 (``math.inf`` switches the guard off)."""
    tol = real("drift_tol", drift_tol)
    if not tol > 0.0:
        raise InvalidParameterError("drift_tol", drift_tol, "> 0 (inf to switch the guard off)")
    return tol


def drift_action(on_drift: str) -> str:
    """``on_drift`` validated: one of :data:`ON_DRIFT`."""
    if not isinstance(on_drift, str) or on_drift not in ON_DRIFT:
        raise InvalidParameterError("on_drift", on_drift, f"one of {ON_DRIFT}")
    return on_drift


def guard(engine: Engine, r: Run, dt: float, drift_tol: float, on_drift: str,
          drift_floor: float | None = None) -> Trajectory:
    """The :class:`Trajectory` of run ``r`` (at step ``dt``) held to ``drift_tol``: a run that
    did not fail and drifted more (or whose momentum is not finite) is
    :attr:`Status.INACCURATE`, with :func:`step_for_drift` of the engine's ``order``; raised
    as :class:`DriftError` if ``on_drift == "raise"``. An engine whose ``momentum_conserved``
    is False (external torques act) is not held to it (``drift_tol = inf`` on the result).
    ``drift_floor`` is the momentum a drift is measured against when ``|H_0|`` is smaller
    (:func:`~reorient.trajectory.relative_drift`); None (default): the momentum the run's
    parts move, :func:`~reorient.trajectory.momentum_scale` (scale-free: the same relative
    error gets the same verdict at any mass)."""
    if not getattr(engine, "momentum_conserved", True):
        return r.trajectory(engine, math.inf)
    if drift_floor is None:
        drift_floor = _run_scale(engine, r)
    drift = relative_drift(r.momentum, drift_floor)
    if r.status is Status.FAILED or drift <= drift_tol:
        return r.trajectory(engine, drift_tol, None, drift_floor)
    suggested = step_for_drift(dt, drift, drift_tol, getattr(engine, "order", None))
    ended = r.status.value + (f", {r.detail}" if r.detail else "")
    flagged = replace(r, status=Status.INACCURATE,
                      detail=f"{drift_text(drift, drift_tol, suggested)}; {ended}"
                      ).trajectory(engine, drift_tol, suggested, drift_floor)
    if on_drift == "raise":
        raise DriftError(flagged.message, flagged)
    return flagged


def _run_scale(engine: Engine, r: Run) -> float:
    """:func:`momentum_scale` of a run of one system (``x`` of shape ``(T, nx)``); a batch, or a
    scale that is not finite (the drift is NaN then anyway), falls back to :data:`DRIFT_FLOOR`."""
    if r.x.ndim != 2 or len(r.x) == 0 or not np.all(np.isfinite(r.x)):
        return DRIFT_FLOOR
    scale = momentum_scale(engine.momentum, r.x, tuple(engine.state_names))
    return scale if math.isfinite(scale) else DRIFT_FLOOR


def drive(engine: Engine, controller: Controller, x0: Sequence[float] | np.ndarray,
          t_final: float, dt: float | None = None, control_period: float | None = None,
          events: Sequence[Event] = (), drift_tol: float = DRIFT_TOL,
          on_drift: str = "flag") -> Trajectory:
    """Run ``engine`` from ``x0`` under ``controller`` for ``t_final`` (s) and return its
    :class:`Trajectory`.

    Parameters
    ----------
    engine
        A :class:`~reorient.sim.engine.Engine`: :class:`PlantEngine` or a MuJoCo engine.
    controller
        ``u = controller(t, x)`` (an array of the engine's inputs, or a number for one input).
    x0
        Initial state, ordered as ``engine.state_names``.
    t_final
        Duration (s), > 0; the run ends exactly there (or at a terminal event).
    dt
        Step (s); the engine's ``default_dt`` if None.
    control_period
        If given, the controller is sampled at this period (a whole number of steps) and
        held; otherwise it is evaluated at every stage the engine evaluates an input.
    events
        :class:`~reorient.events.Event` guards; a terminal one stops the run at its crossing.
    drift_tol
        Tolerance of the run's relative momentum drift (:mod:`reorient.trajectory`).
    on_drift
        ``"flag"``: a run over ``drift_tol`` returns :attr:`Status.INACCURATE`; ``"raise"``:
        it raises :class:`~reorient.errors.DriftError` (carrying the trajectory).

    An engine with a ``compiled_run(controller, x0, times, due)`` (a compiled loop:
    :class:`reorient.sim.floating_loop.CompiledFloating`) runs the whole run itself when it
    returns one (a controller with a compiled step, sampled, no events); otherwise this loop.
    """
    if not all(hasattr(engine, a) for a in ("state_names", "input_names", "default_dt", "step",
                                             "momentum")):
        raise InvalidTypeError("engine", engine, f"an Engine (PlantEngine or a MuJoCo engine), "
                               f"not {type(engine).__name__}")
    if isinstance(events, str) or not isinstance(events, Sequence) or not all(
            isinstance(e, Event) for e in events):
        raise InvalidTypeError("events", events, "a sequence of Event")
    t_final = positive("t_final", t_final)
    dt = engine.default_dt if dt is None else positive("dt", dt)
    drift_tol, on_drift = drift_tolerance(drift_tol), drift_action(on_drift)
    names = tuple(engine.state_names)
    x = initial_state(x0, names)
    period = hold_period(control_period, dt)
    schedule = Schedule.uniform(t_final, dt)
    check_initial(events, x)
    compiled = getattr(engine, "compiled_run", None)
    if compiled is not None and not events:  # an engine that runs a whole run compiled
        reset_controller(controller)
        done = compiled(controller, x, schedule.times,
                        None if period is None else sample_times(schedule.times, period))
        if done is not None:
            return guard(engine, done, dt, drift_tol, on_drift)
    inputs = AppliedInput(controller, (len(engine.input_names),), period)
    return guard(engine, run(engine, inputs, x, schedule, events), dt, drift_tol, on_drift)


def initial_state(x0: object, names: Sequence[str]) -> np.ndarray:
    """``x0`` as a float state of ``len(names)`` finite real numbers, or a typed error."""
    if isinstance(names, str) or not isinstance(names, Sequence) or not all(
            isinstance(n, str) for n in names):
        raise InvalidTypeError("names", names, "a sequence of state names")
    x = real_array("x0", x0)
    if x.shape != (len(names),) or not np.all(np.isfinite(x)):
        raise InvalidParameterError("x0", x0, f"{len(names)} finite numbers ({', '.join(names)})")
    return x

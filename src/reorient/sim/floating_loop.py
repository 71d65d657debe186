"""A floating robot under a sampled controller, compiled end to end (numba): an engine behind drive.

:func:`simulate_compiled` is :func:`reorient.simulate` of a
:class:`~reorient.models.multibody.FloatingBaseDynamics` plant (bare or inside its
:class:`~reorient.models.stops.JointStops`) under any controller with a compiled step
(``controller.compiled_step()``, :class:`~reorient.models.contracts.CompiledStep`: the
:class:`~reorient.control.attitude.QPController` with an
:class:`~reorient.control.attitude.AttitudeReference`, :class:`~reorient.control.shape_pd.ShapePD`,
...), sampled every ``control_period``, as one compiled call: the loop that
:func:`reorient.sim.compose.loop` composes from this module's plant step (:func:`floating_advance`,
:func:`floating_momentum`, :func:`floating_normalize`) and the controller's step, on the same
schedule (:class:`~reorient.sim.schedule.Schedule`), the same sample-and-hold rule
(:class:`~reorient.sim.hold.SampleHold` decides which samples are due), the same RK4 step with
the quaternion normalised after it. :class:`CompiledFloating` is that loop as an engine of
:func:`reorient.sim.loop.drive` (``drive(CompiledFloating(plant), controller, ...)``): a
controller without a compiled step, or a run with events, goes through the Python loop on the
same plant. The plant is the compiled tree of :mod:`reorient.models.floating_kernel`
(Pinocchio's ABA to round-off) plus the stop law on one branch at a time, each step cut where a
stop's contact changes (:func:`~reorient._kernels.scalar.stop_branch`;
:mod:`reorient.models.stops`, "Steps cut at contact", as the Python engine does), its offsets
from the state's :class:`~reorient.models.contracts.StateLayout`. The result is the same
:class:`~reorient.sim.trajectory.Trajectory` with the drift guard applied; non-terminal event
crossings are not recorded (the states are). The controller is sampled (a ``control_period``
is required). :func:`simulate_qp` is the fall's entry (the QP controller's checks first).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from reorient._kernels.scalar import rk4_combine, rk4_stage, stop_branch, stop_mode
from reorient._numba import numba
from reorient.control.attitude import AttitudeReference, QPController
from reorient.errors import InvalidParameterError
from reorient.models.contracts import CompiledStep
from reorient.models.floating_kernel import momentum, state_derivative_in, workspace
from reorient.models.multibody import FloatingBaseDynamics
from reorient.models.stops import EVENT_TOL, MAX_EVENTS, NO_STOP, JointStops
from reorient.models.tree_kernel import TreeArrays
from reorient.sim.compose import NONFINITE_STATE, loop
from reorient.sim.core import Status, Trajectory
from reorient.sim.hold import sample_times
from reorient.sim.loop import PlantEngine, Run, guard
from reorient.sim.schedule import Schedule, hold_period
from reorient.sim.trajectory import DRIFT_TOL

#: the blocks of the state the plant step reads, in order (StateLayout.floating)
FLOATING_BLOCKS = ("quat", "joints", "omega", "rates")


def plant_step(plant: FloatingBaseDynamics | JointStops) -> CompiledStep:
    """The compiled plant step (:class:`CompiledStep`, prefix ``floating``) of a floating tree,
    bare or in its stops: its tree arrays, the stop law of each joint, scratch."""
    inner = plant.plant if isinstance(plant, JointStops) else plant
    if not isinstance(inner, FloatingBaseDynamics):
        raise InvalidParameterError("plant", type(plant).__name__, "a FloatingBaseDynamics "
                                    "(or JointStops around one)")
    nj, nx = len(inner.joint_names), len(inner.state_names)
    law = plant.input_law if isinstance(plant, JointStops) else np.tile(NO_STOP, (nj, 1))
    vectors = tuple(np.empty(nx) for _ in range(6))  # k1..k4, the stage point, the trial step
    return CompiledStep(__name__, "floating", (inner.tree, np.ascontiguousarray(law, dtype=float),
                                               np.empty(nj), workspace(inner.tree), *vectors,
                                               np.zeros(nj, np.int64), np.zeros(nj, np.int64),
                                               EVENT_TOL, MAX_EVENTS))


@numba.njit(cache=True)
def _normalize(x: np.ndarray, start: int) -> None:
    """The quaternion block ``x[start:start + 4]`` back on the unit sphere
    (:meth:`FloatingBaseDynamics.normalize_state`)."""
    norm = math.sqrt(x[start] ** 2 + x[start + 1] ** 2 + x[start + 2] ** 2 + x[start + 3] ** 2)
    for a in range(start, start + 4):
        x[a] /= norm


@numba.njit(cache=True)
def floating_normalize(starts: np.ndarray, x: np.ndarray) -> None:
    """The plant step's normalisation: the quaternion block back on the unit sphere."""
    _normalize(x, starts[0])


@numba.njit(cache=True)
def _rhs(d_plant: TreeArrays, starts: np.ndarray, y: np.ndarray, u: np.ndarray, law: np.ndarray,
         modes: np.ndarray, tau: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:
    """``x_dot`` of the plant with each stop held in its contact mode ``modes`` (the smooth
    branch of :func:`~reorient._kernels.scalar.stop_torque_one` it is on: :func:`stop_branch`);
    the state's blocks start at ``starts`` (:meth:`~reorient.models.contracts.StateLayout.starts`)."""
    joints, rates = starts[1], starts[3]
    for k in range(u.shape[0]):
        tau[k] = u[k] + stop_branch(modes[k], y[joints + k], y[rates + k], law[k, 0], law[k, 1],
                                    law[k, 2], law[k, 3])
    state_derivative_in(d_plant, starts, y, tau, work, out)


@numba.njit(cache=True)
def _modes_into(starts: np.ndarray, y: np.ndarray, law: np.ndarray, nj: int,
                modes: np.ndarray) -> bool:
    """Each joint's stop contact mode at ``y`` (:func:`stop_mode`) into ``modes``; True if any
    changed."""
    joints, rates = starts[1], starts[3]
    changed = False
    for k in range(nj):
        m = stop_mode(y[joints + k], y[rates + k], law[k, 0], law[k, 1], law[k, 2], law[k, 3])
        if m != modes[k]:
            changed = True
        modes[k] = m
    return changed


@numba.njit(cache=True)
def _rk4_into(d_plant: TreeArrays, starts: np.ndarray, x: np.ndarray, u: np.ndarray,
              law: np.ndarray,
              modes: np.ndarray, h: float, tau: np.ndarray, work: np.ndarray, k1: np.ndarray,
              k2: np.ndarray, k3: np.ndarray, k4: np.ndarray, y: np.ndarray, out: np.ndarray
              ) -> bool:
    """``out`` = one RK4 step of ``h`` from ``x`` with the stops held in ``modes``, the
    quaternion normalised; False if it is not finite. The compiled form of
    :func:`reorient.sim.integrators.rk4_step` (:func:`rk4_stage`, :func:`rk4_combine`)."""
    nx = x.shape[0]
    _rhs(d_plant, starts, x, u, law, modes, tau, work, k1)
    for a in range(nx):
        y[a] = rk4_stage(x[a], h / 2, k1[a])
    _rhs(d_plant, starts, y, u, law, modes, tau, work, k2)
    for a in range(nx):
        y[a] = rk4_stage(x[a], h / 2, k2[a])
    _rhs(d_plant, starts, y, u, law, modes, tau, work, k3)
    for a in range(nx):
        y[a] = rk4_stage(x[a], h, k3[a])
    _rhs(d_plant, starts, y, u, law, modes, tau, work, k4)
    finite = True
    for a in range(nx):
        out[a] = rk4_combine(x[a], h, k1[a], k2[a], k3[a], k4[a])
        finite = finite and math.isfinite(out[a])
    if finite:
        _normalize(out, starts[0])
    return finite


@numba.njit(cache=True)
def _step(d_plant: TreeArrays, starts: np.ndarray, x: np.ndarray, u: np.ndarray, law: np.ndarray, h: float,
          tau: np.ndarray, work: np.ndarray, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray,
          k4: np.ndarray, y: np.ndarray, trial: np.ndarray, modes: np.ndarray,
          probe: np.ndarray, event_tol: float, max_events: int) -> bool:
    """``x`` advanced by ``h`` in place: RK4 on each stop's smooth branch, the step cut where a
    stop's contact branch changes, located by bisection to ``event_tol`` of the step left, at
    most ``max_events`` times (:mod:`reorient.models.stops`, "Steps cut at contact"; the
    Python engine's :meth:`~reorient.sim.loop.PlantEngine.step`); False on a non-finite state."""
    nj = u.shape[0]
    left = h
    for event in range(max_events + 1):
        _modes_into(starts, x, law, nj, modes)
        if not _rk4_into(d_plant, starts, x, u, law, modes, left, tau, work, k1, k2, k3, k4, y, trial):
            return False
        for k in range(nj):
            probe[k] = modes[k]
        if event == max_events or not _modes_into(starts, trial, law, nj, probe):
            for a in range(x.shape[0]):
                x[a] = trial[a]
            return True
        lo, hi = 0.0, 1.0  # the mode at lo * left is the start's, at hi * left it is not
        while (hi - lo) > event_tol:
            mid = 0.5 * (lo + hi)
            if not _rk4_into(d_plant, starts, x, u, law, modes, mid * left, tau, work, k1, k2, k3, k4, y,
                             trial):
                return False
            for k in range(nj):
                probe[k] = modes[k]
            if _modes_into(starts, trial, law, nj, probe):
                hi = mid
            else:
                lo = mid
        if not _rk4_into(d_plant, starts, x, u, law, modes, hi * left, tau, work, k1, k2, k3, k4, y,
                         trial):
            return False
        for a in range(x.shape[0]):
            x[a] = trial[a]
        left -= hi * left
        if left <= 0.0:
            return True
    return True


@numba.njit(cache=True)
def floating_advance(p: tuple, starts: np.ndarray, x: np.ndarray, u: np.ndarray,  # type: ignore[type-arg]
                     h: float) -> bool:
    """The plant step's advance: ``x`` over ``h`` in place with the input ``u`` held, RK4 on each
    stop's smooth branch, the step cut where a stop's contact changes (:func:`_step`); False on
    a non-finite state."""
    (tree, law, tau, work, k1, k2, k3, k4, y, trial, modes, probe, event_tol, max_events) = p
    return _step(tree, starts, x, u, law, h, tau, work, k1, k2, k3, k4, y, trial, modes, probe,
                 event_tol, max_events)


@numba.njit(cache=True)
def floating_momentum(p: tuple, starts: np.ndarray, x: np.ndarray,  # type: ignore[type-arg]
                      out: np.ndarray) -> None:
    """World-axes angular momentum of the state (:func:`~reorient.models.floating_kernel.momentum`)."""
    tree, work = p[0], p[3]
    quat, joints, omega, rates, end = starts[0], starts[1], starts[2], starts[3], starts[4]
    h = momentum(tree, x[quat:joints], x[joints:omega], x[omega:rates], x[rates:end], work)
    out[0], out[1], out[2] = h[0], h[1], h[2]


def _checked(plant: FloatingBaseDynamics | JointStops, controller: Any,
             x0: Sequence[float] | np.ndarray, control_period: float | None
             ) -> tuple[PlantEngine, CompiledStep, CompiledStep, np.ndarray]:
    engine = PlantEngine(plant)
    step = getattr(controller, "compiled_step", None)
    if not callable(step):
        raise InvalidParameterError("controller", type(controller).__name__, "a controller with a "
                                    "compiled step (compiled_step(), e.g. QPController, ShapePD)")
    layout = getattr(controller, "layout", None)
    if layout is not None and tuple(layout.names) != tuple(engine.state_names):
        raise InvalidParameterError("controller", "its state layout", f"the plant's state "
                                    f"{tuple(engine.state_names)}")
    if tuple(b for b, _ in plant.layout.blocks) != FLOATING_BLOCKS:
        raise InvalidParameterError("plant.layout", plant.layout.blocks,
                                    f"the floating layout's blocks {FLOATING_BLOCKS}")
    x = np.array(x0, dtype=float)
    if x.shape != (len(engine.state_names),) or not np.all(np.isfinite(x)):
        raise InvalidParameterError("x0", x0, f"{len(engine.state_names)} finite numbers")
    if control_period is None:  # a continuous law is not compiled
        raise InvalidParameterError("control_period", None, "a sampling period (s), a whole "
                                    "multiple of dt (use reorient.simulate for a continuous law)")
    return engine, plant_step(plant), step(), x


def _run(engine: PlantEngine, plant: CompiledStep, step: CompiledStep, controller: Any,
         x: np.ndarray, times: np.ndarray, due: np.ndarray) -> Run:
    """The composed loop over ``times``; a step's nonzero status at sample ``k`` is handed back
    to the Python controller at that very sample (it raises its typed error there)."""
    starts = engine.model.layout.starts()
    T, nj = len(times), len(engine.input_names)
    X, U, H = np.empty((T, len(x))), np.empty((T, nj)), np.empty((T, 3))
    run = loop(plant.module, plant.function, step.module, step.function)
    code, k = run(plant.data, step.data, starts, times, due, x, X, U, H)
    after = getattr(controller, "after_compiled", None)
    if callable(after):
        after(step)
    status, detail, end = Status.COMPLETED, "", T
    if code == NONFINITE_STATE:
        status, end, detail = Status.FAILED, k, f"non-finite state at t = {times[k]:.6g} s"
    elif code != 0:  # the Python controller raises its typed error at this very sample
        controller(float(times[k]), X[k])
        status, end, detail = Status.FAILED, k, f"controller step status {code} at t = {times[k]:.6g} s"
    return Run(times[:end], X[:end], U[:end], H[:end], status, (), detail)


def simulate_compiled(plant: FloatingBaseDynamics | JointStops, controller: Any,
                      x0: Sequence[float] | np.ndarray, t_final: float, dt: float,
                      control_period: float, drift_tol: float = DRIFT_TOL) -> Trajectory:
    """:func:`reorient.simulate` of ``plant`` under ``controller`` (one with a compiled step)
    sampled every ``control_period`` (module docstring), compiled. A step that fails raises the
    typed error the Python controller raises there; a non-finite state ends the run
    :attr:`Status.FAILED`."""
    engine, p, c, x = _checked(plant, controller, x0, control_period)
    times = Schedule.uniform(t_final, dt).times
    due = sample_times(times, hold_period(control_period, dt))
    return guard(engine, _run(engine, p, c, controller, x, times, due), dt, drift_tol, "flag")


def simulate_qp(plant: FloatingBaseDynamics | JointStops, controller: QPController,
                x0: Sequence[float] | np.ndarray, t_final: float, dt: float,
                control_period: float, drift_tol: float = DRIFT_TOL) -> Trajectory:
    """:func:`simulate_compiled` under a :class:`QPController` with an
    :class:`AttitudeReference` (the compiled fall). The controller must be built for this
    plant (its layout and joints)."""
    if type(controller) is not QPController or type(controller.reference) is not AttitudeReference:
        raise InvalidParameterError("controller", type(controller).__name__, "a QPController "
                                    "with an AttitudeReference")
    if controller.servo.n_joints != len(plant.input_names):
        raise InvalidParameterError("controller", f"a servo of {controller.servo.n_joints} joints",
                                    f"one of the plant's {len(plant.input_names)} joints")
    return simulate_compiled(plant, controller, x0, t_final, dt, control_period, drift_tol)


class CompiledFloating(PlantEngine):
    """The compiled loop as an engine of :func:`reorient.sim.loop.drive` (module docstring):
    a :class:`PlantEngine` of the plant (its RK4) that also runs a whole sampled run compiled
    (:meth:`compiled_run`) when the controller has a compiled step."""

    def __init__(self, plant: FloatingBaseDynamics | JointStops) -> None:
        super().__init__(plant)
        self.plant = plant

    def compiled_run(self, controller: Any, x: np.ndarray, times: np.ndarray,
                     due: np.ndarray | None) -> Run | None:
        """The run of :func:`simulate_compiled`, or None when it does not apply (no compiled
        step, a continuous controller): drive then runs its own loop."""
        if due is None or not callable(getattr(controller, "compiled_step", None)):
            return None
        _, p, c, x = _checked(self.plant, controller, x, 0.0)
        return _run(self, p, c, controller, x, times, due)

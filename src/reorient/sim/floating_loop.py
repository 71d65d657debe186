"""A floating robot under a sampled controller, compiled end to end (numba): an engine behind drive.

:func:`simulate_compiled` is :func:`reorient.simulate` of a
:class:`~reorient.models.multibody.FloatingBaseDynamics` plant (bare or inside its
:class:`~reorient.models.stops.JointStops`) under any controller with a compiled step
(``controller.compiled_step()``, :class:`~reorient.models.contracts.CompiledStep`: the
:class:`~reorient.control.attitude.QPController` with an
:class:`~reorient.control.attitude.AttitudeReference`, :class:`~reorient.control.shape_pd.ShapePD`,
...), sampled every ``control_period``, as one compiled call: the loop that
:func:`reorient.sim.compose.loop` composes from this module's plant step (:func:`floating_rhs`,
:func:`floating_momentum`, :func:`floating_normalize`) and the controller's step, on the same
schedule (:class:`~reorient.sim.schedule.Schedule`), the same sample-and-hold rule
(:class:`~reorient.sim.hold.SampleHold` decides which samples are due), the same RK4 step with
the quaternion normalised after it. :class:`CompiledFloating` is that loop as an engine of
:func:`reorient.sim.loop.drive` (``drive(CompiledFloating(plant), controller, ...)``): a
controller without a compiled step, or a run with events, goes through the Python loop on the
same plant. The plant is the compiled tree of :mod:`reorient.models.floating_kernel`
(Pinocchio's ABA to round-off) plus the stop law
:func:`~reorient._kernels.scalar.stop_torque_one`, its offsets from the state's
:class:`~reorient.models.contracts.StateLayout`. The result is the same
:class:`~reorient.sim.trajectory.Trajectory` with the drift guard applied; non-terminal event
crossings are not recorded (the states are). The controller is sampled (a ``control_period``
is required). :func:`simulate_qp` is the fall's entry (the QP controller's checks first).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from reorient._kernels.scalar import stop_torque_one
from reorient._numba import numba
from reorient.control.attitude import AttitudeReference, QPController
from reorient.errors import InvalidParameterError
from reorient.models.contracts import CompiledStep
from reorient.models.floating_kernel import momentum, state_derivative_in, workspace
from reorient.models.multibody import FloatingBaseDynamics
from reorient.models.stops import NO_STOP, JointStops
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
    nj = len(inner.joint_names)
    law = plant.input_law if isinstance(plant, JointStops) else np.tile(NO_STOP, (nj, 1))
    return CompiledStep(__name__, "floating", (inner.tree, np.ascontiguousarray(law, dtype=float),
                                               np.empty(nj), workspace(inner.tree)))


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
def floating_rhs(p: tuple, starts: np.ndarray, y: np.ndarray, u: np.ndarray,  # type: ignore[type-arg]
                 out: np.ndarray) -> None:
    """``x_dot`` of the plant inside its stops (:meth:`JointStops.forward_dynamics`); the state's
    blocks start at ``starts`` (:meth:`~reorient.models.contracts.StateLayout.starts`)."""
    tree, law, tau, work = p
    joints, rates = starts[1], starts[3]
    for k in range(u.shape[0]):
        tau[k] = u[k] + stop_torque_one(y[joints + k], y[rates + k], law[k, 0], law[k, 1],
                                        law[k, 2], law[k, 3])
    state_derivative_in(tree, starts, y, tau, work, out)


@numba.njit(cache=True)
def floating_momentum(p: tuple, starts: np.ndarray, x: np.ndarray,  # type: ignore[type-arg]
                      out: np.ndarray) -> None:
    """World-axes angular momentum of the state (:func:`~reorient.models.floating_kernel.momentum`)."""
    tree, _, _, work = p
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

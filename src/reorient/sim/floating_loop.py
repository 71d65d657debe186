"""A floating robot under the sampled QP controller, compiled end to end (numba).

:func:`simulate_qp` is :func:`reorient.simulate` of a
:class:`~reorient.models.multibody.FloatingBaseDynamics` plant (bare or inside its
:class:`~reorient.models.stops.JointStops`) under a :class:`~reorient.control.attitude.QPController`
with an :class:`~reorient.control.attitude.AttitudeReference`, sampled every ``control_period``,
as one compiled call: the same schedule (:class:`~reorient.sim.schedule.Schedule`), the same
sample-and-hold rule (:class:`~reorient.sim.hold.SampleHold` decides which samples are due), the
same RK4 step with the quaternion normalised after it, and the same controller step
(:func:`~reorient.control.attitude.reference_into` and
:func:`~reorient.control.attitude.control_step`, which the Python controller runs too). The plant
is the compiled tree of :mod:`reorient.models.floating_kernel` (Pinocchio's ABA to round-off)
plus the stop law on one branch at a time, each step cut where a stop's contact changes
(:func:`~reorient._kernels.scalar.stop_branch`; :mod:`reorient.models.stops`, "Steps cut at
contact", as the Python engine does). The result is the same
:class:`~reorient.sim.trajectory.Trajectory` with the drift guard applied; non-terminal event
crossings are not recorded (the states are). The controller is sampled (a ``control_period``
is required: the QP's horizon is its period).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from reorient._kernels.scalar import rk4_combine, rk4_stage, stop_branch, stop_mode
from reorient._numba import numba
from reorient.control.attitude import (
    _BODY_MODE,
    COUNTERS,
    AttitudeReference,
    QPController,
    control_step,
    reference_into,
)
from reorient.control.qp import BODY, STATUS_OK, _table_matrix, servo_coordinates, work_size
from reorient.errors import InvalidParameterError
from reorient.models.floating_kernel import momentum, state_derivative_in, workspace
from reorient.models.multibody import FloatingBaseDynamics
from reorient.models.stops import EVENT_TOL, MAX_EVENTS, NO_STOP, JointStops
from reorient.models.tree_kernel import TreeArrays, locked_inertia, tree_arrays
from reorient.rotation_kernels import quat_to_matrix_into
from reorient.sim.core import Status, Trajectory
from reorient.sim.hold import sample_times
from reorient.sim.loop import PlantEngine, Run, guard
from reorient.sim.schedule import Schedule, hold_period
from reorient.sim.trajectory import DRIFT_TOL

#: kernel exit codes beyond the QP's status codes
_NONFINITE_STATE = -1
#: the blocks of the state the loop reads, in order (StateLayout.floating)
_FLOATING_BLOCKS = ("quat", "joints", "omega", "rates")


@dataclass(frozen=True)
class LoopData:
    """Everything the compiled loop reads, from a plant and a :class:`QPController`
    (:meth:`from_controller`)."""

    plant_tree: TreeArrays
    qp_tree: TreeArrays
    table: np.ndarray
    use_table: bool
    consts: np.ndarray
    groups: np.ndarray
    servo_rows: np.ndarray
    motor_rows: np.ndarray
    clip: float
    stop_law: np.ndarray
    nwork: int
    niwork: int

    @classmethod
    def from_controller(cls, plant: FloatingBaseDynamics | JointStops, controller: QPController
                        ) -> LoopData:
        inner = plant.plant if isinstance(plant, JointStops) else plant
        if not isinstance(inner, FloatingBaseDynamics):
            raise InvalidParameterError("plant", type(plant).__name__, "a FloatingBaseDynamics "
                                        "(or JointStops around one)")
        if type(controller) is not QPController or type(controller.reference) is not AttitudeReference:
            raise InvalidParameterError("controller", type(controller).__name__, "a QPController "
                                        "with an AttitudeReference")
        qp = controller.qp
        tree, table = qp._tree, qp._coef
        if table is None and tree is None:
            raise InvalidParameterError("controller", type(qp.model).__name__, "a QP whose model "
                                        "is a rigid-body tree or the hybrid robot's table")
        if tree is None:  # the table serves; a one-body tree stands in for the unused argument
            tree = _placeholder_tree()
        law = (plant.input_law if isinstance(plant, JointStops)
               else np.tile(NO_STOP, (len(inner.joint_names), 1)))
        nw, niw = work_size(qp.n)
        return cls(inner.tree, tree, np.zeros((1, 1)) if table is None else table,
                   table is not None, qp._consts, qp._groups, controller.servo.rows,
                   controller.servo.motor_rows, controller.clip, law, nw, niw)


@functools.cache
def _placeholder_tree() -> TreeArrays:
    import pinocchio as pin

    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(1, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    return tree_arrays(model, [], [], [], pin.neutral(model))


@numba.njit(cache=True)
def _normalize(x: np.ndarray, start: int) -> None:
    """The quaternion block ``x[start:start + 4]`` back on the unit sphere
    (:meth:`FloatingBaseDynamics.normalize_state`)."""
    norm = math.sqrt(x[start] ** 2 + x[start + 1] ** 2 + x[start + 2] ** 2 + x[start + 3] ** 2)
    for a in range(start, start + 4):
        x[a] /= norm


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
def _loop(plant_tree: TreeArrays, qp_tree: TreeArrays, table: np.ndarray, use_table: bool,
          consts: np.ndarray, groups: np.ndarray, servo_rows: np.ndarray, motor_rows: np.ndarray,
          clip: float, law: np.ndarray, ref_row: np.ndarray, h_world: np.ndarray,
          starts: np.ndarray, times: np.ndarray, due: np.ndarray, x0: np.ndarray, nwork: int,
          niwork: int, X: np.ndarray, U: np.ndarray, H: np.ndarray, counts: np.ndarray,
          u_prev: np.ndarray, event_tol: float, max_events: int) -> tuple[int, int]:
    """The closed loop from ``x0`` over ``times``; fills ``X``, ``U``, ``H`` (samples),
    ``counts`` and the controller's last command ``u_prev``; returns ``(code, k)``: ``code`` 0
    for a complete run, a QP status (the state of sample ``k`` written, not its input) or
    :data:`_NONFINITE_STATE` at sample ``k``. The state's blocks (quaternion, joints, body rate,
    joint rates) start at ``starts`` (:meth:`~reorient.models.contracts.StateLayout.starts`)."""
    nx, nj = x0.shape[0], U.shape[1]
    quat, joints, omega, rates, end = starts[0], starts[1], starts[2], starts[3], starts[4]
    work = workspace(plant_tree)
    qp_work, qp_iwork = np.empty(nwork), np.empty(niwork, np.int64)
    R, R3 = np.empty((3, 3)), np.empty((3, 3))
    theta, ref, h_body = np.empty(3), np.empty(3), np.empty(3)
    n_qp = u_prev.shape[0]
    phi, phi_dot = np.empty(n_qp), np.empty(n_qp)
    req, u = np.empty(nj), np.zeros(nj)
    qp_out, tau = np.empty(2 * n_qp), np.empty(nj)
    k1, k2, k3, k4, y = (np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx))
    trial, modes, probe = np.empty(nx), np.zeros(nj, np.int64), np.zeros(nj, np.int64)
    x = x0.copy()
    _normalize(x, quat)
    T = times.shape[0]
    for k in range(T):
        t = times[k]
        X[k] = x
        if due[k]:
            quat_to_matrix_into(x[quat:joints], R)
            mode = reference_into(ref_row, t, R, theta, ref, R3)
            if mode == BODY:
                counts[_BODY_MODE] += 1
            servo_coordinates(servo_rows, x[joints:omega], x[rates:end], phi, phi_dot)
            for a in range(3):
                h_body[a] = R[0, a] * h_world[0] + R[1, a] * h_world[1] + R[2, a] * h_world[2]
            M = _table_matrix(table, phi[0], phi[1]) if use_table else locked_inertia(qp_tree, phi)
            status = control_step(M, consts, groups, mode, theta, ref, h_body, phi, phi_dot,
                                  x[rates:end], servo_rows, motor_rows, clip, u_prev, counts, req, u,
                                  qp_out, qp_work, qp_iwork)
            if status != STATUS_OK:
                return status, k
        U[k] = u
        H[k] = momentum(plant_tree, x[quat:joints], x[joints:omega], x[omega:rates], x[rates:end],
                        work)
        if k == T - 1:
            break
        if not _step(plant_tree, starts, x, u, law, times[k + 1] - t, tau, work, k1, k2, k3, k4,
                     y, trial, modes, probe, event_tol, max_events):
            return _NONFINITE_STATE, k + 1
    return STATUS_OK, T - 1


def simulate_qp(plant: FloatingBaseDynamics | JointStops, controller: QPController,
                x0: Sequence[float] | np.ndarray, t_final: float, dt: float,
                control_period: float, drift_tol: float = DRIFT_TOL) -> Trajectory:
    """:func:`reorient.simulate` of ``plant`` under ``controller`` sampled every
    ``control_period`` (module docstring), compiled. A QP step that fails raises the typed
    error the Python controller raises there; a non-finite state ends the run
    :attr:`Status.FAILED`. The controller must be built for this plant (its layout and joints)."""
    data = LoopData.from_controller(plant, controller)
    engine = PlantEngine(plant)
    if tuple(controller.layout.names) != tuple(engine.state_names):
        raise InvalidParameterError("controller", "its state layout", f"the plant's state "
                                    f"{tuple(engine.state_names)}")
    if controller.servo.n_joints != len(plant.input_names):
        raise InvalidParameterError("controller", f"a servo of {controller.servo.n_joints} joints",
                                    f"one of the plant's {len(plant.input_names)} joints")
    h_world = np.asarray(controller.h_world, dtype=float)
    if h_world.shape != (3,) or not np.all(np.isfinite(h_world)):
        raise InvalidParameterError("controller.h_world", controller.h_world,
                                    "a finite world-frame momentum (3,)")
    x = np.array(x0, dtype=float)
    if x.shape != (len(engine.state_names),) or not np.all(np.isfinite(x)):
        raise InvalidParameterError("x0", x0, f"{len(engine.state_names)} finite numbers")
    if control_period is None:  # the QP's horizon is its period; a continuous law is not compiled
        raise InvalidParameterError("control_period", None, "a sampling period (s), a whole "
                                    "multiple of dt (use reorient.simulate for a continuous law)")
    if tuple(b for b, _ in controller.layout.blocks) != _FLOATING_BLOCKS:
        raise InvalidParameterError("controller.layout", controller.layout.blocks,
                                    f"the floating layout's blocks {_FLOATING_BLOCKS}")
    starts = controller.layout.starts()
    times = Schedule.uniform(t_final, dt).times
    due = sample_times(times, hold_period(control_period, dt))
    T, nj = len(times), len(plant.input_names)
    X, U, H = np.empty((T, len(x))), np.empty((T, nj)), np.empty((T, 3))
    counts, u_prev = np.zeros(len(COUNTERS), np.int64), np.zeros(controller.qp.n)
    d = data
    code, k = _loop(d.plant_tree, d.qp_tree, d.table, d.use_table, d.consts, d.groups,
                    d.servo_rows, d.motor_rows, d.clip, d.stop_law, controller.reference.row,
                    h_world, starts, times, due, x, d.nwork, d.niwork, X, U, H, counts, u_prev,
                    EVENT_TOL, MAX_EVENTS)
    controller.counts[:] = counts
    status, detail, end = Status.COMPLETED, "", T
    if code == _NONFINITE_STATE:
        status, end, detail = Status.FAILED, k, f"non-finite state at t = {times[k]:.6g} s"
    elif code != STATUS_OK:  # the Python controller raises its typed error at this very sample
        controller.u_prev = u_prev
        controller(float(times[k]), X[k])
        status, end, detail = Status.FAILED, k, f"QP step status {code} at t = {times[k]:.6g} s"
    run = Run(times[:end], X[:end], U[:end], H[:end], status, (), detail)
    return guard(engine, run, dt, drift_tol, "flag")

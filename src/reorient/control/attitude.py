"""Sampled attitude controller of a floating robot: a reference, the QP and the group servo.

:class:`AttitudeReference` is the attitude the body should have: a minimum-jerk ZYX stroke
from the initial attitude ``theta_0`` to the target over ``duration`` (held after), tracked
with feedback gain ``K`` (1/s). Away from gimbal lock the QP tracks ZYX Euler rates,
``theta_dot_ref = theta_dot_d + K wrap(theta_d - theta)`` (:func:`~reorient.control.qp.reference_rate`);
within :data:`SWITCH_COS` of pitch ±pi/2, where ``Q(theta)^-1`` and the Euler error lose
meaning, it tracks the body angular velocity

    omega_ref = K log(R^T R_d) + R^T R_d Q(theta_d) theta_dot_d

(attitude error on SO(3), :func:`~reorient.rotations.rotation_log`, plus the reference's own
body rate carried into the current body frame), which is regular at every attitude.

:class:`QPController` runs on any plant with the floating layout ``[quat, joints, omega,
rates]`` (:class:`~reorient.models.multibody.FloatingBaseDynamics`, MuJoCo's
:class:`~reorient.sim.mujoco_engine.FloatingTree`): at each sample it reads the attitude, the
group coordinates (:class:`~reorient.control.qp.GroupServo`), forms the reference, solves the
QP (:class:`~reorient.control.qp.ReorientationQP`) and turns the rates into joint torques with
the QP's own servo law. It never gives up mid-flight: a step whose torque rows leave no command
is re-solved without them (``relaxed``); a coordinate past its stop by more than the QP's
tolerance is driven back (``beyond_stop``); a step with no command even then holds the
previous one (``held``). Every run starts with :meth:`QPController.reset` (no previous command,
counters at zero), so a replay of the recorded states reproduces the commands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reorient._kernels.scalar import horner
from reorient._numba import numba
from reorient._validate import positive, typed_fields
from reorient.control.qp import (
    BODY,
    EULER,
    HORIZON,
    STATUS_BEYOND_STOP,
    STATUS_NO_COMMON_POINT,
    STATUS_OK,
    GroupServo,
    ReorientationQP,
    _reduced_terms_into,
    _table_matrix,
    _tick,
    reference_rate_one,
    servo_coordinates,
    servo_torques,
)
from reorient.control.quintic import Quintic
from reorient.errors import InvalidParameterError
from reorient.models.contracts import CompiledStep, StateLayout
from reorient.models.tree_kernel import locked_inertia, placeholder_tree
from reorient.rotation_kernels import (
    euler_rate,
    euler_to_matrix_into,
    matrix_to_euler,
    matrix_to_quat_into,
    quat_to_log,
    quat_to_matrix_into,
    wrap_angle,
)
from reorient.rotations import quat_to_matrix

#: below this ``|cos(pitch)|`` (pitch within ~5.7 deg of ±90 deg) the QP tracks body rates
SWITCH_COS = 0.1
#: a servo torque beyond its motor band by more than this fraction of the torque limit counts
#: as clipped (round-off of the QP's band rows is far below it)
CLIP_TOL = 1e-9
#: the counters of :class:`QPController`, in the order of its compiled step's ``counts``
COUNTERS = ("relaxed", "clipped", "beyond stop", "held", "body-rate mode")
_RELAXED, _CLIPPED, _BEYOND, _HELD, _BODY_MODE = range(5)
#: layout of :attr:`AttitudeReference.row`: theta0 (3), delta (3), duration, gain, the
#: progress quintic's position (6) and velocity (5) coefficients
REFERENCE_WIDTH = 19

_jit = numba.njit(cache=True)


@dataclass(frozen=True)
class AttitudeReference:
    """Minimum-jerk ZYX stroke from ``theta0`` to ``theta_target`` over ``duration`` (s), with
    attitude feedback ``gain`` (1/s); the module docstring gives both forms of the reference."""

    theta0: np.ndarray
    theta_target: np.ndarray
    duration: float
    gain: float

    def __post_init__(self) -> None:
        typed_fields(self)
        for name in ("theta0", "theta_target"):
            v = np.array(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise InvalidParameterError(name, getattr(self, name), "finite [yaw, pitch, roll] (rad)")
            object.__setattr__(self, name, v)
        positive("duration", self.duration)
        positive("gain", self.gain)
        delta = np.array([wrap_angle(float(d)) for d in self.theta_target - self.theta0])
        a = Quintic.rest_to_rest(self.duration, 0.0, 1.0).coefficients
        object.__setattr__(self, "_row", np.array([*self.theta0, *delta, self.duration, self.gain,
                                                   *a, *(a[1:] * np.arange(1, 6))]))

    @property
    def row(self) -> np.ndarray:
        """The reference as the compiled step's parameter row (:data:`REFERENCE_WIDTH`)."""
        return self._row  # type: ignore[attr-defined,no-any-return]

    def __call__(self, t: float, R: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
        """``(mode, theta, ref)`` at time ``t`` for the body attitude ``R``: ``mode`` is the
        QP's :data:`EULER` (``ref`` Euler rates) or :data:`BODY` (``ref`` = ``omega_ref``)."""
        theta, ref, work = np.empty(3), np.empty(3), np.empty((3, 3))
        mode = reference_into(self.row, float(t), np.ascontiguousarray(R, dtype=float), theta, ref,
                              work)
        return int(mode), theta, ref


@_jit
def reference_into(p: np.ndarray, t: float, R: np.ndarray, theta: np.ndarray, ref: np.ndarray,
                   work: np.ndarray) -> int:
    """:meth:`AttitudeReference.__call__` with its :attr:`~AttitudeReference.row` ``p``: writes
    the ZYX angles of ``R`` into ``theta`` and the reference into ``ref``, returns the mode.
    The progress ``s(t)`` is the rest-to-rest quintic (held at its ends, as :class:`Quintic`);
    ``theta_d = theta_0 + s delta``, ``theta_dot_d = s_dot delta``; Euler mode
    ``ref = theta_dot_d + K wrap(theta_d - theta)`` (:func:`~reorient.control.qp.reference_rate`),
    body mode ``K log(R^T R_d) + R^T R_d Q(theta_d) theta_dot_d``. ``work`` is (3, 3) scratch."""
    yaw, pitch, roll = matrix_to_euler(R)
    theta[0], theta[1], theta[2] = yaw, pitch, roll
    duration, gain = p[6], p[7]
    if t < 0.0:
        s, ds = 0.0, 0.0
    elif t > duration:
        s, ds = 1.0, 0.0
    else:
        s, ds = horner(p, 8, 6, t), horner(p, 14, 5, t)
    if abs(math.cos(pitch)) >= SWITCH_COS:
        for a in range(3):
            ref[a] = reference_rate_one(theta[a], p[a] + s * p[3 + a], ds * p[3 + a], gain)
        return EULER
    rates = np.empty(3)
    for a in range(3):
        rates[a] = ds * p[3 + a]
    euler_to_matrix_into(p[0] + s * p[3], p[1] + s * p[4], p[2] + s * p[5], work)
    wd = euler_rate(p[1] + s * p[4], p[2] + s * p[5], rates)
    err = np.empty((3, 3))  # R_err = R^T R_d
    for i in range(3):
        for j in range(3):
            err[i, j] = R[0, i] * work[0, j] + R[1, i] * work[1, j] + R[2, i] * work[2, j]
    q = np.empty(4)
    matrix_to_quat_into(err, q)
    quat_to_log(q, ref)
    for i in range(3):
        ref[i] = gain * ref[i] + err[i, 0] * wd[0] + err[i, 1] * wd[1] + err[i, 2] * wd[2]
    return BODY


@_jit
def control_step(M: np.ndarray, consts: np.ndarray, groups: np.ndarray, mode: int,
                 theta: np.ndarray, ref: np.ndarray, h_body: np.ndarray, phi: np.ndarray,
                 phi_dot: np.ndarray, rates: np.ndarray, servo_rows: np.ndarray,
                 motor_rows: np.ndarray, clip: float, u_prev: np.ndarray, counts: np.ndarray,
                 requested: np.ndarray, applied: np.ndarray, qp_out: np.ndarray,
                 work: np.ndarray, iwork: np.ndarray) -> int:
    """One sample of :class:`QPController` after its reference: the QP step (:func:`_tick` on
    the locked inertia ``M`` at ``phi``), re-solved without torque rows if it has no command
    (``relaxed``), the previous command held if it still has none (``held``, with the servo law
    ``M_red (u - phi_dot) / T``), ``beyond stop`` counted, and the group servo's joint torques
    (:func:`~reorient.control.qp.servo_torques`) in ``requested`` / ``applied`` (``clipped``
    when they differ by more than ``clip``). ``u_prev`` becomes the command and ``counts``
    (:data:`COUNTERS`) is advanced; a status other than OK, beyond-stop or no-common-point is
    returned at once with nothing changed (the caller raises)."""
    n = phi.shape[0]
    status = _tick(M, consts, groups, mode, theta[1], theta[2], ref, h_body, phi, phi_dot, u_prev,
                   False, qp_out, work, iwork)
    if status == STATUS_NO_COMMON_POINT:
        counts[_RELAXED] += 1
        status = _tick(M, consts, groups, mode, theta[1], theta[2], ref, h_body, phi, phi_dot,
                       u_prev, True, qp_out, work, iwork)
    if status == STATUS_NO_COMMON_POINT:
        counts[_HELD] += 1
        Jw, c, M_red = np.empty((3, n)), np.empty(3), np.empty((n, n))
        _reduced_terms_into(M, np.zeros(3), Jw, c, M_red)
        for i in range(n):
            qp_out[i] = u_prev[i]
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += M_red[i, j] / consts[HORIZON] * (u_prev[j] - phi_dot[j])
            qp_out[n + i] = acc
    elif status == STATUS_BEYOND_STOP:
        counts[_BEYOND] += 1
    elif status != STATUS_OK:
        return status
    for i in range(n):
        u_prev[i] = qp_out[i]
    servo_torques(servo_rows, motor_rows, qp_out[n:], rates, requested, applied)
    for k in range(applied.shape[0]):
        if abs(applied[k] - requested[k]) > clip:
            counts[_CLIPPED] += 1
            break
    return STATUS_OK


@_jit
def qp_step(c: tuple, t: float, x: np.ndarray, starts: np.ndarray,  # type: ignore[type-arg]
            u: np.ndarray) -> int:
    """:class:`QPController`'s compiled step (:class:`~reorient.models.contracts.CompiledStep`
    of :meth:`QPController.compiled_step`): the attitude and reference
    (:func:`reference_into`), the group coordinates, the body-frame momentum, the locked inertia
    (the hybrid table or the tree kernel) and :func:`control_step`, whose joint torques land in
    ``u``; a status other than OK ends the run (the Python controller raises there)."""
    (tree, table, use_table, consts, groups, servo_rows, motor_rows, clip, ref_row, h_world,
     counts, u_prev, R, R3, theta, ref, h_body, phi, phi_dot, req, qp_out, work, iwork) = c
    quat, joints, omega, rates, end = starts[0], starts[1], starts[2], starts[3], starts[4]
    quat_to_matrix_into(x[quat:joints], R)
    mode = reference_into(ref_row, t, R, theta, ref, R3)
    if mode == BODY:
        counts[_BODY_MODE] += 1
    servo_coordinates(servo_rows, x[joints:omega], x[rates:end], phi, phi_dot)
    for a in range(3):
        h_body[a] = R[0, a] * h_world[0] + R[1, a] * h_world[1] + R[2, a] * h_world[2]
    M = _table_matrix(table, phi[0], phi[1]) if use_table else locked_inertia(tree, phi)
    return control_step(M, consts, groups, mode, theta, ref, h_body, phi, phi_dot, x[rates:end],
                        servo_rows, motor_rows, clip, u_prev, counts, req, u, qp_out, work, iwork)


class QPController:
    """Sampled QP + group servo on a floating plant (module docstring); call as
    ``controller(t, x) -> joint torques`` with the plant's state ``x``. Everything after the
    reference is one compiled call (:func:`control_step`, which a compiled fall also runs)."""

    def __init__(self, layout: StateLayout, qp: ReorientationQP, servo: GroupServo,
                 reference: AttitudeReference, h_world: np.ndarray) -> None:
        if len(servo.joints) != qp.n:
            raise InvalidParameterError("servo", len(servo.joints), f"{qp.n} groups, one per "
                                        "QP coordinate")
        self.layout, self.qp, self.servo, self.reference = layout, qp, servo, reference
        self.h_world = np.asarray(h_world, dtype=float)
        #: a requested torque further than this from the applied one counts as clipped (N m)
        self.clip = CLIP_TOL * max((m.torque_limit for m in servo.motors if m is not None),
                                   default=np.inf)
        self._requested, self._applied = np.empty(servo.n_joints), np.empty(servo.n_joints)
        self._qp_out = np.empty(2 * qp.n)
        #: the step's workspace (data), this controller's own: two controllers on one QP
        #: model never share scratch
        self._work, self._iwork = qp.workspace()
        self.reset()

    def reset(self) -> None:
        """Back to the state before a run: no previous command, counters at zero (every run
        calls it first: :func:`reorient.sim.hold.reset_controller`)."""
        self.u_prev = np.zeros(self.qp.n)
        self.counts = np.zeros(len(COUNTERS), np.int64)

    def compiled_step(self) -> CompiledStep:
        """The compiled step :func:`qp_step` and its data (fresh counters and previous command;
        :meth:`after_compiled` reads them back): the reference must be an
        :class:`AttitudeReference` and the QP's model the hybrid table or a rigid-body tree."""
        if type(self.reference) is not AttitudeReference:
            raise InvalidParameterError("controller", type(self).__name__, "a QPController "
                                        "with an AttitudeReference")
        qp = self.qp
        tree, table = qp._tree, qp._coef
        if table is None and tree is None:
            raise InvalidParameterError("controller", type(qp.model).__name__, "a QP whose model "
                                        "is a rigid-body tree or the hybrid robot's table")
        h_world = np.asarray(self.h_world, dtype=float)
        if h_world.shape != (3,) or not np.all(np.isfinite(h_world)):
            raise InvalidParameterError("controller.h_world", self.h_world,
                                        "a finite world-frame momentum (3,)")
        n, nj = qp.n, self.servo.n_joints
        work, iwork = qp.workspace()
        data = (placeholder_tree() if tree is None else tree,
                np.zeros((1, 1)) if table is None else table, table is not None, qp._consts,
                qp._groups, self.servo.rows, self.servo.motor_rows, self.clip, self.reference.row,
                np.ascontiguousarray(h_world), np.zeros(len(COUNTERS), np.int64), np.zeros(n),
                np.empty((3, 3)), np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3),
                np.empty(n), np.empty(n), np.empty(nj), np.empty(2 * n), work, iwork)
        return CompiledStep(__name__, "qp_step", data)

    def after_compiled(self, step: CompiledStep) -> None:
        """Read a compiled run's counters and last command back (:meth:`compiled_step`)."""
        self.counts[:] = step.data[10]
        self.u_prev = step.data[11].copy()

    @property
    def counters(self) -> dict[str, int]:
        """Control steps that were relaxed, clipped, past a stop, held, in body-rate mode."""
        return dict(zip(COUNTERS, (int(c) for c in self.counts), strict=True))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        quat, joints, _, rates = self.layout.split(np.asarray(x, dtype=float))
        R = quat_to_matrix(quat)
        mode, theta, ref = self.reference(t, R)
        self.counts[_BODY_MODE] += mode == BODY
        phi, phi_dot = self.servo.coordinates(joints, rates)
        h_body = R.T @ self.h_world
        qp = self.qp
        status = control_step(qp.mass_matrix(phi), qp._consts, qp._groups, int(mode),
                              np.asarray(theta, dtype=float), np.asarray(ref, dtype=float),
                              h_body, phi, phi_dot, np.ascontiguousarray(rates), self.servo.rows,
                              self.servo.motor_rows, self.clip, self.u_prev, self.counts,
                              self._requested, self._applied, self._qp_out, self._work,
                              self._iwork)
        if status != STATUS_OK:
            raise qp.error(status, theta, phi, phi_dot, ref, h_body, self.u_prev, mode=mode)
        return self._applied.copy()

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
previous one (``held``). The counters restart at ``t = 0`` so a replay of the recorded states
reproduces the commands.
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
    STATUS_BEYOND_STOP,
    STATUS_NO_COMMON_POINT,
    STATUS_OK,
    GroupServo,
    ReorientationQP,
    _reduced_terms_into,
    _tick,
    reference_rate_one,
    servo_torques,
)
from reorient.control.quintic import Quintic
from reorient.errors import InvalidParameterError
from reorient.models.contracts import StateLayout
from reorient.rotation_kernels import (
    euler_rate,
    euler_to_matrix_into,
    matrix_to_euler,
    matrix_to_quat_into,
    quat_to_log,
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
                acc += M_red[i, j] / consts[4] * (u_prev[j] - phi_dot[j])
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
        self._reset()

    def _reset(self) -> None:
        self.u_prev = np.zeros(self.qp.n)
        self.counts = np.zeros(len(COUNTERS), np.int64)

    @property
    def counters(self) -> dict[str, int]:
        """Control steps that were relaxed, clipped, past a stop, held, in body-rate mode."""
        return dict(zip(COUNTERS, (int(c) for c in self.counts), strict=True))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if t == 0.0:
            self._reset()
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
                              self._requested, self._applied, self._qp_out, qp._work, qp._iwork)
        if status != STATUS_OK:
            raise qp.error(status, theta, phi, phi_dot, ref, h_body, self.u_prev, mode=mode)
        return self._applied.copy()

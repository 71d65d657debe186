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

from dataclasses import dataclass

import numpy as np

from reorient._validate import positive
from reorient.control.qp import (
    BODY,
    EULER,
    STATUS_BEYOND_STOP,
    STATUS_NO_COMMON_POINT,
    STATUS_OK,
    GroupServo,
    ReorientationQP,
    reference_rate,
)
from reorient.control.quintic import Quintic
from reorient.errors import InvalidParameterError
from reorient.models.contracts import StateLayout
from reorient.rotations import (
    euler_rate_map,
    euler_to_matrix,
    matrix_to_euler,
    quat_to_matrix,
    rotation_log,
    wrap_angle,
)

#: below this ``|cos(pitch)|`` (pitch within ~5.7 deg of ±90 deg) the QP tracks body rates
SWITCH_COS = 0.1
#: a servo torque beyond its motor band by more than this fraction of the torque limit counts
#: as clipped (round-off of the QP's band rows is far below it)
CLIP_TOL = 1e-9


@dataclass(frozen=True)
class AttitudeReference:
    """Minimum-jerk ZYX stroke from ``theta0`` to ``theta_target`` over ``duration`` (s), with
    attitude feedback ``gain`` (1/s); the module docstring gives both forms of the reference."""

    theta0: np.ndarray
    theta_target: np.ndarray
    duration: float
    gain: float

    def __post_init__(self) -> None:
        for name in ("theta0", "theta_target"):
            v = np.array(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise InvalidParameterError(name, getattr(self, name), "finite [yaw, pitch, roll] (rad)")
            object.__setattr__(self, name, v)
        positive("duration", self.duration)
        positive("gain", self.gain)
        object.__setattr__(self, "_delta", wrap_angle(self.theta_target - self.theta0))
        object.__setattr__(self, "_progress", Quintic.rest_to_rest(self.duration, 0.0, 1.0))

    def __call__(self, t: float, R: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
        """``(mode, theta, ref)`` at time ``t`` for the body attitude ``R``: ``mode`` is the
        QP's :data:`EULER` (``ref`` Euler rates) or :data:`BODY` (``ref`` = ``omega_ref``)."""
        theta = matrix_to_euler(R)
        s, ds, _ = self._progress(t)  # type: ignore[attr-defined]
        delta = self._delta  # type: ignore[attr-defined]
        theta_d, theta_dot_d = self.theta0 + s * delta, ds * delta
        if abs(np.cos(theta[1])) >= SWITCH_COS:
            return EULER, theta, reference_rate(theta, theta_d, theta_dot_d, self.gain)
        R_err = R.T @ euler_to_matrix(theta_d)
        omega_d = euler_rate_map(theta_d, check=False) @ theta_dot_d
        return BODY, theta, self.gain * rotation_log(R_err) + R_err @ omega_d


class QPController:
    """Sampled QP + group servo on a floating plant (module docstring); call as
    ``controller(t, x) -> joint torques`` with the plant's state ``x``."""

    def __init__(self, layout: StateLayout, qp: ReorientationQP, servo: GroupServo,
                 reference: AttitudeReference, h_world: np.ndarray) -> None:
        if len(servo.joints) != qp.n:
            raise InvalidParameterError("servo", len(servo.joints), f"{qp.n} groups, one per "
                                        "QP coordinate")
        self.layout, self.qp, self.servo, self.reference = layout, qp, servo, reference
        self.h_world = np.asarray(h_world, dtype=float)
        #: a requested torque further than this from the applied one counts as clipped (N m)
        self._clip = CLIP_TOL * max((m.torque_limit for m in servo.motors if m is not None),
                                    default=np.inf)
        self._reset()

    def _reset(self) -> None:
        self.u_prev = np.zeros(self.qp.n)
        self.relaxed = self.clipped = self.beyond_stop = self.held = self.body_mode = 0

    @property
    def counters(self) -> dict[str, int]:
        """Control steps that were relaxed, clipped, past a stop, held, in body-rate mode."""
        return {"relaxed": self.relaxed, "clipped": self.clipped, "beyond stop": self.beyond_stop,
                "held": self.held, "body-rate mode": self.body_mode}

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if t == 0.0:
            self._reset()
        quat, joints, _, rates = self.layout.split(np.asarray(x, dtype=float))
        R = quat_to_matrix(quat)
        mode, theta, ref = self.reference(t, R)
        self.body_mode += mode == BODY
        phi, phi_dot = self.servo.coordinates(joints, rates)
        h_body = R.T @ self.h_world
        u, tau, status = self.qp.tick(theta, phi, phi_dot, ref, h_body, self.u_prev, mode=mode)
        if status == STATUS_NO_COMMON_POINT:
            self.relaxed += 1
            u, tau, status = self.qp.tick(theta, phi, phi_dot, ref, h_body, self.u_prev,
                                          relax_torque=True, mode=mode)
        if status == STATUS_NO_COMMON_POINT:
            self.held += 1
            u = self.u_prev.copy()
            tau = self.qp.servo_gain(phi) @ (u - phi_dot)
        elif status == STATUS_BEYOND_STOP:
            self.beyond_stop += 1
        elif status != STATUS_OK:
            raise self.qp.error(status, theta, phi, phi_dot, ref, h_body, self.u_prev, mode=mode)
        self.u_prev = u
        requested, applied = self.servo.command(tau, rates)
        if np.any(np.abs(applied - requested) > self._clip):
            self.clipped += 1
        return applied

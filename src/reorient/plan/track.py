"""Executing a plan: a planar plan's torque as feedforward plus a joint PD on its reference,
through the motor (:class:`PlanarTracker`); a spatial plan as the attitude reference of the
n-group QP (:class:`PlanReference`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reorient._validate import nonnegative, positive, typed_fields
from reorient.control._planar import Q_DOT, Q
from reorient.control.qp import BODY
from reorient.motor import Motor
from reorient.plan.result import Plan, shape_layout
from reorient.rotations import matrix_to_euler, quat_to_matrix, rotation_log


@dataclass(frozen=True)
class PlanarTracker:
    """``tau = sat(tau_plan(t) + kp (q_plan(t) - q) + kd (q_dot_plan(t) - q_dot))``, saturated by
    :meth:`Motor.saturate` at the joint speed; after ``T`` the plan's final point is the
    reference and the feedforward is zero (the plan ends at rest). ``kp`` (N m/rad), ``kd`` (N m s/rad) >= 0.
    A controller ``u = tracker(t, x)`` for :func:`reorient.simulate` or MuJoCo's engines, on
    the planar state ``[theta, q, theta_dot, q_dot]``. At zero momentum the body angle is a
    function of the shape (the planar tail paper, eq. (7)), so tracking ``q`` tracks ``theta``.
    """

    plan: Plan
    motor: Motor
    kp: float
    kd: float

    def __post_init__(self) -> None:
        typed_fields(self)
        nonnegative("kp", self.kp)
        nonnegative("kd", self.kd)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        ref, u = self.plan.sample(t)
        feedforward = u[0, 0] if t <= self.plan.duration else 0.0
        tau = feedforward + self.kp * (ref[0, Q] - x[Q]) + self.kd * (ref[0, Q_DOT] - x[Q_DOT])
        return np.atleast_1d(self.motor.saturate(tau, x[Q_DOT]))


@dataclass(frozen=True)
class PlanReference:
    """A spatial plan as the attitude reference of :class:`~reorient.control.attitude.QPController`
    (in place of its minimum-jerk :class:`~reorient.control.attitude.AttitudeReference`): always
    in body-rate mode, ``omega_ref = K log(R^T R_d) + R^T R_d omega_d`` with ``R_d`` the plan's
    attitude and ``omega_d = -A^-1 B phi_dot`` its body rate
    (:meth:`~reorient.models.contracts.ReducedModel.body_rate` of ``model``, at the plan's
    momentum ``h_x, h_y, h_z`` when it has one, else zero: ``A^-1 (R_d^T h - B phi_dot)``) on
    the plan's interpolants; after ``T`` the final attitude is held (``omega_d = 0``).
    ``gain`` ``K`` (1/s) > 0."""

    plan: Plan
    model: object
    gain: float

    def __post_init__(self) -> None:
        typed_fields(self)
        positive("gain", self.gain)

    def __call__(self, t: float, R: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
        n = len(self.plan.input_names)
        x, _ = self.plan.sample(min(t, self.plan.duration))
        momentum = "h_x" in self.plan.state_names
        L = shape_layout(n, momentum)
        R_d = quat_to_matrix(x[0, L.slice("quat")])
        h = x[0, L.slice("momentum")] if momentum else None
        omega_d = (np.zeros(3) if t >= self.plan.duration
                   else self.model.body_rate(R_d, x[0, L.slice("shape")], x[0, L.slice("rates")], h))
        R_err = R.T @ R_d
        return BODY, matrix_to_euler(R), self.gain * rotation_log(R_err) + R_err @ omega_d

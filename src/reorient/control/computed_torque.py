"""Computed-torque joint control for the wheeled biped (the wheeled biped appendix), with motor limits.

One law serves stance and flight: ``tau = M (q_dd_ref + kd (q_d_ref - q_d) + kp (q_ref - q)) + h``
with the joint-space ``(M, h)`` of the model at hand (prescribed base: the seed's ``M`` and
``C + G a``; flight: the base-eliminated :meth:`FlightModel.reduced_dynamics`), then each
torque clipped to its motor's torque-speed band (:meth:`reorient.motor.Motor.saturate`,
at the joint's relative speed).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from reorient._validate import finite, positive, real_array, typed_fields
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.models.biped import BaseMotion, FlightModel, StanceModel, WheeledBipedSagittal
from reorient.motor import Motor

#: ``t -> (q_ref, q_dot_ref, q_ddot_ref)``, each (3,)
JointReference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def computed_torque(mass: np.ndarray, bias: np.ndarray, q: np.ndarray, q_dot: np.ndarray,
                    reference: tuple[np.ndarray, np.ndarray, np.ndarray], kp: float,
                    kd: float) -> np.ndarray:
    """``tau = M (q_dd_r + kd (q_d_r - q_d) + kp (q_r - q)) + h`` (N m); every array by shape
    (``n`` joints: ``mass`` (n, n), the others (n,)) and dtype, the gains finite."""
    mass = real_array("mass", mass)
    if mass.ndim != 2 or mass.shape[0] != mass.shape[1]:
        raise InvalidParameterError("mass", mass.shape, "a square matrix (n joints)")
    n = len(mass)
    if isinstance(reference, str | bytes) or not isinstance(reference, tuple | list) or len(reference) != 3:
        raise InvalidTypeError("reference", reference, "(q_ref, q_dot_ref, q_ddot_ref)")
    q_r, qd_r, qdd_r = (real_array(f"reference[{i}]", r, (n,)) for i, r in enumerate(reference))
    bias, q, q_dot = (real_array(k, v, (n,)) for k, v in (("bias", bias), ("q", q), ("q_dot", q_dot)))
    kp, kd = finite("kp", kp), finite("kd", kd)
    return mass @ (qdd_r + kd * (qd_r - q_dot) + kp * (q_r - q)) + bias


def saturate(motors: Sequence[Motor], tau: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
    """Clip each joint torque to its motor's band at the joint speed."""
    if isinstance(motors, str | bytes) or not isinstance(motors, Sequence) or not all(
            isinstance(m, Motor) for m in motors):
        raise InvalidTypeError("motors", motors, "a sequence of Motor, one per joint")
    n = len(motors)
    tau, q_dot = real_array("tau", tau, (n,)), real_array("q_dot", q_dot, (n,))
    if not np.all(np.isfinite(q_dot)):  # a torque band at an unknown speed is no band
        raise InvalidParameterError("q_dot", q_dot, "finite joint speeds (rad/s)")
    return np.array([float(m.saturate(t, w)) for m, t, w in zip(motors, tau, q_dot, strict=True)])


def _gains(kp: float, kd: float, motors: Sequence[Motor]) -> None:
    positive("kp", kp)
    positive("kd", kd)
    if len(motors) != 3:
        raise InvalidParameterError("motors", motors, "three Motor (wheel, knee, hip)")


@dataclass(frozen=True)
class StanceController:
    """Hold the link pitches (torso included) while the base moves as prescribed.

    The reference keeps the absolute pitches ``posture = (phi1, phi2, phi3)`` fixed, so
    ``q_ref = (phi1 - theta0(t), phi2 - phi1, phi3 - phi2)``: the wheel motor counter-turns
    the rolling wheel. Returns the saturated joint torques of
    :class:`reorient.models.biped.StanceModel` (state ``[q, q_dot, t]``).
    """

    biped: WheeledBipedSagittal
    base: BaseMotion
    motors: tuple[Motor, Motor, Motor]
    posture: tuple[float, float, float]
    kp: float = 400.0
    kd: float = 40.0

    def __post_init__(self) -> None:
        typed_fields(self)
        _gains(self.kp, self.kd, self.motors)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        theta0, theta0_dot, a = self.base(t)
        phi = np.asarray(self.posture, dtype=float)
        q_r = np.diff(np.concatenate([[theta0], phi]))
        return q_r, np.array([-theta0_dot, 0.0, 0.0]), np.array([-a[2], 0.0, 0.0])

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        theta0, theta0_dot, a = self.base(t)
        q, q_dot, _ = StanceModel.layout.split(x)
        # M and C + G a at the measured state
        mass, bias = self.biped.joint_terms(q, q_dot, theta0, theta0_dot, a)
        tau = computed_torque(mass, bias, q, q_dot, self.reference(t), self.kp, self.kd)
        return saturate(self.motors, tau, q_dot)


@dataclass(frozen=True)
class FlightController:
    """Track joint references in flight (base free), torques limited by the motors."""

    model: FlightModel
    reference: JointReference
    motors: tuple[Motor, Motor, Motor]
    kp: float = 400.0
    kd: float = 40.0

    def __post_init__(self) -> None:
        typed_fields(self)
        _gains(self.kp, self.kd, self.motors)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        mass, bias = self.model.reduced_dynamics(x)
        q, q_dot = x[3:6], x[9:]
        tau = computed_torque(mass, bias, q, q_dot, self.reference(t), self.kp, self.kd)
        return saturate(self.motors, tau, q_dot)


__all__ = ["FlightController", "JointReference", "StanceController", "computed_torque",
           "saturate"]

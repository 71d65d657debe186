"""Balance on the ground, posture control in flight and a compliant landing for the wheeled biped.

* :func:`lqr_gain`: the continuous-time LQR ``u = -K x`` of a
  :class:`~reorient.models.biped_ground.Linearization` (``A^T P + P A - P B R^-1 B^T P + Q = 0``,
  ``K = R^-1 B^T P``, scipy's Riccati solver).
* :class:`BalanceController`: ``tau = tau_ff - K (x - x_ref)`` about an upright posture of
  :mod:`reorient.models.biped_ground`, with a wheel-speed command (the wheel-angle reference
  ``theta0_ref = theta0* - v t / r``), the legs holding their posture through the same gain,
  each torque clipped to its motor's torque-speed band at the joint's relative speed
  (:func:`~reorient.control.computed_torque.saturate`). The reference may move along the
  family of upright postures (a knee stroke, :class:`KneeStroke`), with the feedforward of the
  stance dynamics along it.
* :class:`FlightPostureController`: in flight the angular momentum ``L`` about the CoM is
  fixed, so the link pitches move as ``phi_dot = J(q) q_dot + 1 L / A_0`` with
  ``J = tril(1) - 1 A_q / A_0`` (``A_0``, ``A_q`` the wheel and joint entries of the angular
  row of :func:`~reorient.models.biped.centroidal_momentum_map`; its last row is the torso gain
  ``1 - A_q / A_0``). The controller asks ``phi_dd = kp (phi* - phi) - kd phi_dot`` and takes the
  joint accelerations of the weighted least-squares fit ``(J^T W J + lambda I) q_dd = J^T W
  phi_dd`` (``J_dot q_dot`` left out), then the computed torque ``M_r q_dd + h_r``
  (:meth:`~reorient.models.biped.FlightModel.reduced_dynamics`).
* :class:`LandingImpedance`: after touchdown the knee and hip are a spring-damper about the
  landing posture plus the holding torque, ``tau = tau* + k (q* - q) - d q_dot``, while the wheel
  motor keeps the LQR's balancing row.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from scipy.linalg import solve_continuous_are

from reorient._validate import finite, nonnegative, positive, real_array, typed_fields
from reorient.control.computed_torque import saturate
from reorient.control.quintic import Quintic
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.models.biped import BipedParams, FlightModel, absolute_angles, pitch_jacobian
from reorient.models.biped_ground import (
    Linearization,
    RollingStance,
    posture_joints,
    upright_posture,
)
from reorient.motor import Motor

#: LQR state weights on (theta0, theta1, theta2, theta3) and their rates, and input weights
#: (wheel, knee, hip): the wheel angle loosely (it may roll), the joints firmly
DEFAULT_Q = (1.0, 100.0, 100.0, 100.0, 0.1, 1.0, 1.0, 1.0)
DEFAULT_R = (10.0, 1.0, 1.0)


def lqr_gain(lin: Linearization, q: tuple[float, ...] = DEFAULT_Q,
             r: tuple[float, ...] = DEFAULT_R) -> np.ndarray:
    """LQR gain ``K`` (3x8) of ``lin`` with diagonal weights ``q`` (8) and ``r`` (3)."""
    if not isinstance(lin, Linearization):
        raise InvalidTypeError("lin", lin, "a Linearization")
    qv, rv = real_array("q", q), real_array("r", r)
    if qv.shape != (8,) or not (np.all(np.isfinite(qv)) and np.all(qv >= 0)):
        raise InvalidParameterError("q", q, "8 finite weights >= 0")
    if rv.shape != (3,) or not (np.all(np.isfinite(rv)) and np.all(rv > 0)):
        raise InvalidParameterError("r", r, "3 finite weights > 0")
    if not (np.all(np.isfinite(lin.A)) and np.all(np.isfinite(lin.B))):
        raise InvalidParameterError("lin", lin, "a finite linearization (A, B)")
    Q, R = np.diag(qv), np.diag(rv)
    try:
        P = solve_continuous_are(lin.A, lin.B, Q, R)
    except (ValueError, np.linalg.LinAlgError) as exc:  # no stabilising solution
        raise InvalidParameterError("lin", lin, f"a stabilisable linearization ({exc})") from None
    return np.linalg.solve(R, lin.B.T @ P)


def _check_motors(motors: tuple[Motor, ...]) -> None:
    if len(motors) != 3 or not all(isinstance(m, Motor) for m in motors):
        raise InvalidParameterError("motors", motors, "three Motor (wheel, knee, hip)")


@dataclass(frozen=True)
class KneeStroke:
    """A rest-to-rest quintic of the knee from ``start`` to ``end`` (rad) over ``duration`` (s)
    beginning at ``t0`` (s), through upright postures with the torso at
    ``torso_pitch + torso_slope (knee - start)`` (rad): the slope lets the torso counter-turn
    the legs' angular momentum."""

    start: float
    end: float
    duration: float
    t0: float = 0.0
    torso_pitch: float = 0.0
    torso_slope: float = 0.0

    #: knee step (rad) of the central differences of :meth:`pitches`
    STEP: ClassVar[float] = 1e-4

    def __post_init__(self) -> None:
        typed_fields(self)
        for name in ("start", "end", "t0", "torso_pitch", "torso_slope"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))
        object.__setattr__(self, "duration", positive("duration", self.duration))

    def knee(self, t: float) -> tuple[float, float, float]:
        """Knee angle, rate and acceleration at ``t``."""
        k, kd, kdd = Quintic.rest_to_rest(self.duration, self.start, self.end)(
            min(max(t - self.t0, 0.0), self.duration))
        return float(k), float(kd), float(kdd)

    def posture(self, params: BipedParams, knee: float) -> np.ndarray:
        """Absolute pitches of the upright posture at ``knee``."""
        torso = self.torso_pitch + self.torso_slope * (knee - self.start)
        return np.array(upright_posture(params, knee, torso))

    def pitches(self, params: BipedParams, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Absolute pitches ``phi`` and their first two time derivatives at ``t``:
        ``phi_dot = phi' k_dot``, ``phi_dd = phi'' k_dot^2 + phi' k_dd`` with ``phi'``, ``phi''``
        the knee derivatives of the closed form :func:`upright_posture` by central differences
        (step :attr:`STEP`; error ``O(STEP^2)``)."""
        k, kd, kdd = self.knee(t)
        h = self.STEP
        lo, mid, hi = (self.posture(params, k + d) for d in (-h, 0.0, h))
        d1, d2 = (hi - lo) / (2 * h), (hi - 2 * mid + lo) / h**2
        return mid, d1 * kd, d2 * kd**2 + d1 * kdd


@dataclass(frozen=True)
class BalanceController:
    """LQR balance about an upright posture, under motor limits (module docstring).

    ``posture``: absolute pitches (an upright posture,
    :func:`~reorient.models.biped_ground.upright_posture`); ``speed``: forward wheel-speed command
    (m/s); ``stroke``: an optional knee stroke the reference follows (the gain stays that of
    ``posture``). Called with the floating state (:class:`RollingStance`'s layout).
    """

    model: RollingStance
    posture: tuple[float, float, float]
    motors: tuple[Motor, Motor, Motor]
    speed: float = 0.0
    stroke: KneeStroke | None = None
    q: tuple[float, ...] = DEFAULT_Q
    r: tuple[float, ...] = DEFAULT_R
    theta0: float = 0.0
    linearization: Linearization = field(init=False, repr=False)
    gain: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        typed_fields(self)
        _check_motors(self.motors)
        for i, p in enumerate(self.posture):
            finite(f"posture[{i}]", p)
        object.__setattr__(self, "theta0", finite("theta0", self.theta0))
        object.__setattr__(self, "speed", finite("speed", self.speed))
        lin = self.model.linearize(self.posture, self.theta0)
        if not (np.all(np.isfinite(lin.A)) and np.all(np.isfinite(lin.B))):
            raise InvalidParameterError("posture", self.posture, "a posture whose linearization is "
                                        "finite (moderate pitches, rad)")
        object.__setattr__(self, "linearization", lin)
        object.__setattr__(self, "gain", lqr_gain(lin, self.q, self.r))

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(s_ref, s_dot_ref, tau_ff)``: the wheel rolling at the commanded speed, the joints
        at the (moving) posture; the feedforward is the holding torque, or along a stroke the
        joint rows of ``M_s s_dd + h_s`` with the wheel's ``theta0_dd`` from the unactuated row."""
        w = -self.speed / self.model.wheel.radius
        theta0 = self.theta0 + w * t
        if self.stroke is None:
            s = np.concatenate([[theta0], posture_joints(self.posture, theta0)])
            return s, np.array([w, -w, 0.0, 0.0]), self.linearization.tau
        phi, rate, acc = self.stroke.pitches(self.model.params, t)
        s = np.concatenate([[theta0], posture_joints(tuple(phi), theta0)])
        s_dot = np.concatenate([[w], np.diff(np.concatenate([[w], rate]))])
        mass, bias = self.model.terms(s, s_dot)
        base = np.concatenate([[0.0], np.diff(np.concatenate([[0.0], acc]))])
        unit = np.array([1.0, -1.0, 0.0, 0.0])  # theta0_dd with the pitches fixed
        th_dd = -(mass[0] @ base + bias[0]) / (mass[0] @ unit)
        tau = (mass @ (base + th_dd * unit) + bias)[1:]
        return s, s_dot, tau

    def unclipped(self, t: float, x: np.ndarray) -> np.ndarray:
        """``tau_ff - K (x - x_ref)`` before the motor limits (N m)."""
        s_ref, sd_ref, tau_ff = self.reference(t)
        err = np.concatenate([x[2:6] - s_ref, x[8:12] - sd_ref])
        return tau_ff - self.gain @ err

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return saturate(self.motors, self.unclipped(t, x), x[9:12])


@dataclass(frozen=True)
class LandingImpedance:
    """Knee and hip as a spring-damper about the balance posture (module docstring); the
    wheel torque is ``balance``'s. ``stiffness`` (N m/rad) > 0, ``damping`` (N m s/rad) >= 0."""

    balance: BalanceController
    stiffness: float = 60.0
    damping: float = 4.0

    def __post_init__(self) -> None:
        typed_fields(self)
        positive("stiffness", self.stiffness)
        nonnegative("damping", self.damping)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        b = self.balance
        s_ref, _, tau_ff = b.reference(t)
        tau = b.unclipped(t, x)
        tau[1:] = tau_ff[1:] + self.stiffness * (s_ref[2:] - x[4:6]) - self.damping * x[10:12]
        return saturate(b.motors, tau, x[9:12])


@dataclass(frozen=True)
class FlightPostureController:
    """Bring the link pitches to ``posture`` in flight by the joints alone (module docstring).

    ``pitch_weights``: the least-squares weights ``W`` of the shank, thigh and torso pitch;
    ``regularization``: ``lambda`` (> 0), which keeps the fit away from the near-singular
    direction that only the light wheel's spin could turn.
    """

    model: FlightModel
    posture: tuple[float, float, float]
    motors: tuple[Motor, Motor, Motor]
    kp: float = 100.0
    kd: float = 20.0
    pitch_weights: tuple[float, float, float] = (0.2, 0.2, 1.0)
    regularization: float = 1e-3

    def __post_init__(self) -> None:
        typed_fields(self)
        _check_motors(self.motors)
        positive("kp", self.kp)
        positive("kd", self.kd)
        positive("regularization", self.regularization)
        for i, w in enumerate(self.pitch_weights):
            nonnegative(f"pitch_weights[{i}]", w)
        for i, p in enumerate(self.posture):
            finite(f"posture[{i}]", p)

    def pitch_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(J, phi_dot)``: ``phi_dot = J q_dot + 1 L / A_0`` (module docstring)."""
        J = pitch_jacobian(self.model.params, self.model.wheel, x[3:6], x[2])
        return J, absolute_angles(x[9:12], x[8])

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        J, phi_dot = self.pitch_jacobian(x)
        phi = absolute_angles(x[3:6], x[2])
        want = self.kp * (np.asarray(self.posture) - phi) - self.kd * phi_dot
        W = np.diag(np.asarray(self.pitch_weights, dtype=float))
        q_dd = np.linalg.solve(J.T @ W @ J + self.regularization * np.eye(3), J.T @ W @ want)
        mass, bias = self.model.reduced_dynamics(x)
        return saturate(self.motors, mass @ q_dd + bias, x[9:12])


__all__ = ["DEFAULT_Q", "DEFAULT_R", "BalanceController", "FlightPostureController", "KneeStroke",
           "LandingImpedance", "lqr_gain"]

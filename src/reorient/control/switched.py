"""Bang-bang and saturated-PD reorientation through a motor (the motor template report, sec. I-II).

The template turns the body with the motor at its limit: full effort along the
torque-speed line until a switch, then full braking until the body comes to rest
at the halting time ``t_h`` (the motor template report, eqs. (4), (16)). The switch is either a
time ``t_s`` (the time-switched controller of sec. I) or a guard
``G = theta - theta_s`` on the body angle (the motor template report, eq. (33)). The PD of sec. II-B,
eq. (34), regulates the body angle and lets the motor saturate it.

Sign convention. The input ``tau`` is the torque the body exerts on the
appendage, so the body feels ``-tau``: to turn the body towards ``+direction`` the
appendage is driven with ``tau`` of sign ``-direction``. (This holds while the
coupling inertia ``I1 + mu l^2 + mu r l cos q`` is positive, i.e. whenever the
appendage can turn the body; see :class:`~reorient.control.feedback.BodyAngleController`.)
The state is the planar ``[theta, q, theta_dot, q_dot]``; the motor runs at the
joint speed ``q_dot``. Every law also takes a batch of states ``(N, 4)`` and returns ``(N,)``
(:func:`reorient.sim.batch.rollout_batch`, which runs them compiled).

Integration. These laws switch discontinuously; fixed-step RK4 smears a switch over the step
that contains it (an O(dt) error: ~3e-4 rad at dt = 1 ms on the template). Use
``simulate(..., integrator="adaptive")`` where the switch matters, as the template checks do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reorient._validate import finite, nonnegative, real, typed_fields
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.events import Event
from reorient.motor import Motor

from ._planar import Q_DOT, THETA, THETA_DOT
from .motor_limits import MotorLimited


def _direction(value: float) -> float:
    v = real("direction", value)
    if v not in (-1.0, 1.0):
        raise InvalidParameterError("direction", value, "+1 or -1")
    return v


def _motor(value: object) -> Motor:
    if not isinstance(value, Motor):
        raise InvalidTypeError("motor", value, "a reorient.Motor")
    return value


def _full_effort(motor: Motor, x: np.ndarray, direction: float, accelerate: bool) -> np.ndarray:
    """The motor bound that accelerates (or brakes) the body along ``direction``: ``(1,)`` for
    one state, ``(N,)`` for a batch ``(N, 4)``."""
    lo, hi = motor.torque_bounds(x[..., Q_DOT])
    # body accelerates along +direction when tau has sign -direction
    towards_negative_tau = (direction > 0) == accelerate
    return np.atleast_1d(np.asarray(lo if towards_negative_tau else hi, dtype=float))


def _brake_or_rest(motor: Motor, x: np.ndarray, direction: float) -> np.ndarray:
    """Brake while the body still turns along ``direction``; zero torque once at rest."""
    moving = np.atleast_1d(direction * x[..., THETA_DOT] > 0.0)
    return np.where(moving, _full_effort(motor, x, direction, accelerate=False), 0.0)


@dataclass(frozen=True)
class TimeSwitchedBangBang:
    """Full effort for ``t < t_switch``, then full braking until the body rests (the motor template
    report, eq. 16).

    ``t_switch`` (s) comes from the template analysis (``reorient.analysis.template``).
    """

    motor: Motor
    t_switch: float
    direction: float = 1.0

    def __post_init__(self) -> None:
        typed_fields(self)
        nonnegative("t_switch", self.t_switch)
        _motor(self.motor)
        object.__setattr__(self, "direction", _direction(self.direction))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if t < self.t_switch:
            return _full_effort(self.motor, x, self.direction, accelerate=True)
        return _brake_or_rest(self.motor, x, self.direction)


@dataclass(frozen=True)
class EventSwitchedBangBang:
    """Full effort until the guard ``G = direction (theta - theta_switch)`` reaches 0 (the motor template
    report, eq. 33).

    ``theta_switch`` (rad) is the absolute body angle of the switch; then full
    braking until the body rests.
    """

    motor: Motor
    theta_switch: float
    direction: float = 1.0

    def __post_init__(self) -> None:
        typed_fields(self)
        finite("theta_switch", self.theta_switch)
        _motor(self.motor)
        object.__setattr__(self, "direction", _direction(self.direction))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        before = np.atleast_1d(self.direction * (x[..., THETA] - self.theta_switch) < 0.0)
        return np.where(before, _full_effort(self.motor, x, self.direction, accelerate=True),
                        _brake_or_rest(self.motor, x, self.direction))


def body_at_rest(direction: float = 1.0) -> Event:
    """Terminal event at the halting time: ``direction * theta_dot`` falls through 0."""
    d = _direction(direction)
    return Event("body at rest", lambda t, x: float(d * x[THETA_DOT]), terminal=True,
                 direction=-1.0)


@dataclass(frozen=True)
class BodyPD:
    """Body-angle PD of the motor template report, eq. (34), as a joint torque (not yet motor-limited).

    The body-side torque ``tau_b = Kp (theta_f - theta) - Kd theta_dot`` is applied
    through the joint as ``tau = -tau_b`` (the body feels ``-tau``).
    """

    kp: float
    kd: float
    theta_final: float

    def __post_init__(self) -> None:
        typed_fields(self)
        nonnegative("kp", self.kp)
        nonnegative("kd", self.kd)
        finite("theta_final", self.theta_final)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        tau_body = self.kp * (self.theta_final - x[..., THETA]) - self.kd * x[..., THETA_DOT]
        return np.atleast_1d(-tau_body)


def saturated_pd(motor: Motor, kp: float, kd: float, theta_final: float) -> MotorLimited:
    """The PD of the motor template report, eq. (34), subject to the motor band (eq. 36): saturation is
    reported."""
    return MotorLimited(BodyPD(kp, kd, theta_final), motor)

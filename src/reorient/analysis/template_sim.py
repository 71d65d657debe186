"""The template's controllers run through the motor model on planar systems (the motor template
report, secs. I-II, IV).

Controllers act on any model with the :class:`~reorient.models.planar.PlanarTwoBody` state
layout ``[theta, q, theta_dot, q_dot]`` and input ``tau`` (torque on the appendage, so the
body feels ``-tau``): turning the body in ``+direction`` needs ``tau`` of sign ``-direction``
while the connection is negative (every tail with ``d11 + mu r l cos q > 0`` and every
wheel). The motor's torque-speed band (:meth:`reorient.motor.Motor.torque_bounds`) is
evaluated at the joint speed ``q_dot``.

The template itself is exactly the beanie (wheel at the body CoM, the planar tail paper, eq. (6)) with
``I0 = I_d`` and ``I1 = xi I_d / (1 - xi)``: then ``I_d theta_dd = -tau`` and
``theta_dot = -xi q_dot``, which is how the closed forms are checked by integration. The
template against the full nonlinear tail is the scenario
:mod:`reorient.scenarios.template_tail`; the run until the body halts is
:func:`reorient.sim.template.run_to_halt` (analysis does not simulate).
"""

from __future__ import annotations

from reorient._validate import in_interval, positive, real
from reorient.control.switched import EventSwitchedBangBang, TimeSwitchedBangBang
from reorient.errors import InvalidParameterError
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor, check_motor
from reorient.trajectory import Controller


def template_model(body_inertia: float, xi: float) -> PlanarTwoBody:
    """The template as a planar system: a beanie with ``I0 = I_d``, ``I1 = xi I_d / (1 - xi)``."""
    I_d = positive("body_inertia", body_inertia)
    xi = in_interval("xi", xi, 0.0, 1.0, closed_lo=False, closed_hi=False)
    return PlanarTwoBody.beanie(1.0, I_d, 1.0, xi * I_d / (1.0 - xi))


def bang_bang(motor: Motor, t_switch: float | None = None, theta_switch: float | None = None,
              direction: float = 1.0) -> Controller:
    """Full motor effort, then full braking (the motor template report, eqs. (4), (16)).

    The switch is at time ``t_switch`` (s) or, event-based, when the body angle reaches
    ``theta_switch`` (rad; guard ``G = theta - theta_s`` of eq. (33)). Exactly one is given.
    The controllers are :mod:`reorient.control.switched`'s.
    """
    check_motor("motor", motor)
    direction = real("direction", direction)
    if (t_switch is None) == (theta_switch is None):
        raise InvalidParameterError("t_switch", t_switch, "given exactly when theta_switch is not")
    if t_switch is not None:
        return TimeSwitchedBangBang(motor, t_switch, direction)
    return EventSwitchedBangBang(motor, theta_switch, direction)

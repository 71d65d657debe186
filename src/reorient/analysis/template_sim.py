"""The template's controllers run through the motor model on planar systems (seed 002 sec. I-II, IV).

Controllers act on any model with the :class:`~reorient.models.planar.PlanarTwoBody` state
layout ``[theta, q, theta_dot, q_dot]`` and input ``tau`` (torque on the appendage, so the
body feels ``-tau``): turning the body in ``+direction`` needs ``tau`` of sign ``-direction``
while the connection is negative (every tail with ``d11 + mu r l cos q > 0`` and every
wheel). The motor's torque-speed band (:meth:`reorient.motor.Motor.torque_bounds`) is
evaluated at the joint speed ``q_dot``.

The template itself is exactly the beanie (wheel at the body CoM, seed 001 eq. (6)) with
``I0 = I_d`` and ``I1 = xi I_d / (1 - xi)``: then ``I_d theta_dd = -tau`` and
``theta_dot = -xi q_dot``, which is how the closed forms are checked by integration.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from reorient._validate import in_interval, positive
from reorient.analysis.anchors import anchor, stroke_anchor
from reorient.analysis.template import (
    check_beta,
    optimal_gearing,
    optimal_no_load_speed,
    required_power,
)
from reorient.control.switched import (
    EventSwitchedBangBang,
    TimeSwitchedBangBang,
    body_at_rest,
)
from reorient.errors import InvalidParameterError, NotApplicableError
from reorient.models.planar import DimensionlessTail, PlanarTwoBody
from reorient.motor import Motor
from reorient.sim.core import Controller, Trajectory, simulate

if TYPE_CHECKING:
    import pandas as pd

def template_model(body_inertia: float, xi: float) -> PlanarTwoBody:
    """The template as a planar system: a beanie with ``I0 = I_d``, ``I1 = xi I_d / (1 - xi)``."""
    I_d = positive("body_inertia", body_inertia)
    xi = in_interval("xi", xi, 0.0, 1.0, closed_lo=False, closed_hi=False)
    return PlanarTwoBody.beanie(1.0, I_d, 1.0, xi * I_d / (1.0 - xi))


def bang_bang(motor: Motor, t_switch: float | None = None, theta_switch: float | None = None,
              direction: float = 1.0) -> Controller:
    """Full motor effort, then full braking (seed 002 eqs. (4), (16)).

    The switch is at time ``t_switch`` (s) or, event-based, when the body angle reaches
    ``theta_switch`` (rad; guard ``G = theta - theta_s`` of eq. (33)). Exactly one is given.
    The controllers are :mod:`reorient.control.switched`'s.
    """
    if (t_switch is None) == (theta_switch is None):
        raise InvalidParameterError("t_switch", t_switch, "given exactly when theta_switch is not")
    if t_switch is not None:
        return TimeSwitchedBangBang(motor, t_switch, direction)
    return EventSwitchedBangBang(motor, theta_switch, direction)


def run_to_halt(model: PlanarTwoBody, controller: Controller, x0: np.ndarray, t_final: float,
                direction: float = 1.0, dt: float = 1e-3) -> Trajectory:
    """Adaptive (DOP853) integration until the body halts or ``t_final`` passes."""
    return simulate(model, controller, x0, t_final, dt=dt, integrator="adaptive",
                    events=(body_at_rest(direction),))


@dataclass(frozen=True)
class NonlinearTailComparison:
    """Template prediction vs the full nonlinear tail (seed 002 eqs. (65)-(68)).

    Attributes
    ----------
    xi, eta
        Dimensionless tail (seed 002 sec. III).
    stroke
        Tail sweep the template predicts (rad), ``theta_bf / xi``.
    beta
        Current limit.
    angle_error
        ``(theta_h,nonlinear - theta_bf) / theta_bf``.
    time_error
        ``(t_h,nonlinear - t_f) / t_f``.
    stroke_error
        ``(|Delta q|_nonlinear - stroke) / stroke``.
    momentum_drift
        Largest change of angular momentum along the run (kg m^2/s, ``I_t' = 1`` units).
    reverses
        The connection changes sign on the stroke (``1 + eta cos q <= 0`` somewhere, possible
        for ``eta > 1``): there the tail turns the body the wrong way and the template does
        not apply (the run then halts at once and ``angle_error`` is about -1).
    """

    xi: float
    eta: float
    stroke: float
    beta: float
    angle_error: float
    time_error: float
    stroke_error: float
    momentum_drift: float
    reverses: bool


#: samples of the stroke on which the connection's sign is checked
STROKE_SAMPLES = 257


def nonlinear_tail_comparison(xi: float, eta: float, stroke: float, beta: float = 1.0,
                              center: float = np.pi / 2, switch: str = "time",
                              anchoring: str = "local") -> NonlinearTailComparison:
    """Drive the nonlinear tail with the template's optimally geared switched controller.

    The pair ``(xi, eta)`` is realised as ``m0 = m1 = 2 kg`` (``mu = 1``), ``l = 1 m``,
    ``I1 = 0``, ``r = eta``, ``I0 = (1 - xi)/xi - eta^2`` (so ``I_t + m_r l_t^2 = 1``; positive
    by eq. (52)). The tail sweeps ``stroke`` from ``center + stroke/2`` downward
    (``center = pi/2`` is where the connection equals ``xi``) and the task lasts ``t_f = 1 s``.
    ``anchoring``: ``"local"`` is seed 002's template, ``I_d = I_b + m_r l_b^2``,
    ``theta_bf = xi stroke``; ``"stroke"`` uses :func:`~reorient.analysis.anchors.stroke_anchor`
    over the sweep (``theta_bf`` is then the exact rotation of eq. (7)). ``switch`` is
    ``"time"`` (at ``t_c``) or ``"angle"`` (eq. (33)).
    """
    tail = DimensionlessTail(xi, eta)
    stroke = positive("stroke", stroke)
    beta = check_beta(beta)
    if switch not in ("time", "angle"):
        raise InvalidParameterError("switch", switch, "'time' or 'angle'")
    if anchoring not in ("local", "stroke"):
        raise InvalidParameterError("anchoring", anchoring, "'local' or 'stroke'")
    model = PlanarTwoBody(2.0, (1.0 - tail.xi) / tail.xi - tail.eta**2, 2.0, 0.0, tail.eta, 1.0)
    q0 = center + stroke / 2.0
    reverses = bool(np.any(model.connection(np.linspace(q0 - stroke, q0, STROKE_SAMPLES)) >= 0))
    if anchoring == "stroke" and reverses:
        raise NotApplicableError("the connection reverses on this stroke: no stroke anchor")
    a = anchor(model) if anchoring == "local" else stroke_anchor(model, q0, q0 - stroke)
    theta_f = a.xi * stroke
    t_f = 1.0
    motor = Motor.from_power(
        float(required_power(a.effective_inertia, theta_f, t_f, a.xi, beta)),
        float(optimal_no_load_speed(theta_f, t_f, a.xi, beta)), beta)
    g = optimal_gearing(beta)
    if switch == "time":
        controller = bang_bang(motor, t_switch=g.switch_fraction * t_f)
    else:
        controller = bang_bang(motor, theta_switch=g.theta_switch * theta_f)
    traj = run_to_halt(model, controller, np.array([0.0, q0, 0.0, 0.0]), 3.0 * t_f)
    th, q_end = traj.final_state[0], traj.final_state[1]
    return NonlinearTailComparison(tail.xi, tail.eta, stroke, beta, (th - theta_f) / theta_f,
                                   (traj.t[-1] - t_f) / t_f, (abs(q_end - q0) - stroke) / stroke,
                                   traj.momentum_drift(), reverses)


def nonlinear_tail_error_table(xi: float, etas: Sequence[float], strokes: Sequence[float],
                               beta: float = 1.0, switch: str = "time",
                               anchoring: str = "local") -> pd.DataFrame:
    """:func:`nonlinear_tail_comparison` over a grid of ``eta`` and ``stroke`` (rad), one row each."""
    import pandas as pd

    return pd.DataFrame([vars(nonlinear_tail_comparison(xi, e, s, beta, switch=switch,
                                                        anchoring=anchoring))
                         for e in etas for s in strokes])

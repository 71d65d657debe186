"""The template against the full nonlinear tail (the motor template report, eqs. (65)-(68)),
scenario ``template-tail``.

A dimensionless tail ``(xi, eta)`` is driven with the template's optimally geared switched
controller (:mod:`reorient.analysis.template`, :func:`~reorient.analysis.template_sim.bang_bang`)
and the body angle, halting time and tail stroke it reaches are compared with what the
template predicts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import bounded_fields, finite, positive, sequence_items, typed_fields
from reorient.analysis.anchors import anchor, stroke_anchor
from reorient.analysis.template import (
    check_beta,
    optimal_gearing,
    optimal_no_load_speed,
    positive_result,
    required_power,
)
from reorient.analysis.template_sim import bang_bang
from reorient.errors import InvalidParameterError, NotApplicableError
from reorient.models.planar import DimensionlessTail, PlanarTwoBody
from reorient.motor import Motor
from reorient.results import PrimaryError, Result
from reorient.scenarios.registry import register, step_count
from reorient.sim.core import Trajectory
from reorient.sim.template import run_to_halt
from reorient.verdict import Verdict

if TYPE_CHECKING:
    import pandas as pd

#: samples of the stroke on which the connection's sign is checked
STROKE_SAMPLES = 257
#: duration of the task (s): the template halts the body at ``t_f``
TASK_TIME = 1.0
#: the nonlinear run stops when the body halts or after this many task times
HALT_HORIZON = 3.0
#: the sampling step of the adaptive run (s): the step guard counts its samples
SAMPLE_DT = 1e-3
#: the scalar figures of a comparison, the columns of its table
FIGURES = ("xi", "eta", "stroke", "beta", "angle_error", "time_error", "stroke_error",
           "momentum_drift", "reverses")


@dataclass(frozen=True)
class TailComparisonOptions:
    """Inputs of :func:`nonlinear_tail_comparison` and their defaults (``xi``, ``eta``,
    ``stroke`` default to a representative tail: the function itself requires them).

    ``stroke`` (rad) is swept from ``center + stroke/2`` (rad) downward; ``beta`` is the
    current limit; ``switch`` ``"time"`` or ``"angle"``; ``anchoring`` ``"local"`` or
    ``"stroke"``.
    """

    xi: float = 0.2
    eta: float = 0.5
    stroke: float = 1.5
    beta: float = 1.0
    center: float = np.pi / 2
    switch: str = "time"
    anchoring: str = "local"

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        DimensionlessTail(self.xi, self.eta)
        positive("stroke", self.stroke)
        check_beta(self.beta)
        bounded_fields(self, finite=("center",))
        if self.switch not in ("time", "angle"):
            raise InvalidParameterError("switch", self.switch, "'time' or 'angle'")
        if self.anchoring not in ("local", "stroke"):
            raise InvalidParameterError("anchoring", self.anchoring, "'local' or 'stroke'")


@dataclass(frozen=True)
class NonlinearTailComparison(Result):
    """Template prediction vs the full nonlinear tail (the motor template report, eqs. (65)-(68)).

    Attributes
    ----------
    xi, eta
        Dimensionless tail (the motor template report, sec. III).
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
        Largest change of angular momentum along the run (kg m²/s, ``I_t' = 1`` units).
    reverses
        The connection changes sign on the stroke (``1 + eta cos q <= 0`` somewhere, possible
        for ``eta > 1``): there the tail turns the body the wrong way and the template does
        not apply (the run then halts at once and ``angle_error`` is about -1).
    predicted_rotation, predicted_time
        The template's ``theta_bf`` (rad) and ``t_f`` (s).
    trajectory
        The nonlinear run.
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
    predicted_rotation: float
    predicted_time: float
    trajectory: Trajectory = field(repr=False)

    def primary_error(self) -> PrimaryError:
        """:attr:`angle_error`, the body rotation's relative to the template's (a fraction)."""
        return PrimaryError("body rotation error relative to the template", (self.angle_error,), "")

    def results_table(self) -> pd.DataFrame:
        """One row: :meth:`figures`."""
        import pandas as pd

        return pd.DataFrame([self.figures()])
    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, positive=("stroke", "beta", "predicted_time"),
                       nonnegative=("momentum_drift",),
                       finite=("xi", "eta", "angle_error", "time_error", "stroke_error",
                               "predicted_rotation"))

    def figures(self) -> dict[str, float | bool]:
        """The scalar figures (:data:`FIGURES`), one row of :func:`nonlinear_tail_error_table`."""
        return {name: getattr(self, name) for name in FIGURES}

    @property
    def verdict(self) -> Verdict:
        """No task to verify (:meth:`~reorient.verdict.Verdict.no_task`)."""
        return Verdict.no_task("a comparison of the motor template's prediction with the nonlinear "
                               "tail")

    def to_pandas(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame([self.figures()])

    def plot(self, ax: Any = None) -> Any:
        from reorient.plot.template import plot_tail_comparison

        return plot_tail_comparison(self, ax)

    def summary(self) -> str:
        note = "; the connection reverses on the stroke" if self.reverses else ""
        return (f"tail xi = {self.xi:g}, eta = {self.eta:g}, stroke {self.stroke:g} rad, "
                f"beta = {self.beta:g}: nonlinear run against the template, body angle "
                f"{100 * self.angle_error:+.3g}%, halting time {100 * self.time_error:+.3g}%, "
                f"stroke {100 * self.stroke_error:+.3g}%{note}")


@register("template-tail", TailComparisonOptions, "the motor template's prediction against the "
          "full nonlinear tail driven by its optimally geared bang-bang (the motor template "
          "report, secs. III-IV)", angles=("stroke", "center"),
          steps=lambda o: step_count("stroke", o.stroke, HALT_HORIZON * TASK_TIME, SAMPLE_DT))
def run_tail_comparison(options: TailComparisonOptions) -> NonlinearTailComparison:
    """The comparison ``options`` describes (:func:`nonlinear_tail_comparison`)."""
    tail = DimensionlessTail(options.xi, options.eta)
    stroke, beta = float(options.stroke), float(options.beta)
    model = PlanarTwoBody(2.0, (1.0 - tail.xi) / tail.xi - tail.eta**2, 2.0, 0.0, tail.eta, 1.0)
    q0 = options.center + stroke / 2.0
    reverses = bool(np.any(model.connection(np.linspace(q0 - stroke, q0, STROKE_SAMPLES)) >= 0))
    if options.anchoring == "stroke" and reverses:
        raise NotApplicableError("the connection reverses on this stroke: no stroke anchor")
    a = anchor(model) if options.anchoring == "local" else stroke_anchor(model, q0, q0 - stroke)
    theta_f = a.xi * stroke
    t_f = TASK_TIME
    motor = Motor.from_power(
        float(positive_result(required_power(a.effective_inertia, theta_f, t_f, a.xi, beta),
                              xi=options.xi, eta=options.eta, stroke=stroke)),
        float(optimal_no_load_speed(theta_f, t_f, a.xi, beta)), beta)
    g = optimal_gearing(beta)
    if options.switch == "time":
        controller = bang_bang(motor, t_switch=g.switch_fraction * t_f)
    else:
        controller = bang_bang(motor, theta_switch=g.theta_switch * theta_f)
    traj = run_to_halt(model, controller, np.array([0.0, q0, 0.0, 0.0]), HALT_HORIZON * t_f, dt=SAMPLE_DT
                       ).check(f"nonlinear tail run (xi = {tail.xi:g}, eta = {tail.eta:g}, "
                               f"stroke = {stroke:g} rad)")
    th, q_end = traj.final_state[0], traj.final_state[1]
    return NonlinearTailComparison(tail.xi, tail.eta, stroke, beta, (th - theta_f) / theta_f,
                                   (traj.t[-1] - t_f) / t_f, (abs(q_end - q0) - stroke) / stroke,
                                   traj.momentum_drift(), reverses, theta_f, t_f, traj)


def nonlinear_tail_comparison(xi: float, eta: float, stroke: float,
                              beta: float = TailComparisonOptions.beta,
                              center: float = TailComparisonOptions.center,
                              switch: str = TailComparisonOptions.switch,
                              anchoring: str = TailComparisonOptions.anchoring
                              ) -> NonlinearTailComparison:
    """Drive the nonlinear tail with the template's optimally geared switched controller.

    The pair ``(xi, eta)`` is realised as ``m0 = m1 = 2 kg`` (``mu = 1``), ``l = 1 m``,
    ``I1 = 0``, ``r = eta``, ``I0 = (1 - xi)/xi - eta^2`` (so ``I_t + m_r l_t^2 = 1``; positive
    by eq. (52)). The tail sweeps ``stroke`` from ``center + stroke/2`` downward
    (``center = pi/2`` is where the connection equals ``xi``) and the task lasts
    ``t_f = 1 s``. ``anchoring``: ``"local"`` is the motor template report's template,
    ``I_d = I_b + m_r l_b^2``,
    ``theta_bf = xi stroke``; ``"stroke"`` uses :func:`~reorient.analysis.anchors.stroke_anchor`
    over the sweep (``theta_bf`` is then the exact rotation of eq. (7)). ``switch`` is
    ``"time"`` (at ``t_c``) or ``"angle"`` (eq. (33)). Defaults: :class:`TailComparisonOptions`.
    """
    return run_tail_comparison(TailComparisonOptions(xi, eta, stroke, beta, center, switch,
                                                     anchoring))


def nonlinear_tail_error_table(xi: float, etas: Sequence[float], strokes: Sequence[float],
                               beta: float = TailComparisonOptions.beta,
                               switch: str = TailComparisonOptions.switch,
                               anchoring: str = TailComparisonOptions.anchoring) -> pd.DataFrame:
    """:func:`nonlinear_tail_comparison` over a grid of ``eta`` and ``stroke`` (rad), one row
    each (columns :data:`FIGURES`)."""
    import pandas as pd

    etas = [finite(f"etas[{i}]", e) for i, e in enumerate(sequence_items("etas", etas))]
    strokes = [finite(f"strokes[{i}]", s) for i, s in enumerate(sequence_items("strokes", strokes))]
    return pd.DataFrame([nonlinear_tail_comparison(xi, e, s, beta, switch=switch,
                                                   anchoring=anchoring).figures()
                         for e in etas for s in strokes])

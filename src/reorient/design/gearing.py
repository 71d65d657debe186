"""Which gear ratio is best for the motor you have: the template's time against gear ratio.

For a planar robot (:class:`~reorient.models.planar.PlanarTwoBody`), a motor
(:class:`~reorient.motor.Motor`: shaft stall torque ``tau_s``, no-load speed ``omega_0``,
current limit ``beta``, rotor ``J_r``, gearbox efficiency ``eta_g``) and a task (turn the body
by ``theta`` from rest at zero momentum, the tail starting at ``q0``), the motor behind a
reduction ``G`` gives the joint the peak power ``P = eta_g tau_s omega_0 / 4`` (the same for
every ``G``) and the no-load speed ``omega_0 / G``; its rotor adds ``G J_r`` to the momentum the
joint exchanges with the body and ``G^2 J_r`` to the joint's inertia
(:meth:`~reorient.models.planar.PlanarTwoBody.with_rotor`). So the stroke (the planar tail
paper, eq. (7)) and the template's anchor of that stroke (``I_d(G)``, ``xi(G)``,
:func:`~reorient.analysis.anchors.stroke_anchor`) depend on ``G``, and the motor template
report's switched manoeuvre halts at (sec. I, eqs. (1)-(2), (27)-(28), (33))

    t_h(G) = switched_halting_time(I_d(G), theta, P, omega_0 / G, xi(G), beta).

**Without a rotor** ``I_d`` and ``xi`` do not depend on ``G`` and the optimum is in closed
form: the fastest manoeuvre has the dimensionless no-load speed ``omega~*(beta)``
(:func:`~reorient.analysis.template.optimal_gearing`), and ``omega~ = xi omega_0 / (G gamma
|theta|)`` with ``gamma = (4 P xi / (I_d theta^2))^(1/3)`` gives

    G* = xi omega_0 / (omega~* gamma |theta|).

**With a rotor** the reflected inertia grows as ``G^2``: ``t_h(G)`` is minimised numerically
(the grid's best ratio refined by bounded Brent in ``log G``), and ``G*`` moves below the
rotorless optimum.

How this differs from :func:`reorient.design.design`: ``design`` sizes a tail and a motor (its
power) for a task; :func:`gearing` keeps the motor you have and finds the reduction that makes it
fastest, and the band of reductions that meet the duration.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from reorient._validate import finite, flag, nonzero_array, positive, positive_array, real_array
from reorient.analysis.anchors import stroke_anchor
from reorient.analysis.holonomy import stroke_end
from reorient.analysis.template import optimal_gearing, rescaling_rate, switched_halting_time
from reorient.errors import InfeasibleError, InvalidParameterError, SingularityError
from reorient.models.planar import PlanarTwoBody, check_planar
from reorient.motor import Motor, check_motor
from reorient.results import Result

if TYPE_CHECKING:
    import pandas as pd

#: ratios of the default sweep, log-spaced over a decade either side of the rotorless optimum
RATIOS = 200
#: span of the default sweep about the rotorless optimum (a factor either way)
SPAN = 10.0
#: the sentence that says what :func:`gearing` answers and :func:`reorient.design.design` does not
DIFFERS_FROM_DESIGN = ("gearing keeps your motor and finds the reduction that makes it fastest; "
                       "design sizes a tail and a motor (its power) for the task")


@dataclass(frozen=True)
class GearingStudy(Result):
    """The template's halting time against gear ratio for one robot, motor and task (module
    docstring). Times in s, angles in rad."""

    model: PlanarTwoBody
    """The robot, without the motor's rotor (each ratio adds its own)."""
    motor: Motor
    rotation: float
    duration: float
    q0: float
    ratios: np.ndarray
    """The gear ratios swept."""
    times: np.ndarray
    """Template halting time at each ratio, the rotor included (inf where no stroke reaches
    the rotation)."""
    rotorless_times: np.ndarray
    """The same without the rotor (``rotor_inertia = 0``)."""
    optimal_gear_ratio: float
    minimum_time: float
    rotorless_optimal_gear_ratio: float
    """The closed-form optimum without the rotor (module docstring)."""
    rotorless_minimum_time: float
    feasible_gear_ratios: tuple[float, float] | None
    """``[lo, hi]``: the ratios whose halting time meets the duration (None if none does)."""
    planner_time: float | None = None
    """The minimum-time planner's duration at the optimal ratio (the nonlinear tail within the
    motor band and the stops), if checked."""
    planner_feasible: bool | None = None

    def to_pandas(self) -> pd.DataFrame:
        """One row per ratio: ``gear_ratio``, ``time_s`` and ``rotorless_time_s``."""
        import pandas as pd

        return pd.DataFrame({"gear_ratio": self.ratios, "time_s": self.times,
                             "rotorless_time_s": self.rotorless_times})

    def summary(self) -> str:
        band = ("no ratio meets the duration" if self.feasible_gear_ratios is None else
                f"ratios {self.feasible_gear_ratios[0]:.4g}:1 to {self.feasible_gear_ratios[1]:.4g}:1 "
                f"meet {self.duration:g} s")
        text = (f"gearing: optimal {self.optimal_gear_ratio:.4g}:1 turns the body "
                f"{math.degrees(self.rotation):.4g} deg in {self.minimum_time:.4g} s (template); "
                f"{band}; without the rotor {self.rotorless_optimal_gear_ratio:.4g}:1 in "
                f"{self.rotorless_minimum_time:.4g} s")
        if self.planner_time is not None:
            verdict = "" if self.planner_feasible else " (the planner did not converge)"
            text += f"; the planner at {self.optimal_gear_ratio:.4g}:1: {self.planner_time:.4g} s{verdict}"
        return text + f". ({DIFFERS_FROM_DESIGN})"


def _inputs(model: object, motor: object, rotation: object, q0: object
            ) -> tuple[PlanarTwoBody, Motor, float, float]:
    """The arguments every gearing function shares, checked (each named): a planar model, a
    motor, a finite nonzero rotation (rad) and a finite tail angle (rad)."""
    rotation = finite("rotation", rotation)
    if rotation == 0.0:
        raise InvalidParameterError("rotation", rotation, "nonzero")
    return check_planar("model", model), check_motor("motor", motor), rotation, finite("q0", q0)


def _anchor(model: PlanarTwoBody, motor: Motor, q0: float, rotation: float) -> tuple[float, float]:
    """``(I_d, xi)`` of the stroke that turns the body by ``rotation`` with ``motor``'s rotor."""
    m = model.with_rotor(motor)
    q_end = stroke_end(m, q0, rotation)
    if q_end == q0:  # a rotation too small for a stroke of any length
        raise InvalidParameterError("rotation", rotation, "large enough that the stroke moves the tail")
    a = stroke_anchor(m, q0, q_end)
    return a.effective_inertia, a.xi


def halting_times(model: PlanarTwoBody, motor: Motor, rotation: float, ratios: np.ndarray,
                  q0: float = 0.0) -> np.ndarray:
    """Template halting time (s) of ``motor`` behind each of ``ratios`` (module docstring); inf
    where the stops or a blind angle (``M01 = 0``) leave no stroke. Without a rotor one anchor
    serves every ratio."""
    model, motor, rotation, q0 = _inputs(model, motor, rotation, q0)
    G = positive_array("ratios", ratios)
    P = motor.output_rated_power
    if motor.rotor_inertia == 0.0:
        I_d, xi = _anchor(model, motor, q0, rotation)
        return switched_halting_time(I_d, rotation, P, motor.no_load_speed / G, xi, motor.current_limit)
    anchors = np.full((G.size, 2), np.nan)
    for i, g in enumerate(G.ravel()):
        try:
            anchors[i] = _anchor(model, motor.with_gear_ratio(float(g)), q0, rotation)
        except (InfeasibleError, SingularityError):
            continue  # this ratio's rotor leaves no stroke: inf
    ok = np.isfinite(anchors[:, 0])
    out = np.full(G.size, np.inf)
    if ok.any():
        out[ok] = switched_halting_time(anchors[ok, 0], rotation, P, motor.no_load_speed / G.ravel()[ok],
                                        anchors[ok, 1], motor.current_limit)
    return out.reshape(G.shape)


def rotorless_optimum(model: PlanarTwoBody, motor: Motor, rotation: float, q0: float = 0.0
                      ) -> float:
    """``G* = xi omega_0 / (omega~* gamma |theta|)`` (module docstring), the closed-form optimum
    without the rotor."""
    model, motor, rotation, q0 = _inputs(model, motor, rotation, q0)
    I_d, xi = _anchor(model, dataclasses.replace(motor, rotor_inertia=0.0), q0, rotation)
    gamma = float(rescaling_rate(I_d, motor.output_rated_power, xi, rotation))
    return xi * motor.no_load_speed / (optimal_gearing(motor.current_limit).omega_m * gamma * abs(rotation))


def optimal_ratio(model: PlanarTwoBody, motor: Motor, rotation: float, q0: float = 0.0
                  ) -> tuple[float, float]:
    """``(G*, t_h(G*))``: the gear ratio at which ``motor`` turns the body by ``rotation`` (rad)
    fastest, and that time (s) (module docstring). Without a rotor the closed form; with one,
    bounded Brent in ``log G`` over ``[G0 / SPAN, 2 G0]`` about the rotorless ``G0`` (the
    reflected inertia pulls the optimum below it, the rotor's momentum a little above)."""
    model, motor, rotation, q0 = _inputs(model, motor, rotation, q0)
    g0 = rotorless_optimum(model, motor, rotation, q0)
    if motor.rotor_inertia == 0.0:
        return g0, float(halting_times(model, motor, rotation, np.array([g0]), q0)[0])

    def time_at(u: float) -> float:
        return float(halting_times(model, motor, rotation, np.array([math.exp(u)]), q0)[0])

    res = minimize_scalar(time_at, bounds=(math.log(g0 / SPAN), math.log(2.0 * g0)), method="bounded",
                          options={"xatol": 1e-10})
    return float(math.exp(res.x)), float(res.fun)


def _band(f: Any, ratios: np.ndarray, times: np.ndarray, duration: float, best: float
          ) -> tuple[float, float] | None:
    """``[lo, hi]`` of the ratios with ``f(G) <= duration`` about ``best`` (the time is
    unimodal in ``G``: one interval): the last grid ratio out of time on each side, refined by
    Brent against its inner neighbour (or ``best``); the sweep's end where the band runs past it."""
    if f(best) > duration:
        return None

    def edge(out: np.ndarray, inner_of: Any, end: float) -> float:
        if out.size == 0:
            return end  # the band runs past the sweep
        k = int(out[0])
        a, b = float(ratios[k]), float(inner_of(k))
        if not np.isfinite(times[k]):
            return b  # no stroke at the outer ratio: the grid point inside is the edge
        return float(brentq(lambda g: f(g) - duration, min(a, b), max(a, b), xtol=1e-12, rtol=1e-12))

    late = ~(times <= duration)
    left = np.flatnonzero(late & (ratios < best))[::-1]
    right = np.flatnonzero(late & (ratios > best))
    lo = edge(left, lambda k: min(ratios[k + 1], best), float(ratios[0]))
    hi = edge(right, lambda k: max(ratios[k - 1], best), float(ratios[-1]))
    return lo, hi


def gearing(model: PlanarTwoBody, motor: Motor, rotation: float, duration: float, *,
            q0: float = 0.0, ratios: np.ndarray | None = None, check: bool = True) -> GearingStudy:
    """The template's time against gear ratio for ``motor`` on ``model`` turning the body by
    ``rotation`` (rad) in ``duration`` (s) from the tail angle ``q0`` (module docstring).

    ``ratios`` (default :data:`RATIOS` log-spaced over :data:`SPAN` either side of the
    rotorless optimum) are swept; the optimum is :func:`optimal_ratio`'s. ``check`` runs the
    minimum-time planner (:func:`reorient.plan.planar.minimum_time`) at the optimal ratio, on
    the nonlinear tail within the motor band and the stops. The gear ratio of ``motor`` itself
    is ignored; its rotor and efficiency are kept.
    """
    model = check_planar("model", model).with_rotor(None)
    motor = check_motor("motor", motor)
    theta = float(nonzero_array("rotation", finite("rotation", rotation)))
    T = positive("duration", duration)
    q0 = finite("q0", q0)
    check = flag("check", check)
    bare_motor = dataclasses.replace(motor, rotor_inertia=0.0)
    g0, t0 = optimal_ratio(model, bare_motor, theta, q0)  # the closed form
    if ratios is None:
        G = np.geomspace(g0 / SPAN, g0 * SPAN, RATIOS)
    else:
        G = np.sort(real_array("ratios", ratios).ravel())
        if G.size < 2 or not (np.all(np.isfinite(G)) and G[0] > 0.0):
            raise InvalidParameterError("ratios", ratios, "two or more finite gear ratios > 0")
    times = halting_times(model, motor, theta, G, q0)
    bare = times if motor.rotor_inertia == 0.0 else halting_times(model, bare_motor, theta, G, q0)

    def time_at(g: float) -> float:
        return float(halting_times(model, motor, theta, np.array([g]), q0)[0])

    if not np.isfinite(times).any():
        raise InfeasibleError(f"no gear ratio in [{G[0]:.4g}, {G[-1]:.4g}] leaves a stroke that turns "
                              f"the body {math.degrees(theta):.4g} deg")
    best, t_best = (g0, t0) if motor.rotor_inertia == 0.0 else optimal_ratio(model, motor, theta, q0)
    band = _band(time_at, G, times, T, best)
    planner_time = planner_ok = None
    if check:
        from reorient.plan.planar import minimum_time

        m = motor.with_gear_ratio(best)
        p = minimum_time(model.with_rotor(m), theta, m, q0=q0, q_limits=model.limits)
        planner_time, planner_ok = float(p.duration), bool(p.feasible)
    return GearingStudy(model, motor, theta, T, q0, G, times, bare, best, t_best, g0, t0, band,
                        planner_time, planner_ok)

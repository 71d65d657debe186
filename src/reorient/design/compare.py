"""One task, several appendages: tail vs reaction wheels vs limbs (the motor template report, sec. I and V).

Each appendage is reduced to its template anchor ``(I_d, xi)``
(:mod:`reorient.analysis.anchors`) and the optimally geared motor of the motor template report, sec. I-A then
gives the power, no-load speed and torque the task needs, and the time a common power budget
buys. The default bodies are the planar tail paper's quadruped (sec. 5: ``m0 = 30 kg``, ``I0 = 2 kg m²``,
``m1 = 1.5 kg``, ``l = r = 0.4 m``) with the same mass budget and size spent four ways.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from reorient._validate import bounded_fields, finite, instance, positive, typed_fields
from reorient.analysis.anchors import StrokeAnchorable, TemplateAnchor, anchor, stroke_anchor
from reorient.analysis.holonomy import body_rotation
from reorient.analysis.template import (
    check_beta,
    finite_result,
    minimum_time,
    optimal_no_load_speed,
    positive_result,
    required_power,
)
from reorient.errors import InfeasibleError, InvalidParameterError
from reorient.models.limbs import LimbAssemblage
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor
from reorient.results import Result

if TYPE_CHECKING:
    import pandas as pd

#: largest symmetric tail sweep searched (rad): just short of folding onto the body
MAX_TAIL_SWEEP = 2.0 * np.pi - 1e-6


@dataclass(frozen=True)
class AppendageRow:
    """Requirements of one appendage for the task (SI).

    ``stroke`` is the appendage sweep the task needs (rad); ``rated_power`` (W, the motor's
    peak mechanical power rating, :attr:`reorient.motor.Motor.rated_power`), ``no_load_speed``
    (rad/s, joint side) and ``peak_torque`` (N m, ``beta`` times stall) of the optimally geared
    motor; ``time_at_budget`` (s) is the fastest turn with the common
    power budget.
    """

    name: str
    appendage_mass: float
    xi: float
    effective_inertia: float
    stroke: float
    rated_power: float
    no_load_speed: float
    peak_torque: float
    time_at_budget: float

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, positive=("appendage_mass", "effective_inertia", "stroke", "rated_power",
                                       "no_load_speed", "peak_torque", "time_at_budget"),
                       finite=("xi",))


@dataclass(frozen=True)
class AppendageComparison(Result):
    """Rows of :class:`AppendageRow` for ``rotation`` (rad) in ``duration`` (s)."""

    rotation: float
    duration: float
    beta: float
    power_budget: float
    rows: tuple[AppendageRow, ...]

    def to_pandas(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame([vars(r) for r in self.rows]).set_index("name")

    def summary(self) -> str:
        best = min(self.rows, key=lambda r: r.rated_power)
        powers = ", ".join(f"{r.name} {r.rated_power:.3g} W" for r in self.rows)
        return (f"turn {np.degrees(self.rotation):.3g} deg in {self.duration:g} s "
                f"(beta = {self.beta:g}): motor rated {powers}; least: {best.name}")


def symmetric_tail_sweep(model: PlanarTwoBody, rotation: float) -> float:
    """Sweep ``s`` (rad) of a tail moving ``s/2 -> -s/2`` about the straight-out pose that
    turns the body by ``|rotation|`` at zero momentum (the planar tail paper, eq. (7))."""
    need = abs(finite("rotation", rotation))
    if need == 0.0:
        raise InvalidParameterError("rotation", rotation, "nonzero")

    def excess(s: float) -> float:
        return float(body_rotation(model, s / 2.0, -s / 2.0)) - need

    if excess(MAX_TAIL_SWEEP) < 0.0:
        raise InfeasibleError(f"the tail turns the body by at most "
                              f"{excess(MAX_TAIL_SWEEP) + need:.6g} rad at zero momentum; "
                              f"rotation = {need:.6g} rad asked")
    lo = 1e-12
    while excess(lo) >= 0.0:  # a tiny rotation: shrink the bracket until the sweep falls short
        lo *= 1e-3
        if lo < 1e-300:
            raise InvalidParameterError("rotation", rotation, f"at least {excess(lo) + need:.3g} rad "
                                        "(a sweep of 1e-300 rad turns the body that far)")
    return float(brentq(excess, lo, MAX_TAIL_SWEEP, xtol=min(1e-13, lo)))


def quadruped_appendages(body_mass: float = 30.0, body_inertia: float = 2.0,
                         appendage_mass: float = 1.5, size: float = 0.4,
                         hinge_offset: float = 0.4
                         ) -> dict[str, PlanarTwoBody | LimbAssemblage]:
    """Four ways to spend ``appendage_mass`` (kg) of size ``size`` (m) on the planar tail paper's body.

    * ``tail``: point mass at ``l = size`` hinged ``r = hinge_offset`` behind the CoM (the planar tail paper
      sec. 5, the preset :func:`reorient.models.presets.machairas_quadruped`);
    * ``wheel_offset`` / ``wheel_com``: a thin ring of radius ``size`` (``I1 = m1 size^2``) at
      the hinge or at the body CoM (the planar tail paper, Table 1, eqs. (5), (6));
    * ``legs``: four identical in-phase legs (uniform rods of length ``size``, CoM at
      ``size/2``, ``I = m L^2 / 12``) pivoted at ``+-hinge_offset``, so (79) holds.
    """
    m0, I0 = positive("body_mass", body_mass), positive("body_inertia", body_inertia)
    m1, L = positive("appendage_mass", appendage_mass), positive("size", size)
    r = positive("hinge_offset", hinge_offset)
    leg = m1 / 4.0
    return {
        "tail": PlanarTwoBody.point_mass_tail(m0, I0, m1, r, L),
        "wheel_offset": PlanarTwoBody.offset_wheel(m0, I0, m1, m1 * L * L, r),
        "wheel_com": PlanarTwoBody.beanie(m0, I0, m1, m1 * L * L),
        "legs": LimbAssemblage(m0, I0, [r, r, -r, -r], [L / 2] * 4, [1.0] * 4, [leg] * 4,
                               [leg * L * L / 12.0] * 4),
    }


def compare_appendages(rotation: float, duration: float,
                       appendages: dict[str, PlanarTwoBody | LimbAssemblage] | None = None,
                       beta: float = 1.0, power_budget: float | None = None
                       ) -> AppendageComparison:
    """Requirements of each appendage for turning the body by ``rotation`` in ``duration``.

    Tails (``r l != 0``) use the stroke-averaged anchor over the symmetric sweep of
    :func:`symmetric_tail_sweep`; wheels and limbs have a constant connection
    (:func:`~reorient.analysis.anchors.anchor`). ``power_budget`` (W) defaults to the smallest
    required power among the appendages.
    """
    th = finite("rotation", rotation)
    tf = positive("duration", duration)
    beta = check_beta(beta)
    models = quadruped_appendages() if appendages is None else instance("appendages", appendages, Mapping)
    if not models:
        raise InvalidParameterError("appendages", appendages, "at least one appendage by name")
    anchors: dict[str, tuple[TemplateAnchor, float]] = {}
    for name, model in models.items():
        if isinstance(model, StrokeAnchorable) and model.eta != 0.0:  # shape-dependent: a tail
            s = symmetric_tail_sweep(model, th)
            anchors[name] = (stroke_anchor(model, s / 2.0, -s / 2.0), s)
        else:
            a = anchor(model)
            anchors[name] = (a, abs(th) / a.xi)
    given = {"rotation": rotation, "duration": duration}
    powers = {n: float(positive_result(finite_result(
        required_power(a.effective_inertia, th, tf, a.xi, beta), **given), **given))
        for n, (a, _) in anchors.items()}
    budget = min(powers.values()) if power_budget is None else positive("power_budget",
                                                                        power_budget)
    rows = []
    for name, (a, stroke) in anchors.items():
        w = float(optimal_no_load_speed(th, tf, a.xi, beta))
        mass = float(models[name].appendage_mass)
        rows.append(AppendageRow(name, mass, a.xi, a.effective_inertia, stroke, powers[name], w,
                                 Motor.from_power(powers[name], w, beta).torque_limit,
                                 float(minimum_time(a.effective_inertia, th, budget, a.xi,
                                                    beta))))
    return AppendageComparison(th, tf, beta, budget, tuple(rows))

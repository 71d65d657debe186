"""Gear ratio for a given motor (reorient.design.gearing) and the template with a motor rotor.

Oracles: the three-body plant (body + wheel + rotor, itself checked against a sympy
Lagrangian in test_planar_rotor.py) integrated under the motor's bang-bang; a numeric
minimisation of the template time for the rotorless closed form; the minimum-time planner
(CasADi + IPOPT on the nonlinear tail) minimised over the gear ratio.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from reorient import InvalidParameterError
from reorient.analysis.template import plan, switched_halting_time
from reorient.analysis.template_sim import bang_bang
from reorient.design.gearing import gearing, halting_times, rotorless_optimum
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor
from reorient.sim.template import run_to_halt

LIZARD = PlanarTwoBody(1.5, 0.004, 0.12, 2e-5, 0.06, 0.2)
ROTATION = math.radians(60)


def motor(ratio: float = 36.0, rotor: float = 0.0) -> Motor:
    """The issue's lizard motor: 7.4 V, 1.1 ohm, 0.008 N m/A, 6 A."""
    return Motor.from_datasheet(7.4, 1.1, 0.008, ratio, max_current=6.0, rotor_inertia=rotor)


@pytest.mark.parametrize("rotor", [0.0, 3e-6])
def test_template_with_a_rotor_halts_when_the_three_body_wheel_does(rotor: float) -> None:
    """A reaction wheel (d10 = 0) is the template exactly: with the rotor's I_d = (S m11 -
    m01^2) / m01 and xi = m01 / S, the time-switched bang-bang halts the body at the template's
    time and angle (the motor template report, eqs. (13), (15), extended)."""
    mot = motor(20.0, rotor)
    wheel = PlanarTwoBody.beanie(1.5, 0.004, 0.1, 4e-4).with_rotor(mot)
    p = plan(wheel.anchor_inertia, math.radians(30), mot.output_rated_power,
             mot.output_no_load_speed, wheel.xi, mot.current_limit)
    traj = run_to_halt(wheel, bang_bang(mot, t_switch=p.t_switch, direction=1.0), np.zeros(4),
                       3 * p.t_halt)
    assert traj.t[-1] == pytest.approx(p.t_halt, rel=1e-7)
    assert traj.x[-1, 0] == pytest.approx(math.radians(30), rel=1e-7)
    if rotor:  # the rotor is a first-order effect here: G^2 J_r = 3 % of the wheel, 20 % slower
        bare = PlanarTwoBody.beanie(1.5, 0.004, 0.1, 4e-4)
        p0 = plan(bare.anchor_inertia, math.radians(30), mot.output_rated_power,
                  mot.output_no_load_speed, bare.xi, mot.current_limit)
        assert p.t_halt > 1.05 * p0.t_halt


def test_rotorless_optimum_is_the_closed_form_and_the_numeric_minimum() -> None:
    s = gearing(LIZARD, motor(), ROTATION, 0.3, check=False)
    assert s.rotorless_optimal_gear_ratio == pytest.approx(rotorless_optimum(LIZARD, motor(), ROTATION))
    def time_at(u: float) -> float:
        return float(halting_times(LIZARD, motor(), ROTATION, np.array([math.exp(u)]))[0])

    res = minimize_scalar(time_at, bounds=(math.log(5), math.log(200)), method="bounded",
                          options={"xatol": 1e-10})
    assert s.optimal_gear_ratio == pytest.approx(math.exp(res.x), rel=1e-6)
    assert s.optimal_gear_ratio == pytest.approx(s.rotorless_optimal_gear_ratio, rel=1e-6)
    assert np.array_equal(s.times, s.rotorless_times)  # no rotor: the same numbers
    # each ratio's time is the template plan's halting time for that gearbox
    for g in s.ratios[::40]:
        m = motor(float(g))
        from reorient.analysis.anchors import stroke_anchor
        from reorient.analysis.holonomy import stroke_end
        a = stroke_anchor(LIZARD, 0.0, stroke_end(LIZARD, 0.0, ROTATION))
        t = plan(a.effective_inertia, ROTATION, m.output_rated_power, m.output_no_load_speed, a.xi,
                 m.current_limit).t_halt
        assert float(s.times[list(s.ratios).index(g)]) == pytest.approx(t, rel=1e-12)
    lo, hi = s.feasible_gear_ratios
    for edge in (lo, hi):
        assert float(halting_times(LIZARD, motor(), ROTATION, np.array([edge]))[0]) == \
            pytest.approx(0.3, rel=1e-9)


def test_the_rotor_moves_the_optimum_down_and_the_planner_agrees() -> None:
    """Issue 22: gearing's optimum against the minimum-time planner's optimum over G (the
    nonlinear tail within the motor band, CasADi + IPOPT), with a 1e-6 kg m^2 rotor."""
    from reorient.plan.planar import minimum_time

    mot = motor(rotor=1e-6)
    s = gearing(LIZARD, mot, ROTATION, 0.3)
    assert s.optimal_gear_ratio < 0.9 * s.rotorless_optimal_gear_ratio
    assert s.minimum_time > s.rotorless_minimum_time

    def planned(u: float) -> float:
        m = mot.with_gear_ratio(math.exp(u))
        p = minimum_time(LIZARD.with_rotor(m), ROTATION, m)
        assert p.feasible
        return p.duration

    res = minimize_scalar(planned, bounds=(math.log(15), math.log(60)), method="bounded",
                          options={"xatol": 1e-3})
    assert s.optimal_gear_ratio == pytest.approx(math.exp(res.x), rel=0.01)  # measured 0.02 %
    assert s.planner_feasible and s.planner_time == pytest.approx(res.fun, rel=1e-3)
    assert s.minimum_time == pytest.approx(res.fun, rel=0.02)  # template vs planner: 0.9 %


def test_switched_halting_time_broadcasts_the_plan() -> None:
    I, P, w, xi = 0.01, 3.0, np.array([5.0, 20.0, 80.0]), 0.3
    t = switched_halting_time(I, 0.5, P, w, xi, 0.6)
    assert t.shape == (3,)
    for k in range(3):
        assert t[k] == pytest.approx(plan(I, 0.5, P, float(w[k]), xi, 0.6).t_halt, rel=1e-14)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"rotation": 0.0}, "rotation"), ({"duration": -1.0}, "duration"), ({"ratios": [3.0]}, "ratios"),
    ({"ratios": [0.0, 2.0]}, "ratios"), ({"check": "yes"}, "check")])
def test_bad_input_is_named(kwargs: dict, field: str) -> None:
    args = {"rotation": ROTATION, "duration": 0.3, **kwargs}
    with pytest.raises(InvalidParameterError, match=rf"^{field}"):
        gearing(LIZARD, motor(), **args)

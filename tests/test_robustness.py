"""The reproductions of issue 14 ("Nothing silently wrong") in the models, analysis, design and
motor modules: bounded work on long strokes, typed errors naming the user's argument, results
that carry (or raise on) a failed verification, constructors that store validated values.

Each physics claim is checked by an independent route: enumeration of the sign changes of
``M01`` on a fine grid, dense sampling of the closed form (7), a direct evaluation of the
criterion at the returned mass, a grid search of the template's halting time.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from reorient import Motor, rotations
from reorient.analysis.anchors import stroke_anchor
from reorient.analysis.holonomy import body_rotation
from reorient.analysis.template import (
    BETA_MIN,
    LOG_OMEGA_BOUNDS,
    critical_switch_time,
    halting_dimensionless,
    optimal_gearing,
    required_power,
)
from reorient.design import (
    design,
    max_rejectable_rate,
    min_tail_mass,
    stroke_rotation,
    tail_model,
)
from reorient.design.compare import symmetric_tail_sweep
from reorient.errors import (
    InfeasibleError,
    InvalidParameterError,
    InvalidTypeError,
    ReorientError,
    SimulationFailedError,
)
from reorient.models.planar import MAX_UNCOUPLED_ANGLES, PlanarTwoBody
from reorient.models.presets import machairas_quadruped

#: a sized tail for a small robot (the designer's example): 3 kg body, 0.2 m tail
SMALL = dict(body_mass=3.0, body_inertia=0.02, length=0.2)


def _sign_changes(model: PlanarTwoBody, lo: float, hi: float, n: int = 200_001) -> np.ndarray:
    """Zeros of ``M01(q) = d11 + mu r l cos q`` on ``[lo, hi]`` by a dense grid (independent of
    the closed form ``cos q* = -d11 / (mu r l)``)."""
    q = np.linspace(lo, hi, n)
    m01 = model.mass_matrix(q)[:, 0, 1]
    i = np.flatnonzero(np.sign(m01[:-1]) != np.sign(m01[1:]))
    return q[i]


# -- uncoupled angles and the stroke rotation: bounded work, periodicity -----------------------
def test_uncoupled_angles_of_a_huge_sweep_raise_naming_q1_at_once() -> None:
    m = machairas_quadruped()
    t0 = time.perf_counter()
    with pytest.raises(InvalidParameterError) as e:
        m.uncoupled_angles(0.0, 1e10)
    assert e.value.field == "q1" and time.perf_counter() - t0 < 0.5


def test_uncoupled_angles_match_grid_enumeration() -> None:
    m = PlanarTwoBody(10.0, 0.02, 1.0, 0.0, 0.39, 0.3)  # r > l, I1 = 0: mu r l > d11, two zeros a turn
    roots = m.uncoupled_angles(-7.0, 30.0)
    grid = _sign_changes(m, -7.0, 30.0)
    assert len(roots) == len(grid) == 12
    np.testing.assert_allclose(roots, grid, atol=37.0 / 200_000)
    # the count bound: exactly the largest sweep that is still listed
    turns = MAX_UNCOUPLED_ANGLES // 2
    assert m.uncoupled_angles(0.0, 2.0 * np.pi * turns - 1.0).size == MAX_UNCOUPLED_ANGLES


@pytest.mark.parametrize("turns", [0.3, 3.7, 41.2])
def test_stroke_rotation_by_periodicity_equals_dense_sampling(turns: float) -> None:
    m = machairas_quadruped()
    lo = -1.5
    hi = lo + 2.0 * np.pi * turns
    q = np.linspace(lo, hi, 400_001)
    phi = body_rotation(m, lo, q)
    assert stroke_rotation(m, lo, hi) == pytest.approx(phi.max() - phi.min(), rel=1e-9)


def test_stroke_rotation_of_a_billion_radians_is_bounded_work() -> None:
    m = machairas_quadruped()
    t0 = time.perf_counter()
    s = stroke_rotation(m, -1.5, 1e9)
    assert time.perf_counter() - t0 < 0.5
    # at least the net rotation of the whole sweep, at most it plus one turn's swing each side
    net = abs(float(body_rotation(m, -1.5, 1e9)))
    phi_turn = body_rotation(m, -1.5, np.linspace(-1.5, -1.5 + 2 * np.pi, 20_001))
    swing = float(phi_turn.max() - phi_turn.min())
    assert net <= s <= net + 2.0 * swing


def test_design_functions_on_long_strokes_are_bounded() -> None:
    m = machairas_quadruped()
    t0 = time.perf_counter()
    with pytest.raises(InfeasibleError):  # M01 = 0 at q = pi inside the stroke
        max_rejectable_rate(m, 0.2, -1.5, 1e9)
    mass = float(min_tail_mass(0.5, 30.0, 2.0, 0.4, 0.4, -1.5, 1e9))
    assert time.perf_counter() - t0 < 2.0
    reached = stroke_rotation(tail_model(mass, 30.0, 2.0, 0.4, 0.4), -1.5, 1e9)
    # angles near 1e9 rad carry ~1e-7 rad of rounding (ulp(1e9) = 1.2e-7), so does the rotation
    assert reached == pytest.approx(0.5, rel=1e-6)


def test_design_refuses_an_unresolvable_stroke_at_once() -> None:
    """``design --q-max-deg 1e300``: a stroke bound beyond 1e9 rad (a turn no longer resolved)
    is refused by name instead of hanging."""
    t0 = time.perf_counter()
    with pytest.raises(InvalidParameterError) as e:
        design(0.5, 0.3, **SMALL, q_max=math.radians(1e300))
    assert e.value.field == "q_max" and time.perf_counter() - t0 < 0.5


def test_max_rejectable_rate_closed_form_equals_quadrature() -> None:
    """The swept coupling inertia integral M01 dq in closed form, against a dense trapezoid."""
    m = PlanarTwoBody(10.0, 0.2, 1.0, 0.01, 0.1, 0.3)
    q = np.linspace(-1.5, 1.5, 200_001)
    m01 = m.mass_matrix(q)[:, 0, 1]
    swept = float(np.sum((m01[1:] + m01[:-1]) * np.diff(q)) / 2.0)
    expected = swept / (float(m.locked_inertia(-1.5)) * 0.2)
    assert max_rejectable_rate(m, 0.2, -1.5, 1.5) == pytest.approx(expected, rel=1e-9)


def test_stroke_anchor_over_many_turns_by_periodicity() -> None:
    """Wheel-like sweep of many turns (no M01 zero): the stroke-averaged inertia equals the
    one-turn average, the mean of -D* over a dense grid of one period."""
    m = PlanarTwoBody(10.0, 0.2, 1.0, 0.05, 0.1, 0.2)  # mu r l < d11
    q = np.linspace(0.0, 2.0 * np.pi, 200_001)[:-1]
    mean = float(np.mean(-m.reduced_body_dynamics(q, 0.0, 0.0)[0]))
    anc = stroke_anchor(m, 0.0, 2.0 * np.pi * 1e6)
    assert anc.effective_inertia == pytest.approx(mean, rel=1e-9)


# -- tiny and extreme numbers ---------------------------------------------------------------
def test_design_of_a_tiny_rotation_finds_its_mass() -> None:
    """``design(1e-12, ...)`` used to stop in brentq's ValueError: the lower mass bracket now
    shrinks until it falls short, and the mass found turns the body by exactly that."""
    rep = design(1e-12, 0.3, **SMALL)
    assert rep.verified
    reached = stroke_rotation(tail_model(rep.min_tail_mass, **SMALL), -np.pi / 2, np.pi / 2)
    assert reached == pytest.approx(1e-12, rel=1e-9)


def test_symmetric_sweep_of_a_tiny_rotation() -> None:
    m = machairas_quadruped()
    s = symmetric_tail_sweep(m, 1e-15)
    assert float(body_rotation(m, s / 2, -s / 2)) == pytest.approx(1e-15, rel=1e-6)


def test_required_power_refuses_a_vanishing_current_limit() -> None:
    with pytest.raises(InvalidParameterError) as e:
        required_power(0.2, 0.5, 0.3, 0.3, beta=1e-300)
    assert e.value.field == "beta"


def test_optimal_gearing_is_bracketed_down_to_beta_min() -> None:
    """At the smallest accepted current limit the optimum is inside the search interval and
    no point of a dense grid halts sooner (below it the grid's end was returned silently)."""
    g = optimal_gearing(BETA_MIN)
    lo, hi = LOG_OMEGA_BOUNDS
    assert lo + 0.1 < math.log(g.omega_m) < hi - 0.1
    w = np.exp(np.linspace(lo, hi, 20_001))
    t_h = halting_dimensionless(w, critical_switch_time(w, BETA_MIN), BETA_MIN)[0]
    assert g.t_halt <= t_h.min() * (1.0 + 1e-9)


def test_planar_model_refuses_inertias_that_overflow() -> None:
    with pytest.raises(InvalidParameterError) as e:
        PlanarTwoBody(10.0, 0.2, 1.0, 0.01, 1e200, 0.3)
    assert e.value.field == "hinge_offset"


# -- failed verification ---------------------------------------------------------------------
def test_design_with_a_failed_verification_raises() -> None:
    """``design(radians(10), 1e-4, ...)``: the check on the nonlinear model fails (the
    integrator gives up), so no numbers are reported from it."""
    with pytest.raises(SimulationFailedError, match="verify=False"):
        design(math.radians(10), 1e-4, **SMALL)
    rep = design(math.radians(10), 1e-4, **SMALL, verify=False)
    assert not rep.verified and rep.summary().startswith("design (not verified")


def test_design_verified_first_in_summary() -> None:
    rep = design(math.radians(30), 0.3, **SMALL)
    assert rep.verified and rep.verification == "passed"
    assert rep.summary().startswith("design verified: ")
    # independent: the run's own halt is the designed rotation
    traj = rep.maneuver()
    assert traj.final_state[0] == pytest.approx(math.radians(30), rel=2e-2)
    assert traj.final_state[2] == pytest.approx(0.0, abs=1e-6)


def test_design_flags_a_tail_reaching_its_stop() -> None:
    """A motor geared for the template on a tail with a narrow stroke: when the run ends at a
    stop instead of the halt, :attr:`verification` says so and :meth:`summary` leads with it."""
    from reorient.design.sizing import _verification
    from reorient.trajectory import EventRecord, Status, Trajectory

    x = np.zeros((2, 4))
    stop = Trajectory(np.array([0.0, 0.1]), x, np.zeros((2, 1)), np.zeros(2), ("a",) * 4, ("u",),
                      Status.EVENT, (EventRecord("joint 1 limit [-1, 1]", 0.1, x[-1]),))
    assert _verification(stop, 1.0).startswith("joint 1 limit")
    halt = Trajectory(np.array([0.0, 0.1]), x, np.zeros((2, 1)), np.zeros(2), ("a",) * 4, ("u",),
                      Status.EVENT, (EventRecord("body at rest", 0.1, x[-1]),))
    assert _verification(halt, 1.0) == "passed"
    rep = design(math.radians(30), 0.3, **SMALL, verify=False)
    import dataclasses

    bad = dataclasses.replace(rep, verification=_verification(stop, 1.0))
    assert not bad.verified and bad.summary().startswith("DESIGN NOT VERIFIED (joint 1 limit")


# -- typed errors naming the user's argument, validated values stored -------------------------
@pytest.mark.parametrize("arg", ["body_mass", "body_inertia", "length", "hinge_offset",
                                 "radius_of_gyration"])
def test_design_errors_name_the_argument_given(arg: str) -> None:
    kw = dict(SMALL, hinge_offset=0.0, radius_of_gyration=0.0)
    kw[arg] = -1.0
    with pytest.raises(InvalidParameterError) as e:
        design(0.5, 0.3, **kw)
    assert e.value.field == arg
    with pytest.raises(InvalidParameterError) as e:
        min_tail_mass(0.5, **kw)
    assert e.value.field == arg


def test_motor_stores_validated_floats() -> None:
    with pytest.raises(InvalidTypeError) as e:
        Motor("2", 1.0)
    assert e.value.field == "stall_torque"
    with pytest.raises(InvalidTypeError):
        Motor(True, 1.0)
    m = Motor(np.float32(2.0), np.int64(3))
    assert type(m.stall_torque) is float and type(m.no_load_speed) is float
    assert m.rated_power == pytest.approx(2.0 * 3.0 / 4.0)
    with pytest.raises(InvalidParameterError):
        Motor(1e300, 1e300)  # rated power overflows


@pytest.mark.parametrize("call", [
    lambda: stroke_rotation("model", -1.0, 1.0),
    lambda: body_rotation(None, 0.0, 1.0),
    lambda: max_rejectable_rate(1.0, 0.2),
    lambda: body_rotation(machairas_quadruped(), "0", 1.0),
    lambda: body_rotation(machairas_quadruped(), 0.0, np.array([1.0, 1j])),
    lambda: required_power(0.2, "0.5", 0.3),
    lambda: required_power(0.2, 0.5, 0.3, beta="1.0"),
])
def test_wrong_kinds_are_typed(call) -> None:
    with pytest.raises(ReorientError):
        call()


@pytest.mark.parametrize("call", [
    lambda: rotations.skew(np.ones(2)),
    lambda: rotations.euler_to_matrix("abc"),
    lambda: rotations.quat_to_matrix(np.ones(3)),
    lambda: rotations.rot_x(np.array([1j])),
    lambda: rotations.matrix_to_quat(np.ones((2, 3, 3))),
    lambda: rotations.quat_rate(np.ones(3), np.ones(3)),
])
def test_rotation_kernels_refuse_wrong_kinds_and_shapes(call) -> None:
    with pytest.raises(InvalidParameterError):
        call()


def test_rotation_kernels_propagate_nan() -> None:
    from reorient.rotations import euler_to_matrix, rot_x

    assert np.isnan(rot_x(np.nan)).any()
    assert np.isnan(euler_to_matrix(np.array([0.0, np.nan, 0.0]))).any()

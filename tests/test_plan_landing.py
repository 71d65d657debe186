"""The kinematic landing planner and the plan-and-track fall controller (issue 23).

The plans are replayed through an independent route: the shape spline's rates pushed through
the reduced model's body rate (the numba tree kernel, not the planner's CasADi tree) by an
adaptive integrator; the falls through the Pinocchio plant and MuJoCo."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reorient.errors import InvalidParameterError
from reorient.plan.kinematic import landing_plan, minimum_time, motor_bounds
from reorient.rotations import euler_to_matrix, quat_to_matrix, rotation_log
from reorient.scenarios import falling
from reorient.scenarios.fall import fall_setup


@pytest.fixture(scope="module")
def hybrid():
    return fall_setup().spec.reduced()


def _replay(model, plan, R0, h=None):
    """The body attitude at ``T`` from the plan's shape through ``omega = A^-1 (R^T h - B
    phi_dot)`` (ReducedModel.body_rate), integrated by scipy's RK45 on the rotation matrix."""

    def rhs(t, y):
        R = y.reshape(3, 3)
        phi, rate, _ = plan.shape(t)
        w = model.body_rate(R, phi[0], rate[0], h)
        return (R @ np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])).ravel()

    sol = solve_ivp(rhs, (0.0, plan.duration), R0.ravel(), rtol=1e-10, atol=1e-12)
    return sol.y[:, -1].reshape(3, 3)


def _tilt(R):
    return math.acos(min(1.0, max(-1.0, R[2, 2])))


def test_a_landing_plan_levels_the_body_through_the_raw_kinematics_within_its_bounds(hybrid):
    R0 = euler_to_matrix([0.3, math.radians(-40), math.radians(60)])
    rates, acc = motor_bounds(hybrid)
    plan = landing_plan(hybrid, 0.4, start=R0, rates=rates, accelerations=acc)
    assert plan.feasible, plan.reason
    R = _replay(hybrid, plan, R0)
    assert _tilt(R) < 2e-3                      # level through the independent route
    assert np.linalg.norm(rotation_log(R.T @ quat_to_matrix(plan.q[-1]))) < 2e-3
    t = np.linspace(0.0, plan.duration, 2001)
    phi, rate, dd = plan.shape(t)
    lo, hi = np.asarray(hybrid.coordinate_limits).T
    assert np.all(phi >= lo - 1e-9) and np.all(phi <= hi + 1e-9)
    assert np.all(np.abs(rate) <= rates * (1 + 1e-6))
    assert np.all(np.abs(dd) <= acc * (1 + 1e-6))
    assert np.allclose(rate[[0, -1]], 0.0, atol=1e-9)   # from rest, to rest


def test_at_nonzero_momentum_the_plan_carries_the_drift(hybrid):
    R0 = euler_to_matrix([0.0, math.radians(-20), math.radians(30)])
    phi0 = hybrid.rest_shape
    A, _ = hybrid.momentum_matrices(phi0)
    h = R0 @ A @ np.array([0.8, -0.4, 0.2])      # released turning
    plan = landing_plan(hybrid, 0.45, start=R0, h0=h)
    assert plan.feasible, plan.reason
    R = _replay(hybrid, plan, R0, h)
    assert _tilt(R) < 2e-3
    # the same shape at zero momentum does not level the body: the drift was planned for
    assert _tilt(_replay(hybrid, plan, R0, None)) > 0.05


def test_minimum_time_separates_the_reachable_durations(hybrid):
    R0 = euler_to_matrix([0.0, math.radians(-40), math.radians(60)])
    fastest = minimum_time(hybrid, start=R0)
    assert fastest.feasible and math.isfinite(fastest.minimum_time)
    assert _tilt(_replay(hybrid, fastest, R0)) < 2e-3
    short = landing_plan(hybrid, 0.8 * fastest.minimum_time, start=R0)
    assert not short.feasible and "closest approach" in short.reason
    assert _tilt(_replay(hybrid, short, R0)) > 1e-2          # it really falls short
    assert landing_plan(hybrid, 1.2 * fastest.minimum_time, start=R0).feasible


def test_a_warm_replan_from_the_flown_state_reuses_the_nlp(hybrid):
    R0 = euler_to_matrix([0.0, math.radians(-40), math.radians(60)])
    cold = landing_plan(hybrid, 0.4, start=R0)
    dt = 0.02
    phi, rate, _ = cold.shape(dt)
    R1 = quat_to_matrix(cold.q[np.searchsorted(cold.t, dt)])
    warm = landing_plan(hybrid, 0.4 - cold.t[np.searchsorted(cold.t, dt)], start=R1, phi0=phi[0],
                        phi_dot0=rate[0], warm_start=cold, elapsed=float(cold.t[np.searchsorted(cold.t, dt)]))
    assert warm.feasible and warm.stats.build_time == 0.0
    assert warm.stats.iterations < cold.stats.iterations


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"controls": 3}, "controls"), ({"steps": 1.5}, "steps"), ({"duration": 0.0}, "duration"),
    ({"phi_dot0": [np.nan, 0.0]}, "phi_dot0"), ({"rates": [1.0, -1.0]}, "rates"),
    ({"start": np.ones((3, 3))}, "start"), ({"stop_inset": -1.0}, "stop_inset"),
])
def test_bad_plan_inputs_name_the_argument(hybrid, kwargs, name):
    args = {"duration": 0.4, "start": np.eye(3), **kwargs}
    with pytest.raises(InvalidParameterError) as exc:
        landing_plan(hybrid, args.pop("duration"), **args)
    assert exc.value.field == name


def test_plan_and_track_lands_the_hybrid_robot_and_mujoco_agrees():
    qp = falling(configurations=("hybrid",), height=1.0)
    plan = falling(configurations=("hybrid",), height=1.0, controller="plan", validate=True)
    run = plan.runs[0]
    assert plan.verdict.met, plan.verdict.line()
    assert np.degrees(np.abs(plan.touchdown_error[1:])).max() < 1.0
    assert run.landing is not None and run.landing.reachable and run.landing.replans >= 3
    assert run.trajectory.momentum_drift() < 1e-6           # momentum conserved in flight
    assert math.degrees(run.mujoco_difference) < 0.05        # the same controller in MuJoCo
    # the default controller is the QP, unchanged (the seed fall's numbers, in deg)
    assert np.allclose(np.degrees(qp.touchdown_error), [9.815362, 0.012776, -0.033645], atol=1e-5)
    assert qp.runs[0].landing is None


def test_an_unreachable_release_says_so_with_the_height_that_suffices():
    low = falling(configurations=("hybrid",), height=0.05, initial_attitude=(0, 0, math.radians(60)),
                  controller="plan", replan_period=0.02)
    report = low.runs[0].landing
    assert not report.reachable
    assert report.minimum_time > 0.9 * low.flight_time
    assert report.sufficient_height > 0.05
    high = falling(configurations=("hybrid",), height=1.5 * report.sufficient_height,
                   initial_attitude=(0, 0, math.radians(60)), controller="plan", replan_period=0.02)
    assert high.runs[0].landing.reachable


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"replan_period": 0.003}, "replan_period"), ({"replan_period": -1.0}, "replan_period"),
    ({"controller": "mpc"}, "controller"),
])
def test_bad_controller_options_name_the_key(kwargs, name):
    with pytest.raises(InvalidParameterError) as exc:
        falling(configurations=("hybrid",), **kwargs)
    assert exc.value.field == name


def test_go2_from_3_m_at_roll_90_deg_lands_level_with_the_plan_in_both_engines():
    # issue 23's done-when: the per-step QP lands this release 35.6 deg off
    from tests.test_fall_any_robot import go2

    result = falling(go2(), height=3.0, initial_attitude=(0.0, 0.0, math.pi / 2),
                     configurations=("all",), controller="plan", dt=1 / 3000, validate=True)
    run = result.runs[0]
    assert result.verdict.met, result.verdict.line()
    assert np.degrees(np.abs(result.touchdown_error[1:])).max() < 5.0
    assert min(run.limit_margin.values()) >= 0.0              # no joint past its stop
    assert math.degrees(run.mujoco_difference) < 0.01         # MuJoCo from the writer's MJCF
    assert math.degrees(run.raw_difference) < 0.01            # and from the raw URDF


def test_a_scenario_file_takes_the_plan_controller_and_names_a_bad_replan_period():
    from reorient.scenarios.files import ScenarioFileError, loads

    text = ('[robot]\nbuilder = "hybrid"\n[task]\nscenario = "fall"\n'
            '[controller]\nkind = "plan"\nreplan_period = 0.04\n')
    options = loads(text).options
    assert options.controller == "plan" and options.replan_period == 0.04
    with pytest.raises(ScenarioFileError) as exc:
        loads(text.replace("0.04", "0.003"))
    assert "controller.replan_period" in str(exc.value) and "multiple" in str(exc.value)

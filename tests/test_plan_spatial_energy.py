"""The spatial planner beyond minimum time at zero momentum (reorient.plan.spatial): minimum copper
losses in a fixed duration for the hybrid robot levelling, planning at nonzero angular momentum
(the reduced torques against Pinocchio's forward dynamics, the plan's torques replayed open loop on
our plant started with that momentum), and bad input: an unreachable goal (the best attitude
against the momentum map integrated by scipy), a duration too short, typed errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reorient.errors import InvalidParameterError
from reorient.plan.spatial import (
    FEASIBILITY_TOL,
    ShapeSpace,
    group_torque,
    shape_change,
    shape_energy,
    shape_torque,
)
from reorient.robot.spec import RobotSpec
from reorient.rotations import quat_rate, quat_to_matrix, rot_y, rotation_log
from reorient.sim.core import simulate
from support import falling_cat

#: the hybrid levelling's options (as tests/test_plan_spatial.py)
LEVEL = {"free_yaw": True, "closed": False, "nodes": 30, "acceleration": 1e5}


@pytest.fixture(scope="module")
def level():
    """The fall setup, its release attitude and the minimum-time levelling plan."""
    from reorient.scenarios.fall import fall_setup

    s = fall_setup()
    R0 = quat_to_matrix(s.plant.layout.block(s.x0, "quat"))
    return s, R0, shape_change(s.spec, np.eye(3), start=R0, **LEVEL)


def _replay(s: object, plan: object, x0: np.ndarray) -> np.ndarray:
    """The plan's group torques (:func:`group_torque`, at the plan's momentum) replayed open loop
    on our Pinocchio plant, each wheel joint its least-norm share ``tau_g / 4``; the final body
    ``z`` axis in the world."""
    torque = group_torque(ShapeSpace.of(s.spec))
    names = s.plant.joint_names
    wheels = [names.index(j) for j in s.spec.appendages[0].joints]
    tail = names.index(s.spec.appendages[1].joints[0])
    momentum = "h_x" in plan.state_names

    def feedforward(t: float, x: np.ndarray) -> np.ndarray:
        xs, us = plan.sample(min(t, plan.duration), "quadratic")
        h = xs[0, 8:] if momentum else np.zeros(3)
        tg = np.asarray(torque(xs[0, :4], xs[0, 4:6], xs[0, 6:8], h, us[0])).ravel()
        tau = np.zeros(len(names))
        tau[wheels] = tg[0] / len(wheels)
        tau[tail] = tg[1]
        return tau

    run = simulate(s.plant, feedforward, x0, plan.duration, dt=plan.duration / 1500)
    return quat_to_matrix(s.plant.layout.block(run.final_state, "quat"))[:, 2]


@pytest.fixture(scope="module")
def energy_plans(level):
    s, R0, p = level
    return {k: shape_energy(s.spec, np.eye(3), k * p.duration, start=R0, warm_start=p, **LEVEL)
            for k in (1.25, 1.6)}


def test_minimum_energy_levelling_saves_energy_and_replays(level, energy_plans) -> None:
    s, _, p = level
    assert p.feasible, p.reason
    energies = []
    for k, e in energy_plans.items():
        assert e.feasible, e.reason
        assert e.kind == "minimum_energy"
        assert e.duration == pytest.approx(k * p.duration, rel=1e-12)
        assert quat_to_matrix(e.x[-1, :4])[2, 2] == pytest.approx(1.0, abs=1e-9)
        lo, hi = s.model.coordinate_limits[1]
        assert lo - FEASIBILITY_TOL <= e.x[:, 5].min() and e.x[:, 5].max() <= hi + FEASIBILITY_TOL
        energies.append(e.energy)
    # a longer manoeuvre costs less, and every one less than the minimum-time plan
    assert p.energy > energies[0] > energies[1] > 0
    # the 1.6 T plan's torques on our plant level the body by T (tilt < 0.1 deg)
    z = _replay(s, energy_plans[1.6], s.x0)
    assert np.degrees(np.arccos(min(z[2], 1.0))) < 0.1


def test_group_torque_is_the_plant_inverse_dynamics() -> None:
    # tau(q, phi, phi_dot, h, phi_dd) through Pinocchio's ABA gives back phi_dd at any momentum,
    # and equals the zero-momentum reduced torque at h = 0
    spec = falling_cat()
    space = ShapeSpace.of(spec)
    torque, reduced = group_torque(space), shape_torque(space)
    plant = spec.plant()
    rng = np.random.default_rng(4)
    for _ in range(8):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        phi, rate, acc = rng.uniform(-1, 1, 2), rng.normal(size=2), 5 * rng.normal(size=2)
        h = 0.05 * rng.normal(size=3)
        tau = np.asarray(torque(q, phi, rate, h, acc)).ravel()
        x_dot = plant.forward_dynamics(plant.initial_state(q, phi, rate, h), tau)
        np.testing.assert_allclose(x_dot[-2:], acc, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.asarray(torque(q, phi, rate, np.zeros(3), acc)).ravel(),
                                   np.asarray(reduced(phi, rate, acc)).ravel(), rtol=0, atol=1e-12)


def test_levelling_with_angular_momentum_replays_on_the_plant(level) -> None:
    from reorient.scenarios.fall import fall_setup

    s0, _, p0 = level
    s = fall_setup(initial_rate=(1.0, -0.5, 0.0))  # released turning: h = R A omega_0 != 0
    R0 = quat_to_matrix(s.plant.layout.block(s.x0, "quat"))
    assert np.linalg.norm(s.h_world) > 1e-2
    p = shape_change(s.spec, np.eye(3), start=R0, h0=s.h_world, **LEVEL)
    assert p.feasible, p.reason
    np.testing.assert_allclose(p.x[:, 8:], np.tile(s.h_world, (len(p.t), 1)), rtol=0, atol=1e-12)
    assert quat_to_matrix(p.x[-1, :4])[2, 2] == pytest.approx(1.0, abs=1e-9)
    assert p.duration < s.flight_time
    # our plant started with that momentum, driven by the plan's torques: level at T (< 0.05 deg)
    z = _replay(s, p, s.x0)
    assert np.degrees(np.arccos(min(z[2], 1.0))) < 0.05
    # h0 = 0 is the zero-momentum NLP: the same plan as no h0 at all
    q = shape_change(s0.spec, np.eye(3), start=quat_to_matrix(s0.plant.layout.block(s0.x0, "quat")),
                     h0=np.zeros(3), **LEVEL)
    np.testing.assert_array_equal(q.x, p0.x)
    assert q.duration == p0.duration and q.state_names == p0.state_names


def test_too_short_duration_gives_the_closest_approach(level) -> None:
    s, R0, p = level
    short = shape_energy(s.spec, np.eye(3), 0.8 * p.duration, start=R0, warm_start=p, **LEVEL)
    assert not short.feasible
    assert "best attitude reached" in short.reason
    assert any("fixed duration" in b for b in short.binding)
    assert any("torque-speed line" in b or "current limit" in b for b in short.binding)
    tilt = np.degrees(np.arccos(quat_to_matrix(short.x[-1, :4])[2, 2]))
    assert 1.0 < tilt < np.degrees(np.arccos(quat_to_matrix(p.x[0, :4])[2, 2]))  # closer, not there
    assert f"{tilt:.4g} deg" in short.reason
    # the same through minimum time with max_duration: the same closest approach
    bounded = shape_change(s.spec, np.eye(3), start=R0, max_duration=0.8 * p.duration, **LEVEL)
    assert not bounded.feasible
    assert any("max_duration" in b for b in bounded.binding)
    assert np.degrees(np.arccos(quat_to_matrix(bounded.x[-1, :4])[2, 2])) == pytest.approx(tilt, abs=1e-3)


def test_unreachable_goal_reports_the_stop() -> None:
    # one bend group: the attitude is a function of the bend (holonomic), about y only; the stop
    # at 1.2 rad bounds the rotation, so rot_y(1 rad) is out of reach
    cat = falling_cat()
    spec = RobotSpec("cat_bend", cat.links, cat.joints, cat.root, cat.appendages[:1])
    p = shape_change(spec, rot_y(1.0), closed=False, nodes=20, max_duration=1.0)
    assert not p.feasible
    stop = [b for b in p.binding if "joint stop" in b]
    assert stop, p.binding
    end = -1.2 if stop[0].startswith("lower") else 1.2
    # second route: the momentum map (numba kernel) integrated along the bend to that stop
    red = spec.reduced()

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        return quat_rate(q, red.body_rate(quat_to_matrix(q), np.array([end * t]), np.array([end])))

    run = solve_ivp(rhs, (0.0, 1.0), [1.0, 0, 0, 0], rtol=1e-11, atol=1e-12)
    best = rotation_log(quat_to_matrix(run.y[:, -1]))
    np.testing.assert_allclose(rotation_log(quat_to_matrix(p.x[-1, :4])), best, atol=2e-3)
    assert f"{np.degrees(abs(1.0 - best[1])):.3g}" in p.reason


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"nodes": 3}, "nodes"), ({"h0": [1.0, 0.0]}, "h0"), ({"h0": [np.nan, 0, 0]}, "h0"),
    ({"phi0": [2.0, 0.0]}, "phi0"), ({"acceleration": -1.0}, "acceleration"),
    ({"max_duration": 0.0}, "max_duration"), ({"target": np.diag([1.0, 1.0, -1.0])}, "target"),
])
def test_typed_errors(kwargs: dict, field: str) -> None:
    spec = falling_cat()
    args = {"target": rot_y(0.1), **kwargs}
    with pytest.raises(InvalidParameterError) as err:
        shape_change(spec, args.pop("target"), **args)
    assert err.value.field == field


def test_energy_typed_errors() -> None:
    spec = falling_cat()
    with pytest.raises(InvalidParameterError) as err:
        shape_energy(spec, rot_y(0.1), 0.0)
    assert err.value.field == "duration"

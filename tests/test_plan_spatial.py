"""The zero-momentum shape-change planner (reorient.plan.spatial): the CasADi locked inertia
against the numba kernel; the two-body falling cat turning 180 deg in roll, re-integrated
through the reduced model's own momentum map (numba kernel, scipy) and its planned torques
replayed open loop on the Pinocchio plant; the hybrid robot levelled from the default fall
release with the plan as the n-group QP's reference, in our plant and in MuJoCo, and re-planned
warm from a nearby release."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reorient.models.tree_kernel import locked_inertia
from reorient.plan.spatial import FEASIBILITY_TOL, ShapeSpace, shape_change, shape_cycles, shape_torque
from reorient.plan.track import PlanReference
from reorient.plan.tree import locked_blocks
from reorient.rotations import matrix_to_euler, quat_rate, quat_to_matrix, rot_x, rotation_log
from reorient.sim.core import simulate
from support import CAT_MOTOR, falling_cat


@pytest.fixture(scope="module")
def cat_plan():
    spec = falling_cat()
    return spec, shape_change(spec, rot_x(np.pi), cycles=2, amplitude=0.8, nodes=40)


def test_casadi_blocks_equal_numba_kernel() -> None:
    red = falling_cat().reduced()
    f = locked_blocks(red.tree)
    rng = np.random.default_rng(1)
    for _ in range(10):
        phi = rng.uniform(-1.2, 1.2, 2)
        A, B, C = (np.asarray(v) for v in f(phi))
        M = locked_inertia(red.tree, phi)
        np.testing.assert_allclose(np.block([[A, B], [B.T, C]]), M, rtol=0, atol=1e-12)


def test_falling_cat_turns_180_deg_at_zero_momentum(cat_plan) -> None:
    spec, p = cat_plan
    assert p.feasible, p.reason
    R = quat_to_matrix(p.x[-1, :4])
    np.testing.assert_allclose(rotation_log(R), [np.pi, 0, 0], atol=1e-6)
    phi = p.x[:, 4:6]
    assert phi.min() >= -1.2 - FEASIBILITY_TOL and phi.max() <= 1.2 + FEASIBILITY_TOL
    np.testing.assert_allclose(phi[-1], phi[0], atol=1e-9)  # a closed loop, at rest
    assert shape_cycles(p) >= 1.0
    # second route: the plan's shape path through the reduced model's momentum map
    red = spec.reduced()

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        x, _ = p.sample(t)
        w = red.body_rate(quat_to_matrix(q), x[0, 4:6], x[0, 6:8])
        return quat_rate(q, w)

    run = solve_ivp(rhs, (0, p.duration), [1.0, 0, 0, 0], rtol=1e-10, atol=1e-12, max_step=p.duration / 400)
    err = rotation_log(quat_to_matrix(run.y[:, -1]).T @ R)
    assert np.linalg.norm(err) < 5e-3


def test_cat_planned_torques_replayed_on_the_pinocchio_plant(cat_plan) -> None:
    # the reduced zero-momentum torques (shape_torque) drive Pinocchio's ABA plant open loop
    spec, p = cat_plan
    torque = shape_torque(ShapeSpace.of(spec))
    plant = spec.plant()

    def feedforward(t: float, x: np.ndarray) -> np.ndarray:
        xs, us = p.sample(min(t, p.duration), "quadratic")
        return np.asarray(torque(xs[0, 4:6], xs[0, 6:8], us[0])).ravel()

    tau = np.array([feedforward(t, None) for t in p.t])
    assert np.all(np.abs(tau) <= CAT_MOTOR.torque_limit * (1 + 1e-6))
    x0 = plant.initial_state(np.array([1.0, 0, 0, 0]), np.zeros(2), np.zeros(2), np.zeros(3))
    run = simulate(plant, feedforward, x0, p.duration, dt=p.duration / 1200)
    quat, angles, _, _ = plant.split(run.final_state)
    err = rotation_log(quat_to_matrix(quat).T @ quat_to_matrix(p.x[-1, :4]))
    assert np.linalg.norm(err) < 2e-2
    np.testing.assert_allclose(angles, p.x[-1, 4:6], atol=2e-2)


@pytest.fixture(scope="module")
def hybrid_plan():
    from reorient.scenarios.fall import fall_setup

    setup = fall_setup()
    R0 = quat_to_matrix(setup.plant.layout.block(setup.x0, "quat"))
    plan = shape_change(setup.spec, np.eye(3), start=R0, free_yaw=True, closed=False, nodes=30,
                        acceleration=1e5)
    return setup, R0, plan


def test_hybrid_levels_from_the_fall_release_and_replays(hybrid_plan) -> None:
    from reorient.control.attitude import QPController
    from reorient.control.qp import GroupServo, ReorientationQP
    from reorient.sim.mujoco import floating_rollout
    from reorient.sim.mujoco_engine import FloatingTree

    s, R0, p = hybrid_plan
    assert p.feasible, p.reason
    np.testing.assert_allclose(matrix_to_euler(R0)[1:], np.radians([-40.0, 60.0]), atol=1e-12)
    assert quat_to_matrix(p.x[-1, :4])[2, 2] == pytest.approx(1.0, abs=1e-9)  # level
    lo, hi = s.model.coordinate_limits[1]
    assert lo - FEASIBILITY_TOL <= p.x[:, 5].min() and p.x[:, 5].max() <= hi + FEASIBILITY_TOL  # stops
    assert p.duration < s.flight_time
    o = s.options

    def controller() -> QPController:
        qp = ReorientationQP(s.model, weights=o.weights, horizon=o.control_period,
                             actuated=s.configurations["hybrid"])
        servo = GroupServo.for_plant(s.plant.joint_names, s.spec.appendages)
        return QPController(s.plant.layout, qp, servo, PlanReference(p, s.model, o.gain), s.h_world)

    ours = simulate(s.stops or s.plant, controller(), s.x0, s.flight_time, dt=s.dt,
                    control_period=s.control_period)
    engine = FloatingTree(s.spec.to_mjcf(s.dt, stops=s.stops or False), s.spec.driven_joints)
    twin = floating_rollout(engine, controller(), s.x0, s.flight_time, s.dt, s.control_period)
    for traj in (ours, twin):
        R = quat_to_matrix(s.plant.layout.block(traj.x[-1], "quat"))
        assert np.degrees(np.arccos(min(R[2, 2], 1.0))) < 0.2  # level at touchdown


def test_hybrid_warm_replan_from_a_nearby_release(hybrid_plan) -> None:
    from reorient.rotations import euler_to_matrix

    s, R0, p = hybrid_plan
    near = euler_to_matrix(matrix_to_euler(R0) + np.radians([0.0, 1.0, -1.0]))
    q = shape_change(s.spec, np.eye(3), start=near, free_yaw=True, closed=False, nodes=30,
                     acceleration=1e5, warm_start=p)
    assert q.feasible, q.reason
    assert q.stats.iterations < p.stats.iterations / 3  # IPOPT's warm start with multipliers
    assert quat_to_matrix(q.x[-1, :4])[2, 2] == pytest.approx(1.0, abs=1e-9)


def test_cat_replayed_in_mujoco_by_shape_tracking(cat_plan) -> None:
    # the QP tracks body rates greedily and cannot make the loop; the plan is executed by its
    # shape: planned torques plus a joint PD on the planned shape, through the motors
    from reorient.sim.mujoco import floating_rollout
    from reorient.sim.mujoco_engine import FloatingTree

    spec, p = cat_plan
    torque = shape_torque(ShapeSpace.of(spec))
    plant = spec.plant()
    engine = FloatingTree.from_spec(spec, dt=5e-4)
    kp, kd = 20.0, 1.0

    def tracker(t: float, x: np.ndarray) -> np.ndarray:
        _, angles, _, rates = plant.split(x)
        xs, us = p.sample(min(t, p.duration), "quadratic")
        ff = np.asarray(torque(xs[0, 4:6], xs[0, 6:8], us[0])).ravel() if t <= p.duration else 0.0
        tau = ff + kp * (xs[0, 4:6] - angles) + kd * (xs[0, 6:8] - rates)
        return np.array([float(CAT_MOTOR.saturate(v, w)) for v, w in zip(tau, rates, strict=True)])

    x0 = plant.initial_state(np.array([1.0, 0, 0, 0]), np.zeros(2), np.zeros(2), np.zeros(3))
    run = floating_rollout(engine, tracker, x0, p.duration + 0.2, dt=5e-4)
    quat, _, omega, _ = plant.split(run.final_state)
    err = rotation_log(quat_to_matrix(quat).T @ rot_x(np.pi))
    assert np.degrees(np.linalg.norm(err)) < 1.0
    assert np.linalg.norm(omega) < 0.05
    assert run.relative_drift() < 1e-6  # MuJoCo's own momentum stays at zero

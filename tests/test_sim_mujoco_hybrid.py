"""MuJoCo as an independent engine for the 3-D hybrid tail + wheel robot (seed 000).

Our plant is :class:`FloatingBaseDynamics` (Pinocchio ABA, classical RK4 on the quaternion
``q_dot = q ⊗ [0, omega] / 2``, renormalised); MuJoCo integrates the free joint with its own
RK4 (exponential map of the stage-weighted body rate). With the same zero-order-hold torques
at the same step the two agree on joint angles and every rate to round-off, and on the
attitude up to the difference of the two RK4 variants, which is high order in ``dt``.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import reorient.scenarios.fall as fall
from reorient import simulate
from reorient.models.contracts import StateLayout
from reorient.models.hybrid import (
    TAIL_JOINT,
    WHEEL_JOINTS,
    HybridParams,
    HybridTailWheel,
)
from reorient.models.multibody import FloatingBaseDynamics
from reorient.robot import builders
from reorient.rotations import matrix_to_euler, quat_to_matrix
from reorient.sim.mujoco import (
    INERTIA_FLOOR,
    FloatingTree,
    floating_rollout,
    hybrid_engine,
    hybrid_mjcf,
    hybrid_replay,
    hybrid_rollout,
    urdf_joint_names,
)

DT = 1e-3
CONTROL_PERIOD = 2e-3
T_FINAL = 0.5
#: joint angles and all rates: both engines integrate the same ODE in the same coordinates
#: (measured 2e-13)
JOINT_TOL = 1e-10
#: attitude (quaternion components, ZYX angles) at dt = 1 ms: the two RK4 variants on SO(3)
#: differ (measured 1e-13 here, 6e-11 on a robot turning at 12 rad/s); it shrinks like dt^4
ATTITUDE_TOL = 1e-10
#: momentum about the CoM: MuJoCo vs the hand-derived H^O, and its RK4 drift (kg m^2/s;
#: measured 4e-13 of |h| = 0.06)
MOMENTUM_TOL = 1e-11


def box_inertia(mass: float, sides: np.ndarray) -> np.ndarray:
    """Uniform box about its CoM, ``m (b^2 + c^2) / 12`` etc. (satisfies A + B >= C)."""
    s2 = np.asarray(sides, dtype=float) ** 2
    return mass / 12.0 * np.diag([s2[1] + s2[2], s2[0] + s2[2], s2[0] + s2[1]])


def random_params(rng: np.random.Generator) -> HybridParams:
    """A physically realizable random robot: rotated box body and tail, box-shaped
    (anisotropic, ``I_xx != I_zz``) wheel rotors spinning about their ``y``."""
    m_B, m_T, m_W = rng.uniform(0.5, 3.0), rng.uniform(0.05, 0.5), rng.uniform(0.02, 0.2)
    Rb = Rotation.random(random_state=rng).as_matrix()
    Rt = Rotation.random(random_state=rng).as_matrix()
    I_W = np.diag(box_inertia(m_W, rng.uniform([0.03, 0.005, 0.06], [0.06, 0.02, 0.12])))
    return HybridParams(
        body_mass=m_B, body_inertia=Rb @ box_inertia(m_B, rng.uniform(0.05, 0.3, 3)) @ Rb.T,
        tail_mass=m_T, wheel_mass=m_W, wheel_inertia=I_W,
        l_B=rng.uniform(0.0, 0.2), l_T=rng.uniform(0.1, 0.4), a=rng.uniform(-0.2, 0.2),
        b=rng.uniform(-0.2, 0.2), c=rng.uniform(-0.05, 0.05), d=rng.uniform(-0.1, 0.1),
        tail_inertia=Rt @ box_inertia(m_T, rng.uniform([0.01, 0.01, 0.1], [0.04, 0.04, 0.4])) @ Rt.T)


def random_start(rng: np.random.Generator, plant: FloatingBaseDynamics) -> np.ndarray:
    """Random attitude, joint angles and rates, and a random (nonzero) momentum."""
    quat = Rotation.random(random_state=rng).as_quat(scalar_first=True)
    n = len(plant.joint_names)
    return plant.initial_state(quat, rng.uniform(-1.5, 1.5, n), rng.uniform(-10, 10, n),
                               rng.uniform(-0.05, 0.05, 3))


def torques(t: float, x: np.ndarray) -> np.ndarray:
    """Open-loop profile, one distinct signal per joint (N m), order tail, wheel_1..4
    (wheels reach ~30 rad/s, the body ~3 rad/s in T_FINAL)."""
    return np.array([0.2 * math.sin(17 * t), 0.004 * math.cos(23 * t), -0.003,
                     0.005 * math.sin(41 * t + 0.3), 0.002 + 0.004 * t])


@pytest.fixture(scope="module")
def robot() -> tuple[HybridParams, FloatingBaseDynamics, np.ndarray]:
    rng = np.random.default_rng(20261213)  # the conftest seed; module scope for reuse
    p = random_params(rng)
    plant = FloatingBaseDynamics.from_urdf(builders.hybrid(p).to_urdf())
    return p, plant, random_start(rng, plant)


def test_mjcf_is_the_urdf_robot(robot):
    """Same joints, masses and inertias as the URDF; the wheels' own inertia is anisotropic."""
    p, plant, _ = robot
    assert urdf_joint_names(builders.hybrid(p).to_urdf()) == plant.joint_names
    mj = mujoco.MjModel.from_xml_string(hybrid_mjcf(p, 2e-3))
    assert mj.opt.timestep == 2e-3 and mj.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert np.all(mj.opt.gravity == 0.0) and mj.nu == 5 and mj.nv == 6 + 5
    assert math.isclose(mj.body_subtreemass[1], p.total_mass, rel_tol=1e-15)
    assert not math.isclose(p.wheel_inertia[0], p.wheel_inertia[2], rel_tol=1e-3)
    # a point-mass tail (the default) gets only the inertia floor
    mj0 = mujoco.MjModel.from_xml_string(hybrid_mjcf(HybridParams.default()))
    assert np.allclose(mj0.body_inertia[mj0.body("tail_link").id], INERTIA_FLOOR, rtol=1e-9)


def test_mujoco_momentum_is_the_hand_derived_momentum(robot, rng):
    """MuJoCo's ``subtree_angmom`` at random states equals ``HybridTailWheel.momentum_world``
    (seed 000 eqs. 2, 11 with the wheel and tail inertia terms): geometry and inertias agree."""
    p, plant, _ = robot
    engine = hybrid_engine(p)
    model = HybridTailWheel(p, independent_wheels=True)
    order = [plant.joint_names.index(n) for n in (*WHEEL_JOINTS, TAIL_JOINT)]
    for _ in range(5):
        x = random_start(rng, plant)
        x[9:12] = rng.normal(size=3)  # any body rate, not only the one of a given momentum
        engine.set_state(x)
        quat, angles, omega, rates = plant.split(x)
        h = model.momentum_world(quat_to_matrix(quat), angles[order], omega, rates[order])
        np.testing.assert_allclose(engine.momentum(), h, rtol=0, atol=1e-13)
        np.testing.assert_allclose(engine.momentum(), plant.momentum(x), rtol=0, atol=1e-13)
        assert np.abs(engine.linear_momentum()).max() < 1e-13
        np.testing.assert_array_equal(engine.state(), np.concatenate([quat / np.linalg.norm(quat),
                                                                      x[4:]]))


@pytest.fixture(scope="module")
def open_loop(robot):
    p, plant, x0 = robot
    ours = simulate(plant, torques, x0, T_FINAL, dt=DT, control_period=CONTROL_PERIOD)
    theirs = hybrid_rollout(p, torques, x0, T_FINAL, dt=DT, control_period=CONTROL_PERIOD)
    return ours, theirs


def test_open_loop_agrees_with_pinocchio_plant(robot, open_loop):
    x0 = robot[2]
    ours, theirs = open_loop
    assert np.linalg.norm(x0[9:12]) > 0.1  # the body starts turning
    np.testing.assert_array_equal(ours.t, theirs.t)
    np.testing.assert_array_equal(ours.u, theirs.u)  # the same held torques, step by step
    np.testing.assert_allclose(theirs.x[:, 4:], ours.x[:, 4:], rtol=0, atol=JOINT_TOL)
    np.testing.assert_allclose(theirs.x[:, :4], ours.x[:, :4], rtol=0, atol=ATTITUDE_TOL)
    th_ours = matrix_to_euler(quat_to_matrix(ours.x[:, :4]))
    th_mj = matrix_to_euler(quat_to_matrix(theirs.x[:, :4]))
    np.testing.assert_allclose(th_mj, th_ours, rtol=0, atol=ATTITUDE_TOL)
    assert np.ptp(th_ours, axis=0).min() > 0.05  # every angle really moved
    assert np.abs(ours.x[:, 4:9] - x0[4:9]).max() > 0.5  # so did the appendages


def test_attitude_gap_is_the_integrator_not_the_physics(robot, open_loop):
    """Halving dt shrinks the quaternion gap by ~2^4 (both RK4 schemes are fourth order);
    a modelling difference would not shrink. Coarse steps lift the gap above round-off."""
    p, plant, x0 = robot
    gaps = []
    for dt in (4e-3, 2e-3):
        ours = simulate(plant, torques, x0, T_FINAL, dt=dt, control_period=4e-3)
        theirs = hybrid_rollout(p, torques, x0, T_FINAL, dt=dt, control_period=4e-3)
        np.testing.assert_allclose(theirs.x[:, 4:], ours.x[:, 4:], rtol=0, atol=JOINT_TOL)
        gaps.append(np.abs(theirs.x[:, :4] - ours.x[:, :4]).max())
    assert gaps[0] > 1e-12  # a real, measurable difference ...
    assert gaps[1] < gaps[0] / 8  # ... of high order


def test_mujoco_conserves_the_momentum_it_started_with(robot, open_loop):
    """Internal torques only: MuJoCo's ``h^O`` stays at the initial momentum, which is
    ``HybridTailWheel.momentum_world`` of every MuJoCo state along the run."""
    p, plant, x0 = robot
    _, theirs = open_loop
    h0 = plant.momentum(x0)
    assert np.linalg.norm(h0) > 1e-3
    np.testing.assert_allclose(theirs.momentum, np.broadcast_to(h0, theirs.momentum.shape),
                               rtol=0, atol=MOMENTUM_TOL)
    assert theirs.momentum_drift() < MOMENTUM_TOL
    model = HybridTailWheel(p, independent_wheels=True)
    order = [plant.joint_names.index(n) for n in (*WHEEL_JOINTS, TAIL_JOINT)]
    for x in theirs.x[::50]:
        quat, angles, omega, rates = plant.split(x)
        h = model.momentum_world(quat_to_matrix(quat), angles[order], omega, rates[order])
        np.testing.assert_allclose(h, h0, rtol=0, atol=MOMENTUM_TOL)


def test_uniform_gravity_does_not_turn_the_body(robot, open_loop):
    """With gravity on, the CoM falls ``g t^2 / 2`` and the attitude and joints do not change
    (the falling scenario's assumption, checked in MuJoCo)."""
    p, _, x0 = robot
    g = 9.81
    engine = hybrid_engine(p, DT, gravity=g)
    com = []  # (t, CoM height) at every control sample, the CoM starting at the origin

    def record(t: float, x: np.ndarray) -> np.ndarray:
        com.append((t, engine.data.subtree_com[1, 2]))
        return torques(t, x)

    falling_run = floating_rollout(engine, record, x0, T_FINAL, control_period=CONTROL_PERIOD)
    np.testing.assert_allclose(falling_run.x, open_loop[1].x, rtol=0, atol=1e-11)
    t, z = np.array(com).T
    assert t[-1] > 0.9 * T_FINAL
    np.testing.assert_allclose(z, -0.5 * g * t**2, rtol=0, atol=1e-11)


def test_a_one_percent_wheel_inertia_error_is_caught(robot, open_loop):
    """The tolerances above are far tighter than a small modelling error."""
    p, _, x0 = robot
    w = np.array(p.wheel_inertia) * [1.0, 1.01, 1.0]
    wrong = hybrid_rollout(dataclasses.replace(p, wheel_inertia=w), torques, x0, T_FINAL,
                           dt=DT, control_period=CONTROL_PERIOD)
    assert np.abs(wrong.x[:, 4:] - open_loop[0].x[:, 4:]).max() > 1e4 * JOINT_TOL
    assert np.abs(wrong.x[:, :4] - open_loop[0].x[:, :4]).max() > 1e3 * ATTITUDE_TOL


# --- the falling scenario (default robot: point-mass tail, floored at INERTIA_FLOOR) -------

#: the default drop, and a tumbling one (nonzero momentum; attitude and rate of
#: tests/test_falling.py::test_tumbling_fall_conserves_its_initial_momentum)
FALLS = {"default": {}, "tumbling": {"initial_attitude": (0.2, -0.3, 0.5),
                                     "initial_rate": (0.8, -0.5, 0.6)}}


@pytest.fixture(scope="module", params=list(FALLS))
def hybrid_fall(request):
    """``falling()``'s hybrid run, and the setup (plant state, controller) it ran with."""
    result = fall.falling(configurations=("hybrid",), **FALLS[request.param])
    return result, fall.fall_setup(**FALLS[request.param])


def test_fall_torques_replayed_in_mujoco_give_the_same_touchdown(hybrid_fall):
    result, _ = hybrid_fall
    run = result.run("hybrid")
    traj = run.trajectory
    mj = hybrid_replay(result.params, traj)
    np.testing.assert_array_equal(mj.t, traj.t)  # incl. the shorter last step to t_f
    assert math.isclose(mj.t[-1], result.flight_time, rel_tol=1e-15)
    theta = matrix_to_euler(quat_to_matrix(mj.x[:, :4]))
    np.testing.assert_allclose(theta, run.theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(theta[-1] - run.theta_target, run.touchdown_error, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mj.x[:, 4:], traj.x[:, 4:], rtol=0, atol=1e-9)
    np.testing.assert_allclose(mj.momentum, np.broadcast_to(result.h_world, mj.momentum.shape),
                               rtol=0, atol=MOMENTUM_TOL)
    _, pitch, roll = theta[-1]
    assert abs(pitch) < math.radians(2.0) and abs(roll) < math.radians(2.0)  # lands level


def test_fall_closed_loop_in_mujoco_with_the_same_qp_controller(hybrid_fall):
    """The scenario's own QP + servo, sampled every control period on MuJoCo's state."""
    result, setup = hybrid_fall
    run = result.run("hybrid")
    mj = hybrid_rollout(result.params, setup.controller("hybrid"), setup.x0, setup.flight_time,
                        dt=setup.dt, control_period=setup.control_period)
    theta = matrix_to_euler(quat_to_matrix(mj.x[:, :4]))
    np.testing.assert_allclose(theta, run.theta, rtol=0, atol=1e-9)
    # the rate servo (gain ~ inertia / control period) amplifies round-off: measured 3.5e-9
    np.testing.assert_allclose(mj.u, run.trajectory.u, rtol=0, atol=2e-8)
    np.testing.assert_allclose(mj.x[:, 4:], run.trajectory.x[:, 4:], rtol=0, atol=2e-8)
    assert np.abs(mj.u).max() > 1e-3  # the controller really acted


def test_floating_engine_reads_and_writes_its_layout_by_joint_name(robot, open_loop):
    """The engine's state is ``StateLayout.floating(joint_names)`` for the names as given,
    whatever the MJCF's document order: a run with the joints listed in reverse is the same
    run, reordered."""
    p, plant, x0 = robot
    names = plant.joint_names[::-1]
    engine = FloatingTree(hybrid_mjcf(p), names)
    assert engine.layout == StateLayout.floating(names)
    to_engine = [plant.state_names.index(n) for n in engine.state_names]
    engine.set_state(x0[to_engine])
    np.testing.assert_allclose(engine.momentum(), plant.momentum(x0), rtol=0, atol=1e-13)
    theirs = open_loop[1]
    flip = [plant.input_names.index(n) for n in engine.input_names]
    run = floating_rollout(engine, lambda t, x: torques(t, x)[flip], x0[to_engine], T_FINAL,
                           control_period=CONTROL_PERIOD)
    np.testing.assert_array_equal(run.x, theirs.x[:, to_engine])
    np.testing.assert_array_equal(run.momentum, theirs.momentum)

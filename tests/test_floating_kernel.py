"""The compiled floating-base dynamics (``reorient.models.floating_kernel``) against Pinocchio.

Oracles: (1) the Pinocchio plant :class:`FloatingBaseDynamics` (``pin.aba`` with the base
velocity from the centroidal map) for ``x_dot`` and ``pin.computeCentroidalMomentum`` for
``h^O``, on the hybrid robot, the two-axis tail, the hand-written URDF tree (an unaligned
prismatic and a continuous joint), the hybrid robot with joint armature, Solo12 with its 12
leg joints driven and G1 with six joints driven; (2) for a tree whose groups couple joints (the
hybrid's four wheels on one coordinate), Pinocchio's CRBA and ``nonLinearEffects`` projected
onto the groups; (3) the physics invariant: a compiled RK4 fall conserves the world angular
momentum, with and without (internal) joint torques. Pinocchio is the independent reference
(no numpy twin: the kernel is checked against a second implementation directly).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pinocchio as pin
import pytest
from numba.core.runtime import _nrt_python as _nrt
from numba.core.runtime import rtsys

from reorient.models.floating_kernel import (
    accelerations,
    momentum,
    plant_arrays,
    state_derivative,
    workspace,
)
from reorient.models.hybrid import HybridParams
from reorient.models.multibody import FloatingBaseDynamics
from reorient.models.tree_kernel import TreeArrays
from reorient.robot import RobotSpec, builders
from reorient.robot.tail2 import two_axis_tail
from support import APPENDAGES, CASES, HELD, ROBOTS, TREE

#: two exact routes to the same accelerations (relative to the largest entry of each block;
#: measured 1.5e-14 at most, Solo12; 9e-16 for the coupled groups)
EXACT = 1e-10
#: momentum from two exact routes (relative to |h|; measured 8e-16)
MOMENTUM = 1e-12
#: RK4 drift of h^O over the 0.5 s fall (relative to |h|; measured 1e-12 at dt = 1 ms)
DRIFT = 1e-10
STATES = 20
G1_JOINTS = ["left_shoulder_pitch_joint", "left_elbow_joint", ("left_knee_joint", "right_knee_joint"),
             "waist_yaw_joint", "right_hip_roll_joint"]


def _with_armature(plant: FloatingBaseDynamics, seed: int) -> FloatingBaseDynamics:
    model = pin.Model(plant.model)
    rng = np.random.default_rng(seed)
    model.armature = np.concatenate([np.zeros(6), rng.uniform(1e-4, 1e-2, model.nv - 6)])
    return FloatingBaseDynamics(model)


def _plants() -> dict[str, FloatingBaseDynamics]:
    hybrid = builders.hybrid(HybridParams.default()).plant()
    solo = pin.buildModelFromUrdf(str(ROBOTS / CASES["solo12"][0]), pin.JointModelFreeFlyer())
    return {"hybrid": hybrid,
            "hybrid_armature": _with_armature(hybrid, 1),
            "two_axis_tail": two_axis_tail().plant(),
            "tree_prismatic": RobotSpec.from_urdf(TREE, appendages=APPENDAGES, held=HELD).plant(),
            "solo12": FloatingBaseDynamics(solo),
            "g1": RobotSpec.from_urdf(ROBOTS / CASES["g1"][0], appendages=G1_JOINTS).plant()}


PLANTS = _plants()


def _states(plant: FloatingBaseDynamics, rng: np.random.Generator, k: int) -> tuple[np.ndarray, np.ndarray]:
    """``k`` random states (quaternions not normalised) and torques."""
    n = len(plant.joint_names)
    x = np.hstack([rng.normal(size=(k, 4)), rng.uniform(-math.pi, math.pi, (k, n)),
                   rng.normal(size=(k, 3)), 3.0 * rng.normal(size=(k, n))])
    return x, rng.normal(size=(k, n))


def _split(x: np.ndarray, n: int):
    return x[:4], x[4:4 + n], x[4 + n:7 + n], x[7 + n:]


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_state_derivative_and_momentum_match_pinocchio(name):
    plant = PLANTS[name]
    tree = plant_arrays(plant)
    n = len(plant.joint_names)
    assert tree.n_groups[0] == n
    work, out = workspace(tree), np.empty(7 + 2 * n)
    xs, taus = _states(plant, np.random.default_rng(21), STATES)
    for x, tau in zip(xs, taus, strict=True):
        expected = plant.forward_dynamics(x, tau)
        state_derivative(tree, x, tau, work, out)
        for block in plant.layout.blocks:  # each block to its own scale
            s = plant.layout.slice(block[0])
            np.testing.assert_allclose(out[s], expected[s], rtol=0,
                                       atol=EXACT * np.abs(expected[s]).max())
        acc = np.empty(3 + n)
        accelerations(tree, *_split(x, n)[1:], tau, work, acc)
        assert np.array_equal(acc, out[4 + n:])
        h = plant.momentum(x)
        np.testing.assert_allclose(momentum(tree, *_split(x, n), work), h, rtol=0,
                                   atol=MOMENTUM * np.linalg.norm(h))


def test_gravity_changes_only_the_base_linear_acceleration():
    # the plant drops gravity; Pinocchio's ABA with it differs by R^T g in a[:3] only
    plant = PLANTS["solo12"]
    model = pin.Model(plant.model)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    data = model.createData()
    for x, tau in zip(*_states(plant, np.random.default_rng(22), 3), strict=True):
        q, v = plant._qv(x)
        tau_v = np.concatenate([np.zeros(6), tau])
        a0, ag = pin.aba(plant.model, plant.data, q, v, tau_v).copy(), pin.aba(model, data, q, v, tau_v)
        R = pin.Quaternion(q[6], *q[3:6]).matrix()
        np.testing.assert_allclose(ag[3:], a0[3:], rtol=0, atol=EXACT * np.abs(a0[3:]).max())
        np.testing.assert_allclose(ag[:3] - a0[:3], R.T @ model.gravity.linear, rtol=0, atol=1e-10)


def test_coupled_groups_match_projected_pinocchio():
    # the reduced tree (wheels on one coordinate): T^T M T [a; phi_ddot] = [0; tau] - T^T nle
    spec = builders.hybrid(HybridParams.default())
    red = spec.reduced()
    model, data, tree = red.model, red.model.createData(), red.tree
    n = red.n_appendages
    S = np.zeros((model.nv, n))
    for g, group in enumerate(spec.appendages):
        for joint, r in zip(group.joints, group.ratios, strict=True):
            S[model.joints[model.getJointId(joint)].idx_v, g] = r
    T = np.zeros((model.nv, 6 + n))
    T[:6, :6] = np.eye(6)
    T[:, 6:] += S
    rng = np.random.default_rng(23)
    work, out = workspace(tree), np.empty(3 + n)
    for _ in range(STATES):
        phi, omega = rng.uniform(-3, 3, n), rng.normal(size=3)
        phi_dot, tau = rng.normal(size=n), rng.normal(size=n)
        q = red.configuration(phi)
        v = np.concatenate([np.zeros(3), omega, S[6:] @ phi_dot])
        Ag = pin.computeCentroidalMap(model, data, q)
        v[:3] = np.linalg.solve(Ag[:3, :3], -Ag[:3, 3:] @ v[3:])
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        nle = pin.nonLinearEffects(model, data, q, v)
        a = np.linalg.solve(T.T @ M @ T, np.concatenate([np.zeros(6), tau]) - T.T @ nle)
        accelerations(tree, phi, omega, phi_dot, tau, work, out)
        for mine, theirs in ((out[:3], a[3:6]), (out[3:], a[6:])):
            np.testing.assert_allclose(mine, theirs, rtol=0, atol=EXACT * np.abs(theirs).max())


# -- compiled callers -----------------------------------------------------------------------------
@numba.njit(cache=True)
def _rk4_fall(tree: TreeArrays, x0: np.ndarray, tau: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """Fixed-step RK4 of :func:`state_derivative` with constant torques; the final state."""
    work = workspace(tree)
    size = x0.shape[0]
    x, y, k = x0.copy(), np.empty(size), np.empty((4, size))
    for _ in range(steps):
        for stage in range(4):  # k_s = f(x + c_s dt k_(s-1)), c = (0, 1/2, 1/2, 1)
            c = 0.0 if stage == 0 else (1.0 if stage == 3 else 0.5)
            for i in range(size):
                y[i] = x[i] + c * dt * k[stage - 1, i] if stage > 0 else x[i]
            state_derivative(tree, y, tau, work, k[stage])
        for i in range(size):
            x[i] += dt / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    return x


@pytest.mark.parametrize("name", ["hybrid", "solo12"])
def test_rk4_fall_conserves_angular_momentum(name):
    plant = PLANTS[name]
    tree = plant_arrays(plant)
    n = len(plant.joint_names)
    rng = np.random.default_rng(24)
    quat = rng.normal(size=4)
    x0 = np.concatenate([quat / np.linalg.norm(quat), rng.uniform(-1, 1, n), rng.normal(size=3),
                         rng.normal(size=n)])
    h0 = plant.momentum(x0)
    # joint torques are internal; scaled by each joint's locked inertia to ~4 rad/s^2 so the
    # rates stay a few rad/s (measured drift 1e-12 at dt = 1 ms, 1e-13 at 0.5 ms: RK4's dt^4)
    diagonal = np.diag(plant.reduced.mass_matrix(x0[4:4 + n]))[3:]
    for tau in (np.zeros(n), 4.0 * diagonal * rng.normal(size=n)):
        x = _rk4_fall(tree, x0, tau, 1e-3, 500)
        assert np.abs(x[4:4 + n] - x0[4:4 + n]).max() > 0.1  # the joints moved
        np.testing.assert_allclose(plant.momentum(x), h0, rtol=0, atol=DRIFT * np.linalg.norm(h0))


def test_state_derivative_allocates_nothing():
    # the RK4 loop allocates its arrays once; 200 steps (800 calls) must allocate no more than 1
    plant = PLANTS["hybrid"]
    tree = plant_arrays(plant)
    (x,), (tau,) = _states(plant, np.random.default_rng(25), 1)
    _rk4_fall(tree, x, tau, 1e-3, 1)  # compile
    was_on = _nrt.memsys_stats_enabled()
    _nrt.memsys_enable_stats()  # numba's runtime counts its allocations (NUMBA_NRT_STATS)
    try:
        counts = []
        for steps in (1, 200):
            before = rtsys.get_allocation_stats().alloc
            _rk4_fall(tree, x, tau, 1e-3, steps)
            counts.append(rtsys.get_allocation_stats().alloc - before)
    finally:
        if not was_on:
            _nrt.memsys_disable_stats()
    assert counts[0] == counts[1]

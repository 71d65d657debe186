"""Every family as a RobotSpec: analytic reduced terms = Pinocchio's from ``spec.to_urdf()``,
and MuJoCo on ``spec.to_mjcf()`` = the native plant.

The analytic terms are each family's own derivation (seed 001 eq. (1), seed 002 eq. (78),
seed 000 eq. (11), seed 003's centroidal map, the two-axis tail's raw kinematics); Pinocchio
sees only the URDF text the spec writes, so the two routes share nothing but the numbers.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from reorient.models.biped import BipedParams, FlightModel, WheelParams, centroidal_momentum_map
from reorient.models.limbs import LimbAssemblage
from reorient.robot import RobotSpec, builders
from reorient.sim.core import simulate
from reorient.sim.mujoco import FloatingTree, floating_rollout
from support import ALL, PLANAR_CASES, THREE_D

#: exact algebra through two independent routes (relative to the largest entry)
EXACT = 1e-12
#: MuJoCo vs Pinocchio ABA over a 0.5 s RK4 run (same step, same held inputs)
ENGINE = 1e-10

LIMBS = {
    "four_legs": LimbAssemblage(30.0, 2.0, [0.4, 0.4, -0.4, -0.4], [0.2] * 4, [1.0] * 4,
                                [0.375] * 4, [0.375 * 0.16 / 12] * 4),
    "uneven": LimbAssemblage(2.0, 0.05, [0.1, -0.15, 0.05], [0.1, 0.2, 0.12], [1.0, -1.0, 1.0],
                             [0.1, 0.2, 0.15], [1e-4, 0.0, 2e-4]),
}


def _analytic_limbs(m: LimbAssemblage) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    def terms(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h_b, h_t = m.momentum_coefficients(phi[0])  # eq. (78), theta_t = theta_b + theta_r
        return np.array([h_b + h_t]), np.array([h_t])
    return terms


def _analytic_biped(p: BipedParams, w: WheelParams
                    ) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    def terms(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        row = centroidal_momentum_map(p, w, phi, 0.0)[2]  # [x0, y0, theta0, theta1..3]
        assert np.allclose(row[:2], 0.0, atol=1e-14)
        return np.array([row[2]]), row[3:]
    return terms


PLANAR_CASES += [(f"limbs-{k}", builders.limbs(m), _analytic_limbs(m)) for k, m in LIMBS.items()]
PLANAR_CASES.append(("biped", builders.biped(), _analytic_biped(BipedParams.default(),
                                                                 WheelParams.default())))


@pytest.mark.parametrize(("name", "spec", "terms"), PLANAR_CASES, ids=[c[0] for c in PLANAR_CASES])
def test_planar_families_match_pinocchio(name, spec, terms):
    # the z row of H^B = A omega + B phi_dot is the planar momentum; x, y decouple from it
    red = spec.reduced()
    rng = np.random.default_rng(1)
    for _ in range(8):
        phi = rng.uniform(-3.0, 3.0, red.n_appendages)
        A, B = red.momentum_matrices(phi)
        a_zz, b_z = terms(phi)
        scale = max(abs(A).max(), abs(B).max())
        assert abs(A[2, 2] - a_zz[0]) <= EXACT * scale
        assert np.allclose(B[2], b_z, rtol=0, atol=EXACT * scale)
        assert np.allclose(A[2, :2], 0, atol=EXACT * scale) and np.allclose(B[:2], 0, atol=EXACT * scale)


def test_biped_joint_inertia_matches_the_flight_model():
    # M_red of the contract = the flight model's base-eliminated joint inertia (seed 003)
    flight = FlightModel(BipedParams.default(), WheelParams.default(), gravity=0.0)
    red = builders.biped().reduced()
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, 3)
        x = np.concatenate([[0.0, 0.0, 0.0], q, np.zeros(6)])
        M_r, _ = flight.reduced_dynamics(x)
        assert np.allclose(red.joint_inertia(q), M_r, rtol=0, atol=EXACT * abs(M_r).max())


@pytest.mark.parametrize(("name", "spec", "model"), THREE_D, ids=[c[0] for c in THREE_D])
def test_3d_families_match_pinocchio(name, spec, model):
    # the whole locked inertia [[A, B], [B^T, C]], hence J, M_red, body rates
    red = spec.reduced()
    assert red.appendage_names == model.appendage_names
    rng = np.random.default_rng(3)
    for _ in range(8):
        phi = rng.uniform(-1.0, 1.0, model.n_appendages)
        M_a, M_p = model.mass_matrix(phi), red.mass_matrix(phi)
        assert np.allclose(M_p, M_a, rtol=0, atol=EXACT * abs(M_a).max())
        theta = rng.uniform(-1.0, 1.0, 3)
        J = model.jacobian(theta, phi)
        assert np.allclose(red.jacobian(theta, phi), J, rtol=0, atol=EXACT * abs(J).max())


@pytest.mark.parametrize(("name", "spec"), ALL, ids=[c[0] for c in ALL])
def test_mujoco_on_spec_mjcf_equals_native_plant(name, spec: RobotSpec):
    # open-loop torques held over each 1 ms step (joint accelerations of a few rad/s^2), from
    # a tumbling start: joints, rates and attitude agree to ENGINE after 0.5 s. (MuJoCo turns a
    # free joint by the exponential map of the stage-weighted rate, we by RK4 on the
    # quaternion: the schemes differ by O(dt^5 |omega|^5) per step, far below ENGINE here.)
    dt, t_final = 1e-3, 0.5
    plant = spec.plant()
    n = len(plant.joint_names)
    rng = np.random.default_rng(4)
    angles = rng.uniform(-0.5, 0.5, n)
    amp = rng.uniform(1.0, 4.0, n) * np.diag(plant.reduced.joint_inertia(angles))
    freq = rng.uniform(2.0, 8.0, n)

    def torque(t: float, x: np.ndarray) -> np.ndarray:
        return amp * np.sin(freq * t)

    x0 = plant.initial_state(np.array([0.9, 0.1, -0.3, 0.2]), angles, rng.uniform(-1, 1, n),
                             h_world=np.array([0.01, -0.02, 0.03]))
    native = simulate(plant, torque, x0, t_final, dt=dt, control_period=dt)
    engine = FloatingTree.from_spec(spec, dt)
    assert engine.state_names == plant.state_names
    mj = floating_rollout(engine, torque, x0, t_final, dt, control_period=dt)
    assert mj.t[-1] == pytest.approx(t_final, abs=1e-15)
    scale = np.maximum(1.0, np.abs(native.x).max(axis=0))
    assert np.all(np.abs(mj.x[-1] - native.x[-1]) <= ENGINE * scale), name
    assert native.momentum_drift() < 1e-10 and mj.momentum_drift() < 1e-10

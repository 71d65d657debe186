"""The shared model contracts: state layouts and the elimination of free coordinates."""

from __future__ import annotations

import numpy as np
import pytest

from reorient.errors import InvalidParameterError
from reorient.models.contracts import Plant, StateLayout, condense
from reorient.models.hybrid import HybridParams
from reorient.models.multibody import FloatingBaseDynamics
from reorient.robot import builders


def test_floating_layout_blocks():
    lay = StateLayout.floating(["tail", "wheel"])
    assert lay.names == ("q_w", "q_x", "q_y", "q_z", "tail", "wheel", "omega_x", "omega_y",
                         "omega_z", "tail_dot", "wheel_dot")
    x = np.arange(11.0)
    quat, joints, omega, rates = lay.split(x)
    assert quat.tolist() == [0, 1, 2, 3] and joints.tolist() == [4, 5]
    assert omega.tolist() == [6, 7, 8] and rates.tolist() == [9, 10]
    assert lay.index("wheel_dot") == 10 and lay.slice("omega") == slice(6, 9)
    assert np.array_equal(lay.block(np.stack([x, x]), "rates"), [[9, 10], [9, 10]])
    with pytest.raises(InvalidParameterError, match="one of"):
        lay.slice("velocity")
    with pytest.raises(InvalidParameterError, match="last axis of length 11"):
        lay.split(np.zeros(10))
    with pytest.raises(InvalidParameterError, match="unique element names"):
        StateLayout.coordinates(["a", "a"])


def test_floating_plant_meets_the_plant_contract():
    plant = FloatingBaseDynamics.from_urdf(builders.hybrid(HybridParams.default()).to_urdf())
    assert isinstance(plant, Plant)
    assert plant.state_names == StateLayout.floating(plant.joint_names).names


def test_condense_solves_the_free_rows():
    # M a + h = [0, tau]: the actuated accelerations satisfy M_red a_q + h_red = tau
    rng = np.random.default_rng(0)
    for k, n in ((1, 1), (3, 2), (3, 5)):
        L = rng.normal(size=(k + n, k + n))
        M = L @ L.T + (k + n) * np.eye(k + n)
        h = rng.normal(size=k + n)
        tau = rng.normal(size=n)
        a = np.linalg.solve(M, np.concatenate([np.zeros(k), tau]) - h)
        M_red, h_red = condense(M, k, h)
        assert np.allclose(M_red @ a[k:] + h_red, tau, atol=1e-12)
        assert condense(M, k)[1] is None
        assert np.allclose(condense(M, k)[0], M_red, atol=0)


def test_euler_rates_are_jacobian_plus_drift():
    # seed 000 eq. (13) with momentum: theta_dot = J phi_dot + (A Q)^-1 R^T h^O, against the
    # body rate omega = A^-1 (R^T h - B phi_dot) mapped through Q^-1 independently
    from reorient.models.hybrid import HybridTailWheel
    from reorient.rotations import euler_rate_map, euler_to_matrix

    model = HybridTailWheel(HybridParams.default())
    rng = np.random.default_rng(5)
    for _ in range(10):
        theta, phi = rng.uniform([-3, -1.2, -3], [3, 1.2, 3]), rng.uniform(-1, 1, 2)
        phi_dot, h = rng.normal(size=2) * 5, rng.normal(size=3) * 0.1
        composed = model.jacobian(theta, phi) @ phi_dot + model.drift(theta, phi, h)
        A, B = model.momentum_matrices(phi)
        omega = np.linalg.solve(A, euler_to_matrix(theta).T @ h - B @ phi_dot)
        direct = np.linalg.solve(euler_rate_map(theta), omega)
        assert np.allclose(composed, direct, rtol=1e-12, atol=1e-12)
        assert np.allclose(model.euler_rates(theta, phi, phi_dot, h), direct, rtol=1e-12, atol=1e-12)

"""Rotations: elementary matrices, ZYX Euler angles, the Euler-rate map Q, quaternions.

Oracles: scipy's Rotation (an independent implementation) and finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.errors import SingularityError
from reorient.rotations import (
    euler_rate_map,
    euler_to_matrix,
    euler_to_quat,
    matrix_to_euler,
    matrix_to_quat,
    quat_rate,
    quat_to_matrix,
    rot_x,
    rot_y,
    rot_z,
    skew,
    wrap_angle,
)


def _vee(W: np.ndarray) -> np.ndarray:
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def test_skew_is_cross_product(rng):
    v, w = rng.normal(size=(2, 3))
    assert np.allclose(skew(v) @ w, np.cross(v, w), atol=1e-15)
    assert skew(rng.normal(size=(5, 3))).shape == (5, 3, 3)


@pytest.mark.parametrize(("fn", "axis"), [(rot_x, "x"), (rot_y, "y"), (rot_z, "z")])
def test_elementary_rotations_match_scipy(fn, axis, rng):
    a = rng.uniform(-np.pi, np.pi, 7)
    assert np.allclose(fn(a), Rotation.from_euler(axis, a[:, None]).as_matrix(), atol=1e-15)


def test_seed000_printed_rot_x_is_not_a_rotation():
    # seed 000, R_T^B = Rot_x(phi_2) printed with entry (1, 3) = 1: not orthogonal
    phi = 0.7
    printed = np.array([[1, 0, 1], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
    assert not np.allclose(printed.T @ printed, np.eye(3))
    assert np.allclose(rot_x(phi).T @ rot_x(phi), np.eye(3), atol=1e-15)
    assert np.isclose(np.linalg.det(rot_x(phi)), 1.0)


def test_zyx_euler_matches_scipy_and_round_trips(rng):
    th = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(20, 3))
    R = euler_to_matrix(th)
    # scipy "ZYX" (intrinsic) with angles (yaw, pitch, roll)
    assert np.allclose(R, Rotation.from_euler("ZYX", th).as_matrix(), atol=1e-14)
    assert np.allclose(matrix_to_euler(R), th, atol=1e-12)


def test_euler_rate_map_from_finite_differences(rng):
    # [omega^B x] = R^T R_dot with theta(t) = theta0 + t theta_dot (seed 000, eq. 13)
    for _ in range(5):
        th0 = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
        thd = rng.normal(size=3)
        h = 1e-5
        Rd = (euler_to_matrix(th0 + h * thd) - euler_to_matrix(th0 - h * thd)) / (2 * h)
        omega = _vee(euler_to_matrix(th0).T @ Rd)
        assert np.allclose(euler_rate_map(th0) @ thd, omega, atol=1e-9)


def test_euler_rate_map_singular_at_pitch_half_pi():
    with pytest.raises(SingularityError, match=r"pitch theta_2 = 1\.5707963"):
        euler_rate_map([0.1, np.pi / 2, 0.3])
    with pytest.raises(SingularityError, match=r"-1\.5707963"):
        euler_rate_map(np.array([[0.0, 0.2, 0.0], [0.0, -np.pi / 2, 0.0]]))
    assert np.isclose(np.linalg.det(euler_rate_map([0.0, 1.5, 0.2])), -np.cos(1.5))


def test_quaternions_match_scipy(rng):
    for _ in range(20):
        R = Rotation.random(random_state=rng)
        xyzw = R.as_quat()
        q = np.array([xyzw[3], *xyzw[:3]])
        assert np.allclose(quat_to_matrix(q), R.as_matrix(), atol=1e-14)
        back = matrix_to_quat(R.as_matrix())
        assert np.allclose(back, q * np.sign(q[0]), atol=1e-12)
    th = np.array([0.3, -0.4, 1.1])
    assert np.allclose(quat_to_matrix(euler_to_quat(th)), euler_to_matrix(th), atol=1e-14)


def test_quat_rate_is_body_angular_velocity(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    omega = rng.normal(size=3)
    h = 1e-6
    Rd = (quat_to_matrix(q + h * quat_rate(q, omega))
          - quat_to_matrix(q - h * quat_rate(q, omega))) / (2 * h)
    assert np.allclose(_vee(quat_to_matrix(q).T @ Rd), omega, atol=1e-8)


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2])
def test_matrix_to_euler_at_exact_gimbal_lock_reproduces_the_matrix(pitch):
    for yaw, roll in ((1.0, -0.5), (-2.5, 3.0), (0.3, 0.3)):
        R = euler_to_matrix(np.array([yaw, pitch, roll]))
        theta = matrix_to_euler(R)
        np.testing.assert_allclose(euler_to_matrix(theta), R, atol=1e-12)
        assert theta[1] == pytest.approx(pitch, abs=1e-12)


def test_matrix_to_euler_is_accurate_next_to_gimbal_lock():
    for eps in (1e-6, 1e-9, 1e-11):
        theta = np.array([0.7, -np.pi / 2 + eps, -0.4])
        R = euler_to_matrix(theta)
        np.testing.assert_allclose(euler_to_matrix(matrix_to_euler(R)), R, atol=1e-14)


def test_wrap_angle():
    np.testing.assert_allclose(wrap_angle([np.pi + 0.1, -np.pi - 0.1, 0.2, 7.0]),
                               [-np.pi + 0.1, np.pi - 0.1, 0.2, 7.0 - 2 * np.pi], atol=1e-15)

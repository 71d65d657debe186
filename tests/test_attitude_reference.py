"""AttitudeReference against an independent route: scipy's Rotation for the ZYX angles, the
desired attitude and the attitude error's log, the minimum-jerk progress in closed form
(10 s^3 - 15 s^4 + 6 s^5), and the desired body rate by central differences of R_d(t), not the
Euler-rate map the reference uses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.control.attitude import SWITCH_COS, AttitudeReference
from reorient.control.qp import BODY, EULER


def _progress(t: float, T: float) -> tuple[float, float]:
    s = min(max(t / T, 0.0), 1.0)
    inside = 0.0 < t < T
    return (10 * s**3 - 15 * s**4 + 6 * s**5,
            (30 * s**2 - 60 * s**3 + 30 * s**4) / T if inside else 0.0)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _desired(ref: AttitudeReference, t: float) -> np.ndarray:
    delta = _wrap(ref.theta_target - ref.theta0)
    return ref.theta0 + _progress(t, ref.duration)[0] * delta


def _matrix(theta: np.ndarray) -> np.ndarray:
    return Rotation.from_euler("ZYX", theta).as_matrix()  # yaw about z, then pitch, then roll


def _expected(ref: AttitudeReference, t: float, R: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    theta = Rotation.from_matrix(R).as_euler("ZYX")
    delta = _wrap(ref.theta_target - ref.theta0)
    s, ds = _progress(t, ref.duration)
    theta_d, theta_dot_d = ref.theta0 + s * delta, ds * delta
    if abs(math.cos(theta[1])) >= SWITCH_COS:
        return EULER, theta, theta_dot_d + ref.gain * _wrap(theta_d - theta)
    h = 1e-6  # the desired body rate from R_d(t) itself: vee(R_d^T dR_d/dt)
    dR = (_matrix(_desired(ref, t + h)) - _matrix(_desired(ref, t - h))) / (2 * h)
    W = _matrix(theta_d).T @ dR
    omega_d = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
    err = R.T @ _matrix(theta_d)
    return BODY, theta, ref.gain * Rotation.from_matrix(err).as_rotvec() + err @ omega_d


@pytest.mark.parametrize("seed", range(4))
def test_the_reference_is_scipys_in_both_modes(seed):
    rng = np.random.default_rng(seed)
    ref = AttitudeReference(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3), 0.3, 12.0)
    modes = set()
    for _ in range(60):
        t = float(rng.uniform(-0.05, 0.4))
        near_lock = rng.random() < 0.5  # pitch within ~5.7 deg of +-90 deg: the body-rate mode
        pitch = rng.choice([-1, 1]) * (math.pi / 2 - rng.uniform(0, 0.09)) if near_lock else \
            rng.uniform(-1.4, 1.4)
        theta = np.array([rng.uniform(-math.pi, math.pi), pitch, rng.uniform(-math.pi, math.pi)])
        R = _matrix(theta)
        mode, angles, rate = ref(t, R)
        want_mode, want_angles, want_rate = _expected(ref, t, R)
        modes.add(mode)
        assert mode == want_mode
        np.testing.assert_allclose(_matrix(angles), R, atol=1e-12)  # the same attitude
        if mode == EULER:
            np.testing.assert_allclose(angles, want_angles, atol=1e-9)
            np.testing.assert_allclose(rate, want_rate, rtol=1e-9, atol=1e-9)
        else:  # central differences: ~1e-9 of the rates
            np.testing.assert_allclose(rate, want_rate, rtol=1e-6, atol=1e-6)
    assert modes == {EULER, BODY}

"""Compiled (numba) rotations of one attitude, for control loops that run inside numba.

The same conventions as :mod:`reorient.rotations` (``R`` maps body to world coordinates, ZYX
angles ``[yaw, pitch, roll]`` with ``R = Rot_z Rot_y Rot_x``, quaternions ``[w, x, y, z]``),
one attitude at a time, matrices written into given ``(3, 3)`` arrays. Each is the twin of a
numpy function of :mod:`reorient.rotations` (which never loads numba), held to it to round-off
by ``tests/test_floating_loop.py``. The gimbal-lock threshold is
:data:`reorient.constants.GIMBAL_LOCK_COS`. A compiled kernel freezes the constants and the
kernels it calls, and numba's disk cache follows only the kernel's own file: the package keys
its cache folder by the kernel sources (:mod:`reorient._numba`).
"""

from __future__ import annotations

import math

import numpy as np

from reorient._numba import numba
from reorient.constants import GIMBAL_LOCK_COS

_jit = numba.njit(cache=True)


@_jit
def quat_to_matrix_into(q: np.ndarray, R: np.ndarray) -> None:
    """``R`` of the quaternion ``q`` normalised first (:func:`reorient.rotations.quat_to_matrix`)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = q[0] / n, q[1] / n, q[2] / n, q[3] / n
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)


@_jit
def matrix_to_euler(R: np.ndarray) -> tuple[float, float, float]:
    """``(yaw, pitch, roll)`` of ``R`` (:func:`reorient.rotations.matrix_to_euler`: pitch from
    ``atan2(-R20, hypot(R00, R10))``, roll 0 at gimbal lock)."""
    cos_pitch = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cos_pitch)
    if cos_pitch < GIMBAL_LOCK_COS:
        return math.atan2(-R[0, 1], R[1, 1]), pitch, 0.0
    return math.atan2(R[1, 0], R[0, 0]), pitch, math.atan2(R[2, 1], R[2, 2])


@_jit
def euler_to_matrix_into(yaw: float, pitch: float, roll: float, R: np.ndarray) -> None:
    """``R = Rot_z(yaw) Rot_y(pitch) Rot_x(roll)`` (:func:`reorient.rotations.euler_to_matrix`)."""
    c1, s1 = math.cos(yaw), math.sin(yaw)
    c2, s2 = math.cos(pitch), math.sin(pitch)
    c3, s3 = math.cos(roll), math.sin(roll)
    R[0, 0], R[0, 1], R[0, 2] = c1 * c2, c1 * s2 * s3 - s1 * c3, c1 * s2 * c3 + s1 * s3
    R[1, 0], R[1, 1], R[1, 2] = s1 * c2, s1 * s2 * s3 + c1 * c3, s1 * s2 * c3 - c1 * s3
    R[2, 0], R[2, 1], R[2, 2] = -s2, c2 * s3, c2 * c3


@_jit
def euler_rate(pitch: float, roll: float, rates: np.ndarray) -> tuple[float, float, float]:
    """``omega^B = Q(theta) theta_dot`` (the hybrid robot appendix, eq. 13;
    :func:`reorient.rotations.euler_rate_map`), ``rates = [yaw, pitch, roll]`` rates."""
    s2, c2 = math.sin(pitch), math.cos(pitch)
    s3, c3 = math.sin(roll), math.cos(roll)
    return (-s2 * rates[0] + rates[2], c2 * s3 * rates[0] + c3 * rates[1],
            c2 * c3 * rates[0] - s3 * rates[1])


@_jit
def wrap_angle(a: float) -> float:
    """``a`` wrapped to ``[-pi, pi)`` (:func:`reorient.rotations.wrap_angle`)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@_jit
def matrix_to_quat_into(R: np.ndarray, q: np.ndarray) -> None:
    """Unit quaternion with ``w >= 0`` of ``R`` by Shepperd's method, the largest of
    ``(tr, R00, R11, R22)`` first (:func:`reorient.rotations.matrix_to_quat`)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    k, best = 0, tr
    for i in range(3):
        if R[i, i] > best:
            k, best = i + 1, R[i, i]
    if k == 0:
        w = 0.5 * math.sqrt(1.0 + tr)
        q[0], q[1] = w, (R[2, 1] - R[1, 2]) / (4 * w)
        q[2], q[3] = (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        r = 0.5 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m])
        q[0] = (R[m, j] - R[j, m]) / (4 * r)
        q[1 + i] = r
        q[1 + j] = (R[j, i] + R[i, j]) / (4 * r)
        q[1 + m] = (R[m, i] + R[i, m]) / (4 * r)
    if q[0] < 0:
        for a in range(4):
            q[a] = -q[a]


@_jit
def quat_to_log(q: np.ndarray, out: np.ndarray) -> None:
    """Rotation vector of the unit quaternion ``q = [w, u]`` with ``w >= 0``:
    ``2 atan2(|u|, w) u / |u|`` (0 for ``|u| < 1e-300``)."""
    s = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if s < 1e-300:
        out[0] = out[1] = out[2] = 0.0
        return
    g = 2.0 * math.atan2(s, q[0]) / s
    out[0], out[1], out[2] = g * q[1], g * q[2], g * q[3]


@_jit
def quat_rate_into(q: np.ndarray, omega: np.ndarray, out: np.ndarray) -> None:
    """``q_dot = 1/2 q ⊗ [0, omega^B]`` (:func:`reorient.rotations.quat_rate`)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    p, r, s = omega[0], omega[1], omega[2]
    out[0] = 0.5 * (-x * p - y * r - z * s)
    out[1] = 0.5 * (w * p + y * s - z * r)
    out[2] = 0.5 * (w * r + z * p - x * s)
    out[3] = 0.5 * (w * s + x * r - y * p)

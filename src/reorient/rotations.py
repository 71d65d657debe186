"""Rotations in 3-D: skew matrices, elementary rotations, ZYX Euler angles, quaternions.

Conventions (the hybrid robot appendix, Table I and eq. 13):

* ``R`` maps body coordinates to world coordinates, ``p^O = R p^B`` (the seed's ``R_B^O``).
* ZYX Euler angles ``theta = [theta_1, theta_2, theta_3] = [yaw, pitch, roll]`` with
  ``R = Rot_z(theta_1) Rot_y(theta_2) Rot_x(theta_3)``.
* The body angular velocity is ``omega^B = Q(theta) theta_dot`` (:func:`euler_rate_map`).
* Quaternions are ``[w, x, y, z]`` (scalar first), unit norm, ``R(q)`` as above.

All functions broadcast over leading axes where that is natural (angles of shape ``(...,)``
give matrices of shape ``(..., 3, 3)``). They are hot-path kernels: NaN propagates as in numpy,
but a string, ``None``, complex input or a wrong trailing shape raises
:class:`~reorient.errors.InvalidParameterError` (:func:`_real`).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

from reorient._validate import flag, real_array
from reorient.constants import EULER_SINGULAR_COS, GIMBAL_LOCK_COS
from reorient.errors import InvalidParameterError, SingularityError


def _real(field: str, value: object, tail: tuple[int, ...] = ()) -> np.ndarray:
    """``value`` as a real float array whose trailing axes are ``tail``; a float array is taken
    as is (the hot path), anything else through :func:`~reorient._validate.real_array`."""
    a = value if isinstance(value, np.ndarray) and value.dtype == np.float64 else real_array(field, value)
    if a.ndim < len(tail) or a.shape[a.ndim - len(tail):] != tail:
        want = ", ".join(("...", *map(str, tail)))
        raise InvalidParameterError(field, a.shape, f"an array of shape ({want})")
    return a


def skew(v: np.ndarray) -> np.ndarray:
    """The matrix ``[v x]`` with ``skew(v) @ w == cross(v, w)``; broadcasts over ``v[..., 3]``."""
    v = _real("v", v, (3,))
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([np.stack([z, -w, y], -1),
                     np.stack([w, z, -x], -1),
                     np.stack([-y, x, z], -1)], -2)


def _elementary(angle: np.ndarray | float, i: int, j: int) -> np.ndarray:
    """Rotation by ``angle`` in the (i, j) coordinate plane (right-handed about the third axis)."""
    a = _real("angle", angle)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((*a.shape, 3, 3))
    k = 3 - i - j
    R[..., k, k] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(angle: np.ndarray | float) -> np.ndarray:
    """``Rot_x(a) = [[1, 0, 0], [0, c, -s], [0, s, c]]``.

    The hybrid robot appendix prints ``R_T^B = Rot_x(phi_2)`` with entry (1,3) = 1 (erratum; not a rotation).
    """
    return _elementary(angle, 1, 2)


def rot_y(angle: np.ndarray | float) -> np.ndarray:
    """``Rot_y(a) = [[c, 0, s], [0, 1, 0], [-s, 0, c]]`` (the hybrid robot appendix: wheel rotation
    ``R_W^B``)."""
    return _elementary(angle, 2, 0)


def rot_z(angle: np.ndarray | float) -> np.ndarray:
    """``Rot_z(a) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]``."""
    return _elementary(angle, 0, 1)


def euler_to_matrix(theta: np.ndarray) -> np.ndarray:
    """``R = Rot_z(yaw) Rot_y(pitch) Rot_x(roll)`` for ``theta[..., 3] = [yaw, pitch, roll]``."""
    th = _real("theta", theta, (3,))
    return rot_z(th[..., 0]) @ rot_y(th[..., 1]) @ rot_x(th[..., 2])


def matrix_to_euler(R: np.ndarray) -> np.ndarray:
    """ZYX angles ``[yaw, pitch, roll]`` of a rotation matrix, pitch in ``[-pi/2, pi/2]``.

    ``pitch = atan2(-R20, hypot(R00, R10))`` (accurate near ±pi/2, unlike ``arcsin``),
    ``roll = atan2(R21, R22)``, ``yaw = atan2(R10, R00)``. At pitch = ±pi/2 (gimbal lock) only
    ``yaw ∓ roll`` is defined: roll is set to 0 and ``yaw = atan2(-R01, R11)``, which
    reproduces ``R`` exactly.
    """
    R = _real("R", R, (3, 3))
    cos_pitch = np.hypot(R[..., 0, 0], R[..., 1, 0])
    pitch = np.arctan2(-R[..., 2, 0], cos_pitch)
    lock = cos_pitch < GIMBAL_LOCK_COS
    roll = np.where(lock, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    yaw = np.where(lock, np.arctan2(-R[..., 0, 1], R[..., 1, 1]),
                   np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return np.stack([yaw, pitch, roll], -1)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """``angle`` wrapped to ``[-pi, pi)`` (attitude errors: yaw may cross ±pi)."""
    return (_real("angle", angle) + np.pi) % (2.0 * np.pi) - np.pi


def euler_rate_map(theta: np.ndarray, check: bool = True) -> np.ndarray:
    """``Q(theta)`` with ``omega^B = Q theta_dot`` for ZYX angles (the hybrid robot appendix, eq. 13).

    ``Q = [[-sin t2, 0, 1], [cos t2 sin t3, cos t3, 0], [cos t2 cos t3, -sin t3, 0]]``
    (the printed matrix is right). ``det Q = -cos t2``: singular at pitch ``t2 = ±pi/2``,
    where this raises :class:`SingularityError` with the angle in the message (unless
    ``check`` is False: ``Q`` itself is defined everywhere, only its inverse is not).
    """
    th = _real("theta", theta, (3,))
    s2, c2 = np.sin(th[..., 1]), np.cos(th[..., 1])
    s3, c3 = np.sin(th[..., 2]), np.cos(th[..., 2])
    if flag("check", check) and np.any(np.abs(c2) < EULER_SINGULAR_COS):
        bad = np.atleast_1d(th[..., 1])[np.abs(np.atleast_1d(c2)) < EULER_SINGULAR_COS][0]
        raise SingularityError(f"ZYX Euler-rate map Q(theta) is singular at pitch theta_2 = "
                               f"{bad:.12g} rad (|cos(pitch)| < {EULER_SINGULAR_COS:g})")
    z, o = np.zeros_like(s2), np.ones_like(s2)
    return np.stack([np.stack([-s2, z, o], -1),
                     np.stack([c2 * s3, c3, z], -1),
                     np.stack([c2 * c3, -s3, z], -1)], -2)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion ``[w, x, y, z]`` (normalised first)."""
    q = _real("q", q, (4,))
    w, x, y, z = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def _sqrt(x: float) -> float:
    """``sqrt`` as numpy and numba take it: NaN for a negative or NaN argument, never an error."""
    return math.sqrt(x) if x >= 0.0 else math.nan


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[w, x, y, z]`` with ``w >= 0`` of a single rotation matrix, by
    Shepperd's method: the largest of ``(tr, R00, R11, R22)`` first (the compiled twin
    :func:`reorient.rotation_kernels.matrix_to_quat_into` runs the same operations inside loops;
    ``tests/test_floating_loop.py`` holds them equal)."""
    R = _real("R", R, (3, 3))
    if R.shape != (3, 3):
        raise InvalidParameterError("R", R.shape, "a single 3x3 matrix")
    m = R.tolist()
    tr = m[0][0] + m[1][1] + m[2][2]
    k, best = 0, tr
    for i in range(3):
        if m[i][i] > best:
            k, best = i + 1, m[i][i]
    q = [0.0, 0.0, 0.0, 0.0]
    if k == 0:
        w = 0.5 * _sqrt(1.0 + tr)
        q = [w, (m[2][1] - m[1][2]) / (4 * w), (m[0][2] - m[2][0]) / (4 * w),
             (m[1][0] - m[0][1]) / (4 * w)]
    else:
        i = k - 1
        j, n = (i + 1) % 3, (i + 2) % 3
        r = 0.5 * _sqrt(1.0 + m[i][i] - m[j][j] - m[n][n])
        q[0] = (m[n][j] - m[j][n]) / (4 * r)
        q[1 + i] = r
        q[1 + j] = (m[j][i] + m[i][j]) / (4 * r)
        q[1 + n] = (m[n][i] + m[i][n]) / (4 * r)
    out = np.array(q)
    return -out if out[0] < 0 else out


def _entries(field: str, value: object) -> object:
    """``value`` checked for :func:`quat_rate`: a float array as it is, numbers as a float
    array, symbolic entries (a CasADi planner's) as given; a string, a bool, a complex or a
    missing entry raises naming ``field``."""
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return value
    if isinstance(value, str | bytes) or value is None:
        return real_array(field, value)
    items = list(value) if isinstance(value, list | tuple | np.ndarray) else [value]
    if any(v is None or isinstance(v, str | bytes | bool | np.bool_ | complex | np.complexfloating)
           for v in items):
        return real_array(field, value)
    if all(isinstance(v, numbers.Real) for v in items):
        return real_array(field, value)
    return value


def quat_rate(q: np.ndarray, omega_body: np.ndarray) -> np.ndarray:
    """``q_dot = 1/2 q ⊗ [0, omega^B]`` for a body-frame angular velocity (NaN propagates)."""
    q, omega_body = _entries("q", q), _entries("omega_body", omega_body)
    try:
        w, x, y, z = q
        p, r, s = omega_body
    except (TypeError, ValueError):
        raise InvalidParameterError("q, omega_body", (q, omega_body),
                                    "a quaternion (4 numbers) and an angular velocity (3)") from None
    return np.array(_quat_rate_terms((w, x, y, z), (p, r, s)))


def _quat_rate_terms(q: Sequence[Any], omega_body: Sequence[Any]) -> list[Any]:
    """The four terms of :func:`quat_rate`, unchecked, for any scalar type that multiplies
    (floats, or CasADi symbols: the planners' kinematics)."""
    w, x, y, z = q
    p, r, s = omega_body
    return [0.5 * (-x * p - y * r - z * s), 0.5 * (w * p + y * s - z * r),
            0.5 * (w * r + z * p - x * s), 0.5 * (w * s + x * r - y * p)]


def rotation_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector ``v`` (axis times angle in ``[0, pi]``, rad) with ``R = exp([v x])``, from
    the unit quaternion ``[w, u]`` with ``w >= 0``: ``v = 2 atan2(|u|, w) u / |u|`` (0 for
    ``|u| < 1e-300``; the compiled twin is :func:`reorient.rotation_kernels.quat_to_log`)."""
    w, x, y, z = matrix_to_quat(R).tolist()
    s = _sqrt(x * x + y * y + z * z)
    if s < 1e-300:
        return np.zeros(3)
    g = 2.0 * math.atan2(s, w) / s
    return np.array([g * x, g * y, g * z])


def euler_to_quat(theta: np.ndarray) -> np.ndarray:
    """Quaternion ``[w, x, y, z]`` of ZYX angles ``[yaw, pitch, roll]``."""
    return matrix_to_quat(euler_to_matrix(theta))

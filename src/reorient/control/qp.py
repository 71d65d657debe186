"""QP reorientation controller for any robot with ``n`` appendage coordinates, and its servo.

The hybrid tail + reaction-wheel appendix (the hybrid robot appendix) names a QP controller but gives only the
model; this is the design, for any :class:`~reorient.models.contracts.ReducedModel` (the
hybrid robot, a robot description's ``RobotSpec.reduced()``, the 2-DOF tail).

**Decision variable.** The next appendage rates ``u = phi_dot_cmd`` (rad/s, one per
coordinate), held for one control period ``T`` (``horizon``) and tracked by a rate servo.

**Cost.** The body's angular velocity is affine in ``u`` (the hybrid robot appendix, eq. 12 with momentum):
``omega^B = Jw u + c``, ``Jw = -A^-1 B``, ``c = A^-1 h^B``, ``h^B = R^T h^O``. The tracking
error is measured either in ZYX Euler rates (``theta_dot = Q^-1 omega^B``, eq. 13: ``J =
Q^-1 Jw = -(A Q)^-1 B``), with ``theta_dot_ref = theta_dot_d + K (theta_d - theta)``
(:func:`reference_rate`), or -- near pitch ±pi/2, where ``Q`` is singular -- in body angular
velocity against ``omega_ref`` (:data:`BODY`; see :mod:`reorient.control.attitude`). With
``W = diag(w_yaw, w_pitch, w_roll)`` minimise

    1/2 || W^(1/2) (J u + c - ref) ||^2 + 1/2 lambda || u - u_prev ||^2
    = 1/2 u^T H u + f^T u + const,   H = J^T W J + lambda I,
    f = J^T W (c - ref) - lambda u_prev.

Fewer inputs than axes cannot track all three, so a small yaw weight puts roll and pitch first.

**Constraints** (all linear in ``u``):

* rate limits ``|u_i| <= u_max_i`` (the motors' no-load speeds by default), zero for a
  coordinate switched off;
* stops, looking one step ahead: ``lo <= phi_i + T u_i <= hi``, and a braking bound
  ``|u_i| <= sqrt(2 alpha_b d)`` with ``d`` the distance to the stop being approached and
  ``alpha_b`` a fraction of the deceleration the coordinate's motor can give;
* torque limits: the joint torques that reach ``u`` in one period, ``M_red (u - phi_dot) / T``,
  must lie in the motors' torque-speed band at the current speed (:class:`~reorient.motor.Motor`),
  where ``M_red = C - B^T A^-1 B`` is the joint inertia with the body free (rows scaled to unit
  normals).

**Solvers.** For ``n = 2`` the QP has two variables and eight half-planes; its optimum is the
unconstrained minimiser, on one constraint line, or at a vertex of two, and the first candidate
that satisfies the KKT conditions is the optimum (:func:`_qp2`, exact). For any other ``n`` a
dense dual active-set kernel (:func:`reorient.control.qpsolve.solve_qp`). Empty feasible sets
give :data:`STATUS_NO_COMMON_POINT` (:meth:`ReorientationQP.solve` raises
:class:`~reorient.errors.InfeasibleError`).

**Kernels.** One step is one compiled call (numba, ``cache=True``): the locked inertia from the
hybrid robot's table fitted once, exactly (the plug-in :mod:`reorient.control.qp_table`), from a
rigid-body tree's compiled kernel (:func:`reorient.models.tree_kernel.locked_inertia`), or from the
model's own ``mass_matrix``; then ``Jw``, ``c``, ``M_red`` (:func:`_reduced_terms`), the QP
(:func:`_assemble`) and its solve (:func:`_tick`). The kernels report failures as status
codes; the Python methods turn them into typed errors.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from reorient._kernels.scalar import torque_band
from reorient._numba import numba
from reorient._validate import (
    in_interval,
    integer,
    nonnegative,
    positive,
    real,
    real_array,
    sequence_items,
    typed_fields,
)
from reorient.control.qp2 import KKT_TOL as KKT_TOL
from reorient.control.qp2 import _qp2, _rows2
from reorient.control.qp_table import _mass_entries as _mass_entries  # re-exported (tests)
from reorient.control.qp_table import _mass_table as _mass_table
from reorient.control.qp_table import _table_matrix, table_for
from reorient.control.qpsolve import ITER_PER_BOUND, solve_qp, work_sizes
from reorient.control.qpsolve import OK as QP_OK
from reorient.errors import (
    InfeasibleError,
    InvalidParameterError,
    ReorientError,
    SingularityError,
)
from reorient.models.contracts import ReducedModel
from reorient.models.tree_kernel import TreeArrays, locked_inertia, tree_buffers, tree_from_buffers
from reorient.motor import Motor
from reorient.rotation_kernels import wrap_angle as wrap_one
from reorient.rotations import EULER_SINGULAR_COS, euler_rate_map

#: default weights on (yaw, pitch, roll) rate errors: roll and pitch first
DEFAULT_WEIGHTS = (0.02, 1.0, 1.0)
#: default regularisation toward the previous command (weight relative to W)
DEFAULT_REGULARIZATION = 1e-7
#: default control period / look-ahead (s)
DEFAULT_HORIZON = 2e-3
#: fraction of a motor's torque limit assumed available for braking before a stop
BRAKING_FRACTION = 0.5
#: default distance (rad) a coordinate may be measured past a stop and still count as resting on
#: it: one control period of overshoot (the servo lags the commanded rate) or a stop's compliance
DEFAULT_STOP_TOLERANCE = 2e-3
#: status codes of the step kernels (:func:`_assemble`, :func:`_tick`)
_OK, _SINGULAR_PITCH, _BEYOND_STOP, _NO_COMMON_POINT, _NONFINITE = 0, 1, 2, 3, 4
STATUS_OK, STATUS_SINGULAR, STATUS_BEYOND_STOP = _OK, _SINGULAR_PITCH, _BEYOND_STOP
STATUS_NO_COMMON_POINT, STATUS_NONFINITE = _NO_COMMON_POINT, _NONFINITE

#: ``h_body``'s default: no momentum
_NO_MOMENTUM = (0.0, 0.0, 0.0)
#: the ``tick`` entry's answer when an argument is not a float64 vector of its length: the
#: Python side then checks and converts it (:meth:`ReorientationQP.tick`)
_BAD_ARGUMENTS = -1

# The kernels below are compiled with numba and cached on disk. Module-level constants are
# frozen into the compiled code, and the cache is keyed by the kernel modules' sources
# (reorient._numba); EULER_SINGULAR_COS (another module) is passed in ``consts`` instead.
_jit = numba.njit(cache=True)


class QPConstants(NamedTuple):
    """The step's constants (the model side of :class:`ReorientationQP`, fixed at construction;
    the kernels read them as one float array, ``ReorientationQP.workspace()``'s companion
    ``consts``, at the positions :data:`W_YAW` ... :data:`SINGULAR_COS` named after its fields)."""

    #: weights on the yaw, pitch and roll rate errors
    w_yaw: float
    w_pitch: float
    w_roll: float
    #: ``lambda``, the pull toward the previous command
    regularization: float
    #: control period ``T`` (s)
    horizon: float
    #: fraction of a motor's torque limit assumed available to brake before a stop
    braking_fraction: float
    #: how far past a stop (rad) still counts as resting on it
    stop_tolerance: float
    #: below this ``|cos(pitch)|`` the Euler metric is singular
    #: (:data:`reorient.constants.EULER_SINGULAR_COS`)
    singular_cos: float


#: where each :class:`QPConstants` field sits in the kernels' ``consts`` array
W_YAW, W_PITCH, W_ROLL, REGULARIZATION, HORIZON, BRAKING, STOP_TOLERANCE, SINGULAR_COS = range(8)
assert QPConstants._fields[HORIZON] == "horizon" and len(QPConstants._fields) == SINGULAR_COS + 1


def reference_rate(theta: np.ndarray, theta_d: np.ndarray, theta_dot_d: np.ndarray,
                   gain: np.ndarray | float) -> np.ndarray:
    """``theta_dot_ref = theta_dot_d + K wrap(theta_d - theta)`` (ZYX angles, rad and rad/s);
    the error is wrapped to ``[-pi, pi)`` so a yaw crossing ±pi is not a 2 pi error. Elementwise
    (broadcasting) :func:`reference_rate_one`, the law the compiled controller step runs."""
    args = [real_array(k, v) for k, v in (("theta", theta), ("theta_d", theta_d),
                                           ("theta_dot_d", theta_dot_d), ("gain", gain))]
    try:
        np.broadcast_shapes(*(a.shape for a in args))
    except ValueError:
        raise InvalidParameterError("theta, theta_d, theta_dot_d, gain", [a.shape for a in args],
                                    "shapes that broadcast together") from None
    return np.vectorize(reference_rate_one, otypes=[float])(*args)


@_jit
def reference_rate_one(theta: float, theta_d: float, theta_dot_d: float, gain: float) -> float:
    """:func:`reference_rate` of one angle (compiled)."""
    return theta_dot_d + gain * wrap_one(theta_d - theta)


# -- the QP of one step, for any number of coordinates ---------------------------------
#: rows of :attr:`ReorientationQP._groups` (one column per coordinate)
_RATE, _LO, _HI, _HAS_MOTOR, _STALL, _NO_LOAD, _TORQUE_LIMIT = range(7)
#: metric of the attitude-rate error: ZYX Euler rates, or body angular velocity
EULER, BODY = 0, 1


@_jit
def _reduced_terms_into(M: np.ndarray, h: np.ndarray, Jw: np.ndarray, c: np.ndarray,
                        M_red: np.ndarray) -> None:
    """``Jw``, ``c``, ``M_red`` of :func:`_reduced_terms` written into the given arrays."""
    n = M.shape[0] - 3
    a00, a01, a02, a11, a12, a22 = M[0, 0], M[0, 1], M[0, 2], M[1, 1], M[1, 2], M[2, 2]
    # adjugate of the symmetric A
    i00, i01, i02 = a11 * a22 - a12 * a12, a02 * a12 - a01 * a22, a01 * a12 - a02 * a11
    i11, i12, i22 = a00 * a22 - a02 * a02, a01 * a02 - a00 * a12, a00 * a11 - a01 * a01
    inv = 1.0 / (a00 * i00 + a01 * i01 + a02 * i02)
    i00, i01, i02, i11, i12, i22 = i00 * inv, i01 * inv, i02 * inv, i11 * inv, i12 * inv, i22 * inv
    for j in range(n):
        b0, b1, b2 = M[0, 3 + j], M[1, 3 + j], M[2, 3 + j]
        Jw[0, j] = -(i00 * b0 + i01 * b1 + i02 * b2)
        Jw[1, j] = -(i01 * b0 + i11 * b1 + i12 * b2)
        Jw[2, j] = -(i02 * b0 + i12 * b1 + i22 * b2)
    c[0] = i00 * h[0] + i01 * h[1] + i02 * h[2]
    c[1] = i01 * h[0] + i11 * h[1] + i12 * h[2]
    c[2] = i02 * h[0] + i12 * h[1] + i22 * h[2]
    for i in range(n):
        for j in range(n):
            M_red[i, j] = (M[3 + i, 3 + j] + M[0, 3 + i] * Jw[0, j] + M[1, 3 + i] * Jw[1, j]
                           + M[2, 3 + i] * Jw[2, j])


@_jit
def _reduced_terms(M: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Jw, c, M_red)`` of ``omega^B = Jw phi_dot + c`` from the locked inertia ``M``:
    ``Jw = -A^-1 B``, ``c = A^-1 h^B`` (the hybrid robot appendix, eq. 12 with momentum) and
    the joint inertia with the body free ``M_red = C - B^T A^-1 B = C + B^T Jw``."""
    n = M.shape[0] - 3
    Jw, c, M_red = np.empty((3, n)), np.empty(3), np.empty((n, n))
    _reduced_terms_into(M, h, Jw, c, M_red)
    return Jw, c, M_red


def work_size(n: int) -> tuple[int, int]:
    """``(float64, int64)`` lengths of the step kernels' workspace for ``n`` coordinates:
    the QP's arrays (:func:`_views`) and the active-set kernel's scratch."""
    n = integer("n", n)
    if n < 1:
        raise InvalidParameterError("n", n, "an integer >= 1")
    nw, niw = work_sizes(n, n)
    return 3 * n * n + 13 * n + 6 + nw, 2 * n + niw


@_jit
def _views(work: np.ndarray, n: int) -> tuple[np.ndarray, ...]:
    """``(H, f, lb, ub, G, glo, ghi, Jw, c, M_red, J, d, lam, qp_work)``: views of ``work``."""
    nn, a = n * n, 0
    H = work[a:a + nn].reshape((n, n))
    a += nn
    f, lb, ub = work[a:a + n], work[a + n:a + 2 * n], work[a + 2 * n:a + 3 * n]
    a += 3 * n
    G = work[a:a + nn].reshape((n, n))
    a += nn
    glo, ghi = work[a:a + n], work[a + n:a + 2 * n]
    a += 2 * n
    Jw, c = work[a:a + 3 * n].reshape((3, n)), work[a + 3 * n:a + 3 * n + 3]
    a += 3 * n + 3
    M_red = work[a:a + nn].reshape((n, n))
    a += nn
    J, d = work[a:a + 3 * n].reshape((3, n)), work[a + 3 * n:a + 3 * n + 3]
    a += 3 * n + 3
    return H, f, lb, ub, G, glo, ghi, Jw, c, M_red, J, d, work[a:a + 2 * n], work[a + 2 * n:]


@_jit
def _finite(x: np.ndarray) -> bool:
    for v in x.ravel():
        if not math.isfinite(v):
            return False
    return True


@_jit
def _assemble(M: np.ndarray, consts: np.ndarray, groups: np.ndarray, mode: int,
              theta_2: float, theta_3: float, ref: np.ndarray, h: np.ndarray, phi: np.ndarray,
              phi_dot: np.ndarray, prev: np.ndarray, relax_torque: bool, work: np.ndarray
              ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                         np.ndarray, np.ndarray, np.ndarray]:
    """``(status, H, f, lb, ub, G, glo, ghi, M_red)`` of one step's QP (module docstring):
    ``min 1/2 u^T H u + f^T u`` s.t. ``lb <= u <= ub``, ``glo <= G u <= ghi`` (torque rows with
    unit normals). ``status`` is :data:`_OK`, :data:`_BEYOND_STOP` (a coordinate past a stop by
    more than the tolerance: its box then only allows rates back inside, at the rate limit if
    one period is not enough), :data:`_SINGULAR_PITCH` or :data:`_NONFINITE` (then the arrays
    are undefined). The arrays are views of ``work`` (:func:`work_size`); nothing is allocated."""
    n = M.shape[0] - 3
    w_yaw, w_pitch, w_roll = consts[W_YAW], consts[W_PITCH], consts[W_ROLL]
    lam, T, braking = consts[REGULARIZATION], consts[HORIZON], consts[BRAKING]
    stop_tol, singular_cos = consts[STOP_TOLERANCE], consts[SINGULAR_COS]
    H, f, lb, ub, G, glo, ghi, Jw, c, M_red, J, d, _, _ = _views(work, n)
    if not (_finite(M) and _finite(ref) and _finite(h) and _finite(phi) and _finite(phi_dot)
            and _finite(prev) and math.isfinite(theta_2) and math.isfinite(theta_3)):
        return _NONFINITE, H, f, lb, ub, G, glo, ghi, M_red
    if mode == EULER and abs(math.cos(theta_2)) < singular_cos:
        return _SINGULAR_PITCH, H, f, lb, ub, G, glo, ghi, M_red
    _reduced_terms_into(M, h, Jw, c, M_red)
    # cost rows: theta_dot = Q^-1 omega (Euler) or omega itself, weights per axis
    if mode == EULER:  # (small products written out: numba's @ goes through BLAS)
        # Q^-1 (the hybrid robot appendix, eq. 13 inverted): yaw rate (s3 wy + c3 wz) / c2,
        # pitch rate c3 wy - s3 wz, roll rate wx + s2 yaw rate
        s2, c2 = math.sin(theta_2), math.cos(theta_2)
        s3, c3 = math.sin(theta_3), math.cos(theta_3)
        q01, q02 = s3 / c2, c3 / c2
        for j in range(n):
            J[0, j] = q01 * Jw[1, j] + q02 * Jw[2, j]
            J[1, j] = c3 * Jw[1, j] - s3 * Jw[2, j]
            J[2, j] = Jw[0, j] + s2 * J[0, j]
        d[0] = q01 * c[1] + q02 * c[2] - ref[0]
        d[1] = c3 * c[1] - s3 * c[2] - ref[1]
        d[2] = c[0] + s2 * (q01 * c[1] + q02 * c[2]) - ref[2]
        w = (w_yaw, w_pitch, w_roll)
    else:
        for a in range(3):
            for j in range(n):
                J[a, j] = Jw[a, j]
            d[a] = c[a] - ref[a]
        w = (w_roll, w_pitch, w_yaw)  # body x, y, z: roll, pitch, yaw axes when level
    for i in range(n):
        for j in range(i, n):
            acc = w[0] * J[0, i] * J[0, j] + w[1] * J[1, i] * J[1, j] + w[2] * J[2, i] * J[2, j]
            H[i, j] = H[j, i] = acc
        H[i, i] += lam
        f[i] = w[0] * J[0, i] * d[0] + w[1] * J[1, i] * d[1] + w[2] * J[2, i] * d[2] - lam * prev[i]
    status = _OK
    for g in range(n):
        r, lo, hi, x = groups[_RATE, g], groups[_LO, g], groups[_HI, g], phi[g]
        has_motor = groups[_HAS_MOTOR, g] > 0.0
        lb[g], ub[g] = -r, r
        if not lo - stop_tol <= x <= hi + stop_tol:
            status = _BEYOND_STOP
        # stops one period ahead; braking within a fraction of the motor's torque before them
        ub[g] = min(ub[g], (hi - x) / T)
        lb[g] = max(lb[g], (lo - x) / T)
        if has_motor:
            brake = 2.0 * braking * groups[_TORQUE_LIMIT, g] / M_red[g, g]
            if hi < math.inf:
                ub[g] = min(ub[g], math.sqrt(brake * max(hi - x, 0.0)))
            if lo > -math.inf:
                lb[g] = max(lb[g], -math.sqrt(brake * max(x - lo, 0.0)))
        if ub[g] < lb[g]:  # past a stop by more than one period at the rate limit
            if x > hi:
                ub[g] = lb[g]
            else:
                lb[g] = ub[g]
        # torque row: tau = M_red (u - phi_dot) / T within the motor's band at phi_dot
        norm = 0.0
        for j in range(n):
            norm += M_red[g, j] * M_red[g, j]
        norm = math.sqrt(norm)
        b = 0.0
        for j in range(n):
            G[g, j] = M_red[g, j] / norm
            b += G[g, j] * phi_dot[j]
        if has_motor and not relax_torque:
            t_lo, t_hi = torque_band(groups[_STALL, g], groups[_NO_LOAD, g],
                                      groups[_TORQUE_LIMIT, g], phi_dot[g])
            glo[g], ghi[g] = b + t_lo * T / norm, b + t_hi * T / norm
        else:
            glo[g], ghi[g] = -math.inf, math.inf
    return status, H, f, lb, ub, G, glo, ghi, M_red


@_jit
def _tick(M: np.ndarray, consts: np.ndarray, groups: np.ndarray, mode: int, theta_2: float,
          theta_3: float, ref: np.ndarray, h: np.ndarray, phi: np.ndarray, phi_dot: np.ndarray,
          prev: np.ndarray, relax_torque: bool, out: np.ndarray, work: np.ndarray,
          iwork: np.ndarray) -> int:
    """One control step: :func:`_assemble`, then :func:`_qp2` for two coordinates or the dense
    active-set kernel :func:`~reorient.control.qpsolve.solve_qp` otherwise. ``out`` (``2 n``)
    receives the command ``u`` and the rate servo's coordinate torques ``M_red (u - phi_dot) / T``
    (the law the torque rows assume); the status is returned (:data:`_NO_COMMON_POINT` if no
    command exists, ``out`` then NaN)."""
    status, H, f, lb, ub, G, glo, ghi, M_red = _assemble(M, consts, groups, mode, theta_2, theta_3,
                                                         ref, h, phi, phi_dot, prev, relax_torque,
                                                         work)
    n = M.shape[0] - 3
    if status == _SINGULAR_PITCH or status == _NONFINITE:
        out[:] = math.nan
        return status
    if n == 2:
        u1, u2, ok = _qp2(H[0, 0], H[0, 1], H[1, 1], f[0], f[1], _rows2(lb, ub, G, glo, ghi))
        out[0], out[1] = u1, u2
    else:
        lam, qp_work = _views(work, n)[12:]
        status_qp, _ = solve_qp(H, f, lb, ub, G, glo, ghi, 2 * ITER_PER_BOUND * 2 * n, out[:n],
                                lam, iwork[:2 * n], qp_work, iwork[2 * n:])
        ok = status_qp == QP_OK
    if not ok:
        out[:] = math.nan
        return _NO_COMMON_POINT
    T = consts[HORIZON]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += M_red[i, j] * (out[j] - phi_dot[j])
        out[n + i] = acc / T
    return status


@_jit
def _tick_table(coef: np.ndarray, consts: np.ndarray, groups: np.ndarray, mode: int,
                theta_2: float, theta_3: float, ref: np.ndarray, h: np.ndarray, phi: np.ndarray,
                phi_dot: np.ndarray, prev: np.ndarray, relax_torque: bool, out: np.ndarray,
                work: np.ndarray, iwork: np.ndarray) -> int:
    """:func:`_tick` with the hybrid robot's fitted mass table (:func:`_table_matrix`)."""
    return _tick(_table_matrix(coef, phi[0], phi[1]), consts, groups, mode, theta_2, theta_3,
                 ref, h, phi, phi_dot, prev, relax_torque, out, work, iwork)


@_jit
def _tick_tree(tree: TreeArrays, consts: np.ndarray, groups: np.ndarray, mode: int,
               theta_2: float, theta_3: float, ref: np.ndarray, h: np.ndarray, phi: np.ndarray,
               phi_dot: np.ndarray, prev: np.ndarray, relax_torque: bool, out: np.ndarray,
               work: np.ndarray, iwork: np.ndarray) -> int:
    """:func:`_tick` with a rigid-body tree's compiled locked inertia
    (:func:`~reorient.models.tree_kernel.locked_inertia`)."""
    return _tick(locked_inertia(tree, phi), consts, groups, mode, theta_2, theta_3, ref, h, phi,
                 phi_dot, prev, relax_torque, out, work, iwork)


@_jit
def _shapes_ok(n: int, theta: np.ndarray, ref: np.ndarray, h: np.ndarray, phi: np.ndarray,
               phi_dot: np.ndarray, prev: np.ndarray, out: np.ndarray) -> bool:
    return (theta.shape[0] == 3 and ref.shape[0] == 3 and h.shape[0] == 3 and phi.shape[0] == n
            and phi_dot.shape[0] == n and prev.shape[0] == n and out.shape[0] == 2 * n)


@_jit
def _entry_table(coef: np.ndarray, consts: np.ndarray, groups: np.ndarray, mode: int,
                 theta: np.ndarray, ref: np.ndarray, h: np.ndarray, phi: np.ndarray,
                 phi_dot: np.ndarray, prev: np.ndarray, relax_torque: bool, out: np.ndarray,
                 work: np.ndarray, iwork: np.ndarray) -> int:
    """:meth:`ReorientationQP.tick`'s call of :func:`_tick_table` from Python: the arguments as
    given (``theta`` whole), their lengths checked here (:data:`_BAD_ARGUMENTS` if one is off)."""
    if not _shapes_ok(groups.shape[1], theta, ref, h, phi, phi_dot, prev, out):
        return _BAD_ARGUMENTS
    return _tick_table(coef, consts, groups, mode, theta[1], theta[2], ref, h, phi, phi_dot, prev,
                       relax_torque, out, work, iwork)


@_jit
def _entry_tree(tree_f: np.ndarray, tree_i: np.ndarray, consts: np.ndarray, groups: np.ndarray,
                mode: int, theta: np.ndarray, ref: np.ndarray, h: np.ndarray, phi: np.ndarray,
                phi_dot: np.ndarray, prev: np.ndarray, relax_torque: bool, out: np.ndarray,
                work: np.ndarray, iwork: np.ndarray) -> int:
    """:func:`_entry_table` for a tree, given as its two buffers
    (:func:`~reorient.models.tree_kernel.tree_buffers`: two arrays cross from Python faster
    than the fifteen of a :class:`TreeArrays`)."""
    if not _shapes_ok(groups.shape[1], theta, ref, h, phi, phi_dot, prev, out):
        return _BAD_ARGUMENTS
    return _tick_tree(tree_from_buffers(tree_f, tree_i), consts, groups, mode, theta[1],
                      theta[2], ref, h, phi, phi_dot, prev, relax_torque, out, work, iwork)


_F1, _F2, _F3 = numba.float64[::1], numba.float64[:, ::1], numba.float64[:, :, ::1]
_I1 = numba.int64[::1]
_ENTRY_TAIL = (numba.int64, _F1, _F1, _F1, _F1, _F1, _F1, numba.boolean, _F1, _F1, _I1)


@functools.cache
def _entries() -> tuple[Any, Any]:
    """The two entries compiled (or loaded from the cache) for float64 vectors only, then closed
    to other argument types: anything else raises TypeError at once (never a compile), and
    :meth:`ReorientationQP.tick` then checks and converts it."""
    _entry_table.compile((_F2, _F1, _F2, *_ENTRY_TAIL))
    _entry_tree.compile((_F1, _I1, _F1, _F2, *_ENTRY_TAIL))
    for entry in (_entry_table, _entry_tree):
        entry.disable_compile()
    return _entry_table, _entry_tree


def _no_common_point(rows: np.ndarray) -> InfeasibleError:
    return InfeasibleError("QP constraints have no common point: " + "; ".join(
        f"{lo:.6g} <= {n1:+.4g} u1 {n2:+.4g} u2 <= {hi:.6g}" for n1, n2, lo, hi in rows.tolist()))


def solve_qp2(h11: float, h12: float, h22: float, f1: float, f2: float,
              rows: Sequence[tuple[float, float, float, float]] | np.ndarray
              ) -> tuple[float, float]:
    """Exact minimiser of ``1/2 u^T H u + f^T u`` s.t. ``lo <= n1 u1 + n2 u2 <= hi``.

    ``rows`` holds four two-sided constraints ``(n1, n2, lo, hi)`` with unit normals; ``H``
    must be positive definite. The optimum is the unconstrained minimiser ``u0``, the
    minimiser on one bound, or a vertex of two bounds, and a candidate that is feasible with
    nonnegative multipliers (KKT) is the unique optimum, so candidates may be tried in any
    order: ``u0``; vertices of two rows that ``u0`` violates (the usual case when both motors
    saturate); one violated bound; a violated bound with either bound of another row. Only a
    bound that ``u0`` violates can be active alone with a positive multiplier, and every
    optimal active set contains such a bound (otherwise ``u0`` would be optimal), which prunes
    the enumeration; no candidate passing means the constraints have no common point.
    The compiled kernel is :func:`_qp2`.
    """
    R = real_array("rows", rows)
    if R.shape != (4, 4):
        raise InvalidParameterError("rows", rows, "four rows (n1, n2, lo, hi)")
    h11, h12, h22 = (real(k, v) for k, v in (("h11", h11), ("h12", h12), ("h22", h22)))
    f1, f2 = real("f1", f1), real("f2", f2)
    # checks in plain floats: this wrapper is also timed against general solvers
    if not (h11 > 0.0 and h11 * h22 - h12 * h12 > 0.0):
        raise InvalidParameterError("H", (h11, h12, h22), "positive definite (h11 > 0, det > 0)")
    if not (math.isfinite(f1) and math.isfinite(f2)):
        raise InvalidParameterError("f", (f1, f2), "finite")
    for n1, n2, lo, hi in R.tolist():
        if not abs(math.hypot(n1, n2) - 1.0) <= 1e-9 or lo != lo or hi != hi:
            raise InvalidParameterError("rows", rows, "unit normals (n1^2 + n2^2 = 1), no NaN")
    u1, u2, ok = _qp2(float(h11), float(h12), float(h22), float(f1), float(f2), R)
    if not ok:
        raise _no_common_point(R)
    return u1, u2


@dataclass(frozen=True)
class QPMatrices:
    """One step's QP in standard form: ``min 1/2 u^T H u + f^T u`` s.t. ``G u <= g``."""

    H: np.ndarray
    f: np.ndarray
    G: np.ndarray
    g: np.ndarray


def _vec(x: Sequence[float] | np.ndarray, n: int, field: str) -> np.ndarray:
    """:func:`_vector` with fast paths for a float64 vector of the right length (no copy) and a
    list or tuple of ``n`` Python floats (the closed loop's own arguments)."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (n,) and x.flags.c_contiguous:
        return x
    if type(x) in (list, tuple) and len(x) == n and all(type(v) is float for v in x):
        return np.array(x)
    return _vector(field, x, n)


def _pitch_roll(theta: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """Pitch and roll of ZYX ``theta = [yaw, pitch, roll]`` as floats (checked as :func:`_vec`)."""
    _, pitch, roll = _vec(theta, 3, "theta").tolist()
    return pitch, roll


def _vector(field: str, x: Sequence[float] | np.ndarray, n: int) -> np.ndarray:
    """``x`` as a contiguous float64 vector of length ``n`` (the kernels' argument type); text,
    complex or boolean entries are refused (:func:`~reorient._validate.real_array`)."""
    return np.ascontiguousarray(real_array(field, x, (n,)))


class ReorientationQP:
    """The QP step of the reorientation controller for any :class:`ReducedModel`
    (module docstring), one decision variable per appendage coordinate.

    Parameters
    ----------
    model
        Any reduced model: :class:`HybridTailWheel`, ``RobotSpec.reduced()``, the 2-DOF tail.
    weights
        ``(w_yaw, w_pitch, w_roll)`` >= 0 on the attitude-rate tracking error.
    regularization
        ``lambda`` > 0, pull toward the previous command (also makes ``H`` definite).
    horizon
        Control period ``T`` (s): the look-ahead of the stops and the torque limits.
    rate_limits
        Largest rate of each coordinate (rad/s); default the model's (:attr:`ReducedModel.rate_limits`,
        the motors' output no-load speeds for the hybrid robot and for a robot description).
    actuated
        Which coordinates the controller may move: booleans, one per coordinate, or a set of
        coordinate names (default all); the others are held at zero rate (the tail-only and
        wheels-only variants of the same robot).
    motors
        The motor on each coordinate (or None: no torque row); default the model's.
    limits
        ``(lower, upper)`` stops of each coordinate; default the model's.
    stop_tolerance
        How far (rad) a coordinate may be measured past a stop and still count as resting on it.
    braking_fraction
        Fraction of a motor's torque limit assumed available to brake before a stop.
    """

    def __init__(self, model: ReducedModel, weights: Sequence[float] = DEFAULT_WEIGHTS,
                 regularization: float = DEFAULT_REGULARIZATION,
                 horizon: float = DEFAULT_HORIZON,
                 rate_limits: Sequence[float] | None = None,
                 actuated: Sequence[bool] | Collection[str] | None = None,
                 stop_tolerance: float = DEFAULT_STOP_TOLERANCE,
                 motors: Sequence[Motor | None] | None = None,
                 limits: Sequence[tuple[float, float]] | None = None,
                 braking_fraction: float = BRAKING_FRACTION) -> None:
        if not isinstance(model, ReducedModel):
            raise InvalidParameterError("model", model, "a ReducedModel (e.g. RobotSpec.reduced())")
        self.model = model
        n = model.n_appendages
        names = model.appendage_names
        self.weights = tuple(nonnegative(f"weights[{i}]", w)
                             for i, w in enumerate(sequence_items("weights", weights, 3)))
        self.regularization = positive("regularization", regularization)
        self.horizon = positive("horizon", horizon)
        self.stop_tolerance = nonnegative("stop_tolerance", stop_tolerance)
        self.braking_fraction = in_interval("braking_fraction", braking_fraction, 0.0, 1.0,
                                            closed_lo=False)
        self.actuated = _actuated(actuated, names)
        self.motors = tuple(model.motors if motors is None else sequence_items("motors", motors))
        if len(self.motors) != n or not all(m is None or isinstance(m, Motor) for m in self.motors):
            raise InvalidParameterError("motors", motors, f"{n} Motors or None, one per coordinate "
                                        f"({', '.join(names)})")
        self.limits = _limits(model.coordinate_limits if limits is None else limits, names)
        given = model.rate_limits if rate_limits is None else sequence_items("rate_limits", rate_limits)
        if len(given) != n:
            raise InvalidParameterError("rate_limits", rate_limits, f"{n} rates, one per coordinate")
        rates = tuple(_rate(f"rate_limits[{i}]", r) for i, r in enumerate(given))
        for name, r, on in zip(names, rates, self.actuated, strict=True):
            if on and not math.isfinite(r):
                raise InvalidParameterError(f"rate_limits[{name!r}]", r, "a finite rate limit (the "
                                            "coordinate has no motor or velocity limit to take it from)")
        self.rate_limits = tuple(r if on else 0.0 for r, on in zip(rates, self.actuated, strict=True))
        groups = np.zeros((7, n))
        for g, (m, (lo, hi), r) in enumerate(zip(self.motors, self.limits, self.rate_limits,
                                                  strict=True)):
            groups[[_RATE, _LO, _HI], g] = r, lo, hi
            if m is not None:
                groups[[_HAS_MOTOR, _STALL, _NO_LOAD, _TORQUE_LIMIT], g] = (
                    1.0, m.output_stall_torque, m.output_no_load_speed, m.torque_limit)
        self._groups = groups
        #: the step's constants (:class:`QPConstants`); the kernels read them as :attr:`consts`
        self.constants = QPConstants(*self.weights, self.regularization, self.horizon,
                                     self.braking_fraction, self.stop_tolerance,
                                     EULER_SINGULAR_COS)
        self._consts = np.array(self.constants)
        self._zeros = np.zeros(n)
        #: the step kernels' workspace (one instance is not to be stepped from two threads)
        nw, niw = work_size(n)
        self._work, self._iwork = np.empty(nw), np.empty(niw, np.int64)
        #: where the step's locked inertia comes from: the hybrid robot's fitted table, a
        #: tree's compiled kernel, or the model's own ``mass_matrix``
        self._coef = table_for(model)
        tree = getattr(model, "tree", None)
        self._tree = tree if isinstance(tree, TreeArrays) else None
        self._tree_buffers = None if self._tree is None else tree_buffers(self._tree)
        self._n = n
        self._zero3 = np.zeros(3)

    @property
    def n(self) -> int:
        """Number of decision variables (appendage coordinates)."""
        return self.model.n_appendages

    def workspace(self) -> tuple[np.ndarray, np.ndarray]:
        """A fresh ``(float64, int64)`` workspace of the step kernels (:func:`work_size`): the
        data side, owned by whoever steps (a :class:`~reorient.control.attitude.QPController`
        has its own; :meth:`tick` uses the QP's)."""
        nw, niw = work_size(self.n)
        return np.empty(nw), np.empty(niw, np.int64)

    def mass_matrix(self, phi: Sequence[float] | np.ndarray) -> np.ndarray:
        """The locked inertia the step uses at ``phi`` (the table, the tree kernel or the model's)."""
        phi = _vector("phi", phi, self.n)
        if self._coef is not None:
            return _table_matrix(self._coef, phi[0], phi[1])
        if self._tree is not None:
            return locked_inertia(self._tree, phi)
        return np.ascontiguousarray(self.model.mass_matrix(phi), dtype=np.float64)

    def joint_inertia(self, phi: Sequence[float] | np.ndarray) -> np.ndarray:
        """``M_red = C - B^T A^-1 B`` (n x n) at ``phi`` from the step's kernel: the joint inertia
        with the body free that the torque rows use (kg m^2)."""
        return _reduced_terms(self.mass_matrix(phi), np.zeros(3))[2]

    def servo_gain(self, phi: Sequence[float] | np.ndarray) -> np.ndarray:
        """``M_red / T``: the rate-servo law ``tau = M_red (u - phi_dot) / T`` that the torque
        rows assume, so a command the QP accepts needs no clipping (N m s/rad)."""
        return self.joint_inertia(phi) / self.horizon

    def jacobian(self, theta: Sequence[float], phi: Sequence[float],
                 h_body: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """``(J, c)`` of ``theta_dot = J phi_dot + c`` from the step's kernel (for checks)."""
        theta = _vector("theta", theta, 3)
        Jw, c, _ = _reduced_terms(self.mass_matrix(phi), _vector("h_body", h_body, 3))
        Q = euler_rate_map(theta)  # raises SingularityError at pitch ±pi/2
        return np.linalg.solve(Q, Jw), np.linalg.solve(Q, c)

    def _args(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
              ref: Sequence[float], h_body: Sequence[float], u_prev: Sequence[float] | None
              ) -> tuple[float, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The step kernels' arguments ``(pitch, roll, ref, h, phi, phi_dot, u_prev)``, checked
        and converted (no copy for float64 arrays)."""
        n = self.n
        t2, t3 = _pitch_roll(theta)
        return (t2, t3, _vec(ref, 3, "theta_dot_ref"), _vec(h_body, 3, "h_body"),
                _vec(phi, n, "phi"), _vec(phi_dot, n, "phi_dot"),
                self._zeros if u_prev is None else _vec(u_prev, n, "u_prev"))

    def tick(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
             ref: Sequence[float], h_body: Sequence[float] = _NO_MOMENTUM,
             u_prev: Sequence[float] | None = None, relax_torque: bool = False,
             mode: int = EULER) -> tuple[np.ndarray, np.ndarray, int]:
        """``(u, tau, status)``: one control step as one compiled call, without raising (the
        closed loop's entry point; :meth:`solve` raises instead).

        ``u`` are the commanded rates (rad/s) and ``tau = M_red (u - phi_dot) / T`` the rate
        servo's coordinate torques (N m), the law the QP's torque rows assume
        (:meth:`servo_gain`). ``mode`` :data:`EULER`: ``ref`` is the desired ZYX Euler rates;
        :data:`BODY`: the desired body angular velocity ``omega^B`` (no singularity; the
        weights then act on body ``x, y, z`` as roll, pitch, yaw). ``status``
        :data:`STATUS_OK`, :data:`STATUS_BEYOND_STOP` (a coordinate past its stop by more than
        the tolerance: the command moves it back), :data:`STATUS_NO_COMMON_POINT` (``u`` NaN),
        :data:`STATUS_SINGULAR` (Euler mode at pitch ±pi/2) or :data:`STATUS_NONFINITE` (NaN
        or infinite input).
        """
        n = self._n
        out = np.empty(2 * n)
        prev = self._zeros if u_prev is None else u_prev
        h = self._zero3 if h_body is _NO_MOMENTUM else h_body
        status = _BAD_ARGUMENTS
        if self._coef is not None or self._tree is not None:
            table, tree = _entries()
            try:  # float64 vectors of the right lengths go straight in (the closed loop's case)
                if self._coef is not None:
                    status = table(self._coef, self._consts, self._groups, mode, theta, ref, h,
                                   phi, phi_dot, prev, relax_torque, out, self._work, self._iwork)
                else:
                    f, i = self._tree_buffers
                    status = tree(f, i, self._consts, self._groups, mode, theta, ref, h, phi,
                                  phi_dot, prev, relax_torque, out, self._work, self._iwork)
            except TypeError:  # other types: checked and converted below
                pass
        if status != _BAD_ARGUMENTS:
            return out[:n], out[n:], status
        t2, t3, ref_, h, phi_, dphi, prev = self._args(theta, phi, phi_dot, ref, h_body, u_prev)
        args = (self._consts, self._groups, int(mode), t2, t3, ref_, h, phi_, dphi, prev,
                bool(relax_torque))
        if self._coef is not None:
            status = _tick_table(self._coef, *args, out, self._work, self._iwork)
        elif self._tree is not None:
            status = _tick_tree(self._tree, *args, out, self._work, self._iwork)
        else:
            status = _tick(self.mass_matrix(phi_), *args, out, self._work, self._iwork)
        return out[:n], out[n:], int(status)

    def command(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
                ref: Sequence[float], h_body: Sequence[float] = (0.0, 0.0, 0.0),
                u_prev: Sequence[float] | None = None, relax_torque: bool = False,
                mode: int = EULER) -> tuple[np.ndarray, int]:
        """``(u, status)`` of :meth:`tick` (the commanded rates and the kernel's status)."""
        u, _, status = self.tick(theta, phi, phi_dot, ref, h_body, u_prev, relax_torque, mode)
        return u, status

    def solve(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
              theta_dot_ref: Sequence[float], h_body: Sequence[float] = (0.0, 0.0, 0.0),
              u_prev: Sequence[float] | None = None, relax_torque: bool = False
              ) -> tuple[float, ...]:
        """Commanded rates (rad/s), one per coordinate, for one control step.

        ``theta`` ZYX angles, ``phi``/``phi_dot`` appendage angles and rates, ``theta_dot_ref``
        the desired Euler rates, ``h_body = R^T h^O`` the momentum in body axes, ``u_prev`` the
        previous command (default zeros). Raises :class:`InfeasibleError` if the limits leave no
        command or a coordinate is past its stop by more than ``stop_tolerance``,
        :class:`SingularityError` at pitch ±pi/2 and :class:`InvalidParameterError` on NaN.
        ``relax_torque`` drops the torque rows (the servo then saturates): the fallback of a
        closed loop when an appendage moves too fast to brake within its torque.
        """
        u, status = self.command(theta, phi, phi_dot, theta_dot_ref, h_body, u_prev, relax_torque)
        if status != _OK:
            raise self.error(status, theta, phi, phi_dot, theta_dot_ref, h_body, u_prev,
                             relax_torque)
        return tuple(u.tolist())

    def error(self, status: int, theta: Sequence[float], phi: Sequence[float],
              phi_dot: Sequence[float], ref: Sequence[float], h_body: Sequence[float],
              u_prev: Sequence[float] | None, relax_torque: bool = False,
              mode: int = EULER) -> ReorientError:
        """The typed error of a kernel's ``status`` (the kernels return codes, not errors)."""
        if status == _SINGULAR_PITCH:
            return SingularityError(f"ZYX Euler-rate map Q(theta) is singular at pitch "
                                    f"theta_2 = {float(theta[1]):.12g} rad")
        if status == _NONFINITE:
            return InvalidParameterError("state", (theta, phi, phi_dot, ref, h_body),
                                         "finite numbers (got NaN or infinity)")
        bad = [f"{name} angle {x:.6g} rad is beyond its stops [{lo:.6g}, {hi:.6g}] rad"
               for name, x, (lo, hi) in zip(self.model.appendage_names, np.asarray(phi, float),
                                            self.limits, strict=True)
               if not lo - self.stop_tolerance <= x <= hi + self.stop_tolerance]
        if status in (_BEYOND_STOP, _NO_COMMON_POINT) and bad:
            return InfeasibleError(f"{'; '.join(bad)} by more than stop_tolerance = "
                                   f"{self.stop_tolerance:g} rad")
        if status == _NO_COMMON_POINT:
            M = self.matrices(theta, phi, phi_dot, ref, h_body, u_prev, relax_torque, mode)
            return InfeasibleError("QP constraints have no common point: " + "; ".join(
                " ".join(f"{c:+.4g} u{j + 1}" for j, c in enumerate(row)) + f" <= {b:.6g}"
                for row, b in zip(M.G, M.g, strict=True)))
        return ReorientError(f"unknown QP status {status}")

    def matrices(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
                 theta_dot_ref: Sequence[float], h_body: Sequence[float] = (0.0, 0.0, 0.0),
                 u_prev: Sequence[float] | None = None, relax_torque: bool = False,
                 mode: int = EULER) -> QPMatrices:
        """The same step's QP as arrays ``G u <= g``, for general solvers (tests, benchmark)."""
        t2, t3, ref, h, phi_, dphi, prev = self._args(theta, phi, phi_dot, theta_dot_ref, h_body,
                                                      u_prev)
        status, H, f, lb, ub, G, glo, ghi, _ = _assemble(
            self.mass_matrix(phi_), self._consts, self._groups, int(mode), t2, t3, ref, h, phi_,
            dphi, prev, bool(relax_torque), np.empty(work_size(self.n)[0]))
        if status in (_SINGULAR_PITCH, _NONFINITE):
            raise self.error(status, theta, phi, phi_dot, theta_dot_ref, h_body, u_prev)
        eye = np.eye(self.n)
        A = np.vstack([eye, -eye, G, -G])
        b = np.concatenate([ub, -lb, ghi, -glo])
        keep = np.isfinite(b)
        return QPMatrices(H, f, A[keep], b[keep])


def _actuated(actuated: Sequence[bool] | Collection[str] | None, names: tuple[str, ...]
              ) -> tuple[bool, ...]:
    """One flag per coordinate from flags or a set of coordinate names."""
    if actuated is None:
        return (True,) * len(names)
    items = sorted(actuated) if isinstance(actuated, set | frozenset) else sequence_items(
        "actuated", actuated)
    if all(isinstance(a, str) for a in items):
        unknown = [a for a in items if a not in names]
        if unknown or not items:
            raise InvalidParameterError("actuated", actuated, f"names among {names}")
        return tuple(n in items for n in names)
    if len(items) != len(names) or not all(isinstance(a, bool | np.bool_) for a in items):
        raise InvalidParameterError("actuated", actuated, f"{len(names)} booleans or names among "
                                    f"{names}")
    if not any(items):
        raise InvalidParameterError("actuated", actuated, "at least one actuated coordinate")
    return tuple(bool(a) for a in items)


def _rate(field: str, value: float) -> float:
    """A rate limit: > 0, possibly infinite (none known)."""
    r = real(field, value)
    if not r > 0.0:
        raise InvalidParameterError(field, value, "> 0")
    return r


def _limits(limits: Sequence[tuple[float, float]], names: tuple[str, ...]
            ) -> tuple[tuple[float, float], ...]:
    if len(sequence_items("limits", limits)) != len(names):
        raise InvalidParameterError("limits", limits, f"{len(names)} (lower, upper) pairs")
    out = []
    for name, pair in zip(names, limits, strict=True):
        lo, hi = (real(f"limits[{name!r}]", v) for v in sequence_items(f"limits[{name!r}]", pair, 2))
        if not lo < hi or math.isnan(lo) or math.isnan(hi):
            raise InvalidParameterError(f"limits[{name!r}]", pair, "lower < upper")
        out.append((lo, hi))
    return tuple(out)


@dataclass(frozen=True)
class RateServo:
    """Joint rate servo: ``tau = saturate(K (phi_dot_cmd - phi_dot), phi_dot)`` joint by joint.

    ``K`` (N m s/rad) is given per call: a gain matrix (the coupled law the QP's torque rows
    assume, :meth:`ReorientationQP.servo_gain`) or per-joint gains. The output is clipped to
    each motor's torque-speed band (:meth:`Motor.saturate`).
    """

    motors: tuple[Motor, ...]

    def __post_init__(self) -> None:
        typed_fields(self)
        if not self.motors:
            raise InvalidParameterError("motors", self.motors, "one Motor per joint (at least one)")

    def command(self, rate_cmd: np.ndarray, rate: np.ndarray, gain: np.ndarray | float
                ) -> tuple[np.ndarray, np.ndarray]:
        """``(requested, applied)`` motor torques (N m) for commanded and measured rates."""
        n = len(self.motors)
        K = np.asarray(gain, dtype=float)
        if K.ndim < 2:
            K = np.diag(np.broadcast_to(K, (n,)))
        if K.shape != (n, n) or not np.all(np.isfinite(K)):
            raise InvalidParameterError("gain", K.shape, f"finite per-joint gains or a {n}x{n} matrix")
        rate = np.asarray(rate, dtype=float)
        tau = K @ (np.asarray(rate_cmd, dtype=float) - rate)
        applied = np.array([m.saturate(t, w) for m, t, w in zip(self.motors, tau, rate, strict=True)],
                           dtype=float)
        return tau, applied

    def torques(self, rate_cmd: np.ndarray, rate: np.ndarray, gain: np.ndarray | float
                ) -> np.ndarray:
        """Saturated motor torques (N m); see :meth:`command`."""
        return self.command(rate_cmd, rate, gain)[1]


@dataclass(frozen=True)
class GroupServo:
    """The rate servo of appendage *groups* on a plant whose joints move independently.

    Group ``g`` drives joints ``k`` at ``q_k = r_k phi_g + o_k``. The servo reads each
    coordinate as the least-squares fit ``phi_g = sum r_k (q_k - o_k) / sum r_k^2`` (likewise
    the rate), applies the QP's law ``tau_g = [M_red (u - phi_dot) / T]_g`` (the gain is
    :meth:`ReorientationQP.servo_gain`) and hands joint ``k`` the share
    ``tau_k = r_k tau_g / sum r^2``: the least-norm joint torques whose generalised force on
    ``phi_g`` is ``tau_g``. Each share is clipped to the group motor's band at the joint's own
    speed, scaled the same way, ``(r_k / sum r^2) band_g(q_dot_k / r_k)``, so equal joints
    (the hybrid robot's four wheels) each see one wheel motor.
    """

    joints: tuple[tuple[int, ...], ...]
    """Plant joint indices (positions in the plant's joint block) of each group."""
    ratios: tuple[tuple[float, ...], ...]
    offsets: tuple[tuple[float, ...], ...]
    motors: tuple[Motor | None, ...]
    n_joints: int
    rows: np.ndarray = field(init=False, repr=False, compare=False)
    """Per plant joint ``[group, r_k, r_k / sum r^2, o_k]`` (group -1: in none), the kernels' form."""
    motor_rows: np.ndarray = field(init=False, repr=False, compare=False)
    """Per group ``[has motor, output stall torque, output no-load speed, torque limit]``."""

    def __post_init__(self) -> None:
        typed_fields(self)
        rows = np.zeros((self.n_joints, 4))
        rows[:, 0] = -1.0  # a joint in no group gets no torque
        for g, (idx, r, o) in enumerate(zip(self.joints, self.ratios, self.offsets, strict=True)):
            r = np.asarray(r, dtype=float)
            rows[list(idx)] = np.column_stack([np.full(len(r), g), r, r / (r @ r), o])
        motors = np.zeros((len(self.motors), 4))
        for g, m in enumerate(self.motors):
            if m is not None:
                motors[g] = 1.0, m.output_stall_torque, m.output_no_load_speed, m.torque_limit
        object.__setattr__(self, "rows", rows)
        object.__setattr__(self, "motor_rows", motors)

    @classmethod
    def for_plant(cls, joint_names: Sequence[str], groups: Sequence[Any]) -> GroupServo:
        """For a plant with joints ``joint_names`` and ``AppendageGroup``-like ``groups``
        (``joints``, ``ratios``, ``offsets``, ``motor``)."""
        names = list(joint_names)
        missing = [j for g in groups for j in g.joints if j not in names]
        if missing:
            raise InvalidParameterError("appendage groups", missing, f"joints of the plant ({names})")
        return cls(tuple(tuple(names.index(j) for j in g.joints) for g in groups),
                   tuple(tuple(g.ratios) for g in groups), tuple(tuple(g.offsets) for g in groups),
                   tuple(g.motor for g in groups), len(names))

    def coordinates(self, q: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(phi, phi_dot)`` of the groups from the plant's joint angles and rates (last axis:
        the plant's joints; leading axes, e.g. the samples of a trajectory, are kept, after the
        group axis): the compiled :func:`servo_coordinates` of the control loop, state by state."""
        q, rates = np.broadcast_arrays(np.asarray(q, dtype=float), np.asarray(rates, dtype=float))
        lead, n = q.shape[:-1], len(self.joints)
        Q = np.ascontiguousarray(q.reshape(-1, q.shape[-1]))
        R = np.ascontiguousarray(rates.reshape(-1, rates.shape[-1]))
        phi, dphi = np.empty((len(Q), n)), np.empty((len(Q), n))
        _servo_coordinates_rows(self.rows, Q, R, phi, dphi)
        return phi.T.reshape(n, *lead), dphi.T.reshape(n, *lead)

    def command(self, tau: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(requested, applied)`` joint torques (N m) for coordinate torques ``tau``
        (:meth:`ReorientationQP.tick`) at the plant's joint ``rates`` (:func:`servo_torques`)."""
        requested, applied = np.zeros(self.n_joints), np.zeros(self.n_joints)
        servo_torques(self.rows, self.motor_rows, np.asarray(tau, dtype=float),
                      np.asarray(rates, dtype=float), requested, applied)
        return requested, applied


@_jit
def servo_coordinates(rows: np.ndarray, q: np.ndarray, rates: np.ndarray, phi: np.ndarray,
                      phi_dot: np.ndarray) -> None:
    """:meth:`GroupServo.coordinates` of one state: ``phi_g = sum_k w_k (q_k - o_k)``,
    ``phi_dot_g = sum_k w_k q_dot_k`` over the joints of group ``g``, ``w_k = r_k / sum r^2``."""
    phi[:] = 0.0
    phi_dot[:] = 0.0
    for k in range(rows.shape[0]):
        g = int(rows[k, 0])
        if g >= 0:
            phi[g] += (q[k] - rows[k, 3]) * rows[k, 2]
            phi_dot[g] += rates[k] * rows[k, 2]


@_jit
def _servo_coordinates_rows(rows: np.ndarray, Q: np.ndarray, R: np.ndarray, phi: np.ndarray,
                            phi_dot: np.ndarray) -> None:
    for i in range(Q.shape[0]):
        servo_coordinates(rows, Q[i], R[i], phi[i], phi_dot[i])


@_jit
def servo_torques(rows: np.ndarray, motors: np.ndarray, tau: np.ndarray, rates: np.ndarray,
                  requested: np.ndarray, applied: np.ndarray) -> None:
    """:meth:`GroupServo.command`: joint ``k`` of group ``g`` is asked for ``w_k tau_g`` and
    given it clipped to ``w_k band_g(q_dot_k / r_k)`` (:func:`torque_band`)."""
    for k in range(rows.shape[0]):
        g = int(rows[k, 0])
        if g < 0:
            requested[k] = applied[k] = 0.0
            continue
        w = rows[k, 2]
        requested[k] = w * tau[g]
        if motors[g, 0] > 0.0:
            lo, hi = torque_band(motors[g, 1], motors[g, 2], motors[g, 3], rates[k] / rows[k, 1])
            a, b = w * lo, w * hi
            if math.isnan(rates[k]) or math.isnan(requested[k]):  # as np.clip: NaN stays NaN
                applied[k] = math.nan
            else:
                applied[k] = min(max(requested[k], min(a, b)), max(a, b))
        else:
            applied[k] = requested[k]

"""Compiled forward dynamics of a free-flying rigid-body tree about its CoM (numba), the twin of
:class:`reorient.models.multibody.FloatingBaseDynamics` (Pinocchio ABA), so a whole fall can
run inside compiled code.

The tree is :class:`~reorient.models.tree_kernel.TreeArrays` (:func:`plant_arrays` flattens a
plant: one coordinate per driven joint). Everything is written in the base frame taken as an
inertial frame at the current instant (Featherstone, *Rigid Body Dynamics Algorithms*, 2008,
ch. 2: spatial vectors in one fixed frame, no per-body transforms), with spatial motions
``[omega; v_O]`` and forces ``[n_O; f]`` about the base origin ``O``. Per body, in base axes:
the mass ``m``, first moment ``h = m c`` and rotational inertia about ``O``
``J = I_c + m (|c|^2 I_3 - c c^T)``, so the momentum of a body moving with ``[omega; v]`` is

    L_O = J omega + h x v,      p = m v + omega x h,

and composite inertias are plain sums. A joint of group ``g`` at ``q = r phi_g + o`` moves
its subtree with ``r S`` per unit ``phi_dot_g``: ``S = [s; o_j x s]`` for a revolute joint of
axis ``s`` through ``o_j``, ``S = [0; s]`` for a prismatic one.

* Mass matrix in ``[a_base (angular, linear); phi_ddot]`` by the composite-rigid-body
  algorithm (Featherstone, sec. 6.2, in one frame): ``F_j = I^c_j S_j``,
  ``M_base,j = F_j``, ``M_ij = M_ji = S_i . F_j`` for ``i`` a grouped ancestor of ``j``,
  ``M_base,base = I^c_base``; plus Pinocchio's armature ``a r^2`` on the group diagonal
  (its ABA and CRBA add it to the joint's diagonal).
* Base velocity from zero linear momentum, ``p = m v_O + omega x h + sum_j F_j,lin phi_dot_j
  = 0`` (Pinocchio's ``M[:3, :3] v_lin = -M[:3, 3:] v[3:]`` with ``M[:3, :3] = m I_3``).
* Bias by the recursive Newton-Euler algorithm at zero acceleration (Featherstone, sec. 5.3,
  in one frame): ``V_j = V_parent + S_j phi_dot``, ``A_j = A_parent + V_j x (S_j phi_dot)``,
  ``f_j = I_j A_j + V_j x* I_j V_j``, summed towards the base; the generalized bias is
  ``S_j . f^c_j`` and ``f^c_base``.
* ``M [a_base; phi_ddot] = [0; tau] - bias`` solved by Cholesky; ``omega_dot`` is the angular
  part of the base's spatial acceleration, which in the base frame is Pinocchio's local
  free-flyer ``a[3:6]``.

No gravity: the plant turns it off, and a uniform field adds ``R^T g`` to the base's linear
acceleration only (every body falls alike), leaving ``omega_dot`` and ``phi_ddot`` unchanged
(``tests/test_floating_kernel.py`` checks this on Pinocchio's ABA), so the accelerations do not
depend on the attitude. The angular momentum about the CoM is ``h_O`` (about the base origin)
since ``p = 0``, in world axes ``R(quat) h_O``.

On a tree whose groups couple several joints (``ReducedMultibody.tree``), the same code gives
the dynamics of the tree constrained to the groups, ``T^T M T [a; phi_ddot] = T^T (tau - bias)``
with ``T`` the map from ``[a; phi_ddot]`` to the joint accelerations (the ratios are constant).

Kernels work in a preallocated array from :func:`workspace` and allocate nothing (except
:func:`momentum`'s small results); one ``work`` serves any number of calls. Shapes are
not checked (compiled callers own them). Cost: ``benchmarks/bench_floating.py``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from reorient._kernels.scalar import floating_starts
from reorient._numba import numba
from reorient.models.tree_kernel import PRISMATIC, WELDED, TreeArrays, rodrigues, tree_arrays
from reorient.rotation_kernels import quat_rate_into, quat_to_matrix_into

if TYPE_CHECKING:
    from reorient.models.multibody import FloatingBaseDynamics

#: columns of a body's row of the workspace: R (9, joint frame -> base axes), joint origin (3),
#: r S (6), body and composite inertia (m, h, J: 13 each), F = I^c r S (6), velocity (6), bias
#: acceleration (6), bias force (6)
_R, _ORIGIN, _S, _BODY, _COMP, _F, _V, _A, _FORCE = 0, 9, 12, 18, 31, 44, 50, 56, 62
_PER_BODY = 68


def plant_arrays(plant: FloatingBaseDynamics) -> TreeArrays:
    """The tree of ``plant`` with each driven joint its own coordinate (``phi`` = the plant's
    joint angles, in ``plant.joint_names`` order: one group per joint, ratio 1, offset 0, with
    the joints that follow it, URDF ``<mimic>``, at their multipliers and offsets: the
    constrained dynamics of the module docstring). The plant drives every joint of its model (a
    robot's held joints are locked into the model's placements by
    :func:`reorient.robot.dynamics.pinocchio_model`), so nothing is welded."""
    return tree_arrays(plant.model, plant.coupled, plant.coupled_ratios, plant.coupled_offsets,
                       pin.neutral(plant.model))


@numba.njit(cache=True)
def workspace(tree: TreeArrays) -> np.ndarray:
    """A ``work`` array for ``tree``: a row per body (kinematics, inertias, velocities, forces),
    then the ``(6 + n) x (6 + n)`` mass matrix and the right-hand side."""
    size = 6 + tree.n_groups[0]
    return np.zeros((tree.parent.shape[0] + size + 1, max(_PER_BODY, size)))


@numba.njit(cache=True)
def _momentum_of(w: np.ndarray, b: int, col: int, w0: float, w1: float, w2: float,
                 v0: float, v1: float, v2: float):
    """``(L_O, p)`` of the inertia ``[m, h, J] = w[b, col:col + 13]`` moving with ``[w; v]``:
    ``L_O = J w + h x v``, ``p = m v + w x h``."""
    m, h0, h1, h2 = w[b, col], w[b, col + 1], w[b, col + 2], w[b, col + 3]
    j = col + 4
    n0 = w[b, j] * w0 + w[b, j + 1] * w1 + w[b, j + 2] * w2 + h1 * v2 - h2 * v1
    n1 = w[b, j + 3] * w0 + w[b, j + 4] * w1 + w[b, j + 5] * w2 + h2 * v0 - h0 * v2
    n2 = w[b, j + 6] * w0 + w[b, j + 7] * w1 + w[b, j + 8] * w2 + h0 * v1 - h1 * v0
    return n0, n1, n2, m * v0 + w1 * h2 - w2 * h1, m * v1 + w2 * h0 - w0 * h2, m * v2 + w0 * h1 - w1 * h0


@numba.njit(cache=True)
def _dot6(w: np.ndarray, b: int, col: int, k: int, other: int) -> float:
    """``w[b, col:col + 6] . w[k, other:other + 6]`` (a motion paired with a force)."""
    return (w[b, col] * w[k, other] + w[b, col + 1] * w[k, other + 1]
            + w[b, col + 2] * w[k, other + 2] + w[b, col + 3] * w[k, other + 3]
            + w[b, col + 4] * w[k, other + 4] + w[b, col + 5] * w[k, other + 5])


@numba.njit(cache=True)
def _kinematics(tree: TreeArrays, phi: np.ndarray, w: np.ndarray) -> None:
    """Forward kinematics in base axes, the motion columns ``r S``, body and composite
    inertias about the base origin and ``F = I^c r S`` into the body rows of ``w``."""
    nb = tree.parent.shape[0]
    for b in range(nb):
        a = tree.parent[b]
        for i in range(6):
            w[b, _S + i] = 0.0
        if a < 0:
            for i in range(3):
                for j in range(3):
                    w[b, _R + 3 * i + j] = 1.0 if i == j else 0.0
                w[b, _ORIGIN + i] = 0.0
        else:
            # R_b = R_a R_place (Rot(axis, q)), o_b = o_a + R_a t_place (+ q s)
            for i in range(3):
                o = w[a, _ORIGIN + i]
                for j in range(3):
                    w[b, _R + 3 * i + j] = (w[a, _R + 3 * i] * tree.rotation[b, 0, j]
                                            + w[a, _R + 3 * i + 1] * tree.rotation[b, 1, j]
                                            + w[a, _R + 3 * i + 2] * tree.rotation[b, 2, j])
                    o += w[a, _R + 3 * i + j] * tree.translation[b, j]
                w[b, _ORIGIN + i] = o
            kind = tree.kind[b]
            if kind != WELDED:
                x, y, z = tree.axis[b, 0], tree.axis[b, 1], tree.axis[b, 2]
                s0 = w[b, _R] * x + w[b, _R + 1] * y + w[b, _R + 2] * z
                s1 = w[b, _R + 3] * x + w[b, _R + 4] * y + w[b, _R + 5] * z
                s2 = w[b, _R + 6] * x + w[b, _R + 7] * y + w[b, _R + 8] * z
                r = tree.ratio[b]
                q = r * phi[tree.group[b]] + tree.offset[b]
                if kind == PRISMATIC:  # S = [0; s]
                    w[b, _S + 3], w[b, _S + 4], w[b, _S + 5] = r * s0, r * s1, r * s2
                    w[b, _ORIGIN] += q * s0
                    w[b, _ORIGIN + 1] += q * s1
                    w[b, _ORIGIN + 2] += q * s2
                else:  # S = [s; o x s], R_b <- R_b Rot(axis, q)
                    o0, o1, o2 = w[b, _ORIGIN], w[b, _ORIGIN + 1], w[b, _ORIGIN + 2]
                    w[b, _S], w[b, _S + 1], w[b, _S + 2] = r * s0, r * s1, r * s2
                    w[b, _S + 3] = r * (o1 * s2 - o2 * s1)
                    w[b, _S + 4] = r * (o2 * s0 - o0 * s2)
                    w[b, _S + 5] = r * (o0 * s1 - o1 * s0)
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rodrigues(x, y, z, q)
                    for i in range(3):
                        e0, e1, e2 = w[b, _R + 3 * i], w[b, _R + 3 * i + 1], w[b, _R + 3 * i + 2]
                        w[b, _R + 3 * i] = e0 * r00 + e1 * r10 + e2 * r20
                        w[b, _R + 3 * i + 1] = e0 * r01 + e1 * r11 + e2 * r21
                        w[b, _R + 3 * i + 2] = e0 * r02 + e1 * r12 + e2 * r22
        # body inertia about O: m, h = m c, J = R I R^T + m (|c|^2 I_3 - c c^T)
        m = tree.mass[b]
        k0, k1, k2 = tree.com[b, 0], tree.com[b, 1], tree.com[b, 2]
        c0 = w[b, _ORIGIN] + w[b, _R] * k0 + w[b, _R + 1] * k1 + w[b, _R + 2] * k2
        c1 = w[b, _ORIGIN + 1] + w[b, _R + 3] * k0 + w[b, _R + 4] * k1 + w[b, _R + 5] * k2
        c2 = w[b, _ORIGIN + 2] + w[b, _R + 6] * k0 + w[b, _R + 7] * k1 + w[b, _R + 8] * k2
        w[b, _BODY], w[b, _BODY + 1], w[b, _BODY + 2], w[b, _BODY + 3] = m, m * c0, m * c1, m * c2
        cc = c0 * c0 + c1 * c1 + c2 * c2
        for i in range(3):
            ci = c0 if i == 0 else (c1 if i == 1 else c2)
            # row i of R I: t_k = sum_l R_il I_lk
            t0 = (w[b, _R + 3 * i] * tree.inertia[b, 0, 0] + w[b, _R + 3 * i + 1] * tree.inertia[b, 1, 0]
                  + w[b, _R + 3 * i + 2] * tree.inertia[b, 2, 0])
            t1 = (w[b, _R + 3 * i] * tree.inertia[b, 0, 1] + w[b, _R + 3 * i + 1] * tree.inertia[b, 1, 1]
                  + w[b, _R + 3 * i + 2] * tree.inertia[b, 2, 1])
            t2 = (w[b, _R + 3 * i] * tree.inertia[b, 0, 2] + w[b, _R + 3 * i + 1] * tree.inertia[b, 1, 2]
                  + w[b, _R + 3 * i + 2] * tree.inertia[b, 2, 2])
            for j in range(i, 3):
                cj = c0 if j == 0 else (c1 if j == 1 else c2)
                value = (t0 * w[b, _R + 3 * j] + t1 * w[b, _R + 3 * j + 1] + t2 * w[b, _R + 3 * j + 2]
                         + m * ((cc if i == j else 0.0) - ci * cj))
                w[b, _BODY + 4 + 3 * i + j] = value
                w[b, _BODY + 4 + 3 * j + i] = value
        for i in range(13):
            w[b, _COMP + i] = w[b, _BODY + i]
    # composite inertias: children after parents, so a reverse sweep sums each subtree
    for b in range(nb - 1, 0, -1):
        a = tree.parent[b]
        for i in range(13):
            w[a, _COMP + i] += w[b, _COMP + i]
    for b in range(1, nb):
        (w[b, _F], w[b, _F + 1], w[b, _F + 2], w[b, _F + 3], w[b, _F + 4],
         w[b, _F + 5]) = _momentum_of(w, b, _COMP, w[b, _S], w[b, _S + 1], w[b, _S + 2],
                                      w[b, _S + 3], w[b, _S + 4], w[b, _S + 5])


@numba.njit(cache=True)
def _base_velocity(tree: TreeArrays, omega: np.ndarray, phi_dot: np.ndarray, w: np.ndarray) -> None:
    """``V_base = [omega; v_O]`` with zero linear momentum,
    ``v_O = -(omega x h + sum_j F_j,lin phi_dot_j) / m`` (after :func:`_kinematics`)."""
    w0, w1, w2 = omega[0], omega[1], omega[2]
    h0, h1, h2 = w[0, _COMP + 1], w[0, _COMP + 2], w[0, _COMP + 3]
    p0, p1, p2 = w1 * h2 - w2 * h1, w2 * h0 - w0 * h2, w0 * h1 - w1 * h0
    for b in range(1, tree.parent.shape[0]):
        g = tree.group[b]
        if g >= 0:
            p0 += w[b, _F + 3] * phi_dot[g]
            p1 += w[b, _F + 4] * phi_dot[g]
            p2 += w[b, _F + 5] * phi_dot[g]
    m = w[0, _COMP]
    w[0, _V], w[0, _V + 1], w[0, _V + 2] = w0, w1, w2
    w[0, _V + 3], w[0, _V + 4], w[0, _V + 5] = -p0 / m, -p1 / m, -p2 / m


@numba.njit(cache=True)
def accelerations(tree: TreeArrays, phi: np.ndarray, omega: np.ndarray, phi_dot: np.ndarray,
                  tau: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:
    """``out = [omega_dot (3), phi_ddot (n)]`` of the tree at joint coordinates ``phi``, body
    rate ``omega^B`` and joint rates ``phi_dot`` under joint torques ``tau`` (module docstring:
    CRBA mass matrix, zero-momentum base velocity, RNEA bias, Cholesky solve); ``work`` from
    :func:`workspace`. No attitude argument: without gravity the accelerations do not depend
    on it."""
    w = work
    nb = tree.parent.shape[0]
    n = tree.n_groups[0]
    size = 6 + n
    _kinematics(tree, phi, w)
    _base_velocity(tree, omega, phi_dot, w)
    # -- mass matrix in rows nb.. of w, coordinates [angular; linear; phi]
    M = nb  # first row
    for i in range(size):
        for j in range(size):
            w[M + i, j] = 0.0
    m, h0, h1, h2 = w[0, _COMP], w[0, _COMP + 1], w[0, _COMP + 2], w[0, _COMP + 3]
    for i in range(3):
        for j in range(3):
            w[M + i, j] = w[0, _COMP + 4 + 3 * i + j]
        w[M + 3 + i, 3 + i] = m
    # off-diagonal blocks: [h x] (L = J omega + h x v) and its transpose
    w[M, 4], w[M, 5], w[M + 1, 3], w[M + 1, 5], w[M + 2, 3], w[M + 2, 4] = -h2, h1, h2, -h0, -h1, h0
    w[M + 4, 0], w[M + 5, 0], w[M + 3, 1], w[M + 5, 1], w[M + 3, 2], w[M + 4, 2] = -h2, h1, h2, -h0, -h1, h0
    for b in range(1, nb):
        g = tree.group[b]
        if g < 0:
            continue
        col = 6 + g
        for i in range(6):
            w[M + i, col] += w[b, _F + i]
            w[M + col, i] += w[b, _F + i]
        for t in range(tree.n_ancestors[b]):
            k = tree.ancestors[b, t]
            row = 6 + tree.group[k]
            value = _dot6(w, k, _S, b, _F)
            w[M + row, col] += value
            if k != b:
                w[M + col, row] += value
        w[M + col, col] += tree.armature[b] * tree.ratio[b] * tree.ratio[b]
    # -- bias: RNEA at zero acceleration, V_j = V_p + S phi_dot, A_j = A_p + V_j x S phi_dot
    for b in range(nb):
        a = tree.parent[b]
        if a < 0:
            for i in range(6):
                w[b, _A + i] = 0.0
        else:
            g = tree.group[b]
            u = phi_dot[g] if g >= 0 else 0.0
            x0, x1, x2 = w[b, _S] * u, w[b, _S + 1] * u, w[b, _S + 2] * u
            y0, y1, y2 = w[b, _S + 3] * u, w[b, _S + 4] * u, w[b, _S + 5] * u
            w0, w1, w2 = w[a, _V] + x0, w[a, _V + 1] + x1, w[a, _V + 2] + x2
            v0, v1, v2 = w[a, _V + 3] + y0, w[a, _V + 4] + y1, w[a, _V + 5] + y2
            w[b, _V], w[b, _V + 1], w[b, _V + 2] = w0, w1, w2
            w[b, _V + 3], w[b, _V + 4], w[b, _V + 5] = v0, v1, v2
            # [w; v] x [x; y] = [w x x; w x y + v x x]
            w[b, _A] = w[a, _A] + w1 * x2 - w2 * x1
            w[b, _A + 1] = w[a, _A + 1] + w2 * x0 - w0 * x2
            w[b, _A + 2] = w[a, _A + 2] + w0 * x1 - w1 * x0
            w[b, _A + 3] = w[a, _A + 3] + w1 * y2 - w2 * y1 + v1 * x2 - v2 * x1
            w[b, _A + 4] = w[a, _A + 4] + w2 * y0 - w0 * y2 + v2 * x0 - v0 * x2
            w[b, _A + 5] = w[a, _A + 5] + w0 * y1 - w1 * y0 + v0 * x1 - v1 * x0
        w0, w1, w2 = w[b, _V], w[b, _V + 1], w[b, _V + 2]
        v0, v1, v2 = w[b, _V + 3], w[b, _V + 4], w[b, _V + 5]
        n0, n1, n2, p0, p1, p2 = _momentum_of(w, b, _BODY, w0, w1, w2, v0, v1, v2)
        e0, e1, e2, q0, q1, q2 = _momentum_of(w, b, _BODY, w[b, _A], w[b, _A + 1], w[b, _A + 2],
                                              w[b, _A + 3], w[b, _A + 4], w[b, _A + 5])
        # f = I A + [w; v] x* [n; p] = I A + [w x n + v x p; w x p]
        w[b, _FORCE] = e0 + w1 * n2 - w2 * n1 + v1 * p2 - v2 * p1
        w[b, _FORCE + 1] = e1 + w2 * n0 - w0 * n2 + v2 * p0 - v0 * p2
        w[b, _FORCE + 2] = e2 + w0 * n1 - w1 * n0 + v0 * p1 - v1 * p0
        w[b, _FORCE + 3] = q0 + w1 * p2 - w2 * p1
        w[b, _FORCE + 4] = q1 + w2 * p0 - w0 * p2
        w[b, _FORCE + 5] = q2 + w0 * p1 - w1 * p0
    rhs = nb + size  # the row of the right-hand side
    for g in range(n):
        w[rhs, 6 + g] = tau[g]
    for b in range(nb - 1, 0, -1):
        a = tree.parent[b]
        for i in range(6):
            w[a, _FORCE + i] += w[b, _FORCE + i]
        g = tree.group[b]
        if g >= 0:
            w[rhs, 6 + g] -= _dot6(w, b, _S, b, _FORCE)
    for i in range(6):
        w[rhs, i] = -w[0, _FORCE + i]
    # -- M x = rhs: Cholesky M = L L^T in the lower triangle, then two triangular solves
    for j in range(size):
        d = w[M + j, j]
        for k in range(j):
            d -= w[M + j, k] * w[M + j, k]
        d = np.sqrt(d)
        w[M + j, j] = d
        for i in range(j + 1, size):
            s = w[M + i, j]
            for k in range(j):
                s -= w[M + i, k] * w[M + j, k]
            w[M + i, j] = s / d
    for i in range(size):
        s = w[rhs, i]
        for k in range(i):
            s -= w[M + i, k] * w[rhs, k]
        w[rhs, i] = s / w[M + i, i]
    for i in range(size - 1, -1, -1):
        s = w[rhs, i]
        for k in range(i + 1, size):
            s -= w[M + k, i] * w[rhs, k]
        w[rhs, i] = s / w[M + i, i]
    out[0], out[1], out[2] = w[rhs, 0], w[rhs, 1], w[rhs, 2]
    for g in range(n):
        out[3 + g] = w[rhs, 6 + g]


@numba.njit(cache=True)
def momentum(tree: TreeArrays, quat: np.ndarray, phi: np.ndarray, omega: np.ndarray,
             phi_dot: np.ndarray, work: np.ndarray) -> np.ndarray:
    """World-axes angular momentum about the CoM, ``h^O = R(quat) h_O`` with
    ``h_O = J omega + h x v_O + sum_j F_j,ang phi_dot_j`` (``quat = [w, x, y, z]``, normalised
    first by :func:`~reorient.rotation_kernels.quat_to_matrix_into`; about the CoM because the
    linear momentum is zero); ``work`` from :func:`workspace`."""
    w = work
    _kinematics(tree, phi, w)
    _base_velocity(tree, omega, phi_dot, w)
    n0, n1, n2, _, _, _ = _momentum_of(w, 0, _COMP, w[0, _V], w[0, _V + 1], w[0, _V + 2],
                                       w[0, _V + 3], w[0, _V + 4], w[0, _V + 5])
    for b in range(1, tree.parent.shape[0]):
        g = tree.group[b]
        if g >= 0:
            n0 += w[b, _F] * phi_dot[g]
            n1 += w[b, _F + 1] * phi_dot[g]
            n2 += w[b, _F + 2] * phi_dot[g]
    R = np.empty((3, 3))
    quat_to_matrix_into(quat, R)
    out = np.empty(3)
    for i in range(3):
        out[i] = R[i, 0] * n0 + R[i, 1] * n1 + R[i, 2] * n2
    return out


@numba.njit(cache=True)
def state_derivative(tree: TreeArrays, x: np.ndarray, tau: np.ndarray, work: np.ndarray,
                     out: np.ndarray) -> None:
    """:func:`state_derivative_in` on the floating layout of ``tree``'s joints
    (:func:`~reorient._kernels.scalar.floating_starts`)."""
    q, j, w, r, end = floating_starts(tree.n_groups[0])
    _derivative(tree, q, j, w, r, end, x, tau, work, out)


@numba.njit(cache=True)
def state_derivative_in(tree: TreeArrays, starts: np.ndarray, x: np.ndarray, tau: np.ndarray,
                        work: np.ndarray, out: np.ndarray) -> None:
    """``out = x_dot`` of :meth:`FloatingBaseDynamics.forward_dynamics` for the state
    ``x = [quat (w, x, y, z), phi (n), omega^B (3), phi_dot (n)]`` whose blocks start at
    ``starts`` (:meth:`~reorient.models.contracts.StateLayout.starts` of the floating layout):
    ``quat_dot = quat ⊗ [0, omega]/2`` on the quaternion as given
    (:func:`~reorient.rotation_kernels.quat_rate_into`), ``phi_dot``, and :func:`accelerations`
    (which needs no attitude); ``work`` from :func:`workspace`."""
    _derivative(tree, starts[0], starts[1], starts[2], starts[3], starts[4], x, tau, work, out)


@numba.njit(cache=True)
def _derivative(tree: TreeArrays, q: int, j: int, w: int, r: int, end: int, x: np.ndarray,
                tau: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:
    """:func:`state_derivative_in` with the blocks' starts as numbers."""
    quat_rate_into(x[q:j], x[w:r], out[q:j])
    for g in range(end - r):
        out[j + g] = x[r + g]
    accelerations(tree, x[j:w], x[w:r], x[r:end], tau, work, out[w:end])

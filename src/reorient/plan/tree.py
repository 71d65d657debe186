"""The locked inertia ``[[A, B], [B^T, C]](phi)`` of a floating tree as a CasADi function.

The same tree kinematics as :func:`reorient.models.tree_kernel.locked_inertia_into` (see that
module's docstring for the equations), written with CasADi operations on the
:class:`~reorient.models.tree_kernel.TreeArrays` so that a planner gets exact derivatives of

    A    = sum_k I_k + m_k (|rho_k|^2 I_3 - rho_k rho_k^T),
    B_g  = sum_k m_k rho_k x (d c_k / d phi_g) + I_k spin_kg,
    C_gh = sum_k m_k (d c_k / d phi_g).(d c_k / d phi_h) + spin_kg^T I_k spin_kh
           - m (d c / d phi_g).(d c / d phi_h) + sum_{j in g} a_j r_j^2 [g = h],

with ``R_b = R_a R_place Rot(axis, q)``, ``p_b = p_a + R_a t_place`` (Rodrigues' formula for a
revolute joint, ``p_b += q s_b`` for a prismatic one), ``c_k = p_k + R_k com_k``,
``rho_k = c_k - c``, and for each grouped ancestor ``j`` of ``k`` with axis ``s_j`` through
``o_j``: ``spin = r_j s_j``, ``d c_k / d phi = r_j s_j x (c_k - o_j)`` (revolute) or
``spin = 0``, ``d c_k / d phi = r_j s_j`` (prismatic). The tests hold the function, evaluated
numerically, to the numba kernel at 1e-12.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from reorient.models.tree_kernel import PRISMATIC, WELDED, TreeArrays


def _rodrigues(axis: np.ndarray, q: ca.SX) -> ca.SX:
    """``Rot = cos I + sin [a x] + (1 - cos) a a^T`` for a unit axis ``a``."""
    a = ca.DM(axis)
    skew = ca.DM([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return ca.cos(q) * ca.DM.eye(3) + ca.sin(q) * skew + (1 - ca.cos(q)) * (a @ a.T)


def locked_blocks(tree: TreeArrays) -> ca.Function:
    """``casadi.Function`` ``phi (n,) -> (A (3, 3), B (3, n), C (n, n))`` (module docstring),
    base at the identity attitude, in base axes."""
    n = int(tree.n_groups[0])
    phi = ca.SX.sym("phi", n)
    nb = len(tree.parent)
    R: list[ca.SX] = [None] * nb
    p: list[ca.SX] = [None] * nb
    s: list[ca.SX] = [None] * nb
    c: list[ca.SX] = [None] * nb
    for b in range(nb):
        a = int(tree.parent[b])
        if a < 0:
            R[b], p[b], s[b] = ca.SX.eye(3), ca.SX.zeros(3), ca.SX.zeros(3)
        else:
            R[b] = R[a] @ ca.DM(tree.rotation[b])
            p[b] = p[a] + R[a] @ ca.DM(tree.translation[b])
            s[b] = R[b] @ ca.DM(tree.axis[b])
            if tree.kind[b] != WELDED:
                q = tree.ratio[b] * phi[int(tree.group[b])] + tree.offset[b]
                if tree.kind[b] == PRISMATIC:
                    p[b] = p[b] + q * s[b]
                else:
                    R[b] = R[b] @ _rodrigues(tree.axis[b], q)
        c[b] = p[b] + R[b] @ ca.DM(tree.com[b])
    m = float(np.sum(tree.mass))
    cg = sum((float(tree.mass[b]) * c[b] for b in range(nb)), ca.SX.zeros(3)) / m
    A = ca.SX.zeros(3, 3)
    B = ca.SX.zeros(3, n)
    C = ca.SX.zeros(n, n)
    dcom = ca.SX.zeros(3, n)  # m d c / d phi
    for b in range(nb):
        mb = float(tree.mass[b])
        Ic = R[b] @ ca.DM(tree.inertia[b]) @ R[b].T
        rho = c[b] - cg
        A = A + Ic + mb * (ca.dot(rho, rho) * ca.SX.eye(3) - rho @ rho.T)
        Jv = ca.SX.zeros(3, n)  # d c_b / d phi
        Jw = ca.SX.zeros(3, n)  # spin of body b per group
        for t in range(int(tree.n_ancestors[b])):
            j = int(tree.ancestors[b, t])
            g = int(tree.group[j])
            w = tree.ratio[j] * s[j]
            if tree.kind[j] == PRISMATIC:
                Jv[:, g] = Jv[:, g] + w
            else:
                Jv[:, g] = Jv[:, g] + ca.cross(w, c[b] - p[j])
                Jw[:, g] = Jw[:, g] + w
        for g in range(n):
            B[:, g] = B[:, g] + mb * ca.cross(rho, Jv[:, g])
        B = B + Ic @ Jw
        C = C + mb * Jv.T @ Jv + Jw.T @ Ic @ Jw
        dcom = dcom + mb * Jv
    armature = np.zeros(n)
    for b in range(nb):
        if tree.group[b] >= 0:
            armature[int(tree.group[b])] += tree.armature[b] * tree.ratio[b] ** 2
    C = C - dcom.T @ dcom / m + ca.diag(ca.DM(armature))
    return ca.Function("locked_inertia", [phi], [A, B, C])

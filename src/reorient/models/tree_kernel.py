"""Compiled locked inertia of a floating-base rigid-body tree (numba), for per-step controllers.

:class:`TreeArrays` is a Pinocchio model with a free-flyer root flattened once into arrays
(:func:`tree_arrays`): per body its parent, the fixed placement in the parent joint's frame
(``model.jointPlacements``), the joint (revolute about / prismatic along a unit axis, or
welded), its inertia (``model.inertias``: mass, CoM, rotational inertia about the CoM) and the
joint's coordinate as a linear function of the appendage coordinates,
``q_j = ratio_j phi_g + offset_j`` for joint ``j`` of group ``g``. A joint in no group is held:
its motion at the reference configuration is folded into its placement (Pinocchio's own
``data.liMi``), so a held joint of any type is welded exactly where Pinocchio puts it.

:func:`locked_inertia` (``numba.njit``, callable from other compiled code) returns the locked
inertia in ``xi = [omega^B, phi_dot]`` about the system CoM with zero linear momentum and the
base at the identity attitude, the matrix of
:meth:`reorient.models.contracts.BodyKinematics.locked_inertia`:

    M = sum_k m_k Jv_k^T Jv_k + Jw_k^T I_k Jw_k,
    Jv_k = [-[rho_k x], d rho_k / d phi],   Jw_k = [I_3, spin_k],

with ``rho_k = c_k - c`` the body CoM from the system CoM ``c = sum m_k c_k / m``. The columns
of ``d c_k / d phi`` and ``spin_k`` come from the body's grouped ancestors ``j`` (itself
included): ``r_j (s_j x (c_k - o_j))`` and ``r_j s_j`` for a revolute joint with axis ``s_j``
through ``o_j``, ``r_j s_j`` and 0 for a prismatic one. Expanding the blocks with
``sum_k m_k rho_k = 0`` (so the CoM's own motion drops out of ``B``) and
``d rho_k = d c_k - d c``:

    A    = sum_k I_k + m_k (|rho_k|^2 I_3 - rho_k rho_k^T)
    B_g  = sum_k m_k rho_k x (d c_k / d phi_g) + I_k spin_kg
    C_gh = sum_k m_k (d c_k / d phi_g).(d c_k / d phi_h) + spin_kg^T I_k spin_kh
           - m (d c / d phi_g).(d c / d phi_h) + sum_{j in g} a_j r_j^2 [g = h]

(``a_j`` Pinocchio's joint armature, which its CRBA adds to the diagonal). Only the grouped
ancestors of each body are visited, so the cost grows with the depth of the grouped chains,
not with the number of groups squared per body.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from reorient._numba import numba
from reorient.errors import InvalidParameterError

#: joint kinds of :attr:`TreeArrays.kind`
WELDED, REVOLUTE, PRISMATIC = 0, 1, 2
#: Pinocchio joint models that move as a revolute / prismatic joint about one fixed axis
REVOLUTE_JOINTS = frozenset({"JointModelRX", "JointModelRY", "JointModelRZ",
                             "JointModelRevoluteUnaligned", "JointModelRUBX", "JointModelRUBY",
                             "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"})
PRISMATIC_JOINTS = frozenset({"JointModelPX", "JointModelPY", "JointModelPZ",
                              "JointModelPrismaticUnaligned"})
#: joints whose motion depends on other joints cannot be welded on their own
_COUPLED_JOINTS = frozenset({"JointModelMimic"})


class TreeArrays(NamedTuple):
    """A floating-base tree as arrays; body ``0`` is the base (Pinocchio joint 1), body ``b``
    Pinocchio joint ``b + 1``. Build with :func:`tree_arrays`.

    Bodies are in Pinocchio's order, so a parent precedes its children. ``ancestors[b, :n]``
    with ``n = n_ancestors[b]`` lists the grouped bodies on the path from the base to ``b``
    (``b`` included), padded with -1.
    """

    #: (nb,) parent body, -1 for the base
    parent: np.ndarray
    #: (nb,) :data:`WELDED`, :data:`REVOLUTE` or :data:`PRISMATIC`
    kind: np.ndarray
    #: (nb, 3, 3) rotation of the joint frame in the parent joint's frame (placement, held motion)
    rotation: np.ndarray
    #: (nb, 3) origin of the joint frame in the parent joint's frame (m)
    translation: np.ndarray
    #: (nb, 3) unit joint axis in the joint frame
    axis: np.ndarray
    #: (nb,) body mass (kg)
    mass: np.ndarray
    #: (nb, 3) body CoM in the joint frame (m)
    com: np.ndarray
    #: (nb, 3, 3) rotational inertia about the CoM, joint-frame axes (kg m^2)
    inertia: np.ndarray
    #: (nb,) appendage group of the joint, -1 when welded
    group: np.ndarray
    #: (nb,) ``q = ratio phi_g + offset``
    ratio: np.ndarray
    offset: np.ndarray
    #: (nb,) joint armature (kg m^2 or kg), added to the group's diagonal as ``a ratio^2``
    armature: np.ndarray
    #: (nb, depth) grouped ancestors-or-self, padded with -1
    ancestors: np.ndarray
    #: (nb,) number of valid entries of each row of :attr:`ancestors`
    n_ancestors: np.ndarray
    #: (1,) the number of groups ``n`` (``phi`` has shape ``(n,)``)
    n_groups: np.ndarray


def tree_arrays(model: pin.Model, groups: Sequence[Sequence[str]],
                ratios: Sequence[Sequence[float]], offsets: Sequence[Sequence[float]],
                q_reference: np.ndarray) -> TreeArrays:
    """Flatten ``model`` (root joint a free flyer) with appendage ``groups`` of joint names
    (joint ``k`` of group ``g`` at ``ratios[g][k] phi_g + offsets[g][k]``) and every other
    joint welded at ``q_reference`` (Pinocchio ``q``, shape ``(model.nq,)``)."""
    nb = model.njoints - 1
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise InvalidParameterError("model", model.name, "a model whose root joint is a free flyer")
    q = np.asarray(q_reference, dtype=float)
    if q.shape != (model.nq,):
        raise InvalidParameterError("q_reference", q_reference, f"shape ({model.nq},)")
    member: dict[int, tuple[int, float, float]] = {}
    for g, (names, rs, os) in enumerate(zip(groups, ratios, offsets, strict=True)):
        for name, r, o in zip(names, rs, os, strict=True):
            if not model.existJointName(name):
                raise InvalidParameterError("groups", name, f"a joint of model {model.name!r}")
            j = model.getJointId(name)
            if j in member:
                raise InvalidParameterError("groups", name, "a joint in one group only")
            kind = model.joints[j].shortname()
            if kind not in REVOLUTE_JOINTS | PRISMATIC_JOINTS:
                raise InvalidParameterError(f"joint {name!r}", kind, "a revolute or prismatic "
                                            "joint (" + ", ".join(sorted(REVOLUTE_JOINTS
                                                                         | PRISMATIC_JOINTS)) + ")")
            member[j] = (g, float(r), float(o))
    q = q.copy()
    q[:7] = [0, 0, 0, 0, 0, 0, 1]  # base at the origin, identity orientation
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    t = TreeArrays(parent=np.full(nb, -1, np.int64), kind=np.zeros(nb, np.int64),
                   rotation=np.tile(np.eye(3), (nb, 1, 1)), translation=np.zeros((nb, 3)),
                   axis=np.zeros((nb, 3)), mass=np.zeros(nb), com=np.zeros((nb, 3)),
                   inertia=np.zeros((nb, 3, 3)), group=np.full(nb, -1, np.int64),
                   ratio=np.zeros(nb), offset=np.zeros(nb), armature=np.zeros(nb),
                   ancestors=np.full((nb, max(1, len(member))), -1, np.int64),
                   n_ancestors=np.zeros(nb, np.int64),
                   n_groups=np.array([len(groups)], np.int64))
    chains: list[list[int]] = [[] for _ in range(nb)]
    for j in range(1, model.njoints):
        b = j - 1
        inertia = model.inertias[j]
        t.mass[b], t.com[b], t.inertia[b] = inertia.mass, inertia.lever, inertia.inertia
        if j == 1:
            continue
        if model.parents[j] == 0:
            raise InvalidParameterError("model", model.name, "one tree below the free flyer (joint "
                                        f"{model.names[j]!r} is attached to the world)")
        t.parent[b] = model.parents[j] - 1
        chains[b] = list(chains[t.parent[b]])
        jm = model.joints[j]
        if j not in member:
            if jm.shortname() in _COUPLED_JOINTS:
                raise InvalidParameterError(f"joint {model.names[j]!r}", jm.shortname(),
                                            "a joint that can be held on its own")
            placement = data.liMi[j]  # jointPlacement * M_joint(q_reference)
        else:
            placement = model.jointPlacements[j]
            g, r, o = member[j]
            s = np.asarray(data.joints[j].S).ravel()  # motion subspace [linear; angular]
            revolute = jm.shortname() in REVOLUTE_JOINTS
            t.kind[b] = REVOLUTE if revolute else PRISMATIC
            t.axis[b] = s[3:] if revolute else s[:3]
            t.group[b], t.ratio[b], t.offset[b] = g, r, o
            t.armature[b] = model.armature[jm.idx_v]
            chains[b].append(b)
        t.rotation[b], t.translation[b] = placement.rotation, placement.translation
        t.ancestors[b, :len(chains[b])] = chains[b]
        t.n_ancestors[b] = len(chains[b])
    depth = max(1, int(t.n_ancestors.max()))
    return t._replace(ancestors=np.ascontiguousarray(t.ancestors[:, :depth]))


@functools.cache
def placeholder_tree() -> TreeArrays:
    """A one-body tree: stands in for an unused tree argument of a compiled kernel (a QP step
    on the hybrid robot's table)."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(1, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    return tree_arrays(model, [], [], [], pin.neutral(model))


#: the float and the integer fields of :class:`TreeArrays`, in the order of :func:`tree_buffers`
_FLOAT_FIELDS = ("rotation", "translation", "axis", "mass", "com", "inertia", "ratio", "offset",
                 "armature")
_INT_FIELDS = ("parent", "kind", "group", "ancestors", "n_ancestors", "n_groups")


def tree_buffers(tree: TreeArrays) -> tuple[np.ndarray, np.ndarray]:
    """``tree`` as two flat arrays (float64, int64: ``[n_bodies, depth]`` then the fields),
    which :func:`tree_from_buffers` reads back as views inside compiled code: two arrays cross
    from Python to a kernel much faster than a tuple of fifteen."""
    nb, depth = tree.parent.shape[0], tree.ancestors.shape[1]
    floats = np.concatenate([np.asarray(getattr(tree, k), np.float64).ravel() for k in _FLOAT_FIELDS])
    ints = np.concatenate([np.array([nb, depth], np.int64)]
                          + [np.asarray(getattr(tree, k), np.int64).ravel() for k in _INT_FIELDS])
    return floats, ints


@numba.njit(cache=True)
def tree_from_buffers(floats: np.ndarray, ints: np.ndarray) -> TreeArrays:
    """The :class:`TreeArrays` of :func:`tree_buffers`, its arrays views of the two buffers."""
    nb, depth = ints[0], ints[1]
    a = 0
    rotation = floats[a:a + 9 * nb].reshape((nb, 3, 3))
    a += 9 * nb
    translation = floats[a:a + 3 * nb].reshape((nb, 3))
    a += 3 * nb
    axis = floats[a:a + 3 * nb].reshape((nb, 3))
    a += 3 * nb
    mass = floats[a:a + nb]
    a += nb
    com = floats[a:a + 3 * nb].reshape((nb, 3))
    a += 3 * nb
    inertia = floats[a:a + 9 * nb].reshape((nb, 3, 3))
    a += 9 * nb
    ratio, offset, armature = floats[a:a + nb], floats[a + nb:a + 2 * nb], floats[a + 2 * nb:a + 3 * nb]
    b = 2
    parent, kind, group = ints[b:b + nb], ints[b + nb:b + 2 * nb], ints[b + 2 * nb:b + 3 * nb]
    b += 3 * nb
    ancestors = ints[b:b + nb * depth].reshape((nb, depth))
    b += nb * depth
    n_ancestors, n_groups = ints[b:b + nb], ints[b + nb:b + nb + 1]
    return TreeArrays(parent, kind, rotation, translation, axis, mass, com, inertia, group, ratio,
                      offset, armature, ancestors, n_ancestors, n_groups)


@numba.njit(cache=True, inline="always")
def rodrigues(x: float, y: float, z: float, q: float) -> tuple[float, ...]:
    """Rows of ``Rot = cos q I + sin q [a x] + (1 - cos q) a a^T`` about the unit axis
    ``a = (x, y, z)`` (Rodrigues' formula), as nine numbers ``r00, r01, ..., r22``."""
    co, si = np.cos(q), np.sin(q)
    v = 1.0 - co
    return (co + v * x * x, v * x * y - si * z, v * x * z + si * y,
            v * x * y + si * z, co + v * y * y, v * y * z - si * x,
            v * x * z - si * y, v * y * z + si * x, co + v * z * z)


@numba.njit(cache=True)
def locked_inertia_into(tree: TreeArrays, phi: np.ndarray, out: np.ndarray) -> None:
    """Write the ``(3 + n) x (3 + n)`` locked inertia (module docstring) into ``out``.

    Two passes over the bodies: forward kinematics in base axes and the system CoM, then the
    blocks from each body's grouped ancestors. Scratch arrays are allocated once per call.
    Shapes are not checked here (compiled callers own them): ``phi`` must have shape ``(n,)``
    and ``out`` ``(3 + n, 3 + n)`` with ``n = tree.n_groups[0]``.
    """
    nb = tree.parent.shape[0]
    n = tree.n_groups[0]
    R = np.empty((nb, 3, 3))  # joint frame -> base axes
    p = np.empty((nb, 3))     # joint frame origin (base frame)
    s = np.empty((nb, 3))     # joint axis, base axes
    c = np.empty((nb, 3))     # body CoM
    cols = np.empty((tree.ancestors.shape[1], 6))  # (d c_k / d phi, spin_k) per ancestor
    dcom = np.zeros((3, n))   # m d c / d phi
    Ic = np.empty((3, 3))
    m_tot = 0.0
    cg0 = cg1 = cg2 = 0.0
    # -- pass 1: forward kinematics, R_b = R_a R_place Rot(axis, q), p_b = p_a + R_a t_place
    for b in range(nb):
        a = tree.parent[b]
        if a < 0:
            for i in range(3):
                for j in range(3):
                    R[b, i, j] = 1.0 if i == j else 0.0
                p[b, i] = 0.0
                s[b, i] = 0.0
        else:
            for i in range(3):
                p[b, i] = p[a, i]
                for j in range(3):
                    acc = 0.0
                    for k in range(3):
                        acc += R[a, i, k] * tree.rotation[b, k, j]
                    R[b, i, j] = acc
                    p[b, i] += R[a, i, j] * tree.translation[b, j]
            kind = tree.kind[b]
            if kind != WELDED:
                x, y, z = tree.axis[b, 0], tree.axis[b, 1], tree.axis[b, 2]
                for i in range(3):
                    s[b, i] = R[b, i, 0] * x + R[b, i, 1] * y + R[b, i, 2] * z
                g = tree.group[b]
                q = tree.ratio[b] * phi[g] + tree.offset[b]
                if kind == PRISMATIC:
                    for i in range(3):
                        p[b, i] += q * s[b, i]
                else:
                    # R_b <- R_b Rot(axis, q)
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rodrigues(x, y, z, q)
                    for i in range(3):
                        e0, e1, e2 = R[b, i, 0], R[b, i, 1], R[b, i, 2]
                        R[b, i, 0] = e0 * r00 + e1 * r10 + e2 * r20
                        R[b, i, 1] = e0 * r01 + e1 * r11 + e2 * r21
                        R[b, i, 2] = e0 * r02 + e1 * r12 + e2 * r22
        m = tree.mass[b]
        for i in range(3):
            c[b, i] = (p[b, i] + R[b, i, 0] * tree.com[b, 0] + R[b, i, 1] * tree.com[b, 1]
                       + R[b, i, 2] * tree.com[b, 2])
        m_tot += m
        cg0 += m * c[b, 0]
        cg1 += m * c[b, 1]
        cg2 += m * c[b, 2]
    cg0 /= m_tot
    cg1 /= m_tot
    cg2 /= m_tot
    # -- pass 2: the blocks
    for i in range(3 + n):
        for j in range(3 + n):
            out[i, j] = 0.0
    for b in range(nb):
        m = tree.mass[b]
        # I_k in base axes: R I R^T
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for k in range(3):
                    acc += R[b, i, k] * (tree.inertia[b, k, 0] * R[b, j, 0]
                                         + tree.inertia[b, k, 1] * R[b, j, 1]
                                         + tree.inertia[b, k, 2] * R[b, j, 2])
                Ic[i, j] = acc
        r0, r1, r2 = c[b, 0] - cg0, c[b, 1] - cg1, c[b, 2] - cg2
        rr = r0 * r0 + r1 * r1 + r2 * r2
        # A += I_k + m (|rho|^2 I - rho rho^T)
        out[0, 0] += Ic[0, 0] + m * (rr - r0 * r0)
        out[0, 1] += Ic[0, 1] - m * r0 * r1
        out[0, 2] += Ic[0, 2] - m * r0 * r2
        out[1, 1] += Ic[1, 1] + m * (rr - r1 * r1)
        out[1, 2] += Ic[1, 2] - m * r1 * r2
        out[2, 2] += Ic[2, 2] + m * (rr - r2 * r2)
        na = tree.n_ancestors[b]
        for t in range(na):
            j = tree.ancestors[b, t]
            g = tree.group[j]
            r = tree.ratio[j]
            w0, w1, w2 = r * s[j, 0], r * s[j, 1], r * s[j, 2]
            if tree.kind[j] == PRISMATIC:
                v0, v1, v2 = w0, w1, w2
                w0 = w1 = w2 = 0.0
            else:  # r s_j x (c_k - o_j)
                d0, d1, d2 = c[b, 0] - p[j, 0], c[b, 1] - p[j, 1], c[b, 2] - p[j, 2]
                v0, v1, v2 = w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0
            cols[t, 0], cols[t, 1], cols[t, 2] = v0, v1, v2
            cols[t, 3], cols[t, 4], cols[t, 5] = w0, w1, w2
            # B_g += m rho x v + I_k w
            out[0, 3 + g] += m * (r1 * v2 - r2 * v1) + Ic[0, 0] * w0 + Ic[0, 1] * w1 + Ic[0, 2] * w2
            out[1, 3 + g] += m * (r2 * v0 - r0 * v2) + Ic[1, 0] * w0 + Ic[1, 1] * w1 + Ic[1, 2] * w2
            out[2, 3 + g] += m * (r0 * v1 - r1 * v0) + Ic[2, 0] * w0 + Ic[2, 1] * w1 + Ic[2, 2] * w2
            dcom[0, g] += m * v0
            dcom[1, g] += m * v1
            dcom[2, g] += m * v2
        # C_gh += m v_t . v_u + w_t^T I_k w_u over pairs t <= u of grouped ancestors, into
        # the upper triangle (a pair t < u within one group counts twice)
        for t in range(na):
            g = tree.group[tree.ancestors[b, t]]
            w0, w1, w2 = cols[t, 3], cols[t, 4], cols[t, 5]
            iw0 = Ic[0, 0] * w0 + Ic[0, 1] * w1 + Ic[0, 2] * w2
            iw1 = Ic[1, 0] * w0 + Ic[1, 1] * w1 + Ic[1, 2] * w2
            iw2 = Ic[2, 0] * w0 + Ic[2, 1] * w1 + Ic[2, 2] * w2
            for u in range(t, na):
                h = tree.group[tree.ancestors[b, u]]
                term = (m * (cols[t, 0] * cols[u, 0] + cols[t, 1] * cols[u, 1]
                             + cols[t, 2] * cols[u, 2])
                        + iw0 * cols[u, 3] + iw1 * cols[u, 4] + iw2 * cols[u, 5])
                if g == h and u != t:
                    term *= 2.0
                out[3 + min(g, h), 3 + max(g, h)] += term
        if tree.group[b] >= 0:
            g = tree.group[b]
            out[3 + g, 3 + g] += tree.armature[b] * tree.ratio[b] * tree.ratio[b]
    # C -= m (d c / d phi)^T (d c / d phi), i.e. dcom^T dcom / m (upper triangle)
    for g in range(n):
        for h in range(g, n):
            out[3 + g, 3 + h] -= (dcom[0, g] * dcom[0, h] + dcom[1, g] * dcom[1, h]
                                  + dcom[2, g] * dcom[2, h]) / m_tot
    # exactly symmetric: the lower triangle from the upper
    for i in range(3 + n):
        for j in range(i + 1, 3 + n):
            out[j, i] = out[i, j]


@numba.njit(cache=True)
def locked_inertia(tree: TreeArrays, phi: np.ndarray) -> np.ndarray:
    """The ``(3 + n) x (3 + n)`` locked inertia ``[[A, B], [B^T, C]]`` in
    ``xi = [omega^B, phi_dot]`` (module docstring; :func:`locked_inertia_into` in a new array)."""
    n = tree.n_groups[0]
    out = np.empty((3 + n, 3 + n))
    locked_inertia_into(tree, phi, out)
    return out

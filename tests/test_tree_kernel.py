"""The compiled locked inertia (``reorient.models.tree_kernel``) against Pinocchio and MuJoCo.

Oracles: (1) Pinocchio's route, the joint-space inertia ``M(q)`` (CRBA) restricted by
``v = T xi`` to zero linear momentum, ``T`` from the centroidal map ``A_G`` (the code
``ReducedMultibody.mass_matrix`` ran before the kernel); (2) a plain-numpy twin that runs the
same tree arrays through :meth:`BodyKinematics.locked_inertia` (dense Jacobians, no expanded
blocks); (3) MuJoCo's ``mj_angmomMat`` on ``spec.to_mjcf()`` for the momentum blocks ``A, B``.
Robots: every builder family, a hand-made Pinocchio tree with every supported joint type
(armature, held spherical and continuous joints), the hand-written URDF of
``test_robot_tree`` (continuous, unaligned prismatic, mimic offsets) and three real robots of
``example-robot-data`` (Solo12, Talos, G1), with groups of several joints, ratios and offsets.
"""

from __future__ import annotations

import math

import mujoco
import numba
import numpy as np
import pinocchio as pin
import pytest

from reorient.errors import InvalidParameterError
from reorient.models.contracts import BodyKinematics
from reorient.models.multibody import ReducedMultibody
from reorient.models.tree_kernel import (
    PRISMATIC,
    REVOLUTE,
    WELDED,
    TreeArrays,
    locked_inertia,
    locked_inertia_into,
    tree_arrays,
)
from reorient.robot import RobotSpec
from support import ALL, APPENDAGES, CASES, HELD, ROBOTS, TREE, mujoco_matrices

#: exact algebra through two independent routes (relative to the largest entry of M)
EXACT = 1e-12
#: the kernel and its numpy twin: the same kinematics, summed in another order
TWIN = 1e-13


# -- the oracles ------------------------------------------------------------------------------
def pinocchio_locked_inertia(model: pin.Model, groups, ratios, offsets, q_reference: np.ndarray,
                             phi: np.ndarray) -> np.ndarray:
    """``T^T M(q) T`` with ``M`` from ``pin.crba`` and ``v = T xi``: the base linear velocity
    ``v_b = -A_G,lin,b^-1 A_G,lin,rest v_rest`` cancels the linear momentum (``A_G`` from
    ``pin.computeCentroidalMap``); joint ``k`` of group ``g`` at ``ratio phi_g + offset``."""
    q = np.array(q_reference, dtype=float)
    q[:7] = [0, 0, 0, 0, 0, 0, 1]
    n = len(groups)
    S = np.zeros((model.nv, n))
    for g, (names, rs, os) in enumerate(zip(groups, ratios, offsets, strict=True)):
        for name, r, o in zip(names, rs, os, strict=True):
            j = model.joints[model.getJointId(name)]
            value = r * phi[g] + o
            q[j.idx_q:j.idx_q + j.nq] = [value] if j.nq == 1 else [math.cos(value), math.sin(value)]
            S[j.idx_v, g] = r
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    Ag = pin.computeCentroidalMap(model, data, q)
    rest = np.zeros((model.nv - 3, 3 + n))
    rest[:3, :3] = np.eye(3)
    rest[3:, 3:] = S[6:]
    T = np.vstack([-np.linalg.solve(Ag[:3, :3], Ag[:3, 3:] @ rest), rest])
    return T.T @ M @ T


def _rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def numpy_twin(tree: TreeArrays, phi: np.ndarray) -> np.ndarray:
    """The kernel's matrix from the same arrays by :meth:`BodyKinematics.locked_inertia`:
    forward kinematics body by body, dense CoM and spin Jacobians, ``rho`` and ``d rho`` taken
    about the system CoM explicitly, plus the armature ``a r^2`` on the group diagonal."""
    nb, n = len(tree.parent), int(tree.n_groups[0])
    R, p, s = np.zeros((nb, 3, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
    R[0] = np.eye(3)
    for b in range(1, nb):
        a = tree.parent[b]
        R[b] = R[a] @ tree.rotation[b]
        p[b] = p[a] + R[a] @ tree.translation[b]
        s[b] = R[b] @ tree.axis[b]
        if tree.group[b] >= 0:
            q = tree.ratio[b] * phi[tree.group[b]] + tree.offset[b]
            if tree.kind[b] == REVOLUTE:
                R[b] = R[b] @ _rodrigues(tree.axis[b], q)
            else:
                p[b] = p[b] + q * s[b]
    c = p + np.einsum("kij,kj->ki", R, tree.com)
    dc, spin = np.zeros((nb, 3, n)), np.zeros((nb, 3, n))
    for k in range(nb):
        for j in tree.ancestors[k, :tree.n_ancestors[k]]:
            g, r = tree.group[j], tree.ratio[j]
            if tree.kind[j] == PRISMATIC:
                dc[k, :, g] += r * s[j]
            else:
                dc[k, :, g] += r * np.cross(s[j], c[k] - p[j])
                spin[k, :, g] += r * s[j]
    m = tree.mass
    rho = c - m @ c / m.sum()
    drho = dc - np.einsum("k,kin->in", m, dc) / m.sum()
    M = BodyKinematics(masses=m, rho=rho, drho=drho, inertias=R @ tree.inertia @ R.transpose(0, 2, 1),
                       spin=spin).locked_inertia()
    for b in np.flatnonzero(tree.group >= 0):
        M[3 + tree.group[b], 3 + tree.group[b]] += tree.armature[b] * tree.ratio[b] ** 2
    return M


def check(model: pin.Model, groups, ratios, offsets, q_reference: np.ndarray,
          phis: np.ndarray) -> TreeArrays:
    """Kernel = Pinocchio (``EXACT``) and = numpy twin (``TWIN``) at every ``phi``."""
    tree = tree_arrays(model, groups, ratios, offsets, q_reference)
    for phi in phis:
        M = locked_inertia(tree, phi)
        M_pin = pinocchio_locked_inertia(model, groups, ratios, offsets, q_reference, phi)
        scale = np.abs(M_pin).max()
        np.testing.assert_allclose(M, M_pin, rtol=0, atol=EXACT * scale)
        np.testing.assert_allclose(M, numpy_twin(tree, phi), rtol=0, atol=TWIN * scale)
        assert np.array_equal(M, M.T)
    return tree


def _spec_groups(spec: RobotSpec) -> tuple[list, list, list]:
    g = spec.appendages
    return [x.joints for x in g], [x.ratios for x in g], [x.offsets for x in g]


# -- every builder family, through RobotSpec.reduced() -----------------------------------------
@pytest.mark.parametrize(("name", "spec"), ALL, ids=[c[0] for c in ALL])
def test_builder_families_match_pinocchio(name, spec: RobotSpec):
    red = spec.reduced()
    groups, ratios, offsets = _spec_groups(spec)
    rng = np.random.default_rng(11)
    phis = rng.uniform(-3.0, 3.0, (4, red.n_appendages))
    check(red.model, groups, ratios, offsets, pin.neutral(red.model), phis)
    for phi in phis:  # ReducedMultibody runs the same kernel on the same arrays
        np.testing.assert_array_equal(red.mass_matrix(phi), locked_inertia(red.tree, phi))


# -- every supported joint type -----------------------------------------------------------------
def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _random_inertia(rng: np.random.Generator) -> pin.Inertia:
    Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    moments = rng.uniform(0.5, 1.5, 3)
    moments[0] = 0.5 * (moments[1] + moments[2])  # triangle inequality holds
    return pin.Inertia(rng.uniform(0.2, 2.0), rng.uniform(-0.2, 0.2, 3), 1e-2 * Q @ np.diag(moments) @ Q.T)


def every_joint_model(rng: np.random.Generator) -> tuple[pin.Model, list[str]]:
    """A free-flying tree with each supported joint type, a spherical joint and armature."""
    kinds = [pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ(),
             pin.JointModelRevoluteUnaligned(_unit(rng)), pin.JointModelRUBX(), pin.JointModelRUBY(),
             pin.JointModelRUBZ(), pin.JointModelRevoluteUnboundedUnaligned(), pin.JointModelPX(),
             pin.JointModelPY(), pin.JointModelPZ(), pin.JointModelPrismaticUnaligned(_unit(rng)),
             pin.JointModelSpherical()]
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, _random_inertia(rng), pin.SE3.Identity())
    names, path = [], [root]
    for k, kind in enumerate(kinds):
        # a random tree, not a chain, numbered depth first (CRBA needs contiguous subtrees)
        parent = path[int(rng.integers(len(path)))]
        path = path[:path.index(parent) + 1]
        Q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        Q[:, 0] *= np.sign(np.linalg.det(Q))  # a rotation
        j = model.addJoint(parent, kind, pin.SE3(Q, rng.uniform(-0.3, 0.3, 3)),
                           f"j{k}_{kind.shortname()[10:]}")
        model.appendBodyToJoint(j, _random_inertia(rng), pin.SE3.Identity())
        names.append(model.names[j])
        path.append(j)
    model.armature = np.concatenate([np.zeros(6), rng.uniform(0.0, 1e-3, model.nv - 6)])  # joints only
    return model, names


def test_every_joint_type_matches_pinocchio():
    rng = np.random.default_rng(5)
    model, names = every_joint_model(rng)
    moving = names[:-1]  # the spherical joint is held
    for _ in range(3):
        order = rng.permutation(len(moving))
        # groups of one to three joints, ratios and offsets; the rest held at random values
        groups = [tuple(moving[i] for i in order[:3]), (moving[order[3]],),
                  tuple(moving[i] for i in order[4:6]), (moving[order[6]],)]
        ratios = [tuple(rng.uniform(-2, 2, len(g))) for g in groups]
        offsets = [tuple(rng.uniform(-1, 1, len(g))) for g in groups]
        q_ref = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        tree = check(model, groups, ratios, offsets, q_ref, rng.uniform(-3, 3, (4, len(groups))))
        assert np.array_equal(tree.group >= 0, tree.kind != WELDED)  # held joints are welded


def test_reduced_multibody_holds_joints_at_the_reference():
    # ReducedMultibody's own q_reference, groups and ratios reach the kernel
    rng = np.random.default_rng(6)
    model, names = every_joint_model(rng)
    groups = [(names[0], names[5]), (names[9],), (names[7], names[3])]
    ratios = [(1.0, -0.5), (2.0,), (0.7, 1.3)]
    offsets = [(0.1, 0.0), (-0.2,), (0.0, 0.4)]
    q_ref = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    red = ReducedMultibody(model, groups, q_reference=q_ref, ratios=ratios, offsets=offsets)
    for phi in rng.uniform(-2, 2, (3, 3)):
        M = red.mass_matrix(phi)
        M_pin = pinocchio_locked_inertia(model, groups, ratios, offsets, q_ref, phi)
        np.testing.assert_allclose(M, M_pin, rtol=0, atol=EXACT * np.abs(M_pin).max())
        A, B = red.momentum_matrices(phi)
        np.testing.assert_array_equal(A, M[:3, :3])
        np.testing.assert_array_equal(B, M[:3, 3:])


# -- URDFs: the hand-written tree and real robots --------------------------------------------
def _random_groups(model: pin.Model, rng: np.random.Generator, n_groups: int, size: int):
    joints = list(model.names)[2:]
    order = rng.permutation(len(joints))[:n_groups * size]
    groups = [tuple(joints[i] for i in order[k * size:(k + 1) * size]) for k in range(n_groups)]
    ratios = [tuple(rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0, size)) for _ in groups]
    offsets = [tuple(rng.uniform(-0.5, 0.5, size)) for _ in groups]
    return groups, ratios, offsets


def test_hand_written_urdf_matches_pinocchio_and_mujoco():
    # continuous eta, unaligned prismatic theta, beta mimicking alpha with an offset, zeta held
    spec = RobotSpec.from_urdf(TREE, appendages=APPENDAGES, held=HELD)
    red = spec.reduced()
    check(red.model, *_spec_groups(spec), pin.neutral(red.model),
          np.random.default_rng(8).uniform(-2, 2, (4, 3)))
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    for phi in np.random.default_rng(9).uniform(-2, 2, (3, 3)):
        A, B = red.momentum_matrices(phi)
        A_mj, B_mj = mujoco_matrices(mj, spec, phi)
        np.testing.assert_allclose(A, A_mj, rtol=0, atol=EXACT * np.abs(A).max())
        np.testing.assert_allclose(B, B_mj, rtol=0, atol=EXACT * np.abs(A).max())
    # the full model: random groups and held values (continuous eta held at a (cos, sin))
    full = pin.buildModelFromXML(TREE, pin.JointModelFreeFlyer())
    rng = np.random.default_rng(10)
    for _ in range(3):
        groups, ratios, offsets = _random_groups(full, rng, 2, 2)
        q_ref = pin.randomConfiguration(full, -np.ones(full.nq), np.ones(full.nq))
        check(full, groups, ratios, offsets, q_ref, rng.uniform(-2, 2, (3, 2)))


@pytest.fixture(scope="module")
def solo12() -> pin.Model:
    return pin.buildModelFromUrdf(str(ROBOTS / CASES["solo12"][0]), pin.JointModelFreeFlyer())


@pytest.mark.parametrize("robot", sorted(CASES))
def test_real_robots_with_random_groups_match_pinocchio(robot):
    model = pin.buildModelFromUrdf(str(ROBOTS / CASES[robot][0]), pin.JointModelFreeFlyer())
    rng = np.random.default_rng(12)
    for n_groups, size in ((3, 1), (3, 3)):
        groups, ratios, offsets = _random_groups(model, rng, n_groups, size)
        q_ref = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        check(model, groups, ratios, offsets, q_ref, rng.uniform(-2, 2, (2, n_groups)))


@pytest.mark.parametrize("robot", sorted(CASES))
def test_real_robot_specs_match_pinocchio_and_mujoco(robot):
    # the RobotSpec route: Talos's gripper group carries its mimic ratios (-1 and 1)
    spec = RobotSpec.from_urdf(ROBOTS / CASES[robot][0], appendages=CASES[robot][1])
    red = spec.reduced()
    rng = np.random.default_rng(13)
    phis = rng.uniform(-0.5, 0.5, (2, red.n_appendages))
    check(red.model, *_spec_groups(spec), pin.neutral(red.model), phis)
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    A, B = red.momentum_matrices(phis[0])
    A_mj, B_mj = mujoco_matrices(mj, spec, phis[0])
    np.testing.assert_allclose(A, A_mj, rtol=0, atol=EXACT * np.abs(A).max())
    np.testing.assert_allclose(B, B_mj, rtol=0, atol=EXACT * np.abs(A).max())


def test_solo12_controller_groupings(solo12):
    # twelve single-joint groups, and four legs of three joints driven together
    legs = [tuple(f"{leg}_{j}" for j in ("HAA", "HFE", "KFE")) for leg in ("FL", "FR", "HL", "HR")]
    rng = np.random.default_rng(14)
    for groups in ([(n,) for leg in legs for n in leg], legs):
        ratios = [tuple(rng.uniform(0.5, 1.5, len(g))) for g in groups]
        offsets = [tuple(rng.uniform(-0.3, 0.3, len(g))) for g in groups]
        check(solo12, groups, ratios, offsets, pin.neutral(solo12), rng.uniform(-2, 2, (3, len(groups))))


# -- compiled callers ---------------------------------------------------------------------------
@numba.njit(cache=True)
def _sum_of_diagonals(tree: TreeArrays, phis: np.ndarray) -> np.ndarray:
    n = phis.shape[1]
    out = np.empty((3 + n, 3 + n))
    acc = np.zeros(phis.shape[0])
    for k in range(phis.shape[0]):
        locked_inertia_into(tree, phis[k], out)
        acc[k] = np.trace(out) + locked_inertia(tree, phis[k])[0, 3]
    return acc


def test_kernel_is_callable_from_compiled_code(solo12):
    legs = [tuple(f"{leg}_{j}" for j in ("HAA", "HFE", "KFE")) for leg in ("FL", "FR", "HL", "HR")]
    tree = tree_arrays(solo12, legs, [(1.0,) * 3] * 4, [(0.0,) * 3] * 4, pin.neutral(solo12))
    phis = np.random.default_rng(15).uniform(-1, 1, (5, 4))
    expected = [np.trace(M) + M[0, 3] for M in (locked_inertia(tree, p) for p in phis)]
    np.testing.assert_allclose(_sum_of_diagonals(tree, phis), expected, rtol=1e-15)


# -- refused inputs -----------------------------------------------------------------------------
def test_bad_trees_and_groups_are_refused(solo12):
    q0 = pin.neutral(solo12)
    with pytest.raises(InvalidParameterError, match="in one group only"):
        tree_arrays(solo12, [("FL_HAA",), ("FL_HAA",)], [(1.0,), (1.0,)], [(0.0,), (0.0,)], q0)
    with pytest.raises(InvalidParameterError, match="a joint of model"):
        tree_arrays(solo12, [("nope",)], [(1.0,)], [(0.0,)], q0)
    with pytest.raises(InvalidParameterError, match=r"shape \(19,\)"):
        tree_arrays(solo12, [("FL_HAA",)], [(1.0,)], [(0.0,)], q0[:-1])
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.addJoint(1, pin.JointModelHelicalUnaligned(np.array([0.0, 0.0, 1.0]), 0.1),
                   pin.SE3.Identity(), "screw")
    with pytest.raises(InvalidParameterError, match="a revolute or prismatic joint"):
        tree_arrays(model, [("screw",)], [(1.0,)], [(0.0,)], pin.neutral(model))
    model.addJoint(1, pin.JointModelRX(), pin.SE3.Identity(), "arm")
    model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "bolted")
    with pytest.raises(InvalidParameterError, match="'bolted' is attached to the world"):
        tree_arrays(model, [("arm",)], [(1.0,)], [(0.0,)], pin.neutral(model))
    fixed = pin.buildModelFromUrdf(str(ROBOTS / CASES["solo12"][0]))
    with pytest.raises(InvalidParameterError, match="free flyer"):
        tree_arrays(fixed, [("FL_HAA",)], [(1.0,)], [(0.0,)], pin.neutral(fixed))

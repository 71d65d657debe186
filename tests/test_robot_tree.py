"""A hand-written URDF through the one robot description: parse, order, writers, engines.

The tree is not a star and its document order is not Pinocchio's: a chain of three joints
(``zeta`` revolute -> ``eta`` continuous -> ``theta`` prismatic, every origin rotated) and a
branch (``alpha`` revolute -> ``beta`` revolute mimicking ``alpha``), plus a fixed sensor on a
rotated origin and an inertial frame rotated in its link. Checked against Pinocchio on the
original text (masses, order, the centroidal map), against MuJoCo on ``spec.to_mjcf()``
(``mj_angmomMat``), and a 0.5 s run of the Pinocchio plant against MuJoCo's own RK4.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from reorient.errors import InvalidParameterError
from reorient.models.multibody import MissingJointError
from reorient.motor import Motor
from reorient.robot import INERTIA_FLOOR, ROOT_JOINT, FixedBaseError, RobotSpec
from reorient.rotations import euler_rate_map, quat_to_matrix
from support import (
    APPENDAGES,
    HELD,
    TREE,
    group_angles,
    mujoco_matrices,
    pinocchio_matrices,
    tree_urdf,
    urdf_joint,
    welded_inertia,
)


@pytest.fixture(scope="module")
def spec() -> RobotSpec:
    return RobotSpec.from_urdf(TREE, appendages=APPENDAGES, held=HELD)


#: exact algebra through two parsers and two engines (measured 9e-16)
ALGEBRA_TOL = 1e-12
#: a mimic follower on its leader in MuJoCo, and the plant's and MuJoCo's joints and attitude
#: after 0.5 s on a tree with one: MuJoCo's equality leaks 1e-4 of the load (measured 5.2e-10
#: rad off the leader, 8e-10 between the states)
MIMIC_TOL = 1e-9


#: Pinocchio's order: torso's children by joint name (alpha < mount < zeta), depth first
PINOCCHIO_ORDER = ("alpha", "beta", "zeta", "eta", "theta")


@pytest.fixture(scope="module")
def full_model() -> pin.Model:
    return pin.buildModelFromXML(TREE, pin.JointModelFreeFlyer())


def test_joint_order_is_pinocchios_not_the_documents(spec, full_model):
    document = ("zeta", "eta", "theta", "alpha", "beta")
    assert tuple(full_model.names)[2:] == PINOCCHIO_ORDER != document
    assert spec.moving_joints == PINOCCHIO_ORDER
    assert [j.name for j in spec.joints] == ["alpha", "beta", "mount", "frame_joint", "zeta",
                                             "eta", "theta"]
    assert spec.links[0].name == spec.root == "torso"
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    assert [mj.joint(i).name for i in range(mj.njnt)] == [ROOT_JOINT, *spec.driven_joints]
    assert spec.driven_joints == ("alpha", "beta", "eta", "theta")  # zeta is held
    # beta mimics alpha: a joint held on it by an equality, with no motor of its own
    assert [mj.actuator(i).name for i in range(mj.nu)] == [f"tau_{n}" for n in spec.plant_joints]
    assert spec.plant_joints == ("alpha", "eta", "theta")


def test_transmission_and_gazebo_are_ignored(spec):
    assert {j.name for j in spec.joints} == {"alpha", "beta", "mount", "frame_joint", "zeta",
                                             "eta", "theta"}  # no "ghost"


def test_mimic_joint_joins_its_leaders_group(spec):
    (alpha, eta, theta) = spec.appendages
    assert alpha.name == "alpha" and alpha.joints == ("alpha", "beta")
    assert alpha.ratios == (1.0, -0.5) and alpha.offsets == (0.0, 0.1)
    assert eta.joints == ("eta",) and theta.joints == ("theta",)
    assert dict(spec.held) == HELD


def test_mimic_of_a_held_joint_is_held_at_its_image():
    s = RobotSpec.from_urdf(TREE, appendages=["eta"], held={"alpha": 0.6})
    assert s.held["beta"] == -0.5 * 0.6 + 0.1
    assert s.held["theta"] == 0.0 and s.held["zeta"] == 0.0  # the admissible value nearest 0
    with pytest.raises(InvalidParameterError, match=r"held 'beta'.*it mimics 'alpha'"):
        RobotSpec.from_urdf(TREE, appendages=["eta"], held={"alpha": 0.6, "beta": 0.2})


def test_masses_and_inertias_match_pinocchio(spec, full_model):
    """Each Pinocchio joint body carries its link plus the links welded to it; rebuilt here
    from the spec's links and fixed-joint origins by the parallel-axis theorem."""
    assert math.isclose(spec.total_mass, pin.computeTotalMass(full_model), rel_tol=1e-15)
    for name in ("root_joint", *PINOCCHIO_ORDER):
        inertia = full_model.inertias[full_model.getJointId(name)]
        link = spec.root if name == "root_joint" else spec.joint(name).child
        m, c, I = welded_inertia(spec, link)
        assert math.isclose(inertia.mass, m, rel_tol=1e-14)
        np.testing.assert_allclose(inertia.lever, c, rtol=0, atol=ALGEBRA_TOL)
        np.testing.assert_allclose(inertia.inertia, I, rtol=0, atol=ALGEBRA_TOL)
    # a link without <inertial> is massless, as in Pinocchio
    assert spec.link("frame").mass == 0.0 and not np.any(spec.link("frame").inertia_matrix)


def test_urdf_round_trips(spec):
    text = spec.to_urdf()
    assert RobotSpec.from_urdf(text, appendages=APPENDAGES, held=HELD) == spec
    assert RobotSpec.from_urdf(text, appendages=APPENDAGES, held=dict(spec.held)) == spec
    again = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    assert tuple(again.names)[2:] == PINOCCHIO_ORDER


def test_reduced_momentum_matrices_match_pinocchio_and_mujoco(spec, full_model, rng):
    reduced = spec.reduced()
    assert reduced.appendage_names == ("alpha", "eta", "theta")
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    for _ in range(5):
        phi = rng.uniform(-2.0, 2.0, 3)
        A, B = reduced.momentum_matrices(phi)
        A_pin, B_pin = pinocchio_matrices(full_model, spec, phi)
        A_mj, B_mj = mujoco_matrices(mj, spec, phi)
        np.testing.assert_allclose(A, A_pin, rtol=0, atol=ALGEBRA_TOL)
        np.testing.assert_allclose(B, B_pin, rtol=0, atol=ALGEBRA_TOL)
        np.testing.assert_allclose(A, A_mj, rtol=0, atol=ALGEBRA_TOL)
        np.testing.assert_allclose(B, B_mj, rtol=0, atol=ALGEBRA_TOL)
        assert np.abs(B[:, 2]).max() > 1e-3  # the prismatic column is not trivially zero
    theta = np.array([0.3, -0.2, 0.5])
    J = reduced.jacobian(theta, phi)
    np.testing.assert_allclose(A @ euler_rate_map(theta) @ J, -B, rtol=0, atol=ALGEBRA_TOL)


def test_held_joints_are_welded_at_their_values(full_model, rng):
    """Revolute ``zeta``, continuous ``eta`` and prismatic ``theta`` held away from zero: each
    MuJoCo body sits where Pinocchio's full model puts its link, and the reduced matrices
    (Pinocchio's locked model) match the full model's."""
    held = {"zeta": 0.4, "eta": 0.7, "theta": 0.05}
    s = RobotSpec.from_urdf(TREE, appendages=["alpha"], held=held)
    assert s.driven_joints == ("alpha", "beta") and s.pinocchio_model().nq == 7 + 2
    mj = mujoco.MjModel.from_xml_string(s.to_mjcf())
    data = mujoco.MjData(mj)
    data.qpos[3] = 1.0
    data.qpos[mj.joint("alpha").qposadr[0]] = 0.3
    data.qpos[mj.joint("beta").qposadr[0]] = -0.5 * 0.3 + 0.1
    mujoco.mj_forward(mj, data)
    pd = full_model.createData()
    q = pin.neutral(full_model)
    for n, value in group_angles(s, np.array([0.3])).items():
        j = full_model.joints[full_model.getJointId(n)]
        q[j.idx_q:j.idx_q + j.nq] = [value] if j.nq == 1 else [math.cos(value), math.sin(value)]
    pin.forwardKinematics(full_model, pd, q)
    for joint, body in (("zeta", "l1"), ("eta", "l2"), ("theta", "l3"), ("beta", "b2")):
        oMi = pd.oMi[full_model.getJointId(joint)]
        np.testing.assert_allclose(data.xpos[mj.body(body).id], oMi.translation, atol=1e-15)
        np.testing.assert_allclose(data.xmat[mj.body(body).id].reshape(3, 3), oMi.rotation,
                                   atol=1e-15)
    reduced = s.reduced()
    for phi in rng.uniform(-2.0, 2.0, (3, 1)):
        A, B = reduced.momentum_matrices(phi)
        A_pin, B_pin = pinocchio_matrices(full_model, s, phi)
        np.testing.assert_allclose(A, A_pin, rtol=0, atol=ALGEBRA_TOL)
        np.testing.assert_allclose(B, B_pin, rtol=0, atol=ALGEBRA_TOL)


def test_massless_moving_link_gets_only_the_floor():
    """A moving link that carries nothing welded (here ``l2`` on ``eta``, emptied) is refused
    by MuJoCo as such; the writer gives it the floor mass and inertia and nothing else."""
    s = RobotSpec.from_urdf(tree_urdf(l2_inertial=False), appendages=["eta", "theta"])
    mj = mujoco.MjModel.from_xml_string(s.to_mjcf())
    assert mj.body_mass[mj.body("l2").id] == INERTIA_FLOOR
    np.testing.assert_allclose(mj.body_inertia[mj.body("l2").id], INERTIA_FLOOR, rtol=1e-12)
    assert mj.body_mass[mj.body("l1").id] == 0.4  # everything else exact
    assert math.isclose(mj.body_subtreemass[1], s.total_mass + INERTIA_FLOOR, rel_tol=1e-15)


# -- URDF -> plant (Pinocchio ABA) -> MuJoCo: a 0.5 s run -----------------------------------

DT = 1e-3
T_FINAL = 0.5


def torques(t: float) -> np.ndarray:
    """One distinct signal per joint of the plant (alpha, carrying beta; eta; theta)."""
    return np.array([0.3 * math.sin(11 * t) - 0.1 + 0.2 * t, 0.05 * math.cos(17 * t),
                     0.4 * math.sin(7 * t + 0.2)])


def rk4(f, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    k1 = f(x, u)
    k2 = f(x + dt / 2 * k1, u)
    k3 = f(x + dt / 2 * k2, u)
    k4 = f(x + dt * k3, u)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def mujoco_run(spec: RobotSpec, x0: np.ndarray, n_steps: int) -> np.ndarray:
    """MuJoCo from the plant state ``x0`` (CoM at rest at the origin), the same held torques
    each step; returns the final state in the plant's layout."""
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf(DT))
    assert mj.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and mj.opt.timestep == DT
    d = mujoco.MjData(mj)
    names = spec.plant_joints
    qadr = [mj.joint(n).qposadr[0] for n in names]
    vadr = [mj.joint(n).dofadr[0] for n in names]
    act = [mj.actuator(f"tau_{n}").id for n in names]
    n = len(names)
    d.qpos[3:7] = x0[:4]
    d.qpos[qadr] = x0[4:4 + n]
    d.qvel[3:6] = x0[4 + n:7 + n]
    d.qvel[vadr] = x0[7 + n:]
    beta, alpha = mj.joint("beta"), mj.joint("alpha")  # the follower on its leader
    d.qpos[beta.qposadr[0]] = -0.5 * d.qpos[alpha.qposadr[0]] + 0.1
    d.qvel[beta.dofadr[0]] = -0.5 * d.qvel[alpha.dofadr[0]]
    mujoco.mj_forward(mj, d)
    mujoco.mj_subtreeVel(mj, d)
    d.qvel[:3] -= d.subtree_linvel[1]  # zero linear momentum, as the plant assumes
    off = 0.0
    for k in range(n_steps):
        d.ctrl[act] = torques(k * DT)
        mujoco.mj_step(mj, d)
        off = max(off, abs(d.qpos[beta.qposadr[0]] - (-0.5 * d.qpos[alpha.qposadr[0]] + 0.1)))
    mujoco_run.follower_off = off  # type: ignore[attr-defined]
    return np.concatenate([d.qpos[3:7], d.qpos[qadr], d.qvel[3:6], d.qvel[vadr]])


def test_plant_and_mujoco_agree_over_half_a_second(spec, rng):
    plant = spec.plant()
    assert plant.joint_names == spec.plant_joints == ("alpha", "eta", "theta")  # beta follows alpha
    assert plant.input_names == tuple(f"tau_{n}" for n in spec.plant_joints)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    x = plant.initial_state(quat, rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3),
                            h_world=np.array([0.02, -0.01, 0.03]))
    x0 = x.copy()
    n_steps = round(T_FINAL / DT)
    for k in range(n_steps):
        x = plant.normalize_state(rk4(plant.forward_dynamics, x, torques(k * DT), DT))
    theirs = mujoco_run(spec, x0, n_steps)
    # beta is held on alpha exactly in the plant (no coordinate of its own) and by MuJoCo's
    # joint equality, which leaks 1e-4 of the load (robot.mjcf, "Mimic joints")
    assert mujoco_run.follower_off < MIMIC_TOL  # type: ignore[attr-defined]
    np.testing.assert_allclose(theirs[4:], x[4:], rtol=0, atol=MIMIC_TOL)
    np.testing.assert_allclose(quat_to_matrix(theirs[:4]), quat_to_matrix(x[:4]), rtol=0,
                               atol=MIMIC_TOL)
    assert np.abs(x[4:7] - x0[4:7]).min() > 0.05  # every joint really moved
    assert np.linalg.norm(x[7:10]) > 0.1  # and the body turns


# -- refusals ---------------------------------------------------------------------------------

def test_bare_string_for_appendages_is_refused():
    with pytest.raises(InvalidParameterError, match=r"appendages.*not a bare string"):
        RobotSpec.from_urdf(TREE, appendages="alpha")


def test_duplicate_and_overlapping_joints_are_refused():
    with pytest.raises(InvalidParameterError, match=r"appendages = 'eta'.*one group only"):
        RobotSpec.from_urdf(TREE, appendages=["eta", "eta"])
    with pytest.raises(InvalidParameterError, match=r"appendages = 'eta'.*one group only"):
        RobotSpec.from_urdf(TREE, appendages=[("eta", "theta"), "eta"])
    with pytest.raises(InvalidParameterError, match="distinct joint names"):
        RobotSpec.from_urdf(TREE, appendages=[("eta", "eta")])


def test_missing_joint_is_refused_naming_it_and_listing_the_joints():
    with pytest.raises(MissingJointError, match=r"'elbow'.*has: alpha, beta, zeta, eta, theta"):
        RobotSpec.from_urdf(TREE, appendages=["elbow"])
    with pytest.raises(MissingJointError, match="'mount'"):  # fixed joints do not move
        RobotSpec.from_urdf(TREE, appendages=["mount"])


def test_mimic_joint_cannot_be_driven_apart_from_its_leader():
    with pytest.raises(InvalidParameterError, match="'beta' follows 'alpha'"):
        RobotSpec.from_urdf(TREE, appendages=["beta"])
    with pytest.raises(InvalidParameterError, match=r"appendages = 'beta'.*it mimics 'alpha'"):
        RobotSpec.from_urdf(TREE, appendages=["alpha", ("beta", "eta")])
    # named beside its leader it gets the multiplier and offset
    s = RobotSpec.from_urdf(TREE, appendages=[("alpha", "beta")])
    assert s.appendages[0].ratios == (1.0, -0.5) and s.appendages[0].offsets == (0.0, 0.1)


def test_held_values_are_checked_against_limits():
    with pytest.raises(InvalidParameterError, match=r"held 'zeta'.*within its limits \[-2.5, 2.5\]"):
        RobotSpec.from_urdf(TREE, appendages=["eta"], held={"zeta": 3.0})
    with pytest.raises(InvalidParameterError, match=r"held = 'eta'.*outside the appendage groups"):
        RobotSpec.from_urdf(TREE, appendages=["eta"], held={"eta": 0.1})


def test_fixed_base_urdf_is_refused():
    bolted = TREE.replace('<robot name="tree">', '<robot name="tree"><link name="world"/>'
                          + urdf_joint("anchor", "fixed", "world", "torso", "0 0 1", "0 0 0", "1 0 0"))
    with pytest.raises(FixedBaseError, match=r"'world'.*cannot reorient in flight"):
        RobotSpec.from_urdf(bolted, appendages=["eta"])


def test_non_physical_link_inertia_is_refused_naming_the_link():
    bad = TREE.replace('<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/>',
                       '<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0025"/>')
    assert bad != TREE
    with pytest.raises(InvalidParameterError, match=r"rigid bodies = \['b2'\].*body 'b2': principal "
                       r"moments \[0.001, 0.001, 0.0025\] kg m\^2, breaking the triangle inequality"):
        RobotSpec.from_urdf(bad, appendages=["eta"])


def test_motors_go_to_their_groups():
    motor = Motor(0.05, 800.0, 20.0)
    s = RobotSpec.from_urdf(TREE, appendages=["alpha", ("eta", "theta")],
                            motors={"eta+theta": motor})
    assert s.appendages[0].motor is None and s.appendages[1].motor == motor
    assert RobotSpec.from_urdf(s.to_urdf(), appendages=["alpha", ("eta", "theta")],
                               motors={"eta+theta": motor}) == s
    with pytest.raises(InvalidParameterError, match=r"motors = \['eta'\].*group names"):
        RobotSpec.from_urdf(TREE, appendages=["alpha", ("eta", "theta")], motors={"eta": motor})


def test_mjcf_options():
    s = RobotSpec.from_urdf(TREE, appendages=["eta"])
    mj = mujoco.MjModel.from_xml_string(s.to_mjcf(dt=2e-3, gravity=9.81))
    assert mj.opt.timestep == 2e-3 and mj.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_array_equal(mj.opt.gravity, [0.0, 0.0, -9.81])
    assert mj.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert mj.nu == 1 and mj.actuator_gear[0, 0] == 1.0 and mj.nv == 6 + 1
    with pytest.raises(InvalidParameterError, match="dt"):
        s.to_mjcf(dt=0.0)


def test_unsupported_joint_type_is_refused():
    with pytest.raises(InvalidParameterError, match=r"joint 'eta'.* type = 'floating'"):
        RobotSpec.from_urdf(TREE.replace('name="eta" type="continuous"',
                                         'name="eta" type="floating"'), appendages=["alpha"])

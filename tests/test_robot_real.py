"""Real robots from ``example-robot-data`` through the one description.

A quadruped (Solo12) and two humanoids (Talos, with its mimic-jointed grippers, and
Unitree G1) are parsed from their URDF files; the joint order, the masses and inertias, and
the reduced momentum matrices are checked against Pinocchio reading the same files, and the
matrices against MuJoCo on ``spec.to_mjcf()``. ANYmal B's ``base`` link carries a placeholder
inertia (every entry 1e-6) whose principal moments (0, 0, 3e-6) no rigid body has; welded to
the trunk, it is merged into a physical rigid body with a warning. A UR5 arm is refused: it is
bolted to the world.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from reorient.robot import ROOT_JOINT, DescriptionWarning, FixedBaseError, RobotSpec
from support import CASES, ROBOTS, mujoco_matrices, pinocchio_matrices, welded_inertia

#: exact algebra through two parsers and two engines, relative to the largest entry of A
#: (measured 2e-14: Talos against MuJoCo; 6e-16 against Pinocchio)
ALGEBRA_RTOL = 1e-12


@pytest.fixture(scope="module", params=sorted(CASES))
def robot(request) -> tuple[RobotSpec, pin.Model, list]:
    path, appendages = CASES[request.param]
    spec = RobotSpec.from_urdf(ROBOTS / path, appendages=appendages)
    # hold every other joint mid-range, so the held values matter
    held = {n: 0.5 * (spec.joint(n).lower + spec.joint(n).upper) for n in spec.held
            if spec.joint(n).mimic is None and math.isfinite(spec.joint(n).lower)}
    spec = RobotSpec.from_urdf(ROBOTS / path, appendages=appendages, held=held)
    return spec, pin.buildModelFromUrdf(str(ROBOTS / path), pin.JointModelFreeFlyer()), appendages


def test_joint_order_is_pinocchios(robot):
    spec, model, _ = robot
    assert spec.moving_joints == tuple(model.names)[2:]
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    assert [mj.joint(i).name for i in range(mj.njnt)] == [ROOT_JOINT, *spec.driven_joints]
    assert list(spec.driven_joints) == [n for n in spec.moving_joints if n not in spec.held]


def test_masses_and_inertias_match_pinocchio(robot):
    spec, model, _ = robot
    assert math.isclose(spec.total_mass, pin.computeTotalMass(model), rel_tol=1e-14)
    for k, name in enumerate(model.names[1:], start=1):
        link = spec.root if k == 1 else spec.joint(name).child
        m, c, I = welded_inertia(spec, link)
        inertia = model.inertias[k]
        assert math.isclose(inertia.mass, m, rel_tol=1e-13, abs_tol=1e-15)
        scale = max(1.0, np.abs(I).max())
        np.testing.assert_allclose(inertia.lever, c, rtol=0, atol=1e-12)
        np.testing.assert_allclose(inertia.inertia, I, rtol=0, atol=1e-12 * scale)


def test_urdf_round_trips(robot):
    spec, _, appendages = robot
    assert RobotSpec.from_urdf(spec.to_urdf(), appendages=appendages, held=spec.held) == spec


def test_talos_gripper_mimics_join_its_group():
    spec = RobotSpec.from_urdf(ROBOTS / CASES["talos"][0], appendages=["gripper_left_joint"])
    gripper = spec.appendages[0]
    assert gripper.joints[0] == "gripper_left_joint" and len(gripper.joints) == 7
    assert sorted(gripper.ratios) == [-1.0] * 5 + [1.0] * 2
    assert "gripper_right_inner_double_joint" in spec.held  # the right one is held with its leader
    assert spec.held["gripper_right_inner_double_joint"] == spec.held["gripper_right_joint"]


def test_reduced_matrices_match_pinocchio_and_mujoco(robot, rng):
    spec, model, _ = robot
    reduced = spec.reduced()
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    for _ in range(3):
        phi = np.array([rng.uniform(g_lo, g_hi) for g_lo, g_hi in group_ranges(spec)])
        A, B = reduced.momentum_matrices(phi)
        tol = ALGEBRA_RTOL * np.abs(A).max()
        for A_other, B_other in (pinocchio_matrices(model, spec, phi),
                                 mujoco_matrices(mj, spec, phi)):
            np.testing.assert_allclose(A, A_other, rtol=0, atol=tol)
            np.testing.assert_allclose(B, B_other, rtol=0, atol=tol)
        assert np.abs(B).max(axis=0).min() > 1e-6  # every group moves the body


def group_ranges(spec: RobotSpec) -> list[tuple[float, float]]:
    """A range of ``phi`` that keeps each group's leading joint within its limits."""
    out = []
    for g in spec.appendages:
        j = spec.joint(g.joints[0])
        lo, hi = (j.lower, j.upper) if math.isfinite(j.lower) else (-3.0, 3.0)
        out.append((lo, hi))
    return out


def test_anymal_placeholder_base_link_is_merged_into_its_rigid_body():
    # ANYmal B's 'base' (every entry 1e-6: moments (0, 0, 3e-6)) is welded to the trunk: the
    # rigid body is physical and the placeholder is taken with a warning
    with pytest.warns(DescriptionWarning, match=r"link 'base'.*merged with 'base_inertia'"):
        RobotSpec.from_urdf(ROBOTS / "anymal_b_simple_description/robots/anymal.urdf",
                            appendages=["LF_HAA"])


def test_fixed_base_arm_is_refused():
    with pytest.raises(FixedBaseError, match="cannot reorient in flight"):
        RobotSpec.from_urdf(ROBOTS / "ur_description/urdf/ur5_robot.urdf",
                            appendages=["shoulder_pan_joint"])

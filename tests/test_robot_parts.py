"""The parts of a robot description and the tree they form, validated on construction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from reorient._validate import INERTIA_RTOL
from reorient.errors import InvalidParameterError
from reorient.motor import Motor
from reorient.robot import AppendageGroup, Joint, Link, Mimic, RobotSpec


def box(mass: float, a: float, b: float, c: float) -> np.ndarray:
    """Uniform box about its CoM, ``m (b^2 + c^2) / 12`` etc."""
    return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def test_link_keeps_a_rotated_box_and_a_thin_disc(rng):
    R = Rotation.random(random_state=rng).as_matrix()
    I = R @ box(2.0, 0.1, 0.3, 0.2) @ R.T
    link = Link("body", 2.0, (0.1, 0, 0), I)
    np.testing.assert_array_equal(link.inertia_matrix, (I + I.T) / 2)
    assert link.inertia_matrix[0, 1] == link.inertia_matrix[1, 0]
    disc = R @ np.diag([0.25, 0.25, 0.5]) @ R.T  # on the triangle bound, up to round-off
    Link("disc", 1.0, (0, 0, 0), disc)
    Link("frame")  # massless


def test_link_checked_alone_refuses_a_non_physical_inertia_naming_the_link():
    # a link holds any finite symmetric inertia (its rigid body is checked, robot.bodies);
    # check_physical is the test of a link alone
    with pytest.raises(InvalidParameterError, match=r"link 'tail' inertia.*triangle inequality"):
        Link("tail", 1.0, (0, 0, 0), np.diag([1.0, 1.0, 2.0 + 1e-9])).check_physical()
    # a placeholder with every entry equal (ANYmal's base): moments (0, 0, 3e-6)
    with pytest.raises(InvalidParameterError, match=r"link 'base' inertia"):
        Link("base", 1e-6, (0, 0, 0), np.full((3, 3), 1e-6)).check_physical()
    with pytest.raises(InvalidParameterError, match=r"(?s)link 'x' inertia.*semi-definite"):
        Link("x", 1.0, (0, 0, 0), [[1.0, 0.5, 0], [0.5, 1.0, 0], [0, 0, -1.0]]).check_physical()
    with pytest.raises(InvalidParameterError, match=r"(?s)link 'x' inertia.*symmetric"):
        Link("x", 1.0, (0, 0, 0), [[1.0, 0.5, 0], [0, 1.0, 0], [0, 0, 1.0]])
    with pytest.raises(InvalidParameterError, match=r"(?s)link 'x' inertia.*finite"):
        Link("x", 1.0, (0, 0, 0), np.diag([1.0, math.inf, 1.0]))
    with pytest.raises(InvalidParameterError, match=r"link 'x' mass.*>= 0"):
        Link("x", -1.0)
    with pytest.raises(InvalidParameterError, match=r"link 'x' com"):
        Link("x", 1.0, (0, math.nan, 0))
    # round-off on the bound passes
    Link("ok", 1.0, (0, 0, 0), np.diag([1.0, 1.0, 2.0 * (1 + INERTIA_RTOL / 4)])).check_physical()


def test_joint_validation():
    j = Joint("j", "revolute", "a", "b", axis=(0, 0, 1), lower=-1, upper=1, effort=2, velocity=3)
    assert j.moving and j.admits(0.5) and not j.admits(1.5)
    with pytest.raises(InvalidParameterError, match=r"joint 'j' type.*one of"):
        Joint("j", "planar", "a", "b")
    with pytest.raises(InvalidParameterError, match=r"joint 'j' axis.*unit"):
        Joint("j", "continuous", "a", "b", axis=(0, 0, 2))
    with pytest.raises(InvalidParameterError, match=r"joint 'j' limits.*lower <= upper"):
        Joint("j", "revolute", "a", "b", lower=1, upper=-1, effort=1, velocity=1)
    # unknown effort and velocity (inf) and no position limit are URDF's placeholders
    Joint("j", "prismatic", "a", "b", lower=-1, upper=1)
    Joint("j", "revolute", "a", "b", lower=-math.inf, upper=math.inf, effort=1, velocity=1)
    with pytest.raises(InvalidParameterError, match=r"joint 'j' limits.*or \(-inf, inf\) for none"):
        Joint("j", "revolute", "a", "b", lower=-1, upper=math.inf)
    with pytest.raises(InvalidParameterError, match=r"joint 'j' limits.*\(-inf, inf\)"):
        Joint("j", "continuous", "a", "b", lower=-1, upper=1)
    assert Joint("j", "continuous", "a", "b", effort=1.0).velocity == math.inf  # unknown
    with pytest.raises(InvalidParameterError, match=r"joint 'j' velocity.*>= 0"):
        Joint("j", "continuous", "a", "b", velocity=-1.0)
    with pytest.raises(InvalidParameterError, match=r"joint 'j' mimic.*fixed joint"):
        Joint("j", "fixed", "a", "b", mimic=Mimic("k"))
    with pytest.raises(InvalidParameterError, match=r"joint 'j' child.*other than its parent"):
        Joint("j", "fixed", "a", "a")


def test_appendage_group_validation():
    g = AppendageGroup("wheels", ("w1", "w2"), motor=Motor(0.1, 100.0))
    assert g.ratios == (1.0, 1.0) and g.offsets == (0.0, 0.0)
    with pytest.raises(InvalidParameterError, match=r"joints.*non-empty tuple"):
        AppendageGroup("g", "w1")
    with pytest.raises(InvalidParameterError, match=r"ratios.*nonzero"):
        AppendageGroup("g", ("w1", "w2"), (1.0, 0.0))
    with pytest.raises(InvalidParameterError, match=r"ratios.*one per joint"):
        AppendageGroup("g", ("w1", "w2"), (1.0,))
    with pytest.raises(InvalidParameterError, match=r"motor.*Motor"):
        AppendageGroup("g", ("w1",), motor=0.1)


def chain(names_and_parents: list[tuple[str, str, str]], extra: tuple[str, ...] = ()) -> RobotSpec:
    """Unit-mass links (``root``, the children, ``extra``) joined by revolute joints
    ``(joint, parent, child)``."""
    links = {"root", *extra} | {c for _, _, c in names_and_parents}
    return RobotSpec("t", tuple(Link(n, 1.0, (0, 0, 0), np.eye(3)) for n in sorted(links)),
                     tuple(Joint(j, "revolute", p, c, xyz=(0.1, 0, 0), axis=(0, 0, 1), lower=-1,
                                 upper=1, effort=1, velocity=1) for j, p, c in names_and_parents))


def test_order_is_pinocchios_byte_order_of_joint_names():
    """Children of a link in byte order of their joint names (``Z < _b < a``, ``j10 < j2``),
    whatever the document order; checked against Pinocchio reading ``to_urdf``."""
    tree = [("j2", "root", "A"), ("j10", "root", "B"), ("Z", "root", "C"), ("a", "C", "D"),
            ("_b", "C", "E"), ("k", "B", "F"), ("m", "D", "G")]
    spec = chain(tree)
    model = pin.buildModelFromXML(spec.to_urdf(), pin.JointModelFreeFlyer())
    assert spec.moving_joints == tuple(model.names)[2:] == ("Z", "_b", "a", "m", "j10", "k", "j2")
    assert chain(list(reversed(tree))) == spec  # input order plays no part
    assert [x.name for x in spec.links] == ["root", "C", "E", "D", "G", "B", "F", "A"]


def test_tree_refusals():
    with pytest.raises(InvalidParameterError, match=r"exactly one root link"):
        chain([("j1", "root", "A"), ("j2", "B", "C")], extra=("B",))
    with pytest.raises(InvalidParameterError, match=r"each link the child of one joint"):
        chain([("j1", "root", "A"), ("j2", "root", "A")])
    with pytest.raises(InvalidParameterError, match=r"joint 'j2' link = 'nowhere'"):
        chain([("j1", "root", "A"), ("j2", "nowhere", "A2")])
    with pytest.raises(InvalidParameterError, match=r"distinct joint names"):
        chain([("j1", "root", "A"), ("j1", "A", "B")])
    with pytest.raises(InvalidParameterError, match=r"joints = \['j2', 'j3'\].*below 'root'"):
        chain([("j1", "root", "A"), ("j2", "B", "C"), ("j3", "C", "B")])  # a loop apart
    with pytest.raises(InvalidParameterError, match=r"root = 'A'.*'root'"):
        RobotSpec("t", chain([("j1", "root", "A")]).links, chain([("j1", "root", "A")]).joints,
                  root="A")


def test_mimic_chain_is_refused():
    spec = chain([("j1", "root", "A"), ("j2", "A", "B"), ("j3", "B", "C")])
    j2 = dataclasses.replace(spec.joint("j2"), mimic=Mimic("j1"))
    j3 = dataclasses.replace(spec.joint("j3"), mimic=Mimic("j2"))
    with pytest.raises(InvalidParameterError, match=r"mimic = 'j2'.*no mimic chains"):
        RobotSpec("t", spec.links, (spec.joint("j1"), j2, j3))

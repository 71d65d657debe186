"""Robots as their files describe them (issue 21): initial shape, rigid bodies, placeholders.

Oracles: the joints' own limits read from the URDF text; Pinocchio's centroidal momentum of
the plant at release against the reduced model's ``R A(phi0) omega_0``.
"""

from __future__ import annotations

import dataclasses
import math
from importlib.metadata import distribution
from pathlib import Path

import numpy as np
import pytest

from reorient.motor import Motor
from reorient.robot import RobotSpec
from reorient.robot.parts import AppendageGroup
from reorient.scenarios.fall import FallOptions, InitialShapeError, fall_setup, release_shape
from reorient.scenarios.files import ScenarioFileError, builtin, loads

ROBOTS = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")))
A1 = ROBOTS / "a1_description/urdf/a1.urdf"
LEGS = ("FL", "FR", "RL", "RR")


def with_urdf_motors(spec: RobotSpec) -> RobotSpec:
    """Each single-joint group with the motor of its URDF effort and velocity."""
    groups = tuple(dataclasses.replace(g, motor=Motor.from_output(spec.joint(g.joints[0]).effort,
                                                                 spec.joint(g.joints[0]).velocity))
                   for g in spec.appendages)
    return dataclasses.replace(spec, appendages=groups)


@pytest.fixture(scope="module")
def a1_legs() -> RobotSpec:
    joints = [f"{leg}_{j}_joint" for leg in LEGS for j in ("hip", "thigh", "calf")]
    return with_urdf_motors(RobotSpec.from_urdf(A1, appendages=joints))


def test_a_fall_starts_with_every_joint_within_its_limits(a1_legs):
    # A1's calves admit [-2.70, -0.92] rad: 0 (the group offset) is outside; the fall starts at
    # the admissible value nearest 0, the upper limit, read here from the joint itself
    s = fall_setup(a1_legs, height=0.5, initial_rate=(0.4, -0.3, 0.2), configurations=("all",))
    _, q0, _, rates = s.plant.split(s.x0)
    for name, q in zip(s.plant.joint_names, q0, strict=True):
        j = a1_legs.joint(name)
        assert j.lower <= q <= j.upper, name
        assert q == min(max(0.0, j.lower), j.upper)
    assert [q for n, q in zip(s.plant.joint_names, q0, strict=True) if "calf" in n] == \
        [a1_legs.joint(f"{leg}_calf_joint").upper for leg in LEGS]
    assert not np.any(rates)
    # the conserved momentum is the plant's (Pinocchio's centroidal map at the real start shape)
    np.testing.assert_allclose(s.plant.momentum(s.x0), s.h_world, rtol=1e-12, atol=1e-15)
    assert np.linalg.norm(s.h_world) > 0.01


def test_initial_shape_by_group_and_its_errors(a1_legs):
    calf = a1_legs.joint("FL_calf_joint")
    mid = 0.5 * (calf.lower + calf.upper)
    o = FallOptions(a1_legs, initial_shape={"FL_calf_joint": mid})
    assert len(o.initial_shape) == 12  # completed with the defaults
    assert o.initial_shape[2] == mid and o.initial_shape[5] == calf.upper
    s = fall_setup(a1_legs, initial_shape=o.initial_shape)
    assert s.plant.split(s.x0)[1][s.plant.joint_names.index("FL_calf_joint")] == mid
    with pytest.raises(InitialShapeError, match=r"initial_shape 'FL_calf_joint'.*-2.69653, -0.916298"):
        FallOptions(a1_legs, initial_shape={"FL_calf_joint": 0.0})
    with pytest.raises(InitialShapeError, match="12 values, one per group"):
        FallOptions(a1_legs, initial_shape=(0.0, 0.0))
    with pytest.raises(InitialShapeError, match=r"initial_shape.*'knee'"):
        FallOptions(a1_legs, initial_shape={"knee": 0.0})
    with pytest.raises(InitialShapeError, match=r"initial_shape 'FL_hip_joint'.*finite"):
        FallOptions(a1_legs, initial_shape={"FL_hip_joint": math.nan})


def test_initial_shape_follows_ratios_and_offsets():
    # a coupled group phi -> (2 phi + 0.1, -phi): the joints start at their images of phi0
    tree = RobotSpec.from_urdf(A1)
    group = AppendageGroup("hips", ("FL_hip_joint", "FR_hip_joint"), (2.0, -1.0), (0.1, 0.0),
                           Motor.from_output(20.0, 20.0))
    spec = RobotSpec(tree.name, tree.links, tree.joints, appendages=(group,))
    hip = spec.joint("FL_hip_joint")
    assert release_shape(spec) == pytest.approx([0.0])
    s = fall_setup(spec, initial_shape=[0.2])
    q = dict(zip(s.plant.joint_names, s.plant.split(s.x0)[1], strict=True))
    assert q == pytest.approx({"FL_hip_joint": 0.5, "FR_hip_joint": -0.2}, abs=1e-15)
    with pytest.raises(InitialShapeError, match=f"initial_shape 'hips'.*{(hip.upper - 0.1) / 2:.6g}"):
        fall_setup(spec, initial_shape=[0.5])


def test_initial_shape_in_a_scenario_file():
    path = builtin()["urdf-fall"]
    base = path.parent
    text = path.read_text().replace("[task]\n", "[task]\ninitial_shape_deg = [10, 0]\n")
    sf = loads(text, base=base)
    assert sf.options.initial_shape == pytest.approx((math.radians(10.0), 0.0))
    bad = text.replace("initial_shape_deg = [10, 0]", "initial_shape_deg = [10]")
    with pytest.raises(ScenarioFileError, match=r"task.initial_shape_deg: must be 2 values, one per "
                       r"group \['tail', 'wheel'\]"):
        loads(bad, base=base)

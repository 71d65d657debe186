"""Robots as their files describe them (issue 21): initial shape, rigid bodies, placeholders.

Oracles: the joints' own limits read from the URDF text; Pinocchio's centroidal momentum of
the plant at release against the reduced model's ``R A(phi0) omega_0``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from importlib.metadata import distribution
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import example_robots
from reorient.errors import InvalidParameterError
from reorient.models.stops import STOP_DEFLECTION, STOP_FREQUENCY
from reorient.motor import Motor
from reorient.robot import DescriptionWarning, RobotSpec, UnphysicalBodyError, rigid_bodies
from reorient.robot.mjcf import MIMIC_SUBSTEPS
from reorient.robot.parts import AppendageGroup
from reorient.robot.stops import joint_stops, joint_torques
from reorient.rotations import quat_to_matrix, rotation_log
from reorient.scenarios import falling
from reorient.scenarios.fall import (
    FALL_DRIFT_TOL,
    FallOptions,
    InitialShapeError,
    fall_setup,
    release_shape,
)
from reorient.scenarios.files import ScenarioFileError, builtin, loads
from support import pinocchio_matrices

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


# -- rigid bodies, placeholders, name clashes ---------------------------------------------------

#: robots the per-link check refused, each with three groups of its own joints
PLACEHOLDER_ROBOTS = {
    "go1": ("go1_description/urdf/go1.urdf", ["FL_calf_joint", "FR_thigh_joint", "RL_hip_joint"]),
    "b1": ("b1_description/urdf/b1.urdf", ["FL_calf_joint", "FR_thigh_joint", "RL_hip_joint"]),
    "anymal_b": ("anymal_b_simple_description/robots/anymal.urdf", ["LF_HAA", "LF_HFE", "RH_KFE"]),
    "anymal_c": ("anymal_c_simple_description/urdf/anymal.urdf", ["LF_HAA", "LF_HFE", "RH_KFE"]),
    "hyq": ("hyq_description/robots/hyq_no_sensors.urdf", ["lf_haa_joint", "lf_hfe_joint", "rh_kfe_joint"]),
    "pr2": ("pr2_description/urdf/pr2.urdf", ["l_shoulder_pan_joint", "r_elbow_flex_joint",
                                              "head_pan_joint"]),
    "tiago": ("tiago_description/robots/tiago.urdf", ["arm_1_joint", "arm_4_joint", "head_1_joint"]),
    "talos_reduced": ("talos_data/robots/talos_reduced.urdf", ["arm_left_4_joint", "arm_right_4_joint",
                                                               "torso_1_joint"]),
}


def load(path: Path, appendages=()) -> RobotSpec:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        return RobotSpec.from_urdf(path, appendages=appendages)


@pytest.mark.parametrize("name", sorted(PLACEHOLDER_ROBOTS))
def test_rigid_bodies_are_pinocchios_and_the_robot_falls(name):
    path, groups = PLACEHOLDER_ROBOTS[name]
    spec = with_urdf_motors(load(ROBOTS / path, groups))
    # oracle: Pinocchio's own merge of the raw file's links across fixed joints
    model = pin.buildModelFromUrdf(str(ROBOTS / path), pin.JointModelFreeFlyer())
    bodies = rigid_bodies(spec.root, spec.links, spec.joints)
    assert len(bodies) == model.njoints - 1
    for body, inertia in zip(bodies, model.inertias[1:], strict=True):
        scale = max(1.0, np.abs(body.inertia).max())
        assert math.isclose(inertia.mass, body.mass, rel_tol=1e-12, abs_tol=1e-15)
        np.testing.assert_allclose(inertia.lever, body.com, rtol=0, atol=1e-12)
        np.testing.assert_allclose(inertia.inertia, body.inertia, rtol=0, atol=1e-12 * scale)
    # a link named like a joint (ANYmal C's LF_HAA) reaches Pinocchio renamed: the momentum
    # matrices are the raw file's (no joint locked, the held ones at their values)
    phi = np.array([0.1, -0.2, 0.3])
    phi = np.clip(phi, *np.array(spec.reduced().coordinate_limits).T)
    A, B = spec.reduced().momentum_matrices(phi)
    A_pin, B_pin = pinocchio_matrices(model, spec, phi)
    np.testing.assert_allclose(A, A_pin, rtol=0, atol=1e-12 * np.abs(A_pin).max())
    np.testing.assert_allclose(B, B_pin, rtol=0, atol=1e-12 * np.abs(A_pin).max())
    result = falling(spec, height=0.3, configurations=("all",))
    run = result.run("all")
    assert run.trajectory.status.name in ("COMPLETED", "INACCURATE")  # reached touchdown
    assert np.all(np.isfinite(run.trajectory.x[-1]))
    _, q0, _, _ = fall_setup(spec, height=0.3).plant.split(run.trajectory.x[0])
    for n, q in zip(spec.driven_joints, q0, strict=True):
        assert spec.joint(n).admits(q), n


def test_placeholder_base_link_is_merged_with_a_warning_giving_its_change():
    with pytest.warns(DescriptionWarning) as record:
        spec = RobotSpec.from_urdf(ROBOTS / PLACEHOLDER_ROBOTS["go1"][0])
    (w,) = [r for r in record if "link 'base'" in str(r.message)]
    text = str(w.message)
    assert "merged with 'trunk'" in text and "into the rigid body 'base'" in text
    # the reported change: the root body (Pinocchio's merge of the raw file) with and without
    # the 1 mg placeholder, which sits at the root frame
    change = float(text.split("inertia by ")[1].split(" ")[0])
    base = spec.link("base")
    assert base.mass == pytest.approx(1e-6)
    model = pin.buildModelFromUrdf(str(ROBOTS / PLACEHOLDER_ROBOTS["go1"][0]), pin.JointModelFreeFlyer())
    body = model.inertias[1]
    without = body - pin.Inertia(base.mass, np.array(base.com), base.inertia_matrix)
    expected = np.linalg.norm(body.inertia - without.inertia, 2) / np.linalg.norm(body.inertia, 2)
    assert change == pytest.approx(expected, rel=2e-3)  # printed to 3 digits


def test_every_unphysical_body_is_named_at_once():
    with pytest.raises(UnphysicalBodyError) as info:
        RobotSpec.from_urdf(ROBOTS / "romeo_description/urdf/romeo_small.urdf")
    text = str(info.value)
    assert "rigid bodies = ['RShoulderYawLink', 'RElbowYawLink']" in text
    assert text.count("breaking the triangle inequality") == 2
    # a negative principal moment inside a merged body, with its links
    with pytest.raises(UnphysicalBodyError, match=r"body 'base_link' \(links base_link, body, .*"
                       r"a negative moment"):
        RobotSpec.from_urdf(ROBOTS / "romeo_description/urdf/romeo_laas_small.urdf")


def test_mimic_on_a_fixed_joint_is_ignored_with_a_warning():
    with pytest.warns(DescriptionWarning, match=r"joint 'gripper_left_inner_double_joint': <mimic> "
                      r"on a fixed joint ignored"):
        spec = RobotSpec.from_urdf(ROBOTS / "talos_data/robots/talos_reduced.urdf")
    assert spec.joint("gripper_left_inner_double_joint").mimic is None


def test_xacro_stub_is_refused():
    with pytest.raises(InvalidParameterError, match=r"urdf links.*a xacro stub, expand the xacro first"):
        RobotSpec.from_urdf(ROBOTS / "ur_description/urdf/ur3.urdf")


PLACEHOLDERS = """<robot name="caster">
  <link name="body"><inertial><mass value="2"/><inertia ixx="0.02" iyy="0.02" izz="0.02"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="0.3"/><inertia ixx="1e-4"
    iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="wheel"><inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="2e-4"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="swing" type="revolute"><parent link="body"/><child link="arm"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.5" upper="0.5" effort="3" velocity="0"/></joint>
  <joint name="spin" type="continuous"><parent link="body"/><child link="wheel"/>
    <origin xyz="0 0.1 0"/><axis xyz="1 0 0"/></joint>
</robot>"""


def test_placeholder_limits_read_as_the_urdf_world_reads_them(tmp_path):
    spec = RobotSpec.from_urdf(PLACEHOLDERS, appendages=["swing", "spin"])
    swing, spin = spec.joint("swing"), spec.joint("spin")
    assert (swing.lower, swing.upper) == (-math.inf, math.inf)  # lower == upper: no limit
    assert swing.effort == 3.0 and swing.velocity == math.inf  # 0: unknown
    assert spin.effort == spin.velocity == math.inf  # no <limit>: unknown
    assert RobotSpec.from_urdf(spec.to_urdf(), appendages=["swing", "spin"]) == spec
    # MuJoCo's own URDF import reads lower == upper as no limit too
    path = tmp_path / "caster.urdf"
    path.write_text(PLACEHOLDERS)
    mj = mujoco.MjModel.from_xml_path(str(path))
    assert not mj.jnt_limited[mj.joint("swing").id]
    # unknown velocity and effort: the group needs the user's motor, named with the joint and key
    with pytest.raises(InvalidParameterError, match=r"appendage group 'swing' motor.*motors.swing.*"
                       r"joint 'swing' has no known <limit velocity>"):
        FallOptions(spec)
    with pytest.raises(InvalidParameterError, match=r"joint 'swing'.*known <limit velocity>"):
        spec.appendages[0].urdf_limits({j.name: j for j in spec.joints})
    with pytest.raises(InvalidParameterError, match=r"joint 'spin'.*known <limit effort>"):
        spec.appendages[1].urdf_limits({j.name: j for j in spec.joints})


def test_an_exporters_round_limits_are_placeholders_named_with_the_key_to_set():
    """effort x velocity >= 1e5 W (a 25 kW joint) is no robot's joint: Solo12's effort="1000"
    velocity="1000" on all twelve joints is read as unknown, with one warning naming them and
    the keys to set; a real 1e4 W joint (100 N m, 100 rad/s) is kept."""
    from reorient.robot.urdf import PLACEHOLDER_POWER

    with pytest.warns(DescriptionWarning, match=r"urdf joints 'FL_HAA', 'FL_HFE', 'FL_KFE', "
                      r"'FR_HAA' and 8 more: effort x velocity >= 100000 W.*placeholders.*"
                      r"\[motors.<group>\] stall_torque and no_load_speed"):
        solo = RobotSpec.from_urdf(ROBOTS / "solo_description/robots/solo12.urdf",
                                   appendages=["FL_HAA"])
    assert all(j.effort == j.velocity == math.inf for j in solo.joints if j.type != "fixed")
    with pytest.raises(InvalidParameterError, match=r"joint 'FL_HAA'.*known <limit"):
        solo.appendages[0].urdf_limits({j.name: j for j in solo.joints})
    real = PLACEHOLDERS.replace('effort="3" velocity="0"', 'effort="100" velocity="100"')
    with warnings.catch_warnings():
        warnings.simplefilter("error", DescriptionWarning)
        kept = RobotSpec.from_urdf(real).joint("swing")
    assert (kept.effort, kept.velocity) == (100.0, 100.0) and 100.0 * 100.0 < PLACEHOLDER_POWER


def test_urdf_group_motor_sums_the_efforts_along_the_ratios(tmp_path):
    # A1's four thighs as one group: four 33.5 N m joints give the coordinate 134 N m
    toml = f"""
[robot]
builder = "urdf"
urdf = "{A1}"
[[robot.appendages]]
name = "thighs"
joints = ["FL_thigh_joint", "FR_thigh_joint", "RL_thigh_joint", "RR_thigh_joint"]
ratios = [1.0, -1.0, 0.5, 2.0]
[motors.thighs]
from_urdf = true
[task]
scenario = "fall"
"""
    spec = loads(toml).options.spec
    efforts = [spec.joint(f"{leg}_thigh_joint").effort for leg in LEGS]
    motor = spec.appendages[0].motor
    assert motor.stall_torque == pytest.approx(sum(np.abs([1.0, -1.0, 0.5, 2.0]) * efforts), rel=1e-15)
    assert motor.stall_torque == pytest.approx(4.5 * 33.5)
    velocity = min(spec.joint(f"{leg}_thigh_joint").velocity / abs(r)
                   for leg, r in zip(LEGS, [1.0, -1.0, 0.5, 2.0], strict=True))
    assert motor.no_load_speed == pytest.approx(velocity)
    # a joint with a placeholder velocity gives no motor: the error names the joint and key
    (tmp_path / "caster.urdf").write_text(PLACEHOLDERS)
    caster = toml.replace(f'urdf = "{A1}"', 'urdf = "caster.urdf"').replace(
        '["FL_thigh_joint", "FR_thigh_joint", "RL_thigh_joint", "RR_thigh_joint"]', '["swing"]').replace(
        "ratios = [1.0, -1.0, 0.5, 2.0]\n", "")
    with pytest.raises(ScenarioFileError, match=r"motors.thighs.from_urdf.*joint 'swing'.*"
                       r"<limit velocity>"):
        loads(caster, base=tmp_path)


# -- mimic couplings held in every engine -------------------------------------------------------

def _inertial(mass: float, xyz: str, moments: str) -> str:
    ixx, iyy, izz = moments.split()
    return (f'<inertial><origin xyz="{xyz}"/><mass value="{mass}"/><inertia ixx="{ixx}" '
            f'iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial>')


#: a body with a tail (joint "boom"), a flap that mimics it (q_flap = -0.8 q_boom + 0.1) and a
#: tilted wheel (joint "rotor"): a three-link flap-and-tail toy
FLAP_TAIL = f"""<robot name="flap_tail">
  <link name="body">{_inertial(2.0, "0 0 0", "0.02 0.03 0.04")}</link>
  <link name="tail">{_inertial(0.3, "-0.2 0 0", "1e-4 2e-3 2e-3")}</link>
  <link name="flap">{_inertial(0.2, "0 0.15 0", "1e-3 1e-4 1e-3")}</link>
  <link name="wheel">{_inertial(0.2, "0 0 0", "2e-4 1e-4 1e-4")}</link>
  <joint name="boom" type="revolute"><parent link="body"/><child link="tail"/>
    <origin xyz="-0.15 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="3" velocity="30"/></joint>
  <joint name="flap" type="revolute"><parent link="body"/><child link="flap"/>
    <origin xyz="0 0.1 0.05"/><axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.4" effort="3" velocity="30"/>
    <mimic joint="boom" multiplier="-0.8" offset="0.1"/></joint>
  <joint name="rotor" type="continuous"><parent link="body"/><child link="wheel"/>
    <origin xyz="0 0 0.1" rpy="0.3 0 0.2"/><axis xyz="1 0 0"/>
    <limit effort="0.5" velocity="400"/></joint>
</robot>"""


#: a mimic follower off its leader in MuJoCo through a fall: its joint equality leaks 1e-4 of
#: the load (robot.mjcf, "Mimic joints"; measured 1.84e-8 rad on the flap-and-tail toy at 1 ms,
#: 3.5e-9 at 0.5 ms, 1.2e-9 at 0.25 ms, 2.6e-10 at 0.125 ms: solimp is capped at MuJoCo's
#: mjMAXIMP = 0.9999, and omega_n dt = 2 is the stiffest reference measured best (1: 4.4e-8,
#: 1.5: 2.3e-8, 2.25: 1.8e-8, 2.5: 2.3e-8 at 1 ms)), so the fall's validation steps MuJoCo
#: MIMIC_SUBSTEPS = 8 times per step of ours
MUJOCO_MIMIC_TOL = 1e-9


def flap_tail() -> RobotSpec:
    return with_urdf_motors(RobotSpec.from_urdf(FLAP_TAIL, appendages=["boom", "rotor"]))


def test_mimic_follower_is_no_coordinate_of_the_plant():
    spec = flap_tail()
    assert spec.appendages[0].joints == ("boom", "flap")
    assert spec.followers == {"flap": ("boom", -0.8, 0.1)}
    assert spec.plant_joints == ("boom", "rotor") == spec.plant().joint_names
    # the flap's limits bound the boom's coordinate: -0.8 q + 0.1 in [-1.0, 1.4], q in [-1.5, 1.5]
    assert spec.plant_limits()["boom"] == pytest.approx((-1.5, (0.1 + 1.0) / 0.8))
    # the group's URDF motor is the boom's: the flap is moved through it (no effort of its own)
    limits = spec.appendages[0].urdf_limits({j.name: j for j in spec.joints})
    assert limits.effort == 3.0 and limits.velocity == pytest.approx(min(30.0, 30.0 / 0.8))
    mj = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    assert [mj.actuator(i).name for i in range(mj.nu)] == ["tau_boom", "tau_rotor"]
    assert mj.neq == 1 and mj.joint(mj.eq_obj1id[0]).name == "flap"
    np.testing.assert_array_equal(mj.eq_data[0][:5], [0.1, -0.8, 0, 0, 0])


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_mimic_follower_stays_on_its_leader_through_a_fall_in_both_engines(engine):
    from reorient.sim.mujoco import floating_rollout
    from reorient.sim.mujoco_engine import FloatingTree

    spec = flap_tail()
    s = fall_setup(spec, height=0.5, engine=engine, configurations=("all",))
    run = s.run("all")
    assert run.trajectory.status.name in ("COMPLETED", "INACCURATE")
    # our engines: the flap is no state; the plant's full configuration (what Pinocchio and
    # the compiled kernel move) has it on the boom at every sample, to round-off
    model = s.plant.model
    iq_flap = model.joints[model.getJointId("flap")].idx_q
    iq_boom = model.joints[model.getJointId("boom")].idx_q
    off = max(abs(q[iq_flap] - (-0.8 * q[iq_boom] + 0.1))
              for q in (s.plant._qv(x)[0] for x in run.trajectory.x))
    assert off < 1e-15
    boom = run.trajectory.x[:, s.plant.layout.index("boom")]
    assert np.ptp(boom) > 0.2  # and it moved
    # MuJoCo: the flap is a joint of its own, held by the joint equality; as the fall's
    # validation builds it (MIMIC_SUBSTEPS MuJoCo steps per step of ours), recorded every step
    assert s.spec.followers and MIMIC_SUBSTEPS == 8
    engine_mj = FloatingTree(spec.to_mjcf(s.dt / MIMIC_SUBSTEPS, stops=s.stops or False),
                             spec.plant_joints)
    flap, lead = engine_mj.model.joint("flap"), engine_mj.model.joint("boom")
    worst = [0.0]
    advance = engine_mj._advance

    def recording(h):
        x = advance(h)
        d = engine_mj.data
        worst[0] = max(worst[0], abs(d.qpos[flap.qposadr[0]] - (-0.8 * d.qpos[lead.qposadr[0]] + 0.1)))
        return x

    engine_mj._advance = recording
    twin = floating_rollout(engine_mj, s.controller("all"), s.x0, s.flight_time, s.dt, s.control_period)
    assert worst[0] < MUJOCO_MIMIC_TOL, worst[0]
    # the fall's own validation route is that engine: the same run to the bit
    np.testing.assert_array_equal(s.mujoco("all").x, twin.x)
    R_ours = quat_to_matrix(s.plant.layout.block(run.trajectory.x[-1], "quat"))
    R_mj = quat_to_matrix(s.plant.layout.block(twin.x[-1], "quat"))
    assert math.degrees(np.linalg.norm(rotation_log(R_ours.T @ R_mj))) < 0.01


# -- the independent validation route: MuJoCo's own import of the raw file -----------------------

def test_raw_file_replay_agrees_and_catches_a_flaw_the_plant_and_the_writer_share():
    result = falling(flap_tail(), height=0.5, configurations=("all",), validate=True)
    run = result.run("all")
    assert math.degrees(run.raw_difference) < 0.01  # measured 4.4e-6 deg
    assert math.degrees(run.mujoco_difference) < 0.01
    assert "raw-file MuJoCo attitude difference (deg)" in run.figures()
    # the old flaw: the flap driven as a joint of its own (its <mimic> dropped from the
    # description, not from the file); the writer's twin shares it, the raw file does not
    spec = flap_tail()
    joints = tuple(dataclasses.replace(j, mimic=None) for j in spec.joints)
    groups = (*spec.plant_groups, AppendageGroup("flap", ("flap",), motor=Motor.from_output(3.0, 30.0)))
    flawed = RobotSpec(spec.name, spec.links, joints, spec.root, groups, source=spec.source)
    run = falling(flawed, height=0.5, configurations=("all",), validate=True).run("all")
    assert math.degrees(run.mujoco_difference) < 0.01
    assert math.degrees(run.raw_difference) > 1.0


def test_raw_file_replay_reports_why_it_did_not_run():
    from reorient.models.hybrid import HybridParams
    from reorient.robot import builders
    from reorient.sim.mujoco import RawImportError, raw_urdf_mjcf

    with pytest.raises(RawImportError, match="no raw file"):
        raw_urdf_mjcf(builders.hybrid(HybridParams.default()))
    # MuJoCo checks each link: TIAGo's antenna links have a negative principal moment, which
    # its balanceinertia does not mend (refused, in one line); Go1's 1 mg base it balances
    tiago = with_urdf_motors(load(ROBOTS / PLACEHOLDER_ROBOTS["tiago"][0], ["arm_1_joint"]))
    with pytest.raises(RawImportError, match=r"MuJoCo imports \(Error: error 'inertia must have "
                       r"positive eigenvalues' in fullinertia; Element name 'base_antenna_left_link'"):
        raw_urdf_mjcf(tiago)
    run = falling(tiago, height=0.2, validate=True).run("arm_1_joint")
    assert run.raw_difference is None and "positive eigenvalues" in run.raw_note
    assert "no raw-file replay" in run.summary()
    go1 = with_urdf_motors(load(ROBOTS / PLACEHOLDER_ROBOTS["go1"][0], ["FL_calf_joint"]))
    run = falling(go1, height=0.2, validate=True).run("FL_calf_joint")
    assert math.degrees(run.raw_difference) < 0.01


# -- every example-robot-data URDF ------------------------------------------------------------

#: the files refused, and why (tests/example_robots.py picks the groups of the others)
REFUSED = {
    "alex_description/urdf/alex_psyonic_hands.urdf": "a <mimic> of a joint the file does not have",
    "asr_twodof_description/urdf/TwoDofs.urdf": "fixed to the world",
    "hector_description/robots/quadrotor_base.urdf": "no moving joint",
    "iris_description/robots/iris_simple.urdf": "no moving joint",
    "romeo_description/urdf/romeo_laas_small.urdf": "an unphysical moving body",
    "romeo_description/urdf/romeo_small.urdf": "an unphysical moving body",
    "ur_description/urdf/ur3.urdf": "no links (an unexpanded xacro)",
    **{f"ur_description/urdf/{n}.urdf": "fixed to the world"
       for n in ("ur10_joint_limited_robot", "ur10_robot", "ur3_gripper", "ur3_joint_limited_robot",
                 "ur3_robot", "ur5_gripper", "ur5_joint_limited_robot", "ur5_robot")},
    "xarm_description/urdf/xarm7.urdf": "fixed to the world",
    "z1_description/urdf/z1.urdf": "fixed to the world",
}
#: the files whose fall the default suite runs (the rest: tools/robot_table.py, a few minutes)
FALLS = ("a1_description/urdf/a1.urdf", "double_pendulum_description/urdf/double_pendulum.urdf",
         "iris_description/robots/iris.urdf", "talos_data/robots/talos_left_arm.urdf",
         "so_arm_description/urdf/so100.urdf")


def test_every_example_robot_loads_or_is_refused_for_a_stated_reason():
    paths = example_robots.files()
    assert len(paths) == 69
    cases = {c.name: c for c in map(example_robots.case, paths)}
    refused = {n: c.refusal for n, c in cases.items() if c.spec is None}
    assert refused == REFUSED
    loaded = [c for c in cases.values() if c.spec is not None]
    assert len(loaded) == 69 - len(REFUSED) == 52
    shorter = {c.name for c in loaded if c.refused_at_default}
    # a stop holding a strong motor on a light link needs a shorter step (refused at 1 ms): the
    # Allegro fingers (the 1000 N m placeholders of ODRI's files are unknown: a user motor)
    assert shorter == {"allegro_hand_description/urdf/allegro_left_hand.urdf",
                       "allegro_hand_description/urdf/allegro_right_hand.urdf"}, shorter
    for c in loaded:  # every fall starts within the joints' limits
        s = fall_setup(c.spec, configurations=("all",), dt=c.dt)
        _, q0, _, _ = s.plant.split(s.x0)
        assert all(c.spec.joint(n).admits(q) for n, q in zip(s.plant.joint_names, q0, strict=True))


@pytest.mark.parametrize("name", FALLS)
def test_example_robot_falls(name):
    c = example_robots.case(example_robots.ROBOTS / name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        run = falling(c.spec, height=0.3, configurations=("all",), dt=c.dt).run("all")
    assert run.trajectory.status.name in ("COMPLETED", "INACCURATE")
    assert np.all(np.isfinite(run.trajectory.x))


# -- stops that hold their motors ---------------------------------------------------------------

def test_a_stop_holds_its_joints_stall_torque_within_a_degree():
    # an Allegro joint: 15 N m on a 2e-4 kg m^2 effective inertia; a 50 Hz stop would let stall
    # torque push it 42 deg past its stop, this one ~1 deg. Oracle: RK4 of the plant
    # inside its stops, the motor at stall from the stop onwards, the penetration measured
    c = example_robots.case(example_robots.ROBOTS / "allegro_hand_description/urdf/allegro_left_hand.urdf")
    stops = joint_stops(c.spec)
    joint = "joint_14.0"
    (stop,) = [s for s in stops.stops if s.joint == joint]
    tau = joint_torques(c.spec)[joint]
    assert stop.stiffness == pytest.approx(tau / STOP_DEFLECTION)
    assert math.degrees(tau / (stop.inertia * STOP_FREQUENCY**2)) > 40.0  # the 50 Hz stop
    plant = stops.plant
    q0 = np.array([c.spec.joint(n).upper if n == joint else 0.0 for n in plant.joint_names])
    x = plant.initial_state(np.array([1.0, 0, 0, 0]), q0, np.zeros_like(q0))
    u = np.array([tau if n == joint else 0.0 for n in plant.joint_names])
    k = plant.joint_names.index(joint)
    dt, worst = c.dt, 0.0
    for _ in range(round(0.05 / dt)):
        k1 = stops.forward_dynamics(x, u)
        k2 = stops.forward_dynamics(x + dt / 2 * k1, u)
        k3 = stops.forward_dynamics(x + dt / 2 * k2, u)
        k4 = stops.forward_dynamics(x + dt * k3, u)
        x = plant.normalize_state(x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
        worst = max(worst, x[4 + k] - stop.upper)
    # about a degree: measured 1.39 deg (the stiffness is scaled on the effective inertia at
    # phi = 0; at the stop, with the finger's other joints and the palm free, it is another)
    assert math.degrees(worst) < 1.5, math.degrees(worst)
    assert math.degrees(worst) > 0.5  # it does press on the stop


# -- many links: one rigid body (the speed: benchmarks/bench_urdf.py) --------------------------

def test_a_urdf_of_thousands_of_fixed_links_is_one_rigid_body():
    """Every fixed link merged into the root's rigid body, its mass the sum (the reader's speed,
    linear in the links, is measured by benchmarks/bench_urdf.py, not timed here)."""
    from benchmarks.bench_urdf import many_fixed_links  # the benchmark's robot

    text = many_fixed_links(2000)
    spec = RobotSpec.from_urdf(text, appendages=["swing"])
    body = rigid_bodies(spec.root, spec.links, spec.joints)[0]
    assert len(body.links) == 2000
    assert body.mass == pytest.approx(sum(spec.link(n).mass for n in body.links), rel=1e-12)


# -- animation of any robot ---------------------------------------------------------------------

def test_a_robot_with_a_massless_root_link_is_animated(tmp_path):
    from reorient.plot.animate import box_size, fall_movie, save_movie

    # A1's root link 'base' is massless; its rigid body (the trunk welded on) is the box
    c = example_robots.case(A1)
    assert c.spec.link(c.spec.root).mass == 0.0
    result = falling(c.spec, height=0.2, configurations=("all",))
    movie = fall_movie(result, max_frames=5)
    body = rigid_bodies(c.spec.root, c.spec.links, c.spec.joints)[0]
    edges = box_size(body.mass, body.inertia)
    assert np.all(edges > 0.0)
    segments = np.array(movie.artists["box 0"].get_segments())
    assert segments.shape == (12, 2, 2) and np.all(np.isfinite(segments))
    assert save_movie(movie, tmp_path / "a1.gif").stat().st_size > 0
    assert np.all(box_size(0.0, np.zeros((3, 3))) == 0.0)  # a massless body is a point


def test_an_animation_failure_keeps_the_rest_of_the_report(tmp_path, monkeypatch):
    import sys

    from reorient.report import RunRecord, write_report

    animate_module = sys.modules["reorient.plot.animate"]

    def broken(result, path):
        path.write_bytes(b"half a gif")
        raise ValueError("cannot draw")

    monkeypatch.setattr(animate_module, "animate", broken)
    sf = loads(builtin()["urdf-fall"].read_text(), base=builtin()["urdf-fall"].parent)
    sf = dataclasses.replace(sf, options=dataclasses.replace(sf.options, height=0.2))
    record = RunRecord(sf, sf.run(), "reorient run urdf-fall --animate", "0", "2026-01-01T00:00:00Z", 0.0)
    with pytest.warns(RuntimeWarning, match=r"animation not written \(ValueError: cannot draw\)"):
        page = write_report(record, tmp_path / "out", animation=True)
    files = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"report.html", "summary.json", f"{sf.name}.png", f"{sf.name}.json"} <= files
    assert f"{sf.name}.gif" not in files and page.exists()


# -- an accuracy flag relative to the motion ----------------------------------------------------

@pytest.mark.parametrize("name", ["go2", "a1", "solo12"])
def test_a_default_quadruped_fall_is_completed_and_converged(name):
    """Issue 21's bar: every leg joint a group (Go2 and A1 with their URDF motors, Solo12 with
    its real 2.7 N m ones), a default fall is COMPLETED and lands within 0.01 deg of the same
    fall at an eighth of its step. The default step is the robot's (fall_step: the calves'
    stops ring at 1323 and 944 rad/s, so 0.25 ms); the steps are cut where a stop's contact
    changes. Measured: Go2 3.4e-5 deg, A1 9.5e-4 deg, Solo12 5e-8 deg (before: at 1 ms, Go2
    INACCURATE 0.0115 deg, A1 INACCURATE 1.05 deg and not converging to 1/64 ms)."""
    legs = {"go2": ("go2_description/urdf/go2.urdf", ("hip", "thigh", "calf"), "_joint"),
            "a1": ("a1_description/urdf/a1.urdf", ("hip", "thigh", "calf"), "_joint"),
            "solo12": ("solo_description/robots/solo12.urdf", ("HAA", "HFE", "KFE"), "")}[name]
    path, kinds, tail = legs
    sides = ("FL", "FR", "HL", "HR") if name == "solo12" else ("FL", "FR", "RL", "RR")
    spec = load(ROBOTS / path, [f"{leg}_{k}{tail}" for leg in sides for k in kinds])
    joints = {j.name: j for j in spec.joints}
    spec = dataclasses.replace(spec, appendages=tuple(dataclasses.replace(g, motor=(
        Motor.from_output(2.7, 30.0) if name == "solo12" else
        Motor.from_output(g.urdf_limits(joints).effort, g.urdf_limits(joints).velocity)))
        for g in spec.appendages))
    s = fall_setup(spec, configurations=("all",))
    run = s.run("all")
    assert run.trajectory.status.name == "COMPLETED"
    fine = falling(spec, configurations=("all",), dt=s.dt / 8).run("all")
    assert np.degrees(np.abs(run.touchdown_error - fine.touchdown_error)).max() < 0.01


def test_the_drift_guard_measures_against_the_momentum_the_motion_moves():
    # Solo12 with its real motors (2.7 N m; its URDF says 1000): a default fall COMPLETES, and
    # its touchdown attitude is that of an eighth of the step to 2.5e-4 deg (< 0.01 deg)
    legs = [f"{leg}_{j}" for leg in ("FL", "FR", "HL", "HR") for j in ("HAA", "HFE", "KFE")]
    spec = load(ROBOTS / "solo_description/robots/solo12.urdf", legs)
    spec = dataclasses.replace(spec, appendages=tuple(
        dataclasses.replace(g, motor=Motor.from_output(2.7, 30.0)) for g in spec.appendages))
    s = fall_setup(spec, configurations=("all",))
    run = s.run("all")
    assert run.trajectory.status.name == "COMPLETED"
    fine = falling(spec, configurations=("all",), dt=s.dt / 8).run("all")
    assert np.degrees(np.abs(run.touchdown_error - fine.touchdown_error)).max() < 0.01
    # the scale is |B phi_dot|, the legs' momentum with the body held (oracle: Pinocchio's
    # centroidal momentum of the plant's state with omega zeroed)
    x = run.trajectory.x.copy()
    x[:, s.plant.layout.slice("omega")] = 0.0
    legs_momentum = max(np.linalg.norm(s.plant.momentum(row)) for row in x)
    assert run.trajectory.drift_floor == pytest.approx(legs_momentum, rel=1e-9)
    assert run.trajectory.relative_drift() == pytest.approx(
        run.trajectory.momentum_drift() / legs_momentum, rel=1e-9)
    assert run.trajectory.drift_tol == FALL_DRIFT_TOL


def test_balance_inertia_takes_a_broken_file_as_mujoco_does(tmp_path):
    """Romeo's small file has two moving links whose positive principal moments break the
    triangle inequality: refused by default; with balance_inertia (API and TOML) each gets its
    moments' mean, tr(I) / 3 (oracle: the link as read without balancing), with a warning
    naming it. The LAAS variant's negative moment stays refused, as MuJoCo refuses it."""
    from reorient.robot import urdf

    path = ROBOTS / "romeo_description/urdf/romeo_small.urdf"
    with pytest.raises(UnphysicalBodyError, match=r"RShoulderYawLink.*RElbowYawLink"):
        load(path)
    with pytest.warns(DescriptionWarning, match=r"link 'RShoulderYawLink'.*balanced to their mean"):
        spec = RobotSpec.from_urdf(path, balance_inertia=True)
    raw = {x.name: x for x in urdf.read_urdf(path).links}
    for name in ("RShoulderYawLink", "RElbowYawLink"):
        before = raw[name].inertia_matrix
        w = np.linalg.eigvalsh(before)
        assert w[0] > 0.0 and w[0] + w[1] < w[2]  # positive, but no rigid body's
        np.testing.assert_allclose(spec.link(name).inertia_matrix, np.trace(before) / 3 * np.eye(3),
                                   rtol=1e-15, atol=0.0)
    untouched = [n for n in raw if n not in ("RShoulderYawLink", "RElbowYawLink")]
    assert all(np.array_equal(spec.link(n).inertia_matrix, raw[n].inertia_matrix) for n in untouched)
    with pytest.raises(UnphysicalBodyError, match="base_link"), warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        RobotSpec.from_urdf(ROBOTS / "romeo_description/urdf/romeo_laas_small.urdf",
                            balance_inertia=True)
    # the scenario file's key: [robot] balance_inertia = true
    joint = spec.moving_joints[0]
    text = (f'[robot]\nbuilder = "urdf"\nurdf = "{path}"\nbalance_inertia = true\n'
            f'[[robot.appendages]]\nname = "g"\njoints = ["{joint}"]\n'
            f'[motors.g]\nstall_torque = 2.0\nno_load_speed = 20.0\n[task]\nscenario = "fall"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        filed = loads(text).options.spec
        assert filed.link("RElbowYawLink") == spec.link("RElbowYawLink")
        with pytest.raises(ScenarioFileError, match=r"robot\.urdf"):
            loads(text.replace("balance_inertia = true\n", ""))
        with pytest.raises(ScenarioFileError, match=r"robot\.balance_inertia"):
            loads(text.replace("balance_inertia = true", 'balance_inertia = "yes"'))

"""The fall for any robot: the generic path, n > 2 solvers, real URDFs, gimbal lock, stops.

Oracles: the hybrid robot's fitted-table path (its own model, ``HybridTailWheel``) against
the robot description's compiled tree path; the exact 2-variable solver against the dense
active-set kernel on the same QPs; MuJoCo with the same controller in the loop.
"""

from __future__ import annotations

import dataclasses
import math
from importlib.metadata import distribution
from pathlib import Path

import numpy as np
import pytest

from reorient.control import qp as qp_module
from reorient.control.qp import ReorientationQP
from reorient.control.qpsolve import OK, solve_qp, work_sizes
from reorient.errors import InvalidParameterError
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.motor import Motor
from reorient.robot import RobotSpec, builders
from reorient.robot.parts import AppendageGroup
from reorient.robot.tail2 import two_axis_tail
from reorient.scenarios import falling

ROBOTS = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")))
#: a standing posture of the Go2 legs (rad): phi = 0 of each group
POSTURE = {"hip": 0.0, "thigh": 0.8, "calf": -1.6}


def go2() -> RobotSpec:
    """Unitree Go2 from its URDF: 12 single-joint groups at a standing posture, each with a
    motor of the URDF's effort (stall torque) and velocity (no-load speed)."""
    path = ROBOTS / "go2_description/urdf/go2.urdf"
    joints = [f"{leg}_{j}_joint" for leg in ("FL", "FR", "RL", "RR") for j in POSTURE]
    spec = RobotSpec.from_urdf(path, appendages=joints)
    groups = tuple(AppendageGroup(j, (j,), offsets=(POSTURE[j.split("_")[1]],),
                                  motor=Motor.from_output(spec.joint(j).effort, spec.joint(j).velocity))
                   for j in joints)
    return dataclasses.replace(spec, appendages=groups)


def test_generic_path_gives_the_seed_fall():
    # hybrid robot appendix fall: HybridParams (fitted table) vs its RobotSpec (compiled tree)
    table = falling(configurations=("hybrid",))
    tree = falling(builders.hybrid(HybridParams.default()), configurations=("hybrid",))
    assert np.allclose(tree.touchdown_error, table.touchdown_error, rtol=0, atol=1e-9)
    # the numbers of the seed fall before the generic controller (roll, pitch, yaw in deg)
    assert np.allclose(np.degrees(table.touchdown_error), [9.815362, 0.012776, -0.033645],
                       atol=1e-5)


def test_five_coordinates_through_the_active_set_kernel_match_the_coupled_two():
    # independent wheels: n = 5 (dense dual active-set) vs coupled n = 2 (exact enumeration);
    # the servo hands each wheel a quarter, so the two are the same robot under the same law
    coupled = falling(configurations=("hybrid",)).touchdown_error
    p = HybridParams.default()
    five = falling(builders.hybrid(p, independent_wheels=True), configurations=("all",))
    assert np.abs(np.degrees(five.touchdown_error - coupled))[1:].max() < 1e-4
    assert abs(np.degrees(five.touchdown_error - coupled)[0]) < 1e-2


def test_two_variable_kernel_and_active_set_kernel_give_the_same_commands(rng):
    qp = ReorientationQP(HybridTailWheel(HybridParams.default()))
    nw, niw = work_sizes(2, 2)
    n_checked = n_active = 0
    for _ in range(300):
        theta = rng.uniform([-1, -1.2, -1.5], [1, 1.2, 1.5])
        phi = np.array([rng.uniform(-50, 50), rng.uniform(-2.0, 2.0)])
        phi_dot = np.array([rng.uniform(-400, 400), rng.uniform(-15, 15)])
        args = (qp.mass_matrix(phi), qp._consts, qp._groups, qp_module.EULER, theta[1], theta[2],
                rng.normal(size=3) * 5, rng.normal(size=3) * 0.02, phi, phi_dot,
                phi_dot + rng.normal(size=2), False, np.empty(qp_module.work_size(2)[0]))
        status, H, f, lb, ub, G, glo, ghi, _ = qp_module._assemble(*args)
        assert status in (qp_module.STATUS_OK, qp_module.STATUS_BEYOND_STOP)
        u1, u2, ok = qp_module._qp2(H[0, 0], H[0, 1], H[1, 1], f[0], f[1],
                                    qp_module._rows2(lb, ub, G, glo, ghi))
        x = np.empty(2)
        code, _ = solve_qp(H, f, lb, ub, G, glo, ghi, 100, x, np.empty(4), np.empty(4, np.int64),
                           np.empty(nw), np.empty(niw, np.int64))
        assert ok == (code == OK)
        if ok:
            n_checked += 1
            assert np.allclose([u1, u2], x, rtol=0, atol=1e-9 * (1 + np.abs(x).max()))
            g = G @ x
            n_active += int(np.any(np.isclose(x, lb) | np.isclose(x, ub) | np.isclose(g, glo)
                                   | np.isclose(g, ghi)))
    assert n_checked > 200 and n_active > 20


def test_two_axis_tail_falls_the_same_in_mujoco():
    r = falling(two_axis_tail(), height=1.0, validate=True)
    assert [run.name for run in r.runs] == ["tail_yaw", "tail_pitch", "all"]
    for run in r.runs:
        assert run.mujoco_difference is not None and run.mujoco_difference < 1e-6
        assert run.counters["held"] == 0
    # both joints together level the body better than either alone
    err = {run.name: np.abs(run.touchdown_error[1:]).max() for run in r.runs}
    assert err["all"] < min(err["tail_yaw"], err["tail_pitch"])


@pytest.fixture(scope="module")
def quadruped() -> RobotSpec:
    return go2()


def test_quadruped_levels_a_small_tilt_and_runs_out_of_joint_range_on_a_large_one(quadruped):
    small = falling(quadruped, height=1.0, initial_attitude=(0.0, math.radians(-10), math.radians(20)),
                    configurations=("all",), validate=True)
    assert np.abs(np.degrees(small.touchdown_error[1:])).max() < 0.1
    large = falling(quadruped, height=1.0, configurations=("all",))
    run = large.run("all")
    # legs at their stops before a 60 deg roll / -40 deg pitch release is corrected (a finding:
    # a per-step QP cannot plan the cyclic strokes that would do more)
    assert np.abs(np.degrees(large.touchdown_error[1:])).max() > 5.0
    assert min(run.limit_margin.values()) < 0.0 and run.counters["beyond stop"] > 0
    # ... yet resting on compliant stops in both engines, the fall is the same in MuJoCo. Our
    # steps are cut where a stop's contact changes, MuJoCo's are not: at 1 ms MuJoCo's own step
    # error through the slams is 0.012 deg (ours 0.0018 deg from 1/32 ms); at 1/8 ms the
    # engines agree to 6e-4 deg
    fine = falling(quadruped, height=1.0, configurations=("all",), validate=True, dt=1e-3 / 8)
    assert fine.run("all").mujoco_difference < math.radians(1e-3)
    assert np.degrees(np.abs(fine.touchdown_error - large.touchdown_error)).max() < 0.01


def test_humanoid_arms_and_torso():
    path = ROBOTS / "g1_description/urdf/g1_29dof_rev_1_0.urdf"
    groups = ["left_shoulder_roll_joint", "right_shoulder_roll_joint", "left_shoulder_pitch_joint",
              "right_shoulder_pitch_joint", "waist_roll_joint", "waist_pitch_joint"]
    spec = RobotSpec.from_urdf(path, appendages=groups)
    spec = dataclasses.replace(spec, appendages=tuple(
        dataclasses.replace(g, motor=Motor.from_output(spec.joint(g.joints[0]).effort,
                                                       spec.joint(g.joints[0]).velocity))
        for g in spec.appendages))
    # validated at 1/8 ms: MuJoCo does not cut its steps at a stop's contact (see above)
    r = falling(spec, height=1.0, initial_attitude=(0.0, math.radians(-5), math.radians(10)),
                configurations=("all",), validate=True, dt=1e-3 / 8)
    run = r.run("all")
    assert run.mujoco_difference < math.radians(1e-3)
    start = np.abs(np.radians([-5, 10])).max()
    assert np.abs(r.touchdown_error[1:]).max() < start  # it corrects part of the tilt


def test_release_at_gimbal_lock_is_levelled():
    # pitch 89.9999999 deg: the Euler-rate reference is singular; the body-rate reference on
    # SO(3) takes over until the pitch is away from +-90 deg
    r = falling(height=0.2, initial_attitude=(0.0, math.radians(89.9999999), math.radians(60)),
                configurations=("hybrid",))
    run = r.run("hybrid")
    assert run.counters["body-rate mode"] > 0
    assert np.all(np.isfinite(run.touchdown_error))
    assert abs(run.theta[-1, 1]) < abs(run.theta[0, 1])  # the pitch came down from the lock


def test_release_that_used_to_kill_the_fall_completes():
    # yaw 2.75, pitch 0.11, roll -3.09 rad at 1.39 m raised InfeasibleError (tail past its stop)
    r = falling(height=1.39, initial_attitude=(2.75, 0.11, -3.09))
    for run in r.runs:
        assert np.all(np.isfinite(run.touchdown_error))
        assert run.counters["held"] == 0


def test_bad_robot_input():
    with pytest.raises(InvalidParameterError, match="robot"):
        falling("hybrid")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="groups: \\('tail_yaw', 'tail_pitch'\\)"):
        falling(two_axis_tail(), configurations=("wheels",))
    with pytest.raises(InvalidParameterError, match="at least one appendage group"):
        falling(dataclasses.replace(two_axis_tail(), appendages=()))
    with pytest.raises(InvalidParameterError, match="rate_limits"):
        # a group with neither motor nor velocity limit gives the QP no rate bound
        ReorientationQP(builders.biped().reduced())


def test_a_coupled_group_read_from_a_urdf_falls_and_plots_like_the_hybrid_robot():
    # from_urdf names a tuple group by its joints joined with "+": the run, its table and its
    # figure reach the group's joints through the group, not through its name
    import matplotlib.pyplot as plt

    p = HybridParams.default()
    spec = RobotSpec.from_urdf(builders.hybrid(p).to_urdf(),
                               appendages=[("wheel_1", "wheel_2", "wheel_3", "wheel_4"), "tail"],
                               motors={"wheel_1+wheel_2+wheel_3+wheel_4": p.wheel_coordinate_motor,
                                       "tail": p.tail_motor})
    r = falling(spec, configurations=("all",))
    reference = falling(configurations=("hybrid",)).touchdown_error
    assert np.allclose(r.touchdown_error, reference, rtol=0, atol=1e-9)
    assert r.run("all").joints["wheel_1+wheel_2+wheel_3+wheel_4"][0] == "wheel_1"
    assert len(r.plot().axes) == 6
    plt.close("all")

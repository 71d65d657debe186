"""Scenario files: TOML validated into the library's dataclasses, errors at the key path.

Oracles: the file-built robots against the library's own defaults built in Python; the URDF
robot's fall (read from the shipped URDF, compiled tree) against the hybrid robot's fitted
table; the planar maneuver's body rotation against the closed form (the planar tail paper,
eq. (7)) and MuJoCo; motor constants against the armature equations written out here.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from reorient.analysis.holonomy import body_rotation
from reorient.errors import InfeasibleError
from reorient.models.hybrid import HybridParams
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.robot.tail2 import TwoAxisTailParams
from reorient.scenarios import SCENARIOS, DemoOptions, FallOptions, falling
from reorient.scenarios.files import BUILTIN_DIR, ScenarioFileError, builtin, load, loads

BUILTIN = {"quadruped-tail", "hybrid-fall", "biped-flight-pitch", "tail2-fall", "urdf-fall"}


def test_every_builtin_file_loads_and_none_shadows_a_registered_scenario():
    assert set(builtin()) == BUILTIN
    assert not set(builtin()) & set(SCENARIOS)
    for name in BUILTIN:
        sf = load(name)
        assert sf.name == name and sf.description
        assert sf.text == (BUILTIN_DIR / f"{name}.toml").read_text().rstrip() + "\n"
        tomllib.loads(sf.text)


def test_hybrid_file_is_the_default_hybrid_robot_and_fall():
    sf = load("hybrid-fall")
    p, d = sf.options.robot, HybridParams.default()
    for field in ("body_mass", "tail_mass", "wheel_mass", "l_B", "l_T", "a", "b", "c", "d"):
        assert getattr(p, field) == pytest.approx(getattr(d, field), rel=1e-12), field
    np.testing.assert_allclose(p.body_inertia, d.body_inertia, rtol=1e-12)
    np.testing.assert_allclose(p.wheel_inertia, d.wheel_inertia, rtol=1e-12)
    assert p.tail_limits == pytest.approx(d.tail_limits, rel=1e-15)  # [-120, 120] deg = ±2 pi/3
    assert p.tail_motor == d.tail_motor and p.wheel_motor == d.wheel_motor
    o, default = sf.options, FallOptions()
    assert o.initial_attitude == pytest.approx(default.initial_attitude, abs=1e-15)  # roll_deg = 60
    assert (o.height, o.dt, o.control_period, o.gain) == (1.0, 1e-3, 2e-3, 15.0)


def test_urdf_file_falls_as_the_fitted_hybrid_robot():
    """The shipped URDF (compiled tree, Pinocchio) against HybridTailWheel's fitted table."""
    urdf = load("urdf-fall").run()
    table = falling(configurations=("hybrid",))
    np.testing.assert_allclose(urdf.touchdown_error, table.touchdown_error, rtol=0, atol=1e-9)
    spec = load("urdf-fall").options.spec
    assert spec.appendage_names == ("tail", "wheel")
    # from_urdf = true: the URDF joint's effort and velocity, here the hybrid tail motor's
    tail = spec.appendages[0].motor
    assert (tail.output_stall_torque, tail.output_no_load_speed) == (0.6, 25.0)


def test_two_axis_tail_file_is_its_builder_with_the_stops_in_degrees():
    p = load("tail2-fall").options.spec
    d = TwoAxisTailParams()
    assert p.total_mass == pytest.approx(d.body_mass + d.yoke_mass + d.tail_mass, rel=1e-12)
    limits = {j.name: (j.lower, j.upper) for j in p.joints}
    assert limits["tail_yaw"] == pytest.approx((-math.pi / 2, math.pi / 2), rel=1e-15)
    assert limits["tail_pitch"] == pytest.approx((-math.pi / 3, math.pi / 3), rel=1e-15)


def test_planar_file_turns_the_body_by_the_closed_form_and_agrees_with_mujoco():
    sf = load("quadruped-tail")
    m, q = sf.options.model, machairas_quadruped()
    assert (m.body_mass, m.body_inertia, m.appendage_mass, m.hinge_offset, m.appendage_length) == \
        (q.body_mass, q.body_inertia, q.appendage_mass, q.hinge_offset, q.appendage_length)
    result = sf.run()
    traj = result.trajectory
    th, tail = traj.state("theta"), traj.state("q")
    # eq. (7) from the simulated tail angles: the body's rotation at zero momentum
    assert th[-1] - th[0] == pytest.approx(float(body_rotation(m, tail[0], tail[-1])), abs=1e-8)
    assert abs(result.final_error) < math.radians(0.01)
    assert result.mujoco_difference is not None and result.mujoco_difference < 1e-10


def test_datasheet_motor_is_the_armature_line():
    text = """
    [robot]
    builder = "planar"
    [motors.tail]
    voltage = 24.0
    resistance = 0.5
    torque_constant = 0.02
    gear_ratio = 50.0
    max_current = 12.0
    [task]
    scenario = "planar"
    """
    motor = loads(text).options.motor
    # V = R i + k w, tau = k i: stall k V / R at the shaft, no-load V / k; beta = i_max R / V
    assert motor.output_stall_torque == pytest.approx(0.02 * 24.0 / 0.5 * 50.0, rel=1e-14)
    assert motor.output_no_load_speed == pytest.approx(24.0 / 0.02 / 50.0, rel=1e-14)
    assert motor.current_limit == pytest.approx(12.0 * 0.5 / 24.0, rel=1e-14)
    assert motor == Motor.from_datasheet(24.0, 0.5, 0.02, 50.0, 12.0)


def test_degrees_only_where_the_key_says_so():
    o = loads('[task]\nscenario = "fall"\nroll_deg = 30\npitch_deg = 0\nrate_deg_s = [0, 90, 0]\n'
              ).options
    assert o.initial_attitude == pytest.approx((0.0, 0.0, math.pi / 6), abs=1e-15)
    assert o.initial_rate == pytest.approx((0.0, math.pi / 2, 0.0), abs=1e-15)
    demo = loads('[task]\nscenario = "demo"\nstroke_deg = [-30, 30]\nduration = 0.2\n').options
    assert demo == DemoOptions(stroke=(-math.pi / 6, math.pi / 6), duration=0.2)
    assert loads('[task]\nscenario = "demo"\nstroke = [-0.5, 0.5]\n').options.stroke == (-0.5, 0.5)


HYBRID = '[robot]\nbuilder = "hybrid"\n'
FALL = '[task]\nscenario = "fall"\n'


@pytest.mark.parametrize(("text", "message"), [
    (HYBRID + "[robot.tail]\nmass = -1.5\n" + FALL, "robot.tail.mass: must be > 0, got -1.5"),
    (HYBRID + "[robot.tail]\nlimits_deg = [10, 120]\n" + FALL,
     "robot.tail.limits_deg: must be lower < 0 < upper, got [10, 120]"),
    (HYBRID + "[robot.tail]\nmas = 1\n" + FALL, "robot.tail.mas: must be one of the table's keys "
     "(unknown key; it takes hinge_offset, inertia, length, limits_deg, mass)"),
    (FALL + 'height = "high"\n', 'task.height: must be a number (SI units), got "high"'),
    (FALL + "roll = 60\n", "task.roll: must be one of the table's keys"),
    ('[tsak]\nscenario = "fall"\n', "tsak: must be one of the table's keys (unknown key; it takes "
     "name, description, robot, motors, task, controller, simulation, validation); did you mean "
     "task?"),
    ('name = "x"\n', "task: must be a [task] table"),
    (FALL + "[simulation]\ndt = 0.0015\n",
     "controller.control_period: must be a whole multiple of dt = 0.0015 s, got 0.002"),
    (FALL + "heigth = 1\n", "task.heigth: must be one of the table's keys (unknown key; it takes "
     "configurations, height, initial_shape, initial_shape_deg, pitch_deg, rate_deg_s, roll_deg, "
     "scenario, tolerance_deg, yaw_deg); did you mean height?"),
    ('[task]\nscenario = "falling"\n', 'task.scenario: must be one of'),
    ("[task\n", "TOML: must be valid TOML"),
    (FALL + "[controller]\ncontrol_period = 0.0015\n",
     "controller.control_period: must be a whole multiple of dt = 0.001 s, got 0.0015"),
    (FALL + '[controller]\nkind = "pid"\n', "controller.kind: must be one of ['qp', 'plan']"),
    (FALL + '[validation]\nmujoco = "yes"\n', 'validation.mujoco: must be true or false, got "yes"'),
    ('[robot]\nbuilder = "planar"\n[motors.tail]\nstall_torque = 1\nresistance = 12\n'
     '[task]\nscenario = "planar"\n', "motors.tail: must be either"),
    ('[robot]\nbuilder = "planar"\n[motors.wheel]\nstall_torque = 1\n[task]\nscenario = "planar"\n',
     "motors.wheel: must be a motor of one of the robot's groups ['tail']"),
    ('[robot]\nbuilder = "urdf"\nurdf = "nope.urdf"\n' + FALL, 'robot.urdf: must be a URDF file'),
    ('[robot]\nbuilder = "hybrid"\n[task]\nscenario = "demo"\n', "robot: must be absent for scenario"),
    ('[task]\nscenario = "planar"\nrotation_deg = 0\n', "task.rotation_deg: must be nonzero, got 0"),
    ('[task]\nscenario = "biped-flight"\nflight_time = -1\n', "task.flight_time: must be > 0, got -1"),
])
def test_a_bad_value_is_named_by_its_key_path_and_bound(text, message):
    with pytest.raises(ScenarioFileError) as info:
        loads(text, file="robot.toml")
    assert str(info.value).startswith(f"robot.toml: {message}"), str(info.value)
    assert "\n" not in str(info.value)


def test_urdf_groups_are_checked_against_the_urdf(tmp_path):
    (tmp_path / "r.urdf").write_text((BUILTIN_DIR / "hybrid_robot.urdf").read_text())
    text = ('[robot]\nbuilder = "urdf"\nurdf = "r.urdf"\n[[robot.appendages]]\nname = "tail"\n'
            'joints = ["tial"]\n' + FALL)
    with pytest.raises(ScenarioFileError, match=r"robot.appendages\[0\].joints: must be a moving joint"):
        loads(text, base=tmp_path)


def test_work_that_would_run_away_is_refused_with_the_step_count_and_the_way_out():
    with pytest.raises(InfeasibleError) as info:
        loads(FALL + "height = 1e6\n")
    steps = math.ceil(math.sqrt(2e6 / 9.80665) / 1e-3) * 3  # t_f / dt, three configurations
    assert f"{steps:,} integrator steps" in str(info.value)
    assert f"simulation.max_steps = {steps}" in str(info.value)
    lifted = loads(FALL + f"height = 1e6\n[simulation]\nmax_steps = {steps}\n")
    assert lifted.options.height == 1e6
    with pytest.raises(InfeasibleError, match="500,000 integrator steps, over the limit of 200,000"):
        loads('[task]\nscenario = "biped-flight"\nflight_time = 100\n')  # 5 strategies at 1 ms


def test_infeasible_task_is_a_typed_error():
    sf = loads('[task]\nscenario = "planar"\nrotation_deg = 400\n')
    with pytest.raises(InfeasibleError, match="needs more than a full tail turn"):
        sf.run()


def test_bang_bang_reaches_the_target_within_the_templates_known_error():
    """The planar bang-bang (event switch at the template's theta_s) on the quadruped, with the
    motor optimally geared for the task: the body misses the target by what the motor template
    report's dimensionless nonlinear tail (same xi, eta, stroke; another geometry, adaptive
    integration) says the template misses by, and at zero momentum the body angle is eq. (7)'s."""
    from reorient.analysis.anchors import stroke_anchor
    from reorient.analysis.template import optimal_no_load_speed, required_power
    from reorient.scenarios.planar import PlanarOptions, run_planar, stroke_end
    from reorient.scenarios.template_tail import nonlinear_tail_comparison

    model, rotation, duration = machairas_quadruped(), math.radians(10.0), 0.3
    q_end = stroke_end(model, 0.0, rotation)
    a = stroke_anchor(model, 0.0, q_end)
    motor = Motor.from_power(float(required_power(a.effective_inertia, rotation, duration, a.xi)),
                             float(optimal_no_load_speed(rotation, duration, a.xi)))
    run = run_planar(PlanarOptions(model, motor, rotation, duration, controller="bang-bang", dt=1e-4))
    known = nonlinear_tail_comparison(model.xi, model.eta, abs(q_end), center=q_end / 2,
                                      switch="angle", anchoring="stroke")
    assert 0.01 < abs(known.angle_error) < 0.05  # the template's error on this stroke: ~2.4 %
    assert run.final_error / rotation == pytest.approx(known.angle_error, abs=5e-4)
    theta, q = run.trajectory.x[-1, :2]
    assert theta == pytest.approx(float(body_rotation(model, 0.0, q)), rel=1e-9)
    assert run.peak_torque <= motor.torque_limit * (1 + 1e-12)


def test_bang_bang_from_a_file_and_its_bounds():
    text = (BUILTIN_DIR / "quadruped-tail.toml").read_text()
    sf = loads(text, settings={"controller.kind": "bang-bang"})
    assert sf.options.controller == "bang-bang" and sf.mujoco
    assert "# controller.kind = \"bang-bang\"" in sf.text  # the setting recorded with the file
    run = sf.run()  # the file's motor (not optimally geared): MuJoCo runs the same switched law
    assert run.mujoco_difference < math.radians(1e-9)
    theta, q = run.trajectory.x[-1, :2]
    assert theta == pytest.approx(float(body_rotation(sf.options.model, 0.0, q)), rel=1e-9)
    with pytest.raises(InfeasibleError, match=r"in 0\.1726 s by the template, over the duration"):
        loads(text, settings={"controller.kind": "bang-bang", "task.duration": "0.1",
                              "validation.mujoco": "false"}).run()
    no_motor = "\n".join(line for line in text.splitlines() if not line.startswith(
        ("[motors.tail]", "stall_torque", "no_load_speed")))
    with pytest.raises(ScenarioFileError, match="must be a Motor for controller 'bang-bang'"):
        loads(no_motor, settings={"controller.kind": "bang-bang"})


@pytest.mark.parametrize(("settings", "match"), [
    ({"robot.tail.mass": "-1.5"}, "robot.tail.mass: must be > 0, got -1.5"),
    ({"task.bogus": "1"}, "task.bogus: must be one of the table's keys"),
    ({"task.rotation_deg.x": "1"}, "task.rotation_deg.x: must be a key path ending in a table's key"),
    ({"task.rotation_deg": "ten"}, 'task.rotation_deg: must be a number (degrees), got "ten"'),
    ({"robot..mass": "1"}, "robot..mass: must be a key path"),
])
def test_settings_are_checked_as_the_file_is(settings, match):
    with pytest.raises(ScenarioFileError, match=f"^f.toml: {match.replace('(', '.').replace(')', '.')}"):
        loads((BUILTIN_DIR / "quadruped-tail.toml").read_text(), file="f.toml", settings=settings)


def test_settings_replace_add_and_index():
    sf = loads((BUILTIN_DIR / "quadruped-tail.toml").read_text(),
               settings={"task.rotation_deg": "20", "robot.tail.mass": "2.5", "simulation.settle": "0"})
    assert sf.options.rotation == pytest.approx(math.radians(20.0))
    assert sf.options.model.appendage_mass == 2.5 and sf.options.settle == 0.0
    urdf = load("urdf-fall")
    first = tomllib.loads(builtin()["urdf-fall"].read_text())["robot"]["appendages"][0]
    ratios = [-r for r in first.get("ratios", [1.0] * len(first["joints"]))]
    flipped = load("urdf-fall", {"robot.appendages[0].ratios": str(ratios)})
    changed, *rest = flipped.options.robot.appendages
    assert tuple(changed.ratios) == pytest.approx(tuple(ratios))
    assert tuple(urdf.options.robot.appendages[0].ratios) == pytest.approx(tuple(-r for r in ratios))
    assert tuple(rest) == urdf.options.robot.appendages[1:]

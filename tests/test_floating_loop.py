"""The compiled closed loop of a falling robot (reorient.sim.floating_loop) against the Python
route it replaces: reorient.simulate with Pinocchio's ABA plant and the Python QP controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reorient.control.attitude import AttitudeReference, QPController
from reorient.errors import InvalidParameterError
from reorient.models.floating_kernel import plant_arrays, state_derivative, workspace
from reorient.models.hybrid import HybridParams
from reorient.robot import builders
from reorient.robot.tail2 import two_axis_tail
from reorient.rotation_kernels import (
    euler_to_matrix_into,
    matrix_to_euler,
    matrix_to_quat_into,
    quat_to_matrix_into,
    wrap_angle,
)
from reorient.rotations import euler_to_matrix, matrix_to_quat, quat_to_matrix
from reorient.rotations import matrix_to_euler as matrix_to_euler_np
from reorient.rotations import wrap_angle as wrap_np
from reorient.scenarios.fall import fall_setup, falling
from reorient.sim.core import simulate
from reorient.sim.floating_loop import simulate_qp
from reorient.sim.hold import SampleHold, sample_times
from reorient.sim.schedule import Schedule


def _both(setup, name):
    """The same configuration through the compiled loop and through simulate (Python)."""
    plant = setup.stops or setup.plant
    fast, slow = setup.controller(name), setup.controller(name)
    a = simulate_qp(plant, fast, setup.x0, setup.flight_time, setup.dt, setup.control_period)
    b = simulate(plant, slow, setup.x0, setup.flight_time, dt=setup.dt,
                 control_period=setup.control_period)
    return a, b, fast.counters, slow.counters


def _scale(traj):
    return max(1.0, float(np.abs(traj.x).max()))


@pytest.mark.parametrize("robot", ["table", "tree"])
def test_compiled_fall_is_the_python_fall(robot):
    """Hybrid robot, default release: the QP reads the fitted table (HybridParams) or the
    compiled tree (its RobotSpec); both loops give the same samples to round-off."""
    p = HybridParams.default()
    s = fall_setup(p if robot == "table" else builders.hybrid(p), configurations=("hybrid",))
    a, b, ca, cb = _both(s, "hybrid")
    assert a.status == b.status
    assert a.x.shape == b.x.shape
    np.testing.assert_allclose(a.t, b.t, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-10 * _scale(b))
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-10 * max(1.0, np.abs(b.u).max()))
    np.testing.assert_allclose(a.momentum, b.momentum, rtol=0, atol=1e-12)
    assert ca == cb


def test_compiled_fall_through_stops_relaxed_and_body_rate_steps():
    """The old killer release (yaw 2.75, pitch 0.11, roll -3.09 rad): relaxed steps, steps
    beyond a stop, the tail resting on its compliant stop; and a release at gimbal lock (body-
    rate mode). Counters and samples equal the Python loop's."""
    s = fall_setup(height=1.39, initial_attitude=(2.75, 0.11, -3.09), configurations=("hybrid",))
    a, b, ca, cb = _both(s, "hybrid")
    assert ca == cb
    assert ca["relaxed"] > 0 and ca["beyond stop"] > 0
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9 * _scale(b))
    g = fall_setup(height=0.2, initial_attitude=(0.0, math.radians(89.9999999), math.radians(60.0)),
                   configurations=("hybrid",))
    a, b, ca, cb = _both(g, "hybrid")
    assert ca == cb and ca["body-rate mode"] > 0
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-10 * _scale(b))


def test_compiled_fall_of_a_two_axis_tail_with_stops():
    s = fall_setup(two_axis_tail(), configurations=())
    for name in s.configurations:
        a, b, ca, cb = _both(s, name)
        assert ca == cb, name
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9 * _scale(b), err_msg=name)


def test_the_compiled_plant_is_pinocchios_on_the_run():
    """At every sample of a compiled fall, the kernel's state derivative (with the applied
    torques) equals the Pinocchio plant's to 1e-10 relative: the plant the run integrated."""
    s = fall_setup(configurations=("hybrid",))
    traj = simulate_qp(s.plant, s.controller("hybrid"), s.x0, s.flight_time, s.dt, s.control_period)
    tree, work = plant_arrays(s.plant), workspace(plant_arrays(s.plant))
    out = np.empty(traj.x.shape[1])
    worst = 0.0
    for x, u in zip(traj.x, traj.u, strict=True):
        state_derivative(tree, x, u, work, out)
        want = s.plant.forward_dynamics(x, u)
        worst = max(worst, float(np.abs(out - want).max() / max(1.0, np.abs(want).max())))
    assert worst < 1e-10


def test_falling_engines_agree_on_every_figure():
    compiled = falling(engine="compiled").table
    python = falling(engine="python").table
    assert list(compiled.columns) == list(python.columns)
    np.testing.assert_allclose(compiled.to_numpy(float), python.to_numpy(float), rtol=1e-7,
                               atol=1e-9)
    with pytest.raises(InvalidParameterError, match="engine"):
        falling(engine="fast")


def test_sample_times_are_the_samples_a_hold_takes():
    for period, dt, t_final in ((2e-3, 1e-3, 0.4516), (3e-3, 1e-3, 0.1), (1e-3, 1e-3, 0.05),
                                (0.1, 0.02, 1.0 + 1e-12)):
        times = Schedule.uniform(t_final, dt).times
        taken: list[float] = []
        hold = SampleHold(lambda t, x, taken=taken: taken.append(t) or 0.0, period, 1)
        for t in times:
            hold(float(t), np.empty(0))
        assert times[sample_times(times, period)].tolist() == taken
    assert sample_times([0.0, 1e-3], None).all()


def test_a_plan_reference_is_refused():
    s = fall_setup(configurations=("hybrid",))
    ctrl = s.controller("hybrid")
    other = QPController(ctrl.layout, ctrl.qp, ctrl.servo, ctrl.reference, ctrl.h_world)
    other.reference = lambda t, R: ctrl.reference(t, R)  # a reference the kernel cannot read
    with pytest.raises(InvalidParameterError, match="AttitudeReference"):
        simulate_qp(s.plant, other, s.x0, s.flight_time, s.dt, s.control_period)
    assert isinstance(ctrl.reference, AttitudeReference)


def test_rotation_kernels_equal_the_numpy_rotations(rng):
    R, R2, q = np.empty((3, 3)), np.empty((3, 3)), np.empty(4)
    for _ in range(200):
        th = rng.uniform(-np.pi, np.pi, 3) * np.array([1.0, 0.5, 1.0])
        euler_to_matrix_into(*th, R)
        np.testing.assert_allclose(R, euler_to_matrix(th), rtol=0, atol=1e-15)
        np.testing.assert_allclose(matrix_to_euler(R), matrix_to_euler_np(R), rtol=0, atol=1e-14)
        matrix_to_quat_into(R, q)
        np.testing.assert_array_equal(q, matrix_to_quat(R))
        quat_to_matrix_into(q * 3.0, R2)  # normalised first
        np.testing.assert_allclose(R2, quat_to_matrix(q), rtol=0, atol=1e-15)
        a = float(rng.uniform(-20, 20))
        assert wrap_angle(a) == pytest.approx(float(wrap_np(a)), abs=1e-15)


def test_the_engine_is_a_scenario_file_key(tmp_path):
    from reorient.scenarios.files import ScenarioFileError, builtin, load

    text = builtin()["hybrid-fall"].read_text()
    good, bad = tmp_path / "good.toml", tmp_path / "bad.toml"
    good.write_text(text.replace("[simulation]\n", '[simulation]\nengine = "python"\n'))
    bad.write_text(text.replace("[simulation]\n", '[simulation]\nengine = "fast"\n'))
    assert load(good).options.engine == "python"
    assert load("hybrid-fall").options.engine == "compiled"
    with pytest.raises(ScenarioFileError, match=r"simulation\.engine"):
        load(bad)


def test_the_compiled_loop_refuses_what_it_cannot_run_as_python_would():
    s = fall_setup(configurations=("hybrid",))
    ctrl = s.controller("hybrid")
    with pytest.raises(InvalidParameterError, match="control_period"):
        simulate_qp(s.plant, ctrl, s.x0, s.flight_time, s.dt, None)
    other = fall_setup(two_axis_tail(), configurations=("all",))
    with pytest.raises(InvalidParameterError, match="controller"):  # built for another plant
        simulate_qp(s.plant, other.controller("all"), s.x0, s.flight_time, s.dt, s.control_period)
    bad = s.controller("hybrid")
    bad.h_world = np.array([np.nan, 0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="h_world"):
        simulate_qp(s.plant, bad, s.x0, s.flight_time, s.dt, s.control_period)


def test_nan_stays_nan_in_the_stop_law_and_the_servo():
    from reorient.errors import InvalidParameterError
    from reorient.models.stops import stop_law, stop_torque

    args = [np.array(a, dtype=float) for a in ([-2.0, -2.0, 3.0, 0.0],
                                               [np.nan, 1.0, np.nan, np.nan], [-1.0] * 4,
                                               [1.0] * 4, [100.0, np.nan, 100.0, 100.0],
                                               [5.0] * 4)]
    tau = stop_law(*args)  # the unchecked law the plant runs
    assert np.isnan(tau[:3]).all() and tau[3] == 0.0  # inside the stops: no torque at all
    with pytest.raises(InvalidParameterError, match="q_dot"):  # the public entry refuses NaN
        stop_torque(*args)
    servo = fall_setup(configurations=("hybrid",)).controller("hybrid").servo
    requested, applied = servo.command(np.array([0.1, 0.2]), np.array([np.nan, 0.0, 0.0, 0.0, 0.0]))
    assert np.isnan(applied).sum() == 1 and np.isfinite(requested).all()


def test_group_coordinates_are_the_least_squares_fit_of_the_joints(rng):
    """GroupServo.coordinates (the compiled servo_coordinates, state by state) against numpy's
    least squares of q_k = r_k phi_g + o_k over each group's joints, one state and many."""
    servo = fall_setup(configurations=("hybrid",)).controller("hybrid").servo
    q, rates = rng.normal(size=(6, 5)), rng.normal(size=(6, 5))
    phi, phi_dot = servo.coordinates(q, rates)
    assert phi.shape == (2, 6)
    for g, (idx, r, o) in enumerate(zip(servo.joints, servo.ratios, servo.offsets, strict=True)):
        A = np.array(r)[:, None]
        fit = np.linalg.lstsq(A, (q[:, list(idx)] - np.array(o)).T, rcond=None)[0][0]
        rate = np.linalg.lstsq(A, rates[:, list(idx)].T, rcond=None)[0][0]
        np.testing.assert_allclose(phi[g], fit, rtol=0, atol=1e-14)
        np.testing.assert_allclose(phi_dot[g], rate, rtol=0, atol=1e-14)
    one, one_dot = servo.coordinates(q[2], rates[2])
    np.testing.assert_array_equal(one, phi[:, 2])
    np.testing.assert_array_equal(one_dot, phi_dot[:, 2])


def test_the_stop_rows_are_the_stops_of_each_input():
    s = fall_setup(configurations=("hybrid",))
    law = s.stops.input_law
    for stop in s.stops.stops:
        row = law[s.stops.input_names.index(f"tau_{stop.joint}")]
        assert tuple(row) == (stop.lower, stop.upper, stop.stiffness, stop.damping)
    free = [i for i, n in enumerate(s.stops.input_names)
            if n[4:] not in {stop.joint for stop in s.stops.stops}]
    assert free and all(tuple(law[i]) == (-math.inf, math.inf, 0.0, 0.0) for i in free)

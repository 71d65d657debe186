"""Falling scenario: level landing, conservation, actuator limits, comparison table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reorient.errors import InvalidParameterError
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.rotations import euler_to_matrix, quat_to_matrix
from reorient.scenarios import falling


@pytest.fixture(scope="module")
def default_fall():
    return falling()


def test_hybrid_lands_level_and_beats_each_actuator_alone(default_fall):
    r = default_fall
    assert math.isclose(r.flight_time, math.sqrt(2 * 1.0 / 9.80665))
    _, pitch, roll = r.touchdown_error
    assert abs(roll) < math.radians(0.5) and abs(pitch) < math.radians(0.5)
    level = {run.name: np.abs(run.touchdown_error[1:]).max() for run in r.runs}
    assert level["hybrid"] < 0.1 * min(level["tail"], level["wheels"])
    # the tail (about body x) mostly rights roll, the wheels (about body y) cannot
    assert abs(r.run("tail").touchdown_error[2]) < abs(r.run("wheels").touchdown_error[2])


def test_momentum_conserved_and_limits_respected(default_fall):
    p = default_fall.params
    lo, hi = p.tail_limits
    for run in default_fall.runs:
        traj = run.trajectory
        assert traj.momentum_drift() < 1e-9
        assert run.tail_margin > 0 and not traj.events
        assert lo < traj.state("tail").min() and traj.state("tail").max() < hi
        # at the control samples (every 2 ms = 2 steps) the torque is in the band of that speed
        for name, motor in (("tail", p.tail_motor), ("wheel_1", p.wheel_motor)):
            tau = traj.u[::2, traj.input_names.index(f"tau_{name}")]
            tlo, thi = motor.torque_bounds(traj.state(f"{name}_dot")[::2])
            assert np.all(tau >= tlo - 1e-12) and np.all(tau <= thi + 1e-12)
        # ... and not because the servo clipped it: the QP's torque rows, written for the
        # servo's own law tau = M_red(phi) (u - phi_dot) / T, kept every request in the band
        assert run.relaxed_steps == 0 and run.clipped_steps == 0


def test_locked_actuator_stays_locked(default_fall):
    assert np.abs(default_fall.run("tail").trajectory.state("wheel_1_dot")).max() < 0.1
    assert np.abs(default_fall.run("wheels").trajectory.state("tail")).max() < 1e-6


def test_tumbling_fall_conserves_its_initial_momentum():
    omega0 = np.array([0.8, -0.5, 0.6])
    attitude = np.array([0.2, -0.3, 0.5])
    r = falling(initial_attitude=attitude, initial_rate=omega0, configurations=("hybrid",))
    A, _ = HybridTailWheel(r.params).momentum_matrices(np.zeros(2))
    h = euler_to_matrix(attitude) @ A @ omega0
    assert np.allclose(r.h_world, h, atol=1e-15)
    traj = r.run("hybrid").trajectory
    assert np.allclose(traj.momentum, h, rtol=0, atol=1e-9)
    # the body starts with the requested angular velocity
    assert np.allclose(quat_to_matrix(traj.x[0, :4]), euler_to_matrix(attitude), atol=1e-12)
    assert np.abs(r.touchdown_error[1:]).max() < math.radians(2.0)


def test_tumbling_fall_that_drives_the_tail_onto_its_stop_still_runs():
    """Default release attitude plus a tumble: the tail reaches its stop and rests on it
    (within the QP's stop tolerance) instead of the controller giving up. The tail lands on
    its compliant stop, and RK4 conserves momentum through that contact to 1e-9 only at a
    finer step (drift 4.8e-9 at the default 1 ms)."""
    r = falling(initial_rate=(0.8, -0.5, 0.6), dt=2.5e-4)
    tol_deg = np.degrees(2e-3)
    margins = r.table["tail limit margin (deg)"]
    assert margins["hybrid"] < 0.1  # it really did reach the stop ...
    assert margins["hybrid"] >= -tol_deg and margins["tail"] >= -tol_deg  # ... and stayed on it
    err = r.table[["roll error (deg)", "pitch error (deg)"]].abs().max(axis=1)
    assert err["hybrid"] < 5.0
    assert err["hybrid"] < err["tail"] / 3 and err["hybrid"] < err["wheels"] / 3
    assert r.table.loc["hybrid", "momentum drift (kg m^2/s)"] < 1e-9


def test_comparison_table(default_fall):
    table = default_fall.table
    assert list(table.index) == ["tail", "wheels", "hybrid"]
    for col in ("roll error (deg)", "pitch error (deg)", "peak wheel torque (N m)",
                "peak tail mechanical power (W)", "tail limit margin (deg)"):
        assert col in table.columns
    assert np.isclose(table.loc["hybrid", "roll error (deg)"],
                      math.degrees(default_fall.touchdown_error[2]))


def test_figure(default_fall, tmp_path):
    from reorient.plot.trajectory import save

    fig = default_fall.plot()
    assert len(fig.axes) == 6
    assert save(fig, tmp_path / "fall.png").stat().st_size > 10_000


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"height": 0.0}, "height = 0.0 is invalid: must be > 0"),
    ({"configurations": ("legs",)}, "configurations = 'legs'"),
    ({"initial_attitude": (0.0, 0.1)}, "initial_attitude"),
    ({"initial_attitude": (0.0, float("nan"), 0.0)}, "initial_attitude = .* finite angles"),
    ({"initial_rate": (0.1, 0.2)}, "initial_rate = "),
    ({"initial_rate": (0.0, float("inf"), 0.0)}, "initial_rate = "),
    ({"gain": -15.0}, "gain = -15.0 is invalid: must be > 0"),
    ({"control_period": 0.0}, "control_period = 0.0 is invalid: must be > 0"),
    ({"configurations": "tail"}, "configurations = 'tail' is invalid: must be a sequence of names"),
    ({"configurations": ("tail+fin",)}, "groups: \\('wheel', 'tail'\\)"),
    ({"control_period": 1.5e-3}, "control_period = 0.0015 is invalid: must be a whole multiple"),
])
def test_bad_input(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        falling(HybridParams.default(), **kwargs)


def test_touchdown_does_not_depend_on_the_initial_yaw():
    """Yaw about the world vertical changes nothing physical at zero momentum: the level
    landing must be the same starting at yaw 0 or next to ±pi (the error crosses ±pi)."""
    base = falling(configurations=("hybrid",)).touchdown_error
    near_pi = falling(initial_attitude=(np.pi - 0.01, np.radians(-40.0), np.radians(60.0)),
                      configurations=("hybrid",)).touchdown_error
    np.testing.assert_allclose(near_pi, base, atol=1e-6)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_failed_run_raises_instead_of_reporting():
    # a body rate of 1e298 rad/s overflows the plant at the first step: no table from it
    from reorient.errors import SimulationFailedError

    with pytest.raises(SimulationFailedError, match="configuration 'hybrid': the run failed"):
        falling(height=0.2, initial_rate=(1e298, 0.0, 0.0), configurations=("hybrid",))
    with pytest.raises(InvalidParameterError, match=r"height = 1e-300 is invalid: must be >= 1\.96e-05"):
        falling(height=1e-300)


def test_stop_events_watch_the_group_coordinate_at_any_ratio_and_offset():
    """The Python engine's "<group> stop" events are crossings of the group's coordinate, not
    of its first joint: the hybrid robot's tail driven as q = -2 phi + 0.3 (the coordinate's
    range [-0.897, 1.197] from the joint's [-2.094, 2.094]). Oracle: phi from the raw joint
    angle, (q - 0.3) / -2, at the recorded crossing and in the samples around it."""
    import dataclasses

    from reorient.motor import Motor
    from reorient.robot import RobotSpec
    from reorient.robot.parts import AppendageGroup
    from reorient.scenarios.files import BUILTIN_DIR

    urdf = BUILTIN_DIR / "hybrid_robot.urdf"
    wheels = ("wheel_1", "wheel_2", "wheel_3", "wheel_4")
    base = RobotSpec.from_urdf(urdf, appendages=["tail", *wheels])
    tail = base.joint("tail")
    groups = (AppendageGroup("tail", ("tail",), ratios=(-2.0,), offsets=(0.3,),
                             motor=Motor.from_output(2.0 * tail.effort, tail.velocity / 2.0)),
              AppendageGroup("wheel", wheels, motor=Motor.from_output(0.4, 600.0)))
    spec = dataclasses.replace(base, appendages=groups)
    lo, hi = groups[0].coordinate_range({j.name: j for j in spec.joints})
    assert (lo, hi) == pytest.approx(((0.3 - tail.upper) / 2.0, (0.3 - tail.lower) / 2.0))
    run = falling(spec, height=1.39, initial_attitude=(2.75, 0.11, -3.09),
                  configurations=("hybrid",), engine="python").run("hybrid")
    traj = run.trajectory
    iq = traj.state_names.index("tail")
    events = [e for e in traj.events if e.name == "tail stop"]
    assert events
    phi = (traj.x[:, iq] - 0.3) / -2.0
    for e in events:
        at = (e.x[iq] - 0.3) / -2.0
        bound = hi if abs(at - hi) < abs(at - lo) else lo
        assert abs(at - bound) < 1e-9
        k = int(np.searchsorted(traj.t, e.t))  # the samples either side straddle the bound
        assert (phi[k - 1] - bound) * (phi[k] - bound) <= 0.0

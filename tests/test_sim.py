"""Simulation core: momentum conservation, events at mechanical stops, integrators, errors."""

from __future__ import annotations

import numpy as np
import pytest

from reorient import (
    Event,
    InfeasibleError,
    InvalidParameterError,
    Status,
    joint_limit,
    simulate,
)
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped


def chirp(t: float, x: np.ndarray) -> float:
    return 3.0 * np.sin(25.0 * t + 40.0 * t**2)


@pytest.mark.parametrize("model", [machairas_quadruped(),
                                   PlanarTwoBody(20.0, 1.0, 2.0, 0.05, 0.3, 0.5),
                                   PlanarTwoBody.offset_wheel(30.0, 2.0, 0.5, 0.004, 0.3)])
def test_momentum_conserved_to_1e9_relative_over_half_a_second(model):
    """Internal torques only: eq. (1) is invariant; RK4 at the default dt keeps it to 1e-9."""
    x0 = np.array([0.1, 0.3, 0.8, -4.0])  # tumbling: h0 != 0
    traj = simulate(model, chirp, x0, 0.5)
    assert traj.status is Status.COMPLETED
    scale = np.max(np.abs(traj.x[:, 2:]), axis=0) @ np.abs(model.mass_matrix(0.0)).max(axis=0)
    assert traj.momentum_drift() <= 1e-9 * scale
    assert traj.momentum_drift() <= 1e-9 * abs(traj.momentum[0])


def test_adaptive_and_rk4_agree():
    model = machairas_quadruped()
    x0 = [0.0, 0.2, 0.5, -1.0]
    a = simulate(model, chirp, x0, 0.4, dt=5e-4)
    b = simulate(model, chirp, x0, 0.4, dt=5e-4, integrator="adaptive")
    np.testing.assert_allclose(a.t, b.t, atol=1e-15)
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    assert b.momentum_drift() < 1e-10


@pytest.mark.parametrize("integrator", ["rk4", "adaptive"])
def test_joint_limit_ends_the_run_at_the_stop_never_past_it(integrator):
    model = machairas_quadruped()
    stop = 0.5
    traj = simulate(model, lambda t, x: 4.0, [0, 0, 0, 0], 1.0, integrator=integrator,
                    events=[joint_limit(1, -stop, stop, name="tail stop")])
    assert traj.status is Status.EVENT
    assert traj.events[0].name == "tail stop"
    q = traj.state("q")
    assert np.all(q <= stop + 1e-12)
    assert q[-1] == pytest.approx(stop, abs=1e-9)
    assert traj.t[-1] == pytest.approx(traj.events[0].t)
    assert traj.t[-1] < 1.0
    assert "tail stop at t =" in traj.message


def test_non_terminal_event_is_reported_and_run_continues():
    model = machairas_quadruped()
    ev = Event("tail passes 0.2", lambda t, x: 0.2 - x[1], terminal=False, direction=-1)
    traj = simulate(model, lambda t, x: 1.0, [0, 0, 0, 0], 0.3, events=[ev])
    assert traj.status is Status.COMPLETED
    assert len(traj.events) == 1
    assert traj.events[0].x[1] == pytest.approx(0.2, abs=1e-9)


def test_zero_order_hold_samples_at_the_period():
    calls: list[float] = []

    def ctrl(t, x):
        calls.append(t)
        return np.floor(t / 0.01 + 1e-9)

    traj = simulate(machairas_quadruped(), ctrl, [0, 0, 0, 0], 0.05, dt=1e-3,
                    control_period=0.01)
    np.testing.assert_allclose(calls, [0.0, 0.01, 0.02, 0.03, 0.04, 0.05], atol=1e-12)
    held = traj.u[:, 0]
    assert held[5] == 0.0 and held[15] == 1.0 and held[-1] == 5.0


def test_control_period_must_be_a_whole_number_of_steps():
    with pytest.raises(InvalidParameterError, match=r"a whole multiple of dt = 0\.001 s"):
        simulate(machairas_quadruped(), lambda t, x: 0.0, [0, 0, 0, 0], 0.1, dt=1e-3,
                 control_period=2.5e-3)


@pytest.mark.parametrize("period", [None, 2e-3])
def test_recorded_input_is_the_applied_input(period):
    """A stateful controller is called once per sample; the record is what it returned."""
    count = [0]

    def ctrl(t, x):
        count[0] += 1
        return float(count[0])

    traj = simulate(machairas_quadruped(), ctrl, [0, 0, 0, 0], 0.01, dt=1e-3,
                    control_period=period)
    if period is None:  # four stages a step, the first shared with the record, plus the end
        assert count[0] == 4 * 10 + 1
        np.testing.assert_array_equal(traj.u[:, 0], 1 + 4 * np.arange(11))
    else:
        assert count[0] == 6
        np.testing.assert_array_equal(traj.u[::2, 0], np.arange(1, 7))


@pytest.mark.parametrize("integrator", ["rk4", "adaptive"])
def test_run_starting_on_its_stop_and_pushed_out_stops_at_once(integrator):
    traj = simulate(machairas_quadruped(), lambda t, x: 4.0, [0, 0.5, 0, 0], 0.3,
                    integrator=integrator, events=[joint_limit(1, -0.5, 0.5)])
    assert traj.status is Status.EVENT
    assert traj.t[-1] < 1e-9
    assert np.max(traj.state("q")) <= 0.5 + 1e-12


def test_controller_errors_are_not_swallowed():
    def broken(t, x):
        raise ValueError("controller bug")

    with pytest.raises(ValueError, match="controller bug"):
        simulate(machairas_quadruped(), broken, [0, 0, 0, 0], 0.1)


def test_initial_state_past_the_stop_is_infeasible():
    with pytest.raises(InfeasibleError, match="already violates"):
        simulate(machairas_quadruped(), lambda t, x: 0.0, [0, 0.9, 0, 0], 0.1,
                 events=[joint_limit(1, -0.5, 0.5)])


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"t_final": 0.0}, "t_final = 0.0 is invalid: must be > 0"),
    ({"dt": -1e-3}, "dt = -0.001"),
    ({"integrator": "euler"}, "integrator = 'euler'"),
    ({"x0": [0, 0, 0]}, "x0 = "),
    ({"x0": [0, 0, float("nan"), 0]}, "x0 = "),
])
def test_bad_arguments_raise_typed_errors(kwargs, match):
    args = {"x0": [0, 0, 0, 0], "t_final": 0.1}
    args.update(kwargs)
    with pytest.raises(InvalidParameterError, match=match):
        simulate(machairas_quadruped(), lambda t, x: 0.0, **args)


def test_controller_output_shape_is_checked():
    with pytest.raises(InvalidParameterError, match="controller output"):
        simulate(machairas_quadruped(), lambda t, x: [0.0, 1.0], [0, 0, 0, 0], 0.1)


def test_trajectory_table():
    traj = simulate(machairas_quadruped(), chirp, [0, 0, 0, 0], 0.05)
    df = traj.to_pandas()
    assert list(df.columns) == ["t", "theta", "q", "theta_dot", "q_dot", "tau", "momentum"]
    assert len(df) == 51
    assert df["tau"].iloc[10] == pytest.approx(chirp(df["t"].iloc[10], None))
    with pytest.raises(KeyError, match="no state 'phi'"):
        traj.state("phi")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_diverging_run_ends_as_failed_not_with_an_exception():
    model = machairas_quadruped()
    traj = simulate(model, lambda t, x: 1e200 * (1 + x[3] ** 2), [0, 0, 0, 0], 0.1)
    assert traj.status is Status.FAILED
    assert np.all(np.isfinite(traj.x))
    assert traj.message.startswith("integrator failed (")
    assert len(traj.u) == len(traj.t)

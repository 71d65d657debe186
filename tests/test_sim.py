"""Simulation core: momentum conservation, events at mechanical stops, integrators, errors."""

from __future__ import annotations

from dataclasses import dataclass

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
from reorient.sim.engine import Step
from reorient.sim.integrators import INTEGRATORS, RK4, Adaptive, Integrator
from reorient.sim.loop import PlantEngine, drive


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
    with pytest.raises(KeyError, match=r"^state = 'phi' is invalid: must be one of the states"):
        traj.state("phi")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_diverging_run_ends_as_failed_not_with_an_exception():
    model = machairas_quadruped()
    traj = simulate(model, lambda t, x: 1e200 * (1 + x[3] ** 2), [0, 0, 0, 0], 0.1)
    assert traj.status is Status.FAILED
    assert np.all(np.isfinite(traj.x))
    assert traj.message.startswith("integrator failed (")
    assert len(traj.u) == len(traj.t)


# --- the one drive loop: schedule, integrators as classes, the recorded input ------------

@pytest.mark.parametrize("integrator", ["rk4", "adaptive"])
def test_recorded_input_is_what_the_integrator_applied(integrator):
    """A controller with internal state (it latches to -1 once any stage reaches t = 4.5 ms):
    at every sample it is called once, and the record is that call's output, i.e. what the
    step's first stage applied. Calling it again after the run would record -1 throughout."""
    calls: list[tuple[float, np.ndarray, float]] = []
    latched = [False]

    def ctrl(t, x):
        latched[0] = latched[0] or t >= 4.5e-3
        u = -1.0 if latched[0] else 1.0
        calls.append((t, np.array(x), u))
        return u

    traj = simulate(machairas_quadruped(), ctrl, [0, 0.2, 0.5, -1.0], 0.01, dt=1e-3,
                    integrator=integrator)
    assert traj.status is Status.COMPLETED
    for tk, xk, uk in zip(traj.t, traj.x, traj.u[:, 0], strict=True):
        at_sample = [u for t, x, u in calls if t == tk and np.array_equal(x, xk)]
        assert at_sample == [uk]
    np.testing.assert_array_equal(traj.u[:5, 0], 1.0)  # the step that latched began at +1
    np.testing.assert_array_equal(traj.u[5:, 0], -1.0)


@pytest.mark.parametrize("integrator", ["rk4", "adaptive"])
@pytest.mark.parametrize(("t_final", "n"), [(0.0105, 11), (0.01, 10), (5e-4, 1), (1e-13, 1)])
def test_a_run_ends_exactly_at_t_final(integrator, t_final, n):
    """Samples ``k dt`` then ``t_final`` itself; the short last step is integrated (the end
    state is the one of a tight adaptive run), never skipped or stretched to a whole step."""
    model = machairas_quadruped()
    x0 = np.array([0.0, 0.2, 0.5, -1.0])
    traj = simulate(model, chirp, x0, t_final, dt=1e-3, integrator=integrator)
    assert traj.t[-1] == t_final and len(traj.t) == n + 1
    np.testing.assert_array_equal(traj.t[:-1], np.arange(n) * 1e-3)
    ref = simulate(model, chirp, x0, t_final, dt=t_final, integrator="adaptive", rtol=1e-13,
                   atol=1e-14)
    np.testing.assert_allclose(traj.x[-1], ref.x[-1], rtol=0, atol=1e-10)
    if t_final < 1e-9:  # one tiny step: x(t) = x0 + t f(x0, u(0)) to first order
        xdot = model.forward_dynamics(x0, np.array([chirp(0.0, x0)]))
        np.testing.assert_allclose(traj.x[-1], x0 + t_final * xdot, rtol=0, atol=1e-15)
        assert np.abs(traj.x[-1] - x0).max() > 0.0


def test_drive_on_a_plant_engine_is_simulate():
    model = machairas_quadruped()
    ev = [joint_limit(1, -0.5, 0.5)]
    a = simulate(model, lambda t, x: 4.0, [0, 0, 0, 0], 1.0, events=ev)
    b = drive(PlantEngine(model, RK4()), lambda t, x: 4.0, [0, 0, 0, 0], 1.0, events=ev)
    for field in ("t", "x", "u", "momentum"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.message == b.message and a.status is b.status is Status.EVENT


def test_integrators_are_found_by_name_or_given_as_instances():
    assert INTEGRATORS == {"rk4": RK4, "adaptive": Adaptive}
    model = machairas_quadruped()
    x0 = [0.0, 0.2, 0.5, -1.0]
    by_name = simulate(model, chirp, x0, 0.2, dt=0.05, integrator="adaptive", rtol=1e-13,
                       atol=1e-14)
    given = simulate(model, chirp, x0, 0.2, dt=0.05, integrator=Adaptive(rtol=1e-13, atol=1e-14))
    np.testing.assert_array_equal(by_name.x, given.x)
    loose = simulate(model, chirp, x0, 0.2, dt=0.05, integrator=Adaptive(rtol=1e-5, atol=1e-6))
    assert 1e-11 < np.abs(loose.x - given.x).max() < 1e-4  # the tolerances reach scipy
    with pytest.raises(InvalidParameterError, match="rtol = 0"):
        Adaptive(rtol=0.0)


@dataclass(frozen=True)
class Heun(Integrator):
    """A new method written to the contract: the explicit trapezoid (order 2)."""

    def step(self, rhs, t, x, h, events=(), normalize=lambda x: x):
        k1 = rhs(t, x)
        k2 = rhs(t + h, x + h * k1)
        return Step(normalize(x + h / 2 * (k1 + k2)))


@pytest.mark.parametrize(("integrator", "order"), [(Heun(), 2), (RK4(), 4)])
def test_a_new_integrator_plugs_in_and_converges_at_its_order(integrator, order):
    """Halving dt divides the global error by 2^order (against a tight adaptive run)."""
    model = machairas_quadruped()
    x0 = [0.0, 0.2, 0.5, -1.0]
    ref = simulate(model, chirp, x0, 0.2, dt=0.2, integrator="adaptive", rtol=1e-13, atol=1e-14)
    err = [np.abs(simulate(model, chirp, x0, 0.2, dt=dt, integrator=integrator).x[-1]
                  - ref.x[-1]).max() for dt in (4e-3, 2e-3)]
    assert err[0] / err[1] == pytest.approx(2.0**order, rel=0.15)


def test_adaptive_integrator_holds_a_sampled_input_like_rk4():
    """With a zero-order hold each segment sees a constant input: the adaptive run is the
    RK4 run without its truncation error, and conserves momentum to its tolerance."""
    model = machairas_quadruped()
    x0 = [0.1, 0.3, 0.8, -4.0]
    ctrl = lambda t, x: 3.0 * np.sin(25.0 * t) - 0.5 * x[3]  # noqa: E731
    a = simulate(model, ctrl, x0, 0.3, dt=1e-3, control_period=5e-3, integrator="adaptive")
    b = simulate(model, ctrl, x0, 0.3, dt=1e-4, control_period=5e-3)
    np.testing.assert_allclose(a.u[::10], b.u[::100], rtol=0, atol=1e-11)  # held samples
    assert np.all(np.diff(a.u[:, 0])[np.arange(300) % 5 != 4] == 0.0)  # held in between
    np.testing.assert_allclose(a.x, b.x[::10], rtol=0, atol=1e-11)
    assert a.momentum_drift() < 1e-10 * abs(a.momentum[0])


def test_a_trajectory_is_a_result_with_its_stop_in_text_and_json():
    import json

    model = machairas_quadruped()
    traj = simulate(model, lambda t, x: 2.0, [0, 0, 0, 0], 1.0,
                    events=[joint_limit(1, -1.2, 1.2, name="tail stop")])
    data = json.loads(json.dumps(traj.to_dict(), allow_nan=False))
    assert data["status"] == Status.EVENT.value and data["events"][0]["name"] == "tail stop"
    assert data["t"][-1] == pytest.approx(traj.t[-1], rel=0) and abs(data["x"][-1][1]) <= 1.2
    text = traj.summary()
    assert text.startswith("event:") and "tail stop" in text
    assert f"{traj.momentum_drift():.3g}" in text

"""Issue 14, simulation core: nothing silently wrong.

The momentum-drift guard (on by default), runs that end exactly at ``t_final``, the adaptive
integrator's typed refusals and honest failures, the shared validator's typed errors, and
validated joint stops. Each reproduction of the issue text is a test here.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reorient.errors
from reorient import simulate
from reorient._validate import finite, in_interval, nonnegative, positive, positive_array, real, real_array
from reorient.errors import DriftError, InvalidParameterError, InvalidTypeError, ReorientError
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.sim import Status, joint_limit
from reorient.sim.batch import rollout_batch
from reorient.sim.schedule import DEFAULT_DT, MAX_STEPS
from reorient.trajectory import DRIFT_TOL

ZERO4 = [0.0, 0.0, 0.0, 0.0]


def _still(t: float, x: np.ndarray) -> float:
    return 0.0


def _drift(model: PlanarTwoBody, x: np.ndarray) -> float:
    """The relative drift recomputed from the recorded states: the planar momentum
    ``H = m00 theta_dot + m01 q_dot`` (seed 001 eq. (1)) with ``m00 = locked_inertia(q)`` and
    ``m01 = -connection(q) m00``, over ``max(|H_0|, S, (|m00| + |m01|) RATE_FLOOR)`` (at q_0),
    ``S = max_k (|m00 theta_dot| + |m01 q_dot|)`` the momentum body and tail carry
    (reorient.trajectory's scale, at least their momentum at RATE_FLOOR)."""
    from reorient.trajectory import RATE_FLOOR

    m00 = model.locked_inertia(x[:, 1])
    body, tail = m00 * x[:, 2], -model.connection(x[:, 1]) * m00 * x[:, 3]
    h = body + tail
    unit = (m00[0] + abs(model.connection(x[0, 1]) * m00[0])) * RATE_FLOOR  # at q_0
    change = np.max(np.abs(h - h[0]))
    reference = max(abs(h[0]), np.max(np.abs(body) + np.abs(tail)), unit)
    return 0.0 if change == reference == 0.0 else float(change / reference)


# --- 1. the drift guard ----------------------------------------------------------------------

def test_fast_tail_spin_up_is_flagged_not_completed():
    # the reproduction: a tail spun up to ~3e4 rad/s at the default 1 ms step lost
    # its momentum and came back COMPLETED; the guard flags it, with the drift and a step
    m = machairas_quadruped()
    traj = simulate(m, lambda t, x: m.d11 * 2 * math.pi * 1e4 / 25 if t < 5 else 0.0, ZERO4, 10.0)
    assert traj.status is Status.INACCURATE and not traj.accurate
    assert traj.relative_drift() == pytest.approx(_drift(m, traj.x), rel=1e-9)
    assert traj.relative_drift() > 0.1  # of the momentum body and tail exchange, from rest
    # the order-4 estimate, as a whole fraction of the step: far below the re-run budget
    k = DEFAULT_DT / traj.suggested_dt
    assert k == pytest.approx(round(k), rel=1e-12) and traj.suggested_dt == pytest.approx(
        DEFAULT_DT * 0.8 * (DRIFT_TOL / traj.relative_drift()) ** 0.25, rel=1.0 / k)  # k whole
    assert traj.summary().startswith("INACCURATE: ")
    assert f"dt <= {traj.suggested_dt:.3g} s" in traj.summary() and "reached t_final" in traj.message


def test_the_drift_verdict_does_not_depend_on_the_mass_scale():
    # issue 26: against a 1 kg m^2/s floor the same relative error was INACCURATE at 1 kg and
    # COMPLETED at 1e-6 kg; the reference is now the momentum body and tail exchange, so both
    # runs (the same motion: every mass and the torque scaled by 1e-6) get the same verdict
    runs = []
    for scale in (1.0, 1e-6):
        m = PlanarTwoBody(10.0 * scale, 0.2 * scale, 1.0 * scale, 0.01 * scale, 0.1, 0.3)
        traj = simulate(m, lambda t, x, s=scale: s * 3.0 * math.sin(40.0 * t), ZERO4, 0.5, dt=4e-3)
        assert traj.relative_drift() == pytest.approx(_drift(m, traj.x), rel=1e-9)  # raw route
        runs.append(traj)
    big, small = runs
    np.testing.assert_allclose(small.x, big.x, rtol=1e-9, atol=1e-12)
    assert big.status is small.status is Status.INACCURATE
    assert small.relative_drift() == pytest.approx(big.relative_drift(), rel=1e-6)
    assert small.drift_floor == pytest.approx(1e-6 * big.drift_floor, rel=1e-9)


def test_a_run_at_rest_is_judged_against_its_slowest_motion_not_its_round_off():
    # a body held at rest (zero torque, zero rates) drifts only by round-off; against the
    # round-off of its own rates that was a relative drift of about 1 (the biped's "hold"
    # flight came out INACCURATE); the scale is at least each velocity alone at RATE_FLOOR
    from reorient.trajectory import RATE_FLOOR, momentum_scale

    m = PlanarTwoBody(10.0, 0.2, 1.0, 0.01, 0.1, 0.3)
    x = np.array([[0.3, 0.2, 1e-17, -1e-17]])  # round-off rates
    unit = sum(abs(float(m.momentum(np.array([0.3, 0.2, *v])))) for v in ((RATE_FLOOR, 0.0),
                                                                          (0.0, RATE_FLOOR)))
    assert momentum_scale(m.momentum, x, m.state_names) == pytest.approx(unit, rel=1e-12)
    traj = simulate(m, lambda t, x: 1e-18 * math.sin(t), np.array([0.3, 0.2, 0.0, 0.0]), 0.5,
                    dt=4e-3)
    assert traj.status is Status.COMPLETED and traj.relative_drift() < DRIFT_TOL


def test_on_drift_raise_carries_the_flagged_run():
    m = machairas_quadruped()
    with pytest.raises(DriftError, match="relative drift") as info:
        simulate(m, lambda t, x: m.d11 * 2 * math.pi * 400, ZERO4, 0.2, dt=1e-3, on_drift="raise")
    assert isinstance(info.value, ReorientError) and info.value.trajectory.status is Status.INACCURATE


def _wiggle(A: float, w: float):
    return lambda t, x: A * math.sin(w * t)


def test_default_step_is_refined_until_the_drift_meets_the_tolerance():
    # at 1 ms this run drifts 4e-8; the default step re-runs it at dt / 4 (the order-4
    # estimate) and the refined run meets 1e-9; its end state agrees with DOP853 (a second
    # solver) to its own accuracy, and an explicit dt is only flagged, never re-run
    m = machairas_quadruped()
    x0 = [0.0, 0.3, 0.5, 0.0]
    coarse = simulate(m, _wiggle(20.0, 60.0), x0, 1.0, dt=DEFAULT_DT)
    assert coarse.status is Status.INACCURATE and np.allclose(np.diff(coarse.t), DEFAULT_DT)
    auto = simulate(m, _wiggle(20.0, 60.0), x0, 1.0)
    assert auto.status is Status.COMPLETED and auto.accurate and _drift(m, auto.x) <= DRIFT_TOL
    assert np.allclose(np.diff(auto.t), coarse.suggested_dt, rtol=1e-9, atol=0)
    ref = simulate(m, _wiggle(20.0, 60.0), x0, 1.0, dt=0.01, integrator="adaptive")
    assert np.allclose(auto.final_state, ref.final_state, atol=1e-8)


def test_a_run_that_meets_the_tolerance_keeps_its_step_and_its_status():
    m = machairas_quadruped()
    traj = simulate(m, _wiggle(5.0, 20.0), [0.0, 0.3, 0.5, 0.0], 1.0)
    assert traj.status is Status.COMPLETED and len(traj.t) == 1001 and traj.drift_tol == DRIFT_TOL
    assert traj.suggested_dt is None and traj.summary().startswith("completed: ")


def test_drift_tolerance_is_configurable_and_validated():
    m = machairas_quadruped()
    ctrl = _wiggle(20.0, 60.0)
    loose = simulate(m, ctrl, [0.0, 0.3, 0.5, 0.0], 0.5, dt=1e-3, drift_tol=1e-6)
    assert loose.status is Status.COMPLETED and loose.drift_tol == 1e-6
    off = simulate(m, ctrl, [0.0, 0.3, 0.5, 0.0], 0.5, dt=1e-2, drift_tol=math.inf)
    assert off.status is Status.COMPLETED
    for bad in (0.0, -1e-9, math.nan, "1e-9", None, True):
        with pytest.raises(InvalidParameterError, match="drift_tol"):
            simulate(m, ctrl, ZERO4, 0.1, drift_tol=bad)
    with pytest.raises(InvalidParameterError, match="on_drift"):
        simulate(m, ctrl, ZERO4, 0.1, on_drift="ignore")


def test_the_drift_of_a_terminal_event_run_is_held_too():
    # a run stopped by a terminal stop is judged as well, and still says it was stopped
    m = machairas_quadruped()
    traj = simulate(m, lambda t, x: 40.0, ZERO4, 1.0, dt=5e-2, events=(joint_limit(1, -1.0, 1.0),))
    assert traj.status is Status.INACCURATE and "stopped by a terminal event" in traj.message
    assert traj.events and abs(traj.x[-1, 1] - 1.0) < 1e-9


class _Pendulum:
    """A pendulum under gravity: its 'momentum' about the pivot is not conserved."""

    state_names = ("a", "a_dot")
    input_names = ("tau",)
    momentum_conserved = False

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.array([x[1], -9.81 * math.sin(x[0]) + u[0]])

    def momentum(self, x: np.ndarray) -> float:
        return float(x[1])


def test_a_plant_with_external_torques_is_not_held_to_the_guard():
    traj = simulate(_Pendulum(), _still, [1.0, 0.0], 1.0, dt=1e-2)
    assert traj.status is Status.COMPLETED and traj.drift_tol == math.inf
    assert traj.momentum_drift() > 1.0  # the gravity torque changed it, as it should


def _planar_runs():
    return st.tuples(
        st.floats(5.0, 50.0), st.floats(0.5, 5.0), st.floats(0.2, 3.0),  # m0, I0, m1
        st.floats(0.0, 0.5), st.floats(0.1, 0.6),                         # r, l
        st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2),           # theta, q
        st.lists(st.floats(-5.0, 5.0), min_size=2, max_size=2),           # rates
        st.floats(0.0, 30.0), st.floats(0.0, 80.0))                       # torque amplitude, rad/s


@settings(max_examples=40, deadline=None, derandomize=True)
@given(_planar_runs())
def test_property_random_planar_runs_meet_the_tolerance_or_are_flagged(case):
    # over random valid planar runs at the 1 ms step: the drift recomputed from the recorded
    # states is under the tolerance, or the guard fired (and the default step's answer is
    # then accurate or still flagged, never silently wrong)
    m0, I0, m1, r, l, q, v, A, w = case
    m = PlanarTwoBody.point_mass_tail(m0, I0, m1, r, l)
    x0 = [*q, *v]
    traj = simulate(m, _wiggle(A, w), x0, 0.3, dt=1e-3)
    assert (_drift(m, traj.x) > DRIFT_TOL) == (traj.status is Status.INACCURATE)
    auto = simulate(m, _wiggle(A, w), x0, 0.3)
    assert _drift(m, auto.x) <= DRIFT_TOL or auto.status is Status.INACCURATE


@settings(max_examples=6, deadline=None, derandomize=True)
@given(st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2), st.floats(0.0, 2.0),
       st.floats(-1.0, 1.0))
def test_property_random_spatial_runs_meet_the_tolerance_or_are_flagged(rates, spin, torque):
    # the two-axis tail (Pinocchio ABA, a 3-vector momentum): |H_k - H_0| recomputed through
    # the reduced model's H^B = A omega + B phi_dot (seed 000 eq. 11) rotated to world axes
    from reorient.robot.tail2 import TwoAxisTailParams, two_axis_tail
    from reorient.rotations import quat_to_matrix

    plant = two_axis_tail(TwoAxisTailParams()).plant()
    x0 = plant.initial_state(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(2), np.array(rates))
    x0[plant.layout.slice("omega")] = [0.0, 0.0, spin]
    traj = simulate(plant, lambda t, x: np.array([torque, -torque]), x0, 0.05, dt=1e-3)
    quat, phi, omega, rate = plant.layout.split(traj.x)
    h, gross = [], []
    for qk, pk, wk, rk in zip(quat, phi, omega, rate, strict=True):
        M = plant.reduced.mass_matrix(pk)
        h.append(quat_to_matrix(qk) @ (M[:3, :3] @ wk + M[:3, 3:] @ rk))
        # the scale: what each body rate and joint rate carries alone (the norm is frame-free)
        gross.append(sum(np.linalg.norm(M[:3, j] * v) for j, v in enumerate([*wk, *rk])))
    M0 = plant.reduced.mass_matrix(phi[0])
    unit = sum(np.linalg.norm(M0[:3, j]) for j in range(M0.shape[1]))  # every rate at 1
    h = np.array(h)
    change = np.max(np.linalg.norm(h - h[0], axis=1))
    reference = max(np.linalg.norm(h[0]), max(gross), unit)
    drift = 0.0 if change == reference == 0.0 else change / reference
    assert (drift > DRIFT_TOL) == (traj.status is Status.INACCURATE)


# --- 2. a run ends exactly at t_final ----------------------------------------------------------

def test_tiny_and_huge_steps_end_exactly_at_t_final():
    m = machairas_quadruped()
    tiny = simulate(m, _still, ZERO4, 1e-12)
    assert tiny.t.tolist() == [0.0, 1e-12] and tiny.status is Status.COMPLETED
    big = simulate(m, _still, ZERO4, 1.0, dt=2e9)
    assert big.t.tolist() == [0.0, 1.0]
    odd = simulate(m, _wiggle(5.0, 20.0), [0.0, 0.3, 0.5, 0.0], 0.0105, dt=1e-3)
    assert odd.t[-1] == 0.0105 and len(odd.t) == 12 and odd.t[-1] - odd.t[-2] == pytest.approx(5e-4)


def test_adaptive_integrator_returns_its_samples_and_agrees_with_rk4():
    m = machairas_quadruped()
    x0 = [0.0, 0.3, 0.5, 0.0]
    ad = simulate(m, _wiggle(5.0, 20.0), x0, 0.5, dt=1e-2, integrator="adaptive")
    assert len(ad.t) == 51 and ad.t[-1] == 0.5 and ad.status is Status.COMPLETED
    rk = simulate(m, _wiggle(5.0, 20.0), x0, 0.5, dt=1e-4)
    assert np.allclose(ad.final_state, rk.final_state, atol=1e-9)


def test_rollout_batch_ends_at_t_final_like_simulate():
    m = machairas_quadruped()
    X = np.array([[0.0, 0.3, 0.5, 0.0], [0.1, -0.2, 0.0, 1.0]])
    b = rollout_batch(m, lambda t, X: 3.0 * np.sin(20.0 * t) * np.ones(len(X)), X, 0.0105)
    assert b.t[-1] == 0.0105
    for i, x0 in enumerate(X):
        one = simulate(m, _wiggle(3.0, 20.0), x0, 0.0105, dt=DEFAULT_DT)
        assert np.allclose(b.final_states[i], one.final_state, atol=1e-13)
        assert b.relative_drift()[i] == pytest.approx(one.relative_drift(), abs=1e-15)


@pytest.mark.parametrize("t_final", [1e300, math.inf, MAX_STEPS * DEFAULT_DT * 2])
def test_too_long_a_run_is_a_typed_error_before_any_memory(t_final):
    with pytest.raises(InvalidParameterError) as info:
        simulate(machairas_quadruped(), _still, ZERO4, t_final)
    assert info.value.field == "t_final"
    with pytest.raises(InvalidParameterError, match="t_final"):
        rollout_batch(machairas_quadruped(), lambda t, X: 0.0, np.zeros((2, 4)), t_final)


# --- 3. the adaptive integrator ------------------------------------------------------------------

@pytest.mark.parametrize(("field", "value"), [("atol", 0.0), ("atol", math.nan), ("rtol", math.nan),
                                              ("rtol", 0.0), ("rtol", -1e-9), ("atol", math.inf),
                                              ("rtol", "1e-9")])
def test_adaptive_tolerances_are_refused_with_typed_errors(field, value):
    with pytest.raises(InvalidParameterError) as info:
        simulate(machairas_quadruped(), _still, ZERO4, 0.01, integrator="adaptive", **{field: value})
    assert info.value.field == field


@pytest.mark.parametrize("integrator", ["rk4", "adaptive"])
@pytest.mark.parametrize("control_period", [None, 2e-3])
def test_nan_controller_output_is_a_failed_run_with_a_message(integrator, control_period):
    traj = simulate(machairas_quadruped(), lambda t, x: math.nan if t > 0.004 else 0.0, ZERO4, 0.01,
                    dt=1e-3, integrator=integrator, control_period=control_period)
    assert traj.status is Status.FAILED and "non-finite" in traj.message
    assert traj.t[-1] < 0.01 and np.all(np.isfinite(traj.x))
    now = simulate(machairas_quadruped(), lambda t, x: math.nan, ZERO4, 0.01, integrator=integrator)
    assert now.status is Status.FAILED and "controller output" in now.message


# --- 4. the shared validator ---------------------------------------------------------------------

BAD_SCALARS = ["1", None, [1.0], (1.0,), 1 + 0j, complex(1, 1), np.array([1.0, 2.0]), np.array([1.0]),
               True, np.bool_(False), object()]


@pytest.mark.parametrize("value", BAD_SCALARS, ids=lambda v: type(v).__name__ + "-" + str(v)[:12]
                         if type(v) is not object else "object")
@pytest.mark.parametrize("check", [real, finite, positive, nonnegative,
                                   lambda f, v: in_interval(f, v, 0.0, 2.0)])
def test_scalar_checks_raise_typed_errors_naming_the_field(check, value):
    with pytest.raises(InvalidTypeError) as info:
        check("mass", value)
    assert info.value.field == "mass" and isinstance(info.value, ReorientError | TypeError)


@pytest.mark.parametrize("value", [np.float32(1.5), np.int64(2), 3, 0.25, np.array(0.5)], ids=repr)
def test_scalar_checks_return_the_validated_float(value):
    v = positive("mass", value)
    assert type(v) is float and v == float(value)


@pytest.mark.parametrize("value", [[0, 1j, 0, 0], np.array([0, 1j, 0, 0]), ["0", "1"], [None, 1.0],
                                   [[1.0], [1.0, 2.0]], "0000", [True, False]], ids=repr)
def test_real_arrays_refuse_complex_text_objects_and_ragged_input(value):
    with pytest.raises(InvalidTypeError, match="x0"):
        real_array("x0", value)


def test_complex_initial_state_is_refused_never_truncated():
    with pytest.raises(InvalidTypeError, match="x0"):
        simulate(machairas_quadruped(), _still, np.array([0, 1j, 0, 0]), 0.01)
    with pytest.raises(InvalidTypeError, match="x0"):
        rollout_batch(machairas_quadruped(), lambda t, X: 0.0, np.zeros((2, 4)) * 1j, 0.01)
    with pytest.raises(InvalidParameterError, match="x0"):
        simulate(machairas_quadruped(), _still, [0.0, 0.0, 0.0], 0.01)


def test_array_checks_and_constructors_use_the_validator():
    assert positive_array("m", [1, 2]).dtype == float
    with pytest.raises(InvalidTypeError):
        positive_array("m", [1 + 1j])
    for bad in ("30", True, None, 30 + 0j):
        with pytest.raises(InvalidTypeError, match="body_mass"):
            PlanarTwoBody(bad, 2.0, 1.5, 0.0, 0.4, 0.4)
    m = PlanarTwoBody(np.int64(30), np.float32(2.0), 1.5, 0, 0.4, 0.4)
    assert type(m.body_mass) is float and type(m.hinge_offset) is float


@pytest.mark.parametrize("kwargs", [{"t_final": "1"}, {"t_final": None}, {"t_final": True},
                                    {"dt": [1e-3]}, {"dt": 1e-3 + 0j}, {"control_period": "0.01"}])
def test_simulate_arguments_raise_typed_errors(kwargs):
    args = {"t_final": 0.01, **kwargs}
    with pytest.raises(InvalidTypeError) as info:
        simulate(machairas_quadruped(), _still, ZERO4, **args)
    assert info.value.field == next(iter(kwargs))


def test_every_error_class_derives_from_reorient_error():
    classes = [c for _, c in inspect.getmembers(reorient.errors, inspect.isclass)
               if issubclass(c, BaseException)]
    assert len(classes) >= 7
    assert all(issubclass(c, ReorientError) for c in classes)
    assert issubclass(InvalidTypeError, TypeError) and issubclass(InvalidTypeError, InvalidParameterError)


# --- 5. joint stops -------------------------------------------------------------------------------

@pytest.mark.parametrize(("args", "kwargs", "field"), [
    ((-1, -1.2, 1.2), {}, "joint_limit.index"),
    ((1.0, -1.2, 1.2), {}, "joint_limit.index"),
    ((True, -1.2, 1.2), {}, "joint_limit.index"),
    ((1, math.nan, 1.2), {}, "joint_limit.lower"),
    ((1, -1.2, math.nan), {}, "joint_limit.lower"),
    ((1, 1.2, -1.2), {}, "joint_limit.lower"),
    ((1, "-1", 1.2), {}, "joint_limit.lower"),
    ((1, -1.2, 1.2), {"terminal": None}, "joint_limit.terminal"),
    ((1, -1.2, 1.2), {"terminal": 1}, "joint_limit.terminal"),
    ((1, -1.2, 1.2), {"name": 3}, "joint_limit.name"),
])
def test_joint_limit_validates_index_bounds_and_flags(args, kwargs, field):
    with pytest.raises(InvalidParameterError) as info:
        joint_limit(*args, **kwargs)
    assert info.value.field == field


def test_joint_limit_index_is_checked_against_the_state_when_the_run_starts():
    with pytest.raises(InvalidParameterError, match="index"):
        simulate(machairas_quadruped(), _still, ZERO4, 0.01, events=(joint_limit(4, -1.0, 1.0),))
    with pytest.raises(InvalidTypeError, match="events"):
        simulate(machairas_quadruped(), _still, ZERO4, 0.01, events=(lambda t, x: 1.0,))


def test_a_one_sided_stop_stops_the_tail_at_its_bound():
    m = machairas_quadruped()
    traj = simulate(m, lambda t, x: 2.0, ZERO4, 1.0, events=(joint_limit(1, -math.inf, 0.5),))
    assert traj.status is Status.EVENT and abs(traj.x[-1, 1] - 0.5) < 1e-9


@pytest.mark.parametrize("output", [1j, np.array([0.5 + 0j]), True, "1.0", None], ids=repr)
def test_a_complex_or_non_numeric_controller_output_is_refused(output):
    with pytest.raises(InvalidTypeError, match="controller output"):
        simulate(machairas_quadruped(), lambda t, x: output, ZERO4, 0.01, dt=1e-3)

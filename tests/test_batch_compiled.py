"""Compiled batch rollouts equal ``simulate`` row by row, for every library controller.

The oracle is the Python path itself: :func:`reorient.simulate` of each row (math-module
floats, the controllers' own ``__call__``), the numpy batch path (the batch-aware controllers
behind a plain function), and the run reports (:func:`motor_peaks`, :meth:`MotorLimited.saturation`,
:func:`relative_drift`) computed from those trajectories.
"""

from __future__ import annotations

import numpy as np
import pytest

from reorient import InvalidParameterError, simulate
from reorient.control import BodyAngleController, Quintic, TailAngleController, motor_peaks
from reorient.control.motor_limits import MotorLimited
from reorient.control.switched import (
    BodyPD,
    EventSwitchedBangBang,
    TimeSwitchedBangBang,
    saturated_pd,
)
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.sim import batch_kernels as K
from reorient.sim.batch import compile_controller, rollout_batch, rollout_metrics

MOTOR = Motor.from_output(6.0, 25.0, current_limit=0.8)
T_FINAL = 0.25


def _laws(model: PlanarTwoBody) -> dict[str, object]:
    stroke = Quintic.rest_to_rest(0.2, -0.5, 0.6)
    turn = Quintic.rest_to_rest(0.2, 0.0, 0.15)
    return {
        "pd": BodyPD(30.0, 6.0, 0.3),
        "saturated_pd": saturated_pd(MOTOR, 300.0, 20.0, 0.4),
        "time_bang": TimeSwitchedBangBang(MOTOR, 0.08, direction=-1.0),
        "event_bang": EventSwitchedBangBang(MOTOR, 0.05),
        "tail": TailAngleController(model, stroke, 400.0, 40.0),
        "tail_limited": MotorLimited(TailAngleController(model, stroke, 400.0, 40.0), MOTOR),
        "body": BodyAngleController(model, turn, 400.0, 40.0, h0=0.01),
    }


@pytest.fixture(scope="module")
def model() -> PlanarTwoBody:
    return machairas_quadruped()


@pytest.fixture(scope="module")
def starts() -> np.ndarray:
    X0 = np.random.default_rng(13).uniform(-0.3, 0.3, (5, 4))
    X0[:, 1] = np.random.default_rng(14).uniform(-0.6, 0.6, 5)
    return X0


@pytest.mark.parametrize("name", list(_laws(machairas_quadruped())))
def test_compiled_rollout_is_simulate_for_every_controller(model, starts, name):
    law = _laws(model)[name]
    X0 = starts
    if name == "body":  # the body law needs the run's own momentum h0 in every row
        X0 = starts.copy()
        X0[:, [0, 2]] = 0.0
        X0[:, 3] = 0.01 / model.mass_matrix(X0[:, 1])[:, 0, 1]  # eq. (1) at theta_dot = 0
    assert compile_controller(law, len(X0)) is not None
    batch = rollout_batch(model, law, X0, T_FINAL)
    numpy_path = rollout_batch(model, lambda t, X: law(t, X), X0, T_FINAL)  # batch-aware law
    assert batch.x.shape == numpy_path.x.shape == (251, 5, 4)
    np.testing.assert_allclose(batch.x, numpy_path.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch.u, numpy_path.u, rtol=0, atol=1e-12)
    for i in range(len(X0)):
        single = simulate(model, law, X0[i], T_FINAL, dt=1e-3)
        np.testing.assert_array_equal(batch.t, single.t)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.u[:, i], single.u, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.momentum[:, i], single.momentum, rtol=0, atol=1e-12)


def test_four_systems_are_not_mixed(model, starts):
    """N = 4 used to index x[3] of the whole batch: each row must be its own run."""
    law = saturated_pd(MOTOR, 300.0, 20.0, 0.4)
    batch = rollout_batch(model, law, starts[:4], 0.1)
    for i in range(4):
        np.testing.assert_allclose(batch.x[:, i], simulate(model, law, starts[i], 0.1, dt=1e-3).x,
                                   rtol=0, atol=1e-12)


def test_batch_aware_controllers_give_each_row_its_single_value(model, starts):
    for name, law in _laws(model).items():
        U = np.asarray(law(0.07, starts))
        assert U.shape == (5,), name
        for i in range(5):
            np.testing.assert_allclose(U[i], np.asarray(law(0.07, starts[i]))[0], rtol=0,
                                       atol=1e-12, err_msg=name)


def test_kernel_controller_equals_the_python_law(model, starts):
    for name, law in _laws(model).items():
        c = compile_controller(law, 1)
        for x in starts:
            applied = K.control(c.kind, c.limited, c.P[0], c.M[0], 0.07, *x, np.cos(x[1]),
                                np.sin(x[1]))[1]
            assert applied == pytest.approx(float(np.asarray(law(0.07, x))[0]), abs=1e-12), name


def test_metrics_equal_the_run_reports(model, starts):
    law = saturated_pd(MOTOR, 300.0, 20.0, 0.4)
    stops = (-0.7, 0.7)
    m = rollout_metrics(model, law, starts, 0.6, stops=stops, rest_rate=1e-2)
    for i, x0 in enumerate(starts):
        run = simulate(model, law, x0, 0.6, dt=1e-3)
        peaks, sat = motor_peaks(run), law.saturation(run)
        np.testing.assert_allclose(m.final[i], run.x[-1], rtol=0, atol=1e-12)
        assert m.peak_torque[i] == pytest.approx(peaks.peak_torque, abs=1e-12)
        assert m.peak_speed[i] == pytest.approx(peaks.peak_speed, abs=1e-12)
        assert m.peak_power[i] == pytest.approx(peaks.peak_power, abs=1e-12)
        assert m.saturated_time[i] == pytest.approx(sat.duration, abs=1e-12)
        assert m.saturation_fraction[i] == pytest.approx(sat.fraction, abs=1e-12)
        assert m.momentum_drift[i] == pytest.approx(run.relative_drift(), abs=1e-15)
        moving = np.flatnonzero(np.abs(run.state("theta_dot")) > 1e-2)
        first_rest = moving[-1] + 1 if len(moving) else 0
        if first_rest < len(run.t):
            assert m.rest_time[i] == run.t[first_rest]
        else:
            assert np.isnan(m.rest_time[i])
        q = run.state("q")
        beyond = np.flatnonzero((q < stops[0]) | (q > stops[1]))
        if len(beyond):
            assert m.stop_time[i] == run.t[beyond[0]]
        else:
            assert np.isnan(m.stop_time[i])
    assert m.saturated_time.max() > 0.0  # the band was met
    # physics: internal torque only, so momentum (eq. 1) is conserved to the RK4 error
    assert m.momentum_drift.max() < 1e-8
    table = m.to_pandas()
    assert len(table) == 5 and "peak_power" in table


def test_one_model_and_one_controller_per_row(starts):
    models = [PlanarTwoBody(30.0, 2.0, m1, 0.0, 0.4, 0.4) for m1 in (0.5, 1.0, 1.5, 2.0, 3.0)]
    laws = [saturated_pd(MOTOR.with_gear_ratio(g), 300.0, 20.0, 0.4) for g in (1, 2, 3, 4, 5)]
    m = rollout_metrics(models, laws, starts, 0.1, record=True)
    for i in range(5):
        single = simulate(models[i], laws[i], starts[i], 0.1, dt=1e-3)
        np.testing.assert_allclose(m.rollout.x[:, i], single.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(m.final[i], single.x[-1], rtol=0, atol=1e-12)


def test_bad_input_is_refused(model, starts):
    with pytest.raises(InvalidParameterError, match="controller"):
        rollout_metrics(model, lambda t, x: 0.0, starts, 0.1)
    with pytest.raises(InvalidParameterError, match="stops"):
        rollout_metrics(model, BodyPD(1.0, 1.0, 0.0), starts, 0.1, stops=(1.0, -1.0))
    with pytest.raises(InvalidParameterError, match="models"):
        rollout_metrics([model] * 2, BodyPD(1.0, 1.0, 0.0), starts, 0.1)
    # mixed kinds are not one kernel: the numpy path takes them
    assert compile_controller([BodyPD(1.0, 1.0, 0.0), TimeSwitchedBangBang(MOTOR, 0.1)], 2) is None


@pytest.mark.parametrize("name", ["tail_limited", "body", "event_bang"])
def test_compiled_rollout_with_a_motor_rotor_is_simulate(starts, name):
    """The rotor's G J_r and G^2 J_r reach the compiled plant and the compiled reduced laws
    (eqs. (9), (11)) as in PlanarTwoBody itself."""
    rotor = Motor(0.05, 600.0, 40.0, rotor_inertia=2e-4)  # G^2 J_r = 0.32 kg m^2
    model = machairas_quadruped().with_rotor(rotor)
    assert model.m11 > 1.5 * model.d11
    law = _laws(model)[name]
    X0 = starts.copy()
    if name == "body":
        X0[:, [0, 2]] = 0.0
        X0[:, 3] = 0.01 / model.mass_matrix(X0[:, 1])[:, 0, 1]
    batch = rollout_batch(model, law, X0, T_FINAL)
    for i in range(len(X0)):
        single = simulate(model, law, X0[i], T_FINAL, dt=1e-3)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.momentum[:, i], single.momentum, rtol=0, atol=1e-12)
    rotorless = rollout_batch(machairas_quadruped(), _laws(machairas_quadruped())[name], X0, T_FINAL)
    assert np.max(np.abs(rotorless.x - batch.x)) > 1e-3  # the rotor changes the motion

"""The wheeled biped's jump in MuJoCo with contact: takeoff plan within the motor limits,
ballistic flight, landing upright with and without the flight correction, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reorient.control.balance import BalanceController
from reorient.errors import InvalidParameterError
from reorient.models.biped import BipedParams, FlightModel, WheelParams
from reorient.models.biped_ground import RollingStance, upright_posture
from reorient.scenarios import biped_jump
from reorient.scenarios.biped import default_motors
from reorient.scenarios.biped_ground import TORQUE_MARGIN, jump_motors, plan_takeoff

P, W = BipedParams.default(), WheelParams.default()
MODEL = RollingStance(P, W)


@pytest.fixture(scope="module")
def jumps():
    return {fc: biped_jump(height=0.3, initial_pitch_rate=0.0, flight_control=fc)
            for fc in (True, False)}


def test_takeoff_plan_is_within_the_motor_limits_and_leaves_no_spin():
    motors = jump_motors()
    plan = plan_takeoff(MODEL, motors, 0.3)
    assert plan.predicted_apex == pytest.approx(0.3, abs=0.01)
    assert abs(plan.liftoff_momentum) < 1e-6
    ctrl = BalanceController(MODEL, upright_posture(P, plan.stroke.start), motors,
                             stroke=plan.stroke)
    for t in np.linspace(0.0, plan.liftoff_time, 25):
        _, s_dot, tau = ctrl.reference(float(t))
        for m, torque, speed in zip(motors, tau, s_dot[1:], strict=True):
            lo, hi = m.torque_bounds(speed)
            assert TORQUE_MARGIN * lo - 1e-9 <= torque <= TORQUE_MARGIN * hi + 1e-9


def test_jump_lands_upright_and_the_flight_correction_reduces_the_touchdown_error(jumps):
    on, off = jumps[True], jumps[False]
    for res in (on, off):
        assert res.landed_upright
        assert res.apex_height == pytest.approx(0.3, abs=0.03)
        assert list(res.phases) == ["takeoff", "flight", "landing", "balance"]
    assert abs(on.touchdown_pitch_error) < abs(off.touchdown_pitch_error)
    assert abs(on.touchdown_pitch_error) < math.radians(3.0)


def test_flight_is_ballistic_with_its_angular_momentum_conserved(jumps):
    """Between liftoff and touchdown MuJoCo's CoM falls at g and the angular momentum about
    the CoM (the centroidal map) stays put: no contact acts in flight."""
    res = jumps[True]
    fm = FlightModel(P, W)
    t = res.trajectory.t
    start, end = res.phases["flight"] + 0.02, res.phases["landing"] - 0.02
    flight = res.trajectory.x[(t > start) & (t < end)]
    dt = t[1] - t[0]
    com_y = np.array([MODEL.center_of_mass(x)[1] for x in flight])
    accel = np.diff(com_y, 2) / dt**2
    np.testing.assert_allclose(accel, -fm.gravity, rtol=1e-3)
    momentum = np.array([fm.momentum(x) for x in flight])
    assert np.ptp(momentum) < 1e-6


def test_flight_correction_lands_from_a_takeoff_disturbance_that_otherwise_fails():
    on = biped_jump(0.3, initial_pitch_rate=0.5, flight_control=True)
    off = biped_jump(0.3, initial_pitch_rate=0.5, flight_control=False)
    assert on.landed_upright and not off.landed_upright
    assert abs(on.touchdown_pitch_error) < math.radians(2.0)
    assert abs(off.touchdown_pitch_error) > math.radians(10.0)


def test_unreachable_apex_and_bad_postures_name_the_field():
    with pytest.raises(InvalidParameterError, match="reachable apex") as err:
        biped_jump(height=1.0)
    assert err.value.field == "height"
    with pytest.raises(InvalidParameterError) as err:
        biped_jump(height=0.05, motors=default_motors())  # a 17 N m knee cannot hold the crouch
    assert err.value.field in ("height", "motors")
    with pytest.raises(InvalidParameterError) as err:
        biped_jump(crouch_knee=2.6)
    assert err.value.field == "crouch_knee"
    with pytest.raises(InvalidParameterError) as err:
        biped_jump(friction=0.0)
    assert err.value.field == "friction"

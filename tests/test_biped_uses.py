"""Seed 003 biped in use: stance (computed torque on a rolling base) and flight correction."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import quad, simpson

from reorient.errors import InvalidParameterError
from reorient.models.biped import (
    G_EARTH,
    BipedParams,
    RollingBase,
    WheelParams,
    centroidal_momentum_map,
)
from reorient.motor import Motor
from reorient.scenarios.biped import (
    DEFAULT_POSTURE,
    FlightCorrection,
    default_motors,
    flight_correction,
    stance_demo,
)
from support import pinocchio_model


@pytest.fixture(scope="module")
def flight() -> FlightCorrection:
    return flight_correction(0.4)


@pytest.fixture(scope="module")
def flight_tumbling() -> FlightCorrection:
    return flight_correction(0.3, initial_momentum=0.5)


def composite_inertia(p: BipedParams, w: WheelParams, q: np.ndarray) -> float:
    """Rigid-robot pitch inertia about the system CoM, by parallel axes (written out anew)."""
    phi = np.cumsum(q)
    u = np.column_stack([-np.sin(phi), np.cos(phi)])
    knee, hip = p.l1 * u[0], p.l1 * u[0] + p.l2 * u[1]
    points = np.array([[0.0, 0.0], p.x1c * u[0], knee + p.x2c * u[1], hip + p.l3 * u[2]])
    masses = np.array([w.mass, p.m1, p.m2, p.m3])
    com = masses @ points / masses.sum()
    return float(w.inertia + p.I1 + p.I2 + p.I3 + masses @ np.sum((points - com) ** 2, axis=1))


# ---------------------------------------------------------------------------------------
# stance


def test_rolling_base_kinematics_integrate_consistently() -> None:
    """Position is the integral of speed, speed of acceleration; theta0 = -x / r."""
    base = RollingBase(0.1, speed=1.5, accel=1.5, decel=2.5, cruise=0.5)
    breaks = list(base.phases)
    for t in (0.3, 1.2, 2.2, 2.9, base.duration + 0.2):
        x, v, _ = base.kinematics(t)
        pts = [b for b in breaks if b < t]
        assert x == pytest.approx(quad(lambda s: base.kinematics(s)[1], 0, t, points=pts,
                                       limit=200)[0], abs=1e-10)
        assert v == pytest.approx(quad(lambda s: base.kinematics(s)[2], 0, t, points=pts,
                                       limit=200)[0], abs=1e-10)
        theta0, theta0_dot, a = base(t)
        assert theta0 == pytest.approx(-x / 0.1) and theta0_dot == pytest.approx(-v / 0.1)
        assert a[1] == G_EARTH
    with pytest.raises(InvalidParameterError, match=r"decel = 0\.0 is invalid: must be > 0"):
        RollingBase(0.1, decel=0.0)


def test_stance_with_ample_motors_holds_torso_and_torques_match_pinocchio() -> None:
    """Unsaturated computed torque tracks exactly; the torques it applies are Pinocchio's
    RNEA along the reference motion (base rolling, links at fixed pitch)."""
    strong = Motor.from_output(1e4, 1e4)
    res = stance_demo(motors=(strong, strong, strong), speed=1.0, accel=2.0, decel=2.0,
                      cruise=0.1, dt=2e-3)
    assert res.max_torso_error < 1e-8
    assert np.all(res.saturated_fraction == 0.0)
    p = BipedParams.default()
    model = pinocchio_model(p, None, G_EARTH)
    data = model.createData()
    phi = np.asarray(DEFAULT_POSTURE)
    worst = 0.0
    for k in range(0, len(res.trajectory.t), 25):
        t = res.trajectory.t[k]
        x0, v0, acc0 = res.base.kinematics(t)
        theta0, theta0_dot, a = res.base(t)
        q = np.diff(np.concatenate([[theta0], phi]))
        qf = np.concatenate([[x0, 0.0, theta0], q])
        vf = np.array([v0, 0.0, theta0_dot, -theta0_dot, 0.0, 0.0])
        af = np.array([acc0, 0.0, a[2], -a[2], 0.0, 0.0])
        tau_pin = pin.rnea(model, data, qf, vf, af)[3:]
        worst = max(worst, float(np.max(np.abs(res.trajectory.u[k, :3] - tau_pin))))
    assert worst < 1e-5


def test_stance_default_saturates_the_wheel_motor_and_recovers() -> None:
    res = stance_demo()
    motors = default_motors()
    u, x = res.trajectory.u, res.trajectory.x
    for j, m in enumerate(motors):
        lo, hi = m.torque_bounds(x[:, 3 + j])
        assert np.all(u[:, j] >= lo - 1e-12) and np.all(u[:, j] <= hi + 1e-12)
    assert res.saturated_fraction[0] > 0.05          # braking at speed: back-EMF limit
    assert 1e-3 < res.max_torso_error < 0.1          # held within 6 deg
    assert abs(res.to_pandas()["torso_pitch_error"].iloc[-1]) < 1e-3


def test_stance_hard_braking_beyond_motor_limits_loses_the_torso() -> None:
    res = stance_demo(speed=2.0, accel=3.0, decel=6.0, cruise=0.2, dt=2e-3)
    assert res.max_torso_error > 0.5


# ---------------------------------------------------------------------------------------
# flight


def test_flight_strategies_rank_and_land_at_rest(flight: FlightCorrection) -> None:
    df = flight.to_pandas().set_index("strategy")
    c = df["correction"]
    assert c["hold"] == 0.0
    assert c["combined"] > c["leg"] > c["wheel"] > c["leg_cycle"] > 0.0
    assert np.all(df["final_joint_speed"] < 1e-6)
    # fixed-step RK4 at 1 ms: momentum is kept to the integrator's O(dt^4) error (the 1e-10
    # invariant at tight tolerance is test_biped.py::test_flight_conserves_momentum_...)
    assert np.all(df["momentum_drift"] < 2e-8)
    assert np.all(df["max_tracking_error"] < 1e-6)   # the strokes fit inside the motor bands
    motors = default_motors()
    for s in flight.strokes:
        for j, m in enumerate(motors):
            lo, hi = m.torque_bounds(s.trajectory.x[:, 9 + j])
            assert np.all(s.trajectory.u[:, j] >= lo) and np.all(s.trajectory.u[:, j] <= hi)


def test_wheel_only_correction_matches_composite_inertia(flight: FlightCorrection,
                                                         flight_tumbling: FlightCorrection
                                                         ) -> None:
    """Legs locked: ``L = I_c phi_dot - I0 theta1_dot``, so
    ``delta phi = (L T + I0 delta theta1) / I_c`` (``I_c`` about the CoM, wheel included)."""
    p, w = BipedParams.default(), WheelParams.default()
    q0 = np.diff(np.concatenate([[0.0], DEFAULT_POSTURE]))
    i_c = composite_inertia(p, w, q0)
    for run in (flight, flight_tumbling):
        s = run.stroke("wheel")
        d_theta1 = s.trajectory.x[-1, 3] - s.trajectory.x[0, 3]
        expected = (run.initial_momentum * run.flight_time + w.inertia * d_theta1) / i_c
        assert s.delta_pitch == pytest.approx(expected, abs=1e-8)
        hold = run.stroke("hold")
        assert hold.delta_pitch == pytest.approx(run.initial_momentum * run.flight_time / i_c,
                                                 abs=1e-10)


def test_leg_turn_is_the_line_integral_of_the_torso_gain(flight: FlightCorrection) -> None:
    """With ``L = 0`` the reduced model says ``phi3_dot = g(q) . q_dot``, ``g = 1 - A_q /
    A_theta0`` from the momentum map; Simpson quadrature of it along the simulated joint
    path (full dynamics) reproduces the torso turn. The loop lands in its take-off posture."""
    p, w = BipedParams.default(), WheelParams.default()
    for name in ("leg", "leg_cycle", "combined"):
        s = flight.stroke(name)
        x = s.trajectory.x
        rate = []
        for xk in x:
            row = centroidal_momentum_map(p, w, xk[3:6], xk[2])[2]
            rate.append((1.0 - row[3:] / row[2]) @ xk[9:])
        assert simpson(rate, x=s.trajectory.t) == pytest.approx(s.delta_pitch, abs=1e-8)
    cycle = flight.stroke("leg_cycle").trajectory.x
    np.testing.assert_allclose(cycle[-1, 3:6], cycle[0, 3:6], atol=1e-8)


def test_tumbling_flight_conserves_its_momentum(flight_tumbling: FlightCorrection) -> None:
    for s in flight_tumbling.strokes:
        assert s.trajectory.momentum[0] == pytest.approx(0.5, abs=1e-12)
        assert s.momentum_drift < 2e-8   # RK4 at 1 ms, as above
        assert s.correction == pytest.approx(
            s.delta_pitch - flight_tumbling.stroke("hold").delta_pitch, abs=1e-15)


def test_flight_correction_rejects_bad_inputs() -> None:
    with pytest.raises(InvalidParameterError, match=r"flight_time = -1\.0 is invalid"):
        flight_correction(-1.0)
    with pytest.raises(InvalidParameterError, match=r"posture = .* knee in"):
        flight_correction(0.3, posture=(0.5, 0.0, 0.0))
    with pytest.raises(KeyError, match=r"^strategy = 'tail' is invalid: must be one of"):
        FlightCorrection(0.3, 0.0).stroke("tail")


def test_figures_draw_every_strategy(flight: FlightCorrection, tmp_path: Path) -> None:
    from reorient.plot.biped import draw_biped
    from reorient.plot.trajectory import save

    ax = flight.plot()
    assert [line.get_label() for line in ax.get_lines()] == ["hold", "leg", "wheel",
                                                             "combined", "leg_cycle"]
    assert save(ax, tmp_path / "flight.png").stat().st_size > 0
    ax = draw_biped(BipedParams.default(), WheelParams.default(), np.array([-0.5, 1.0, -0.5]),
                    0.0, np.zeros(2))
    # the default crouch: hip straight above the axle at 2 (0.2 cos 0.5), torso upright and
    # drawn 2 l3 = 0.2 long
    chain = ax.get_lines()[0].get_xydata()
    np.testing.assert_allclose(chain[2:], [[0.0, 0.4 * np.cos(0.5)],
                                           [0.0, 0.4 * np.cos(0.5) + 0.2]], atol=1e-12)

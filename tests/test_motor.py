"""DC motor + gearbox: datasheet conversions against the armature equations (seed 002 sec. I)."""

from __future__ import annotations

import numpy as np
import pytest

from reorient.errors import InvalidParameterError
from reorient.motor import Motor


def armature_torque(V: float, R: float, k: float, G: float, i_max: float, speed: np.ndarray,
                    sign: float) -> np.ndarray:
    """Output torque at output ``speed`` with terminal voltage ``sign * V``: ``V = R i + k w``,
    ``tau = k i``, current clipped to ``+-i_max``, gearbox ``G``."""
    i = np.clip((sign * V - k * G * speed) / R, -i_max, i_max)
    return G * k * i


def test_from_datasheet_matches_armature_model(rng: np.random.Generator) -> None:
    for _ in range(5):
        V, R, k, G = rng.uniform(6, 48), rng.uniform(0.1, 3), rng.uniform(0.005, 0.1), \
            rng.uniform(1, 100)
        i_max = rng.uniform(0.2, 1.0) * V / R
        m = Motor.from_datasheet(V, R, k, G, max_current=i_max)
        speed = rng.uniform(-0.9, 0.9, 50) * m.output_no_load_speed
        lo, hi = m.torque_bounds(speed)
        np.testing.assert_allclose(hi, armature_torque(V, R, k, G, i_max, speed, 1.0),
                                   rtol=1e-12, atol=1e-12 * m.output_stall_torque)
        np.testing.assert_allclose(lo, armature_torque(V, R, k, G, i_max, speed, -1.0),
                                   rtol=1e-12, atol=1e-12 * m.output_stall_torque)


def test_peak_power_is_max_of_torque_times_speed(rng: np.random.Generator) -> None:
    m = Motor.from_datasheet(24.0, 0.8, 0.03, 15.0)
    w = np.linspace(0.0, m.output_no_load_speed, 100001)
    assert np.max(m.torque_bounds(w)[1] * w) == pytest.approx(m.rated_power, rel=1e-9)
    # an ideal gearbox keeps the power and trades torque for speed
    g = m.with_gear_ratio(45.0)
    assert g.rated_power == pytest.approx(m.rated_power, rel=1e-15)
    assert g.output_stall_torque == pytest.approx(3 * m.output_stall_torque, rel=1e-15)
    target = rng.uniform(5, 50)
    assert m.with_gear_ratio(m.gear_ratio_for(target)).output_no_load_speed == \
        pytest.approx(target, rel=1e-14)


def test_current_limit_capped_at_one() -> None:
    assert Motor.from_datasheet(12.0, 1.0, 0.02, max_current=100.0).current_limit == 1.0
    assert Motor.from_datasheet(12.0, 1.0, 0.02, max_current=3.0).current_limit == 0.25


@pytest.mark.parametrize("field", ["voltage", "resistance", "torque_constant", "max_current"])
def test_from_datasheet_rejects(field: str) -> None:
    args = {"voltage": 12.0, "resistance": 1.0, "torque_constant": 0.02, "max_current": 2.0}
    args[field] = 0.0
    with pytest.raises(InvalidParameterError, match=rf"^{field} "):
        Motor.from_datasheet(**args)


def test_saturate_beyond_no_load_speed_gives_the_voltage_limited_torque():
    """|w| > (1 + beta) w0: back-EMF alone exceeds the current limit; the motor gives the
    full-voltage torque nearest zero, braking for w > 0 and driving back for w < 0."""
    m = Motor(1.0, 10.0, current_limit=0.5)
    assert float(m.saturate(0.0, 20.0)) == pytest.approx(1.0 * (1 - 20.0 / 10.0))  # -1.0
    assert float(m.saturate(5.0, 20.0)) == pytest.approx(-1.0)
    assert float(m.saturate(0.0, -20.0)) == pytest.approx(-1.0 * (1 - 20.0 / 10.0))  # +1.0
    # inside the band nothing changes, and the band edge is continuous at |w| = (1 + beta) w0
    assert float(m.saturate(0.2, 5.0)) == pytest.approx(0.2)
    edge = (1 + 0.5) * 10.0
    assert float(m.saturate(0.0, edge + 1e-9)) == pytest.approx(float(m.saturate(0.0, edge - 1e-9)),
                                                                abs=1e-9)


def test_electrical_side_from_the_armature_equations(rng: np.random.Generator) -> None:
    """Current, voltage, back-EMF, power and copper loss against ``V = R i + k w``, ``tau = k i``
    written out from the datasheet values (not through Motor's own constants)."""
    V, R, k, G, eff = 7.4, 1.1, 0.008, 36.0, 0.8
    m = Motor.from_datasheet(V, R, k, G, max_current=6.0, gear_efficiency=eff)
    assert m.torque_constant == pytest.approx(k, rel=1e-14)
    assert m.resistance == pytest.approx(R, rel=1e-14)
    assert m.current_bound == pytest.approx(6.0, rel=1e-14)
    u = rng.uniform(-1, 1, 20) * m.torque_limit
    w = rng.uniform(-0.5, 0.5, 20) * m.output_no_load_speed
    e = m.electrical(u, w)
    i = u / (eff * G * k)  # the output torque is eta_g G k i
    np.testing.assert_allclose(e.current, i, rtol=1e-14)
    np.testing.assert_allclose(e.back_emf, k * G * w, rtol=1e-14)
    np.testing.assert_allclose(e.voltage, R * i + k * G * w, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(e.copper_loss, R * i**2, rtol=1e-14)
    # energy balance: the supply gives the copper loss plus the shaft power (output power / eta_g)
    np.testing.assert_allclose(e.power, e.copper_loss + u * w / eff, rtol=1e-12, atol=1e-12)
    # the torque band is where |i| <= i_max and |v| <= V
    lo, hi = m.torque_bounds(w)
    for edge in (lo, hi):
        s = m.electrical(edge, w)
        assert np.all(np.abs(s.current) <= 6.0 * (1 + 1e-12))
        assert np.all(np.abs(s.voltage) <= V * (1 + 1e-12))
        at_limit = np.isclose(np.abs(s.current), 6.0, rtol=1e-12) | \
            np.isclose(np.abs(s.voltage), V, rtol=1e-12)
        assert np.all(at_limit)


def test_gear_efficiency_scales_the_output_torque_and_power() -> None:
    ideal = Motor.from_datasheet(12.0, 1.0, 0.02, 20.0)
    lossy = Motor.from_datasheet(12.0, 1.0, 0.02, 20.0, gear_efficiency=0.7)
    assert lossy.output_stall_torque == pytest.approx(0.7 * ideal.output_stall_torque, rel=1e-15)
    assert lossy.output_no_load_speed == ideal.output_no_load_speed
    assert lossy.output_rated_power == pytest.approx(0.7 * ideal.rated_power, rel=1e-15)
    assert ideal.output_rated_power == pytest.approx(ideal.rated_power, rel=1e-15)


def test_rotor_terms_and_gear_change_keep_the_actuator() -> None:
    m = Motor.from_datasheet(12.0, 1.0, 0.02, 10.0, rotor_inertia=2e-6, gear_efficiency=0.9)
    assert m.rotor_coupling == pytest.approx(2e-5, rel=1e-15)
    assert m.reflected_inertia == pytest.approx(2e-4, rel=1e-15)
    g = m.with_gear_ratio(30.0)
    assert (g.rotor_inertia, g.gear_efficiency, g.voltage) == (2e-6, 0.9, 12.0)
    assert g.reflected_inertia == pytest.approx(900 * 2e-6, rel=1e-15)


@pytest.mark.parametrize(("field", "value"), [("rotor_inertia", -1e-6), ("gear_efficiency", 0.0),
                                              ("gear_efficiency", 1.2), ("voltage", -3.0),
                                              ("rotor_inertia", float("nan"))])
def test_actuator_fields_rejected(field: str, value: float) -> None:
    with pytest.raises(InvalidParameterError, match=rf"^{field} "):
        Motor(1.0, 100.0, **{field: value})


def test_electrical_side_needs_a_voltage() -> None:
    with pytest.raises(InvalidParameterError, match=r"^voltage "):
        Motor(1.0, 100.0).electrical(0.1, 1.0)

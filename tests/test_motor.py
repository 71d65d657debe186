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

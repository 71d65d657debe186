"""DC motor + gearbox: the actuator model every motor-driven simulation uses.

The linear torque-speed line of a DC motor at full voltage, seen at the gearbox
output, is ``tau = tau_s (1 - omega / omega_0)`` with stall torque ``tau_s`` and
no-load speed ``omega_0`` (the motor template report, sec. I: the template's acceleration phase
``theta_b'' = (4P / (omega_m I_d)) (1 - theta_b' / (xi omega_m))``). Driving the
voltage in ``[-V, V]`` gives the four-quadrant band
``tau_s (-1 - omega/omega_0) <= tau <= tau_s (1 - omega/omega_0)``, and an
amplifier current limit caps ``|tau| <= beta tau_s`` (the motor template report, eq. 16).
The rated power is the peak mechanical power ``P = tau_s omega_0 / 4`` at half the no-load
speed (:attr:`Motor.rated_power`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reorient._validate import in_interval, positive
from reorient.errors import InvalidParameterError, InvalidTypeError


@dataclass(frozen=True)
class Motor:
    """A DC motor behind a gearbox.

    Attributes
    ----------
    stall_torque
        Stall torque at the motor shaft (N m).
    no_load_speed
        No-load speed at the motor shaft (rad/s).
    gear_ratio
        Reduction ``G`` (motor turns per output turn), > 0.
    current_limit
        ``beta``: the amplifier limits torque to ``beta`` times stall torque, in (0, 1].
    """

    stall_torque: float
    no_load_speed: float
    gear_ratio: float = 1.0
    current_limit: float = 1.0

    def __post_init__(self) -> None:
        # store the validated floats, never the raw objects (Motor('2', 1.0) is refused)
        for name in ("stall_torque", "no_load_speed", "gear_ratio"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "current_limit", in_interval(
            "current_limit", self.current_limit, 0.0, 1.0, closed_lo=False))
        for name, value in (("output_stall_torque", self.output_stall_torque),
                            ("output_no_load_speed", self.output_no_load_speed),
                            ("rated_power", self.rated_power)):
            if not 0.0 < value < np.inf:
                raise InvalidParameterError(
                    "gear_ratio" if name.startswith("output") else "stall_torque", value,
                    f"such that {name} is finite and > 0 (it is {value:g})")

    @classmethod
    def from_output(cls, stall_torque: float, no_load_speed: float,
                    current_limit: float = 1.0) -> Motor:
        """A motor described directly by its output stall torque and no-load speed."""
        return cls(stall_torque, no_load_speed, 1.0, current_limit)

    @classmethod
    def from_power(cls, rated_power: float, no_load_speed: float,
                   current_limit: float = 1.0) -> Motor:
        """Output-side motor with rated (peak mechanical) power ``P`` (W) and no-load speed
        (rad/s): ``tau_s = 4P/omega_0``."""
        P = positive("rated_power", rated_power)
        w0 = positive("no_load_speed", no_load_speed)
        if not 0.0 < 4.0 * P / w0 < np.inf:
            raise InvalidParameterError("rated_power", rated_power,
                                        f"such that the stall torque 4 P / no_load_speed is finite and > 0 "
                                        f"(no_load_speed = {w0:g})")
        return cls(4.0 * P / w0, w0, 1.0, current_limit)

    @classmethod
    def from_datasheet(cls, voltage: float, resistance: float, torque_constant: float,
                       gear_ratio: float = 1.0, max_current: float | None = None) -> Motor:
        """A motor from its electrical datasheet values (SI units).

        Armature at steady state: ``V = R i + k omega`` and ``tau = k i`` (``k`` is the torque
        constant in N m/A, equal to the back-EMF constant in V s/rad), so the torque-speed line
        is ``tau = (k V / R)(1 - k omega / V)``: stall torque ``k V / R`` and no-load speed
        ``V / k`` at the shaft. An amplifier current limit ``max_current`` (A) gives
        ``beta = max_current R / V`` (capped at 1).
        """
        V = positive("voltage", voltage)
        R = positive("resistance", resistance)
        k = positive("torque_constant", torque_constant)
        beta = 1.0 if max_current is None else min(1.0, positive("max_current", max_current) * R / V)
        if not 0.0 < k * V / R < np.inf or not 0.0 < V / k < np.inf or not beta > 0.0:
            raise InvalidParameterError("voltage, resistance, torque_constant",
                                        (voltage, resistance, torque_constant),
                                        "such that the stall torque k V / R, the no-load speed V / k "
                                        "and the current limit are finite and > 0")
        return cls(k * V / R, V / k, gear_ratio, beta)

    def with_gear_ratio(self, gear_ratio: float) -> Motor:
        """The same motor behind another gearbox (reduction ``gear_ratio``)."""
        return Motor(self.stall_torque, self.no_load_speed, gear_ratio, self.current_limit)

    def gear_ratio_for(self, output_no_load_speed: float) -> float:
        """Reduction that puts the output no-load speed at ``output_no_load_speed`` (rad/s),
        e.g. the optimum of :func:`reorient.analysis.template.optimal_no_load_speed`."""
        ratio = self.no_load_speed / positive("output_no_load_speed", output_no_load_speed)
        if not 0.0 < ratio < np.inf:
            raise InvalidParameterError("output_no_load_speed", output_no_load_speed,
                                        f"such that the reduction {self.no_load_speed:g} / it is "
                                        "finite and > 0")
        return ratio

    @property
    def output_stall_torque(self) -> float:
        """``G tau_s`` (N m)."""
        return self.stall_torque * self.gear_ratio

    @property
    def output_no_load_speed(self) -> float:
        """``omega_0 / G`` (rad/s)."""
        return self.no_load_speed / self.gear_ratio

    @property
    def rated_power(self) -> float:
        """The motor's rating: its peak mechanical power ``tau_s omega_0 / 4`` (W) on the
        torque-speed line at full voltage, at half the no-load speed; unchanged by an ideal
        gearbox. A run can draw more than this while braking (torque against the motion, up to
        ``beta tau_s omega_0``); :func:`reorient.control.motor_peaks` gives what a run draws."""
        return self.stall_torque * self.no_load_speed / 4.0

    @property
    def torque_limit(self) -> float:
        """Current-limited output torque ``beta G tau_s`` (N m)."""
        return self.current_limit * self.output_stall_torque

    def torque_bounds(self, speed: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest output torque available at output ``speed`` (rad/s).

        ``max(-beta tau_s, -tau_s (1 + w/w0)) <= tau <= min(beta tau_s, tau_s (1 - w/w0))``.
        """
        w = np.asarray(speed, dtype=float) / self.output_no_load_speed
        ts = self.output_stall_torque
        hi = np.minimum(self.torque_limit, ts * (1.0 - w))
        lo = np.maximum(-self.torque_limit, -ts * (1.0 + w))
        return lo, hi

    def saturate(self, torque: np.ndarray | float, speed: np.ndarray | float) -> np.ndarray:
        """Clip a commanded output torque to what the motor can give at ``speed``.

        Far beyond the no-load speed (``|w| > (1 + beta) w0``) no torque satisfies both the
        voltage and the current limit; the motor then gives the voltage-limited torque nearest
        to zero, ``tau_s (1 - w/w0)`` for ``w > 0`` (braking) and ``-tau_s (1 + w/w0)`` for
        ``w < 0``: back-EMF drives more current than the limit and the amplifier cannot stop it.
        """
        lo, hi = self.torque_bounds(speed)
        w = np.asarray(speed, dtype=float)
        ts = self.output_stall_torque
        w0 = self.output_no_load_speed
        overspeed = np.where(w > 0, ts * (1.0 - w / w0), -ts * (1.0 + w / w0))
        return np.where(lo > hi, overspeed, np.clip(torque, lo, np.maximum(hi, lo)))


def check_motor(field: str, value: object) -> Motor:
    """``value`` if it is a :class:`Motor`, else :class:`InvalidTypeError` naming ``field``."""
    if not isinstance(value, Motor):
        raise InvalidTypeError(field, value, f"a reorient.Motor, not {type(value).__name__}")
    return value

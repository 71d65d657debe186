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

A real actuator adds three things (the motor template report's template has none of them):

* a **rotor** of spin inertia ``J_r`` at the motor shaft (:attr:`Motor.rotor_inertia`). The
  stator is fixed in the body that carries the motor, so the rotor turns at ``G q_dot``
  relative to it: it adds ``G J_r`` to the momentum the joint exchanges with the body and
  ``G^2 J_r`` (the reflected inertia) to the joint's inertia
  (:meth:`reorient.models.planar.PlanarTwoBody.with_rotor`);
* a **gearbox efficiency** ``eta_g`` in (0, 1], taken as a constant torque factor: the output
  torque is ``eta_g G tau_m`` for a motor torque ``tau_m`` in either direction, so every output
  torque of the band scales by ``eta_g`` (:attr:`Motor.output_stall_torque`);
* the **electrical side** (:meth:`Motor.electrical`) when the supply ``voltage`` ``V`` is known
  (:meth:`Motor.from_datasheet` sets it): torque constant ``k = V / omega_0``, resistance
  ``R = k V / tau_s``, and for an output torque ``u`` at output speed ``w`` the current
  ``i = u / (eta_g G k)``, back-EMF ``e = k G w``, terminal voltage ``v = R i + e``, power drawn
  ``v i`` and copper loss ``R i^2`` (armature at steady state, ``V = R i + k omega``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from reorient._validate import in_interval, label, nonnegative, positive
from reorient.errors import InvalidParameterError, InvalidTypeError


@dataclass(frozen=True)
class Electrical:
    """A motor's electrical state at each sample (:meth:`Motor.electrical`), arrays in SI units."""

    current: np.ndarray
    """Armature current (A)."""
    voltage: np.ndarray
    """Terminal voltage ``R i + e`` (V); the supply bounds ``|v| <= V``."""
    back_emf: np.ndarray
    """Back-EMF ``k G w`` (V)."""
    power: np.ndarray
    """Electrical power drawn from the supply ``v i`` (W; negative while regenerating)."""
    copper_loss: np.ndarray
    """Winding loss ``R i^2`` (W)."""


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
    rotor_inertia
        ``J_r``: the rotor's spin inertia at the motor shaft (kg m²), >= 0 (module docstring).
    gear_efficiency
        ``eta_g``: the gearbox's torque efficiency, in (0, 1] (module docstring).
    voltage
        Supply voltage (V), > 0, or None when unknown (no electrical side).
    """

    stall_torque: float
    no_load_speed: float
    gear_ratio: float = 1.0
    current_limit: float = 1.0
    rotor_inertia: float = 0.0
    gear_efficiency: float = 1.0
    voltage: float | None = None

    def __post_init__(self) -> None:
        # store the validated floats, never the raw objects (Motor('2', 1.0) is refused)
        for name in ("stall_torque", "no_load_speed", "gear_ratio"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "current_limit", in_interval(
            "current_limit", self.current_limit, 0.0, 1.0, closed_lo=False))
        object.__setattr__(self, "rotor_inertia", nonnegative("rotor_inertia", self.rotor_inertia))
        object.__setattr__(self, "gear_efficiency", in_interval(
            "gear_efficiency", self.gear_efficiency, 0.0, 1.0, closed_lo=False))
        if self.voltage is not None:
            object.__setattr__(self, "voltage", positive("voltage", self.voltage))
        if self.rotor_inertia > 0.0 and not self.reflected_inertia < np.inf:
            raise InvalidParameterError("rotor_inertia", self.rotor_inertia,
                                        f"such that the reflected inertia G^2 J_r is finite (G = "
                                        f"{self.gear_ratio:g})")
        for name, value in (("output_stall_torque", self.output_stall_torque),
                            ("output_no_load_speed", self.output_no_load_speed),
                            ("rated_power", self.rated_power)):
            if not 0.0 < value < np.inf:
                raise InvalidParameterError(
                    "gear_ratio" if name.startswith("output") else "stall_torque", value,
                    f"such that {name} is finite and > 0 (it is {value:g})")

    @classmethod
    def from_output(cls, stall_torque: float, no_load_speed: float,
                    current_limit: float = 1.0, voltage: float | None = None) -> Motor:
        """A motor described directly by its output stall torque and no-load speed (a rotor
        needs the gear ratio: give the shaft values and ``gear_ratio`` instead)."""
        return cls(stall_torque, no_load_speed, 1.0, current_limit, voltage=voltage)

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
                       gear_ratio: float = 1.0, max_current: float | None = None,
                       rotor_inertia: float = 0.0, gear_efficiency: float = 1.0) -> Motor:
        """A motor from its electrical datasheet values (SI units).

        Armature at steady state: ``V = R i + k omega`` and ``tau = k i`` (``k`` is the torque
        constant in N m/A, equal to the back-EMF constant in V s/rad), so the torque-speed line
        is ``tau = (k V / R)(1 - k omega / V)``: stall torque ``k V / R`` and no-load speed
        ``V / k`` at the shaft. An amplifier current limit ``max_current`` (A) gives
        ``beta = max_current R / V`` (capped at 1). ``rotor_inertia`` (kg m², at the shaft) and
        ``gear_efficiency`` as in :class:`Motor`; the motor keeps ``voltage`` for
        :meth:`electrical`.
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
        return cls(k * V / R, V / k, gear_ratio, beta, rotor_inertia, gear_efficiency, V)

    def with_gear_ratio(self, gear_ratio: float) -> Motor:
        """The same motor (rotor, efficiency and supply included) behind another gearbox
        (reduction ``gear_ratio``)."""
        return dataclasses.replace(self, gear_ratio=gear_ratio)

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
        """``eta_g G tau_s`` (N m)."""
        return self.stall_torque * self.gear_ratio * self.gear_efficiency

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
    def output_rated_power(self) -> float:
        """Peak mechanical power at the gearbox output, ``eta_g tau_s omega_0 / 4`` (W): what the
        template's ``P`` is (the motor template report, sec. I)."""
        return self.output_stall_torque * self.output_no_load_speed / 4.0

    @property
    def copper_coefficient(self) -> float:
        """``R / (eta_g G k)^2 = omega_0_out / (eta_g tau_s_out)`` (W / (N m)^2): the copper loss
        ``R i^2`` per squared output torque (``i = u / (eta_g G k)``); known without a voltage,
        since ``k V / R`` and ``V / k`` are the stall torque and no-load speed."""
        return self.output_no_load_speed / (self.output_stall_torque * self.gear_efficiency)

    @property
    def rotor_coupling(self) -> float:
        """``G J_r`` (kg m²): the rotor's momentum per unit joint rate, relative to the body
        that carries it (module docstring)."""
        return self.gear_ratio * self.rotor_inertia

    @property
    def reflected_inertia(self) -> float:
        """``G^2 J_r`` (kg m²): the rotor's inertia seen at the joint (module docstring)."""
        return self.gear_ratio * self.gear_ratio * self.rotor_inertia

    @property
    def torque_constant(self) -> float:
        """``k = V / omega_0`` (N m/A, equal to the back-EMF constant in V s/rad); needs
        :attr:`voltage`."""
        return self._supply() / self.no_load_speed

    @property
    def resistance(self) -> float:
        """Winding resistance ``R = k V / tau_s`` (ohm); needs :attr:`voltage`."""
        return self.torque_constant * self._supply() / self.stall_torque

    @property
    def current_bound(self) -> float:
        """The amplifier's current limit ``beta V / R`` (A); needs :attr:`voltage`."""
        return self.current_limit * self._supply() / self.resistance

    def _supply(self) -> float:
        if self.voltage is None:
            raise InvalidParameterError("voltage", None, "known (> 0 V) for the motor's electrical "
                                        "side: give the datasheet values or a voltage")
        return self.voltage

    def electrical(self, torque: np.ndarray | float, speed: np.ndarray | float) -> Electrical:
        """The motor's electrical state while it gives output ``torque`` (N m) at output
        ``speed`` (rad/s) (module docstring): ``i = u / (eta_g G k)``, ``e = k G w``,
        ``v = R i + e``, ``P = v i``, ``R i^2``. Needs :attr:`voltage`."""
        k, R = self.torque_constant, self.resistance
        u = np.asarray(torque, dtype=float)
        w = np.asarray(speed, dtype=float)
        i = u / (self.gear_efficiency * self.gear_ratio * k)
        emf = k * self.gear_ratio * w
        v = R * i + emf
        return Electrical(i, v, emf, v * i, self.copper_coefficient * u * u)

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
    label("field", field)
    if not isinstance(value, Motor):
        raise InvalidTypeError(field, value, f"a reorient.Motor, not {type(value).__name__}")
    return value

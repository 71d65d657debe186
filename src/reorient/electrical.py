"""What a run asks of its motor on the electrical side: current, voltage, power drawn, copper
loss and the energy of the run (:func:`motor_use`, from :meth:`Motor.electrical`).

**Energy under the held input.** The run's input is held over each step (``u[k]`` from
``t[k]`` to ``t[k+1]``, :class:`~reorient.trajectory.Trajectory`), so the current is too and
only the speed varies within a step. The power drawn ``P = v i = R i^2 + k G w i``
(:meth:`Motor.electrical`) is then affine in the speed, so its integral over a step is its
value at the step's mean speed ``w_k = (q[k+1] - q[k]) / dt_k``, exactly:
``E = sum_k dt_k P(u_k, w_k)``; likewise the copper loss and the mechanical work
``W = sum_k u_k (q[k+1] - q[k])``.

This module reads a trajectory by its names only (``t``, ``u``, ``input_names``, ``state``), so
the plotting layer can use it below the simulation layer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from reorient.errors import InvalidTypeError, UnknownNameError
from reorient.motor import Electrical, Motor

if TYPE_CHECKING:
    from reorient.trajectory import Trajectory


def mechanical_power(traj: Trajectory, torque: str = "tau", speed: str = "q_dot") -> np.ndarray:
    """Mechanical power at the motor output, ``P = tau q_dot`` (W), per sample of ``traj``."""
    if not all(hasattr(traj, a) for a in ("t", "u", "input_names", "state")):
        raise InvalidTypeError("traj", traj, f"a Trajectory, not {type(traj).__name__}")
    if not isinstance(speed, str) or speed not in traj.state_names:
        raise UnknownNameError("speed", speed, f"one of the states {traj.state_names}")
    if not isinstance(torque, str) or torque not in traj.input_names:
        raise UnknownNameError("torque", torque, f"one of the inputs {traj.input_names}")
    return traj.u[:, traj.input_names.index(torque)] * traj.state(speed)


#: a run's electrical trajectory columns: name -> :class:`~reorient.motor.Electrical` field
#: (units: A, V, V, W, W; :data:`reorient.report.record.UNITS`)
ELECTRICAL_COLUMNS = {"current": "current", "terminal_voltage": "voltage", "back_emf": "back_emf",
                      "electrical_power": "power", "copper_loss": "copper_loss"}


@dataclass(frozen=True)
class MotorUse:
    """What a run asked of its motor, the electrical side included (:func:`motor_use`).

    Attributes
    ----------
    mechanical_power
        ``tau q_dot`` at the output per sample (W).
    mechanical_work
        Its integral under the held input (J, module docstring).
    electrical
        The motor's :class:`~reorient.motor.Electrical` state per sample (A, V, W), or None when
        the motor's supply voltage is unknown.
    energy
        Electrical energy drawn from the supply over the run (J; regeneration counts negative),
        NaN without a voltage.
    copper_energy
        Energy lost in the winding ``int R i^2 dt`` (J), NaN without a voltage.
    peak_current
        Largest ``|i|`` (A), NaN without a voltage.
    current_bound
        The amplifier's current limit ``beta V / R`` (A), NaN without a voltage.
    supply_voltage
        ``V`` (V), NaN when unknown.
    peak_voltage
        Largest ``|v|`` of the terminal voltage (V; the supply bounds it by ``V``), NaN without
        a voltage.
    """

    mechanical_power: np.ndarray
    mechanical_work: float
    electrical: Electrical | None
    energy: float
    copper_energy: float
    peak_current: float
    current_bound: float
    supply_voltage: float
    peak_voltage: float = float("nan")

    def columns(self) -> dict[str, np.ndarray]:
        """Per-sample columns: ``mechanical_power`` (W) and, with a voltage, ``current`` (A),
        ``terminal_voltage``, ``back_emf`` (V), ``electrical_power``, ``copper_loss`` (W)."""
        out = {"mechanical_power": self.mechanical_power}
        if self.electrical is not None:
            out.update({name: getattr(self.electrical, f) for name, f in ELECTRICAL_COLUMNS.items()})
        return out

    def figures(self) -> dict[str, float]:
        """The run's electrical figures by name (J, A, V): NaN without a voltage."""
        return {"energy": self.energy, "copper_energy": self.copper_energy,
                "mechanical_work": self.mechanical_work, "peak_current": self.peak_current,
                "current_bound": self.current_bound, "peak_voltage": self.peak_voltage}

    def summary(self) -> str:
        """One phrase: the energy drawn and the peak current against its limit, or that the
        supply voltage is unknown."""
        if self.electrical is None:
            return (f"mechanical work {self.mechanical_work:.3g} J; electrical side unknown (no "
                    "supply voltage: give the motor's datasheet values or voltage)")
        return (f"electrical energy {self.energy:.3g} J drawn (copper loss {self.copper_energy:.3g} J, "
                f"mechanical work {self.mechanical_work:.3g} J), peak current "
                f"{self.peak_current:.3g} A of {self.current_bound:.3g} A, peak terminal voltage "
                f"{self.peak_voltage:.3g} V of {self.supply_voltage:g} V")


def motor_use(traj: Trajectory, motor: Motor, torque: str = "tau", speed: str = "q_dot",
              angle: str = "q") -> MotorUse:
    """The mechanical power, the electrical state (:meth:`Motor.electrical`, when the motor has a
    voltage) and the energy of the run ``traj`` of ``motor``, whose output is the joint
    ``angle`` turning at ``speed`` under the input ``torque`` (module docstring)."""
    if not isinstance(motor, Motor):
        raise InvalidTypeError("motor", motor, "a reorient.Motor")
    u = traj.u[:-1, traj.input_names.index(torque)]  # held over each step
    dt = np.diff(traj.t)
    mean_speed = np.diff(traj.state(angle)) / np.where(dt > 0.0, dt, 1.0)
    power = mechanical_power(traj, torque, speed)
    work = float(np.sum(dt * u * mean_speed))
    nan = float("nan")
    if motor.voltage is None:
        return MotorUse(power, work, None, nan, nan, nan, nan, nan)
    elec = motor.electrical(traj.u[:, traj.input_names.index(torque)], traj.state(speed))
    held = motor.electrical(u, mean_speed)  # each step at its mean speed: exact (docstring)
    return MotorUse(power, work, elec, float(np.sum(dt * held.power)),
                    float(np.sum(dt * held.copper_loss)), float(np.max(np.abs(elec.current))),
                    motor.current_bound, motor.voltage, float(np.max(np.abs(elec.voltage))))


__all__ = ["ELECTRICAL_COLUMNS", "MotorUse", "mechanical_power", "motor_use"]

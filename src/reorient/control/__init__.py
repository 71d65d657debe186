"""Trajectories and controllers: callables u = controller(t, x)."""

from reorient.control.feedback import BodyAngleController, TailAngleController
from reorient.control.motor_limits import (
    MotorLimited,
    MotorPeaks,
    SaturationReport,
    motor_peaks,
    motor_power,
)
from reorient.control.quintic import Quintic
from reorient.control.switched import (
    BodyPD,
    EventSwitchedBangBang,
    TimeSwitchedBangBang,
    body_at_rest,
    saturated_pd,
)
from reorient.electrical import MotorUse, motor_use

__all__ = [
    "BodyAngleController",
    "BodyPD",
    "EventSwitchedBangBang",
    "MotorLimited",
    "MotorPeaks",
    "MotorUse",
    "Quintic",
    "SaturationReport",
    "TailAngleController",
    "TimeSwitchedBangBang",
    "body_at_rest",
    "motor_peaks",
    "motor_power",
    "motor_use",
    "saturated_pd",
]

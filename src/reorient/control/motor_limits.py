"""A motor's torque-speed limits around any controller, and what a run asks of the motor.

:class:`MotorLimited` clips a controller's torque to the band the
:class:`~reorient.motor.Motor` allows at the current joint speed (the relative
rate ``q_dot`` of the appendage, the motor's output shaft) and can replay a
finished run to report when, for how long and by how much the request exceeded
the band. :func:`motor_peaks` gives the peak torque, speed and mechanical power
``P = tau q_dot`` of a run (the planar tail paper, sec. 5: the quantities that size a motor);
:func:`motor_use` (:mod:`reorient.electrical`) adds the electrical side and the energy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reorient._validate import bounded_fields, typed_args, typed_fields
from reorient.electrical import mechanical_power
from reorient.errors import InvalidParameterError, InvalidTypeError, UnknownNameError
from reorient.motor import Motor
from reorient.trajectory import Controller, Trajectory

from ._planar import Q_DOT

#: relative tolerance below which a request counts as inside the band
SATURATION_RTOL = 1e-12
#: bound on a state index (``speed_index``): far beyond any model's state
MAX_STATE_INDEX = 10_000


@dataclass(frozen=True)
class SaturationReport:
    """How a run's torque requests met the motor band.

    Attributes
    ----------
    saturated
        Per-sample flag: the request lay outside the band and was clipped.
    requested, applied
        Torque asked by the inner controller and given by the motor (N m).
    duration
        Time spent saturated (s), counting each sample over the step that follows it.
    fraction
        ``duration`` over the run's length.
    peak_excess
        Largest ``|requested - applied|`` (N m); 0 if never saturated.
    """

    saturated: np.ndarray
    requested: np.ndarray
    applied: np.ndarray
    duration: float
    fraction: float
    peak_excess: float

    @property
    def ever(self) -> bool:
        """True if the motor limited the torque at any sample."""
        return bool(self.saturated.any())


@dataclass(frozen=True)
class MotorLimited:
    """``controller`` whose output torque is clipped to ``motor``'s band at speed ``x[speed_index]``.

    The model must have a single input (the joint torque at the motor output).
    ``speed_index`` defaults to 3, ``q_dot`` in the planar state
    ``[theta, q, theta_dot, q_dot]``. A batch of states ``(N, nx)`` gives ``(N,)`` torques,
    row by row (the inner controller must take the batch too).
    """

    controller: Controller
    motor: Motor
    speed_index: int = Q_DOT

    def __post_init__(self) -> None:
        typed_fields(self)
        if not callable(self.controller):
            raise InvalidTypeError("controller", self.controller, "a callable controller(t, x)")
        if not isinstance(self.motor, Motor):
            raise InvalidTypeError("motor", self.motor, "a reorient.Motor")
        i = self.speed_index
        if isinstance(i, bool | np.bool_) or not isinstance(i, int | np.integer):
            raise InvalidTypeError("speed_index", i, "an integer state index")
        if not 0 <= int(i) < MAX_STATE_INDEX:
            raise InvalidParameterError("speed_index", i, f"in [0, {MAX_STATE_INDEX})")
        object.__setattr__(self, "speed_index", int(i))

    def requested(self, t: float, x: np.ndarray) -> float | np.ndarray:
        """The inner controller's torque before the motor limits it (N m): a number for one
        state, ``(N,)`` for a batch of states ``(N, nx)``."""
        u = np.asarray(self.controller(t, x), dtype=float)
        if np.ndim(x) == 1:
            return float(u.reshape(-1)[0])
        n = np.shape(x)[0]
        return np.broadcast_to(u, (n,)) if u.size == 1 else u.reshape(n, -1)[:, 0]

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.atleast_1d(self.motor.saturate(self.requested(t, x), x[..., self.speed_index]))

    def saturation(self, traj: Trajectory) -> SaturationReport:
        """Replay ``traj`` (a run of this controller) and report the saturation."""
        requested = np.array([self.requested(t, x) for t, x in zip(traj.t, traj.x, strict=True)])
        applied = np.asarray(self.motor.saturate(requested, traj.x[:, self.speed_index]))
        excess = np.abs(requested - applied)
        scale = max(self.motor.torque_limit, float(np.max(np.abs(requested), initial=0.0)))
        saturated = excess > SATURATION_RTOL * scale
        span = np.diff(traj.t, append=traj.t[-1])
        duration = float(np.sum(span[saturated]))
        length = float(traj.t[-1] - traj.t[0])
        return SaturationReport(saturated, requested, applied, duration,
                                duration / length if length > 0 else 0.0,
                                float(np.max(excess, initial=0.0)))


@dataclass(frozen=True)
class MotorPeaks:
    """Peak demands of a run at the motor output (SI: N m, rad/s, W)."""

    peak_torque: float
    peak_speed: float
    peak_power: float

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("peak_torque", "peak_speed", "peak_power"))


def _columns(traj: Trajectory, torque: str, speed: str) -> None:
    """Refuse a ``torque`` that is not an input or a ``speed`` that is not a state of ``traj``,
    naming the argument."""
    if torque not in traj.input_names:
        raise UnknownNameError("torque", torque, f"one of the inputs {traj.input_names}")
    if speed not in traj.state_names:
        raise UnknownNameError("speed", speed, f"one of the states {traj.state_names}")


@typed_args
def motor_power(traj: Trajectory, torque: str = "tau", speed: str = "q_dot") -> np.ndarray:
    """Mechanical power at the motor output, ``P = tau q_dot`` (W), per sample
    (:func:`reorient.electrical.mechanical_power`)."""
    _columns(traj, torque, speed)
    return mechanical_power(traj, torque, speed)


@typed_args
def motor_peaks(traj: Trajectory, torque: str = "tau", speed: str = "q_dot") -> MotorPeaks:
    """Largest ``|tau|``, ``|q_dot|`` and ``|tau q_dot|`` over the samples of ``traj``."""
    _columns(traj, torque, speed)
    tau = traj.u[:, traj.input_names.index(torque)]
    return MotorPeaks(float(np.max(np.abs(tau))), float(np.max(np.abs(traj.state(speed)))),
                      float(np.max(np.abs(motor_power(traj, torque, speed)))))


def __getattr__(name: str) -> object:
    """``torque_band``, the compiled band of one motor, from :mod:`reorient._kernels.scalar`
    (loaded on first use: importing this module loads no numba)."""
    if name == "torque_band":
        from reorient._kernels.scalar import torque_band

        return torque_band
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

"""The two uses of the wheeled biped as scenarios: stance (base drives, torso held) and flight.

:func:`stance_demo` (scenario ``biped-stance``) rolls the wheel through accelerate / cruise /
brake and holds the link pitches with computed torque under motor limits.
:func:`flight_correction` (scenario ``biped-flight``) lets the robot fly free and turns the
torso with leg swing, wheel spin or both, each as a rest-to-rest quintic stroke sized to the
motors and the flight time, and reports the torso pitch change.
A one-way leg stroke lands in another posture; ``"leg_cycle"`` instead drives knee and hip
round a closed loop back to the take-off posture, turning the torso by the loop's geometric
phase (the curl of the torso-rate gains over the enclosed area, to first order).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import bounded_fields, finite, positive, real_array, typed_fields
from reorient.control.computed_torque import (
    FlightController,
    JointReference,
    StanceController,
)
from reorient.control.quintic import Quintic
from reorient.errors import InvalidParameterError, UnknownNameError
from reorient.models.biped import (
    JOINT_TORQUES,
    BipedParams,
    FlightModel,
    RollingBase,
    StanceModel,
    WheeledBipedSagittal,
    WheelParams,
    absolute_angles,
    centroidal_momentum_map,
    pitch_jacobian,
)
from reorient.motor import Motor
from reorient.results import PrimaryError, Result
from reorient.scenarios.registry import register, step_count
from reorient.sim.core import Trajectory, simulate
from reorient.verdict import Verdict

if TYPE_CHECKING:
    import pandas as pd

#: absolute pitches (shank, thigh, torso) of the nominal crouch: hip right above the axle
DEFAULT_POSTURE = (-0.5, 0.5, 0.0)
#: knee and hip ranges (rad) about which the flight strokes may swing
KNEE_RANGE = (0.2, 2.2)
HIP_RANGE = (-1.5, 1.0)
#: fraction of a motor's no-load speed / torque limit a quintic stroke may ask for at its peak
SPEED_MARGIN = 0.5
TORQUE_MARGIN = 0.5
#: peak speed and acceleration of a unit rest-to-rest quintic over unit time
QUINTIC_PEAK_SPEED = 1.875
QUINTIC_PEAK_ACCEL = 10.0 / np.sqrt(3.0)
#: one-way strokes: which joints (wheel motor 0, knee 1, hip 2) each strategy moves
STROKES = {"hold": (), "leg": (1, 2), "wheel": (0,), "combined": (0, 1, 2)}
STRATEGIES = (*STROKES, "leg_cycle")
#: finite-difference step for the curl of the torso-rate gains (rad)
CURL_STEP = 1e-5
#: a torque within this of its motor's band edge (N m) counts as saturated
SATURATION_TOL = 1e-9
#: the relative joint angles (wheel motor, knee, hip) and their rates, by state name
JOINTS = ("theta1", "theta2", "theta3")
JOINT_RATES = tuple(f"{n}_dot" for n in JOINTS)


def default_motors() -> tuple[Motor, Motor, Motor]:
    """Wheel hub motor and two knee/hip actuators (output side).

    Knee and hip: 17 N m stall, 40 rad/s no-load, the magnitude of the quasi-direct-drive
    actuators of small legged robots (MIT Mini Cheetah class). Wheel: 12 N m stall,
    60 rad/s no-load (6 m/s rim speed at 0.1 m radius).
    """
    leg = Motor.from_output(17.0, 40.0)
    return Motor.from_output(12.0, 60.0), leg, leg


def _posture_q(posture: Sequence[float], theta0: float = 0.0) -> np.ndarray:
    return np.diff(np.concatenate([[theta0], np.asarray(posture, dtype=float)]))


def _columns(traj: Trajectory, names: Sequence[str]) -> np.ndarray:
    """The states ``names`` of every sample, shape (N, len(names))."""
    return traj.x[:, [traj.state_names.index(n) for n in names]]


def _posture(posture: Sequence[float]) -> tuple[float, float, float]:
    p = tuple(real_array("posture", posture, (3,)).tolist()) if not isinstance(posture, str | bytes) \
        else ()
    if len(p) != 3:
        raise InvalidParameterError("posture", posture, "three absolute pitches (shank, thigh, "
                                    "torso) in rad")
    return p[0], p[1], p[2]


@dataclass(frozen=True)
class StanceOptions:
    """Inputs of a stance run and their defaults (read by :func:`stance_demo` and the CLI).

    ``params``, ``wheel``, ``motors`` ``None`` are the defaults (:meth:`BipedParams.default`,
    :meth:`WheelParams.default`, :func:`default_motors`); ``speed`` (m/s), ``accel`` and
    ``decel`` (peak, m/s^2) and ``cruise`` (s) shape the base motion (:class:`RollingBase`);
    ``posture`` are the held absolute pitches (rad); ``dt`` the RK4 step (s).
    """

    params: BipedParams | None = None
    wheel: WheelParams | None = None
    motors: tuple[Motor, Motor, Motor] | None = None
    speed: float = 1.5
    accel: float = 2.0
    decel: float = 3.0
    cruise: float = 0.5
    posture: Sequence[float] = DEFAULT_POSTURE
    dt: float = 2e-3

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        bounded_fields(self, positive=("dt", "speed", "accel", "decel"), nonnegative=("cruise",))
        object.__setattr__(self, "posture", _posture(self.posture))


@dataclass(frozen=True)
class StanceResult(Result):
    """A stance run: trajectory, torso pitch error, motor use."""

    trajectory: Trajectory
    base: RollingBase
    posture: tuple[float, float, float]
    torso_pitch: np.ndarray
    max_torso_error: float
    peak_torque: np.ndarray
    saturated_fraction: np.ndarray

    def primary_error(self) -> PrimaryError:
        """:attr:`max_torso_error`, the torso pitch's largest departure from its posture."""
        return PrimaryError("largest torso pitch error", (self.max_torso_error,), "rad", ("pitch",))

    @property
    def verdict(self) -> Verdict:
        """No task to verify (:meth:`~reorient.verdict.Verdict.no_task`)."""
        return Verdict.no_task("a demonstration of the torso held by computed torque while the base "
                               "rolls; its figures are the torso error and the motor use")

    def to_pandas(self) -> pd.DataFrame:
        df = self.trajectory.to_pandas()
        df["torso_pitch"] = self.torso_pitch
        df["torso_pitch_error"] = self.torso_pitch - self.posture[2]
        df["x0"] = [self.base.kinematics(t)[0] for t in self.trajectory.t]
        return df

    def plot(self, axes: Any = None) -> Any:
        from reorient.plot.biped import plot_stance

        return plot_stance(self, axes)

    def summary(self) -> str:
        sat = ", ".join(f"{100 * float(f):.3g}%" for f in self.saturated_fraction)
        peaks = ", ".join(f"{float(t):.3g}" for t in self.peak_torque)
        return (f"stance (base to {self.base.speed:g} m/s and back to rest): max torso error "
                f"{self.max_torso_error:.4g} rad; peak torque (wheel, knee, hip) {peaks} N m; "
                f"time each motor saturates: {sat}")


#: simulated time after the base comes to rest (s)
STANCE_SETTLE = 0.5


def stance_steps(options: StanceOptions) -> int:
    """Integrator steps of the stance run: the base's schedule plus :data:`STANCE_SETTLE`."""
    wheel = options.wheel or WheelParams.default()
    base = RollingBase(wheel.radius, options.speed, options.accel, options.decel, options.cruise)
    return step_count("cruise", options.cruise, base.duration + STANCE_SETTLE, options.dt)


@register("biped-stance", StanceOptions, "wheeled biped rolls, cruises and brakes holding its "
          "torso by computed torque under motor limits (the wheeled biped appendix)",
          steps=stance_steps, angles=("posture",), robots=("biped",))
def run_stance(options: StanceOptions) -> StanceResult:
    """The stance run ``options`` describes (:func:`stance_demo`)."""
    params = options.params or BipedParams.default()
    wheel = options.wheel or WheelParams.default()
    motors = options.motors or default_motors()
    posture = options.posture
    base = RollingBase(wheel.radius, options.speed, options.accel, options.decel, options.cruise)
    biped = WheeledBipedSagittal(params)
    ctrl = StanceController(biped, base, motors, posture)
    q0 = _posture_q(posture)
    traj = simulate(StanceModel(biped, base), ctrl, np.concatenate([q0, np.zeros(3), [0.0]]),
                    base.duration + STANCE_SETTLE, dt=options.dt).check("biped stance")
    theta0 = np.array([base(t)[0] for t in traj.t])
    torso = absolute_angles(_columns(traj, JOINTS), theta0)[:, 2]
    tau = traj.u[:, [traj.input_names.index(n) for n in JOINT_TORQUES]]
    rates = _columns(traj, JOINT_RATES)
    lo, hi = zip(*(m.torque_bounds(rates[:, j]) for j, m in enumerate(motors)), strict=True)
    at_bound = (np.isclose(tau, np.array(lo).T, rtol=0, atol=SATURATION_TOL)
                | np.isclose(tau, np.array(hi).T, rtol=0, atol=SATURATION_TOL))
    return StanceResult(traj, base, posture, torso,
                        float(np.max(np.abs(torso - posture[2]))),
                        np.max(np.abs(tau), axis=0), at_bound.mean(axis=0))


def stance_demo(params: BipedParams | None = None, wheel: WheelParams | None = None,
                motors: tuple[Motor, Motor, Motor] | None = None,
                speed: float = StanceOptions.speed, accel: float = StanceOptions.accel,
                decel: float = StanceOptions.decel, cruise: float = StanceOptions.cruise,
                posture: Sequence[float] = StanceOptions.posture,
                dt: float = StanceOptions.dt) -> StanceResult:
    """Roll forward (speed up, cruise, brake; :class:`RollingBase`, peak accelerations
    ``accel``/``decel``) holding the link pitches ``posture`` by computed torque, each torque
    clipped by its motor (wheel, knee, hip). Defaults: :class:`StanceOptions`."""
    return run_stance(StanceOptions(params, wheel, motors, speed, accel, decel, cruise, posture,
                                    dt))


@dataclass(frozen=True)
class FlightStroke:
    """One strategy's run: the stroke asked of each joint and what the torso did."""

    strategy: str
    amplitude: np.ndarray          # (3,) rad, wheel motor, knee, hip (stroke or loop size)
    trajectory: Trajectory
    torso_pitch: np.ndarray        # at the trajectory samples (rad)
    delta_pitch: float             # torso pitch change over the flight (rad)
    correction: float              # delta_pitch minus the passive drift of "hold" (rad)
    max_tracking_error: float      # rad
    final_joint_speed: float       # largest |q_dot| at landing (rad/s)
    momentum_drift: float          # kg m²/s


@dataclass(frozen=True)
class FlightCorrection(Result):
    """Torso pitch correction in a flight of ``flight_time`` for each strategy."""

    flight_time: float
    initial_momentum: float
    strokes: tuple[FlightStroke, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, positive=("flight_time",), finite=("initial_momentum",))

    def stroke(self, strategy: str) -> FlightStroke:
        for s in self.strokes:
            if s.strategy == strategy:
                return s
        raise UnknownNameError("strategy", strategy, f"one of {STRATEGIES}")

    def named_runs(self) -> dict[str, FlightStroke]:
        """Each strategy's stroke by name."""
        return {s.strategy: s for s in self.strokes}

    def primary_error(self) -> PrimaryError | None:
        """The largest joint tracking error over the strategies (rad): how far the legs and
        wheel were from the strokes that make the corrections compared."""
        if not self.strokes:
            return None
        return PrimaryError("largest joint tracking error over the strategies",
                            (max(s.max_tracking_error for s in self.strokes),), "rad")

    @property
    def verdict(self) -> Verdict:
        """No task to verify (:meth:`~reorient.verdict.Verdict.no_task`)."""
        return Verdict.no_task("a comparison of the torso pitch each leg strategy corrects in a "
                               "flight, not a target")

    def to_pandas(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame([{
            "strategy": s.strategy,
            "flight_time": self.flight_time,
            "wheel_stroke": s.amplitude[0], "knee_stroke": s.amplitude[1],
            "hip_stroke": s.amplitude[2],
            "delta_pitch": s.delta_pitch, "correction": s.correction,
            "correction_deg": np.degrees(s.correction),
            "max_tracking_error": s.max_tracking_error,
            "final_joint_speed": s.final_joint_speed, "momentum_drift": s.momentum_drift,
        } for s in self.strokes])

    def plot(self, ax: Any = None) -> Any:
        from reorient.plot.biped import plot_flight

        return plot_flight(self, ax)

    def summary(self) -> str:
        return "\n".join([
            f"flight of {self.flight_time:g} s, momentum {self.initial_momentum:g} kg m²/s: "
            "torso pitch correction per strategy",
            *(f"  {s.strategy:10s} {np.degrees(s.correction):+8.3f} deg "
              f"(tracking error {s.max_tracking_error:.2g} rad)" for s in self.strokes)])


def _torso_gain(model: FlightModel, q: np.ndarray) -> np.ndarray:
    """Torso pitch rate per joint rate at ``L = 0``: ``1 - A_j / A_theta0`` (angular row of
    the centroidal map; ``theta0_dot = -A_q q_dot / A_theta0``)."""
    return pitch_jacobian(model.params, model.wheel, q, 0.0)[2]


def _limit(motor: Motor, speed_per_amp: float, accel_per_amp: float, inertia: float) -> float:
    """Largest amplitude whose peak speed and peak torque stay inside the motor margins."""
    return min(SPEED_MARGIN * motor.output_no_load_speed / speed_per_amp,
               TORQUE_MARGIN * motor.torque_limit / (accel_per_amp * inertia))


def _room(q: float, sign: float, limits: tuple[float, float]) -> float:
    return max((limits[1] - q) if sign > 0 else (q - limits[0]), 0.0)


def _stroke(model: FlightModel, x0: np.ndarray, joints: tuple[int, ...],
            motors: tuple[Motor, Motor, Motor], flight_time: float
            ) -> tuple[np.ndarray, JointReference]:
    """Rest-to-rest quintic strokes that turn the torso nose-up (+).

    Each joint moves in the sign of its torso gain, as far as the quintic's peak speed
    ``1.875 A / T`` and peak torque ``5.77 A M_r[j, j] / T^2`` stay within the motor
    margins and a leg joint within its range.
    """
    q0 = x0[3:6]
    gain = _torso_gain(model, q0)
    m_r = np.diag(model.reduced_dynamics(x0)[0])
    ranges = (None, KNEE_RANGE, HIP_RANGE)
    amp = np.zeros(3)
    for j in joints:
        size = _limit(motors[j], QUINTIC_PEAK_SPEED / flight_time,
                      QUINTIC_PEAK_ACCEL / flight_time**2, m_r[j])
        sign = float(np.sign(gain[j]))
        lim = ranges[j]
        amp[j] = sign * (size if lim is None else min(size, _room(q0[j], sign, lim)))
    quintics = [Quintic.rest_to_rest(flight_time, q0[j], q0[j] + amp[j]) for j in range(3)]

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos, vel, acc = zip(*(qq(t) for qq in quintics), strict=True)
        return np.array(pos, dtype=float), np.array(vel, dtype=float), np.array(acc, dtype=float)

    return amp, reference


def _leg_cycle(model: FlightModel, x0: np.ndarray, motors: tuple[Motor, Motor, Motor],
               flight_time: float) -> tuple[np.ndarray, JointReference]:
    """Knee and hip round an ellipse and back: ``q2 = q2_0 + A2 (1 - cos 2 pi s) / 2``,
    ``q3 = q3_0 + A3 sin 2 pi s`` with ``s(t)`` a rest-to-rest quintic 0 -> 1 (wheel held).

    The loop runs clockwise in ``(q2, q3)`` for ``A2 A3 > 0`` (signed area
    ``-pi A2 A3 / 2``), so ``A3`` takes the sign that makes ``curl * area`` positive, with
    ``curl = d g3/d q2 - d g2/d q3`` of the torso gains at take-off.
    """
    q0 = x0[3:6]
    m_r = np.diag(model.reduced_dynamics(x0)[0])
    e2, e3 = np.array([0.0, CURL_STEP, 0.0]), np.array([0.0, 0.0, CURL_STEP])
    curl = ((_torso_gain(model, q0 + e2)[2] - _torso_gain(model, q0 - e2)[2])
            - (_torso_gain(model, q0 + e3)[1] - _torso_gain(model, q0 - e3)[1])) / (2 * CURL_STEP)
    ds, dds = QUINTIC_PEAK_SPEED / flight_time, QUINTIC_PEAK_ACCEL / flight_time**2
    # peak speed / acceleration per unit amplitude (maxima of the factors, added)
    knee_sign = 1.0 if _room(q0[1], 1.0, KNEE_RANGE) >= _room(q0[1], -1.0, KNEE_RANGE) else -1.0
    a2 = knee_sign * min(_room(q0[1], knee_sign, KNEE_RANGE),
                         _limit(motors[1], np.pi * ds, np.pi * (2 * np.pi * ds**2 + dds),
                                m_r[1]))
    a3 = min(_room(q0[2], 1.0, HIP_RANGE), _room(q0[2], -1.0, HIP_RANGE),
             _limit(motors[2], 2 * np.pi * ds, 2 * np.pi * (2 * np.pi * ds**2 + dds), m_r[2]))
    a3 *= -np.sign(curl) * knee_sign
    phase = Quintic.rest_to_rest(flight_time, 0.0, 1.0)

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, sd, sdd = (float(v) for v in phase(t))
        c, sn, w = np.cos(2 * np.pi * s), np.sin(2 * np.pi * s), 2 * np.pi
        pos = q0 + np.array([0.0, a2 * (1 - c) / 2, a3 * sn])
        vel = np.array([0.0, a2 * np.pi * sn * sd, a3 * w * c * sd])
        acc = np.array([0.0, a2 * np.pi * (w * c * sd**2 + sn * sdd),
                        a3 * w * (-w * sn * sd**2 + c * sdd)])
        return pos, vel, acc

    return np.array([0.0, a2, a3]), reference


def _check_leg_posture(posture: tuple[float, float, float]) -> None:
    q0 = _posture_q(posture)
    if not (KNEE_RANGE[0] <= q0[1] <= KNEE_RANGE[1] and HIP_RANGE[0] <= q0[2] <= HIP_RANGE[1]):
        raise InvalidParameterError("posture", posture, f"knee in {KNEE_RANGE}, hip in {HIP_RANGE}")


@dataclass(frozen=True)
class FlightOptions:
    """Inputs of a flight and their defaults (read by :func:`flight_correction` and the CLI).

    ``flight_time`` (s); ``params``, ``wheel``, ``motors`` ``None`` are the defaults;
    ``posture`` the absolute pitches at take-off (rad), knee and hip within
    :data:`KNEE_RANGE`, :data:`HIP_RANGE`; ``initial_momentum`` about the CoM (kg m²/s);
    ``dt`` the RK4 step (s).
    """

    flight_time: float = 0.4
    params: BipedParams | None = None
    wheel: WheelParams | None = None
    motors: tuple[Motor, Motor, Motor] | None = None
    posture: Sequence[float] = DEFAULT_POSTURE
    initial_momentum: float = 0.0
    dt: float = 1e-3

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        object.__setattr__(self, "flight_time", positive("flight_time", self.flight_time))
        object.__setattr__(self, "dt", positive("dt", self.dt))
        object.__setattr__(self, "initial_momentum", finite("initial_momentum", self.initial_momentum))
        posture = _posture(self.posture)
        _check_leg_posture(posture)
        object.__setattr__(self, "posture", posture)


def flight_steps(options: FlightOptions) -> int:
    """Integrator steps of the flight: ``flight_time`` at ``dt`` for every strategy."""
    return step_count("flight_time", options.flight_time, options.flight_time,
                      options.dt) * len(STRATEGIES)


@register("biped-flight", FlightOptions, "wheeled biped in free flight turns its torso by leg "
          "swing, wheel spin, both, or a closed leg cycle (the wheeled biped appendix)",
          steps=flight_steps, angles=("posture",), robots=("biped",))
def run_flight(options: FlightOptions) -> FlightCorrection:
    """The strategies of :data:`STRATEGIES` in the flight ``options`` describes
    (:func:`flight_correction`)."""
    flight_time = options.flight_time
    params = options.params or BipedParams.default()
    wheel = options.wheel or WheelParams.default()
    motors = options.motors or default_motors()
    model = FlightModel(params, wheel)
    q0 = _posture_q(options.posture)
    amap = centroidal_momentum_map(params, wheel, q0, 0.0)
    # base velocity (x0_d, y0_d, theta0_d) with the joints at rest: p = 0, L_G = L0
    v_base = np.linalg.solve(amap[:, :3], [0.0, 0.0, options.initial_momentum])
    x0 = np.concatenate([[0.0, 0.0, 0.0], q0, v_base, np.zeros(3)])
    strokes = []
    drift = 0.0
    for name in STRATEGIES:
        if name in STROKES:
            amp, reference = _stroke(model, x0, STROKES[name], motors, flight_time)
        else:
            amp, reference = _leg_cycle(model, x0, motors, flight_time)
        traj = simulate(model, FlightController(model, reference, motors), x0, flight_time,
                        dt=options.dt).check(f"biped flight, {name}")
        pitch = model.torso_pitch(traj.x)
        delta = float(pitch[-1] - pitch[0])
        if name == "hold":
            drift = delta
        ref = np.array([reference(t)[0] for t in traj.t])
        strokes.append(FlightStroke(name, amp, traj, pitch, delta, delta - drift,
                                    float(np.max(np.abs(_columns(traj, JOINTS) - ref))),
                                    float(np.max(np.abs(_columns(traj, JOINT_RATES)[-1]))),
                                    traj.momentum_drift()))
    return FlightCorrection(flight_time, options.initial_momentum, tuple(strokes))


def flight_correction(flight_time: float = FlightOptions.flight_time,
                      params: BipedParams | None = None, wheel: WheelParams | None = None,
                      motors: tuple[Motor, Motor, Motor] | None = None,
                      posture: Sequence[float] = FlightOptions.posture,
                      initial_momentum: float = FlightOptions.initial_momentum,
                      dt: float = FlightOptions.dt) -> FlightCorrection:
    """Torso pitch change in free flight by leg swing, wheel spin and both (motors limited).

    The robot leaves the ground at rest in ``posture`` with angular momentum
    ``initial_momentum`` about its CoM (CoM velocity zero; the CoM parabola does not affect
    the attitude). Each strategy drives its joints through a rest-to-rest quintic of
    duration ``flight_time`` (the others held); ``"hold"`` gives the passive drift.
    Defaults: :class:`FlightOptions`.
    """
    return run_flight(FlightOptions(flight_time, params, wheel, motors, posture,
                                    initial_momentum, dt))


__all__ = ["DEFAULT_POSTURE", "FlightCorrection", "FlightOptions", "FlightStroke", "StanceOptions",
           "StanceResult", "default_motors", "flight_correction", "run_flight", "run_stance",
           "stance_demo"]

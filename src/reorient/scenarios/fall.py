"""Falling robot: level the body before touchdown with the tail, the wheels, or both (seed 000).

Scenario ``fall``: inputs and defaults in :class:`FallOptions`, run by :func:`run_fall`
(:func:`falling` and :func:`fall_setup` take the same inputs as keywords).

A hybrid tail + wheel robot is dropped from height ``h``: its CoM falls for
``t_f = sqrt(2 h / g)`` while its attitude about the CoM evolves under conserved angular
momentum only (uniform gravity exerts no torque about the CoM). It starts with an attitude
error (default roll 60 deg, pitch -40 deg) and optionally a body angular velocity, i.e. a
nonzero momentum ``h^O = R A omega_0``; the goal is roll = pitch = 0 at touchdown.

Plant: full multibody dynamics (Pinocchio ABA on the URDF generated from the parameters,
:class:`~reorient.models.multibody.FloatingBaseDynamics`), attitude as a quaternion, four
wheel joints and the tail joint driven by motor torques. Controller, sampled at
``control_period``: ZYX angles from the quaternion, a minimum-jerk reference from the initial
to the level attitude over ``reference_fraction * t_f`` plus PD feedback
(:func:`~reorient.control.qp.reference_rate`), the QP (:class:`ReorientationQP`) choosing
wheel and tail rates, and a rate servo (:class:`RateServo`) turning them into motor torques
clipped to each motor's torque-speed band.

The three configurations are the same robot with an actuator held: ``tail`` (wheels held at
zero speed), ``wheels`` (tail held at rest), ``hybrid`` (both used).

The plant does not care about the attitude (quaternion); the controller works in ZYX angles,
so a run whose pitch passes within ~1e-9 of ±pi/2 stops with ``SingularityError``, and near
there the Euler-rate Jacobian grows like ``1 / cos(pitch)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import in_interval, positive
from reorient.constants import G_EARTH
from reorient.control.qp import RateServo, ReorientationQP, reference_rate
from reorient.control.quintic import Quintic
from reorient.errors import InfeasibleError, InvalidParameterError
from reorient.models.hybrid import (
    N_WHEELS,
    TAIL_JOINT,
    WHEEL_JOINTS,
    HybridParams,
    HybridTailWheel,
)
from reorient.models.multibody import FloatingBaseDynamics
from reorient.results import Result
from reorient.robot import builders
from reorient.rotations import euler_to_quat, matrix_to_euler, quat_to_matrix, wrap_angle
from reorient.scenarios.registry import register
from reorient.sim.core import Trajectory, joint_limit, simulate

if TYPE_CHECKING:
    import pandas as pd

#: configurations: which of (wheel, tail) is actuated
CONFIGURATIONS = {"tail": (False, True), "wheels": (True, False), "hybrid": (True, True)}
#: a servo torque beyond its motor band by more than this fraction of the current limit counts
#: as clipped (round-off of the QP's band rows is far below it)
CLIP_TOL = 1e-9


@dataclass(frozen=True)
class FallOptions:
    """Inputs of a fall and their defaults (the one place they are written; :func:`falling`,
    :func:`fall_setup` and the CLI read them from here).

    ``initial_attitude`` is ZYX ``[yaw, pitch, roll]`` (rad); ``initial_rate`` the initial body
    angular velocity ``omega^B`` (rad/s) with the appendages at rest; ``params`` ``None`` is
    :meth:`HybridParams.default`. ``dt`` is the RK4 step (s), ``control_period`` the sampling
    of the controller (s), ``gain`` the attitude feedback gain (1/s), ``reference_fraction``
    the part of the flight the minimum-jerk reference takes, ``weights`` the QP's. Sequences
    are stored as tuples.
    """

    params: HybridParams | None = None
    height: float = 1.0
    initial_attitude: Sequence[float] = (0.0, math.radians(-40.0), math.radians(60.0))
    initial_rate: Sequence[float] = (0.0, 0.0, 0.0)
    configurations: Sequence[str] = ("tail", "wheels", "hybrid")
    dt: float = 1e-3
    control_period: float = 2e-3
    gain: float = 15.0
    reference_fraction: float = 0.75
    weights: Sequence[float] = (0.02, 1.0, 1.0)

    def __post_init__(self) -> None:
        positive("height", self.height)
        in_interval("reference_fraction", self.reference_fraction, 0.0, 1.0, closed_lo=False)
        theta0 = np.array(self.initial_attitude, dtype=float)
        if theta0.shape != (3,):
            raise InvalidParameterError("initial_attitude", self.initial_attitude,
                                        "[yaw, pitch, roll]")
        if not np.all(np.isfinite(theta0)):
            raise InvalidParameterError("initial_attitude", self.initial_attitude,
                                        "finite angles (rad)")
        omega0 = np.array(self.initial_rate, dtype=float)
        if omega0.shape != (3,) or not np.all(np.isfinite(omega0)):
            raise InvalidParameterError("initial_rate", self.initial_rate,
                                        "a finite body angular velocity [wx, wy, wz] (rad/s)")
        positive("gain", self.gain)
        positive("control_period", self.control_period)
        if not self.configurations:
            raise InvalidParameterError("configurations", self.configurations,
                                        f"at least one of {tuple(CONFIGURATIONS)}")
        for name in self.configurations:
            if name not in CONFIGURATIONS:
                raise InvalidParameterError("configurations", name,
                                            f"one of {tuple(CONFIGURATIONS)}")
        object.__setattr__(self, "initial_attitude", tuple(float(v) for v in theta0))
        object.__setattr__(self, "initial_rate", tuple(float(v) for v in omega0))
        object.__setattr__(self, "configurations", tuple(self.configurations))
        object.__setattr__(self, "weights", tuple(self.weights))


@dataclass(frozen=True)
class FallRun(Result):
    """One configuration's fall: trajectory, attitude and the figures of merit."""

    name: str
    trajectory: Trajectory
    theta: np.ndarray
    """ZYX angles ``[yaw, pitch, roll]`` at every sample (rad), shape (N, 3)."""
    theta_target: np.ndarray
    touchdown_error: np.ndarray
    """``theta(t_f) - theta_target`` per axis ``[yaw, pitch, roll]`` (rad)."""
    peak_torque: tuple[float, float]
    """Largest ``|tau|`` of one wheel motor and of the tail motor (N m)."""
    peak_speed: tuple[float, float]
    """Largest ``|phi_dot|`` of the wheels and of the tail (rad/s)."""
    peak_power: tuple[float, float]
    """Largest ``|tau phi_dot|`` of one wheel motor and of the tail motor (W)."""
    tail_margin: float
    """Smallest distance of the tail to its stops over the run (rad); < 0 means it hit one."""
    relaxed_steps: int
    """Control steps where the torque rows were dropped to stay feasible."""
    clipped_steps: int
    """Control steps where the servo's requested torque left a motor's band and was clipped
    (the QP's torque rows keep this at zero unless they were relaxed)."""

    def figures(self) -> dict[str, float]:
        """The figures of merit, one row of :attr:`FallResult.table` (degrees and SI units)."""
        yaw, pitch, roll = np.degrees(self.touchdown_error)
        return {
            "roll error (deg)": roll, "pitch error (deg)": pitch, "yaw error (deg)": yaw,
            "peak wheel torque (N m)": self.peak_torque[0],
            "peak tail torque (N m)": self.peak_torque[1],
            "peak wheel speed (rad/s)": self.peak_speed[0],
            "peak tail speed (rad/s)": self.peak_speed[1],
            "peak wheel power (W)": self.peak_power[0],
            "peak tail power (W)": self.peak_power[1],
            "tail limit margin (deg)": math.degrees(self.tail_margin),
            "momentum drift (kg m^2/s)": self.trajectory.momentum_drift(),
            "relaxed steps": self.relaxed_steps, "clipped steps": self.clipped_steps,
        }

    def to_pandas(self) -> pd.DataFrame:
        """The trajectory's samples with the ZYX angles ``yaw``, ``pitch``, ``roll`` (rad)."""
        df = self.trajectory.to_pandas()
        for k, name in enumerate(("yaw", "pitch", "roll")):
            df[name] = self.theta[:, k]
        return df

    def plot(self) -> Any:
        from reorient.plot.hybrid import plot_fall_runs

        return plot_fall_runs((self,))

    def summary(self) -> str:
        yaw, pitch, roll = np.degrees(self.touchdown_error)
        return (f"{self.name}: touchdown error roll {roll:+.3g} deg, pitch {pitch:+.3g} deg, "
                f"yaw {yaw:+.3g} deg; tail margin {math.degrees(self.tail_margin):.3g} deg; "
                f"peak torque wheel {self.peak_torque[0]:.3g} N m, tail {self.peak_torque[1]:.3g} "
                f"N m; {self.relaxed_steps} relaxed, {self.clipped_steps} clipped steps")


@dataclass(frozen=True)
class FallResult(Result):
    """All configurations of one fall. ``touchdown_error`` is the primary (hybrid) run's."""

    params: HybridParams
    height: float
    flight_time: float
    h_world: np.ndarray
    runs: tuple[FallRun, ...]
    primary: str = field(default="hybrid")

    def run(self, name: str) -> FallRun:
        for r in self.runs:
            if r.name == name:
                return r
        raise KeyError(f"no run {name!r}; have {[r.name for r in self.runs]}")

    @property
    def touchdown_error(self) -> np.ndarray:
        """``[yaw, pitch, roll]`` error at touchdown of the primary run (rad)."""
        return self.run(self.primary).touchdown_error

    @property
    def table(self) -> pd.DataFrame:
        """Side-by-side comparison of the configurations (degrees and SI units)."""
        import pandas as pd

        return pd.DataFrame({r.name: r.figures() for r in self.runs}).T

    def to_pandas(self) -> pd.DataFrame:
        """:attr:`table`."""
        return self.table

    def plot(self) -> Any:
        from reorient.plot.hybrid import plot_fall

        return plot_fall(self)

    def summary(self) -> str:
        return "\n".join([f"fall from {self.height:g} m (t_f = {self.flight_time:.4g} s), "
                          f"momentum |h| = {np.linalg.norm(self.h_world):.3g} kg m^2/s:",
                          *(f"  {r.summary()}" for r in self.runs)])


class _Controller:
    """Sampled QP + servo; memory (previous command) restarts at t = 0, so a replay of the
    recorded states reproduces the commands."""

    def __init__(self, plant: FloatingBaseDynamics, qp: ReorientationQP, servo: RateServo,
                 theta0: np.ndarray, theta_target: np.ndarray, duration: float, gain: float,
                 h_world: np.ndarray) -> None:
        self.plant, self.qp, self.servo = plant, qp, servo
        self.theta0, self.delta = theta0, wrap_angle(theta_target - theta0)
        self.gain, self.h_world = gain, h_world
        self.progress = Quintic.rest_to_rest(duration, 0.0, 1.0)  # minimum jerk, held after
        names = plant.joint_names
        self._tail = names.index(TAIL_JOINT)
        self._wheels = [names.index(w) for w in WHEEL_JOINTS]
        self.u_prev = (0.0, 0.0)
        self.relaxed = self.clipped = 0

    def _gain(self, phi: tuple[float, float], n: int) -> np.ndarray:
        """The QP's coupled servo law on the plant's joints: each wheel takes a quarter of the
        wheel coordinate's torque, and the wheels' rate error is the coordinate's."""
        K2 = self.qp.servo_gain(phi)
        K = np.zeros((n, n))
        W, T = self._wheels, self._tail
        K[np.ix_(W, W)] = K2[0, 0] / N_WHEELS**2
        K[W, T] = K[T, W] = K2[0, 1] / N_WHEELS
        K[T, T] = K2[1, 1]
        return K

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if t == 0.0:
            self.u_prev, self.relaxed, self.clipped = (0.0, 0.0), 0, 0
        quat, angles, _, rates = self.plant.split(x)
        R = quat_to_matrix(quat)
        theta = matrix_to_euler(R)
        s, ds, _ = self.progress(t)
        ref = reference_rate(theta, self.theta0 + s * self.delta, ds * self.delta, self.gain)
        w0 = self._wheels[0]
        phi = (float(angles[w0]), float(angles[self._tail]))
        phi_dot = (float(rates[w0]), float(rates[self._tail]))
        h_body = R.T @ self.h_world
        try:
            u = self.qp.solve(theta, phi, phi_dot, ref, h_body, self.u_prev)
        except InfeasibleError:
            self.relaxed += 1
            u = self.qp.solve(theta, phi, phi_dot, ref, h_body, self.u_prev, relax_torque=True)
        self.u_prev = u
        cmd = np.empty(len(rates))
        cmd[self._wheels] = u[0]
        cmd[self._tail] = u[1]
        requested, applied = self.servo.command(cmd, rates, self._gain(phi, len(rates)))
        limit = np.array([m.torque_limit for m in self.servo.motors])
        if np.any(np.abs(applied - requested) > CLIP_TOL * limit):
            self.clipped += 1
        return applied


@dataclass(frozen=True)
class FallSetup:
    """Everything a fall needs before it runs: the plant, its initial state, the flight time,
    the conserved momentum, the target attitude and the servo; :meth:`controller` builds the
    controller of one configuration and :meth:`run` simulates it (what :func:`falling` does)."""

    options: FallOptions
    params: HybridParams
    flight_time: float
    model: HybridTailWheel
    plant: FloatingBaseDynamics
    x0: np.ndarray
    h_world: np.ndarray
    theta0: np.ndarray
    theta_target: np.ndarray
    servo: RateServo

    @property
    def height(self) -> float:
        return self.options.height

    @property
    def dt(self) -> float:
        return self.options.dt

    @property
    def control_period(self) -> float:
        return self.options.control_period

    def controller(self, configuration: str) -> _Controller:
        """A fresh sampled QP + servo controller for ``configuration`` (``tail``, ``wheels``,
        ``hybrid``); call it with ``control_period`` sampling."""
        if configuration not in CONFIGURATIONS:
            raise InvalidParameterError("configurations", configuration,
                                        f"one of {tuple(CONFIGURATIONS)}")
        o = self.options
        qp = ReorientationQP(self.model, weights=o.weights, horizon=o.control_period,
                             actuated=CONFIGURATIONS[configuration])
        return _Controller(self.plant, qp, self.servo, self.theta0, self.theta_target,
                           o.reference_fraction * self.flight_time, o.gain, self.h_world)

    def run(self, configuration: str) -> FallRun:
        """Simulate one configuration from release to touchdown."""
        ctrl = self.controller(configuration)
        tail_index = self.plant.layout.index(TAIL_JOINT)
        lo, hi = self.params.tail_limits
        traj = simulate(self.plant, ctrl, self.x0, self.flight_time, dt=self.dt,
                        control_period=self.control_period,
                        events=(joint_limit(tail_index, lo, hi, "tail stop", terminal=False),))
        return _summarise(configuration, traj, self.plant, self.theta_target, lo, hi, ctrl.relaxed,
                          ctrl.clipped)

    @classmethod
    def from_options(cls, options: FallOptions) -> FallSetup:
        """The plant, initial state and servo of the fall ``options`` describes."""
        p = HybridParams.default() if options.params is None else options.params
        theta0 = np.array(options.initial_attitude)
        omega0 = np.array(options.initial_rate)
        t_f = math.sqrt(2.0 * options.height / G_EARTH)
        model = HybridTailWheel(p)
        plant = FloatingBaseDynamics.from_urdf(builders.hybrid(p).to_urdf())
        quat0 = euler_to_quat(theta0)
        A0, _ = model.momentum_matrices(np.zeros(2))
        h_world = quat_to_matrix(quat0) @ A0 @ omega0
        x0 = plant.initial_state(quat0, np.zeros(N_WHEELS + 1), np.zeros(N_WHEELS + 1), h_world)
        theta_target = np.array([theta0[0], 0.0, 0.0])
        # servo: the QP's law tau = M_red(phi) (u - phi_dot) / T, one motor per plant joint
        motors = {**{w: p.wheel_motor for w in WHEEL_JOINTS}, TAIL_JOINT: p.tail_motor}
        servo = RateServo(tuple(motors[n] for n in plant.joint_names))
        return cls(options, p, t_f, model, plant, x0, h_world, theta0, theta_target, servo)


def fall_setup(params: HybridParams | None = None, height: float = FallOptions.height,
               initial_attitude: Sequence[float] = FallOptions.initial_attitude,
               initial_rate: Sequence[float] = FallOptions.initial_rate, dt: float = FallOptions.dt,
               control_period: float = FallOptions.control_period, gain: float = FallOptions.gain,
               reference_fraction: float = FallOptions.reference_fraction,
               weights: Sequence[float] = FallOptions.weights) -> FallSetup:
    """Validate a fall's inputs and build its :class:`FallSetup` (arguments as :func:`falling`)."""
    options = FallOptions(params, height, initial_attitude, initial_rate, dt=dt,
                          control_period=control_period, gain=gain,
                          reference_fraction=reference_fraction, weights=weights)
    return FallSetup.from_options(options)


@register("fall", FallOptions, "hybrid tail + wheel robot dropped and levelled by touchdown: "
          "tail vs wheels vs both (seed 000)")
def run_fall(options: FallOptions) -> FallResult:
    """One run per configuration of ``options`` (:func:`falling`)."""
    s = FallSetup.from_options(options)
    configurations = options.configurations
    runs = tuple(s.run(name) for name in configurations)
    primary = "hybrid" if "hybrid" in configurations else configurations[0]
    return FallResult(s.params, s.height, s.flight_time, s.h_world, runs, primary)


def falling(params: HybridParams | None = None, height: float = FallOptions.height,
            initial_attitude: Sequence[float] = FallOptions.initial_attitude,
            initial_rate: Sequence[float] = FallOptions.initial_rate,
            configurations: Sequence[str] = FallOptions.configurations,
            dt: float = FallOptions.dt, control_period: float = FallOptions.control_period,
            gain: float = FallOptions.gain, reference_fraction: float = FallOptions.reference_fraction,
            weights: Sequence[float] = FallOptions.weights) -> FallResult:
    """Drop the robot from ``height`` (m) and level it by touchdown; one run per configuration.

    ``initial_attitude`` is ZYX ``[yaw, pitch, roll]`` (rad); ``initial_rate`` the initial body
    angular velocity ``omega^B`` (rad/s) with the appendages at rest, which sets the conserved
    momentum ``h^O = R A omega_0``. The target keeps the initial yaw with roll = pitch = 0.
    Defaults: :class:`FallOptions`.
    """
    return run_fall(FallOptions(params, height, initial_attitude, initial_rate, configurations,
                                dt, control_period, gain, reference_fraction, weights))


def _summarise(name: str, traj: Trajectory, plant: FloatingBaseDynamics,
               theta_target: np.ndarray, lo: float, hi: float, relaxed: int,
               clipped: int) -> FallRun:
    layout = plant.layout
    theta = matrix_to_euler(quat_to_matrix(layout.block(traj.x, "quat")))
    err = wrap_angle(theta[-1] - theta_target)
    rates = layout.block(traj.x, "rates")
    it = plant.joint_names.index(TAIL_JOINT)
    iw = [plant.joint_names.index(w) for w in WHEEL_JOINTS]
    tail = traj.x[:, layout.index(TAIL_JOINT)]
    power = np.abs(traj.u * rates)
    return FallRun(
        name, traj, theta, theta_target, err,
        (float(np.abs(traj.u[:, iw]).max()), float(np.abs(traj.u[:, it]).max())),
        (float(np.abs(rates[:, iw]).max()), float(np.abs(rates[:, it]).max())),
        (float(power[:, iw].max()), float(power[:, it].max())),
        float(np.min(np.minimum(tail - lo, hi - tail))), relaxed, clipped)

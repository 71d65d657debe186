"""Falling robot: level the body before touchdown with the tail, the wheels, or both (seed 000).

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
    hybrid_urdf,
)
from reorient.models.multibody import FloatingBaseDynamics
from reorient.rotations import euler_to_quat, matrix_to_euler, quat_to_matrix, wrap_angle
from reorient.sim.core import Trajectory, joint_limit, simulate

if TYPE_CHECKING:
    import pandas as pd

#: configurations: which of (wheel, tail) is actuated
CONFIGURATIONS = {"tail": (False, True), "wheels": (True, False), "hybrid": (True, True)}
#: a servo torque beyond its motor band by more than this fraction of the current limit counts
#: as clipped (round-off of the QP's band rows is far below it)
CLIP_TOL = 1e-9


@dataclass(frozen=True)
class FallRun:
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


@dataclass(frozen=True)
class FallResult:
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

        rows = {}
        for r in self.runs:
            yaw, pitch, roll = np.degrees(r.touchdown_error)
            rows[r.name] = {
                "roll error (deg)": roll, "pitch error (deg)": pitch, "yaw error (deg)": yaw,
                "peak wheel torque (N m)": r.peak_torque[0],
                "peak tail torque (N m)": r.peak_torque[1],
                "peak wheel speed (rad/s)": r.peak_speed[0],
                "peak tail speed (rad/s)": r.peak_speed[1],
                "peak wheel power (W)": r.peak_power[0],
                "peak tail power (W)": r.peak_power[1],
                "tail limit margin (deg)": math.degrees(r.tail_margin),
                "momentum drift (kg m^2/s)": r.trajectory.momentum_drift(),
                "relaxed steps": r.relaxed_steps, "clipped steps": r.clipped_steps,
            }
        return pd.DataFrame(rows).T

    def plot(self) -> Any:
        from reorient.plot.hybrid import plot_fall

        return plot_fall(self)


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

    params: HybridParams
    height: float
    flight_time: float
    model: HybridTailWheel
    plant: FloatingBaseDynamics
    x0: np.ndarray
    h_world: np.ndarray
    theta0: np.ndarray
    theta_target: np.ndarray
    servo: RateServo
    dt: float
    control_period: float
    gain: float
    reference_fraction: float
    weights: tuple[float, ...]

    def controller(self, configuration: str) -> _Controller:
        """A fresh sampled QP + servo controller for ``configuration`` (``tail``, ``wheels``,
        ``hybrid``); call it with ``control_period`` sampling."""
        if configuration not in CONFIGURATIONS:
            raise InvalidParameterError("configurations", configuration,
                                        f"one of {tuple(CONFIGURATIONS)}")
        qp = ReorientationQP(self.model, weights=self.weights, horizon=self.control_period,
                             actuated=CONFIGURATIONS[configuration])
        return _Controller(self.plant, qp, self.servo, self.theta0, self.theta_target,
                           self.reference_fraction * self.flight_time, self.gain, self.h_world)

    def run(self, configuration: str) -> FallRun:
        """Simulate one configuration from release to touchdown."""
        ctrl = self.controller(configuration)
        tail_index = 4 + self.plant.joint_names.index(TAIL_JOINT)
        lo, hi = self.params.tail_limits
        traj = simulate(self.plant, ctrl, self.x0, self.flight_time, dt=self.dt,
                        control_period=self.control_period,
                        events=(joint_limit(tail_index, lo, hi, "tail stop", terminal=False),))
        return _summarise(configuration, traj, self.plant, self.theta_target, lo, hi, ctrl.relaxed,
                          ctrl.clipped)


def fall_setup(params: HybridParams | None = None, height: float = 1.0,
               initial_attitude: Sequence[float] = (0.0, math.radians(-40.0), math.radians(60.0)),
               initial_rate: Sequence[float] = (0.0, 0.0, 0.0), dt: float = 1e-3,
               control_period: float = 2e-3, gain: float = 15.0, reference_fraction: float = 0.75,
               weights: Sequence[float] = (0.02, 1.0, 1.0)) -> FallSetup:
    """Validate a fall's inputs and build its :class:`FallSetup` (arguments as :func:`falling`)."""
    p = HybridParams.default() if params is None else params
    height = positive("height", height)
    in_interval("reference_fraction", reference_fraction, 0.0, 1.0, closed_lo=False)
    theta0 = np.array(initial_attitude, dtype=float)
    if theta0.shape != (3,):
        raise InvalidParameterError("initial_attitude", initial_attitude, "[yaw, pitch, roll]")
    if not np.all(np.isfinite(theta0)):
        raise InvalidParameterError("initial_attitude", initial_attitude, "finite angles (rad)")
    omega0 = np.array(initial_rate, dtype=float)
    if omega0.shape != (3,) or not np.all(np.isfinite(omega0)):
        raise InvalidParameterError("initial_rate", initial_rate,
                                    "a finite body angular velocity [wx, wy, wz] (rad/s)")
    positive("gain", gain)
    positive("control_period", control_period)
    t_f = math.sqrt(2.0 * height / G_EARTH)
    model = HybridTailWheel(p)
    plant = FloatingBaseDynamics.from_urdf(hybrid_urdf(p))
    quat0 = euler_to_quat(theta0)
    A0, _ = model.momentum_matrices(np.zeros(2))
    h_world = quat_to_matrix(quat0) @ A0 @ omega0
    x0 = plant.initial_state(quat0, np.zeros(N_WHEELS + 1), np.zeros(N_WHEELS + 1), h_world)
    theta_target = np.array([theta0[0], 0.0, 0.0])
    # servo: the QP's law tau = M_red(phi) (u - phi_dot) / T, one motor per plant joint
    motors = {**{w: p.wheel_motor for w in WHEEL_JOINTS}, TAIL_JOINT: p.tail_motor}
    servo = RateServo(tuple(motors[n] for n in plant.joint_names))
    return FallSetup(p, height, t_f, model, plant, x0, h_world, theta0, theta_target, servo, dt,
                     control_period, gain, reference_fraction, tuple(weights))


def falling(params: HybridParams | None = None, height: float = 1.0,
            initial_attitude: Sequence[float] = (0.0, math.radians(-40.0), math.radians(60.0)),
            initial_rate: Sequence[float] = (0.0, 0.0, 0.0),
            configurations: Sequence[str] = ("tail", "wheels", "hybrid"),
            dt: float = 1e-3, control_period: float = 2e-3, gain: float = 15.0,
            reference_fraction: float = 0.75,
            weights: Sequence[float] = (0.02, 1.0, 1.0)) -> FallResult:
    """Drop the robot from ``height`` (m) and level it by touchdown; one run per configuration.

    ``initial_attitude`` is ZYX ``[yaw, pitch, roll]`` (rad); ``initial_rate`` the initial body
    angular velocity ``omega^B`` (rad/s) with the appendages at rest, which sets the conserved
    momentum ``h^O = R A omega_0``. The target keeps the initial yaw with roll = pitch = 0.
    """
    setup = fall_setup(params, height, initial_attitude, initial_rate, dt, control_period, gain,
                       reference_fraction, weights)
    if not configurations:
        raise InvalidParameterError("configurations", configurations,
                                    f"at least one of {tuple(CONFIGURATIONS)}")
    for name in configurations:
        if name not in CONFIGURATIONS:
            raise InvalidParameterError("configurations", name, f"one of {tuple(CONFIGURATIONS)}")
    runs = tuple(setup.run(name) for name in configurations)
    primary = "hybrid" if "hybrid" in configurations else configurations[0]
    return FallResult(setup.params, setup.height, setup.flight_time, setup.h_world, runs, primary)


def _summarise(name: str, traj: Trajectory, plant: FloatingBaseDynamics,
               theta_target: np.ndarray, lo: float, hi: float, relaxed: int,
               clipped: int) -> FallRun:
    theta = matrix_to_euler(quat_to_matrix(traj.x[:, :4]))
    err = theta[-1] - theta_target
    err = wrap_angle(err)
    n = len(plant.joint_names)
    rates = traj.x[:, 7 + n:]
    it = plant.joint_names.index(TAIL_JOINT)
    iw = [plant.joint_names.index(w) for w in WHEEL_JOINTS]
    tail = traj.x[:, 4 + it]
    power = np.abs(traj.u * rates)
    return FallRun(
        name, traj, theta, theta_target, err,
        (float(np.abs(traj.u[:, iw]).max()), float(np.abs(traj.u[:, it]).max())),
        (float(np.abs(rates[:, iw]).max()), float(np.abs(rates[:, it]).max())),
        (float(power[:, iw].max()), float(power[:, it].max())),
        float(np.min(np.minimum(tail - lo, hi - tail))), relaxed, clipped)

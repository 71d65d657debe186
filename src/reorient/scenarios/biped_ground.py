"""The wheeled biped on real ground, in MuJoCo with contact: balance after a push, and a jump.

* :func:`biped_balance` (scenario ``biped-balance``): the robot stands in an upright posture
  (:func:`~reorient.models.biped_ground.upright_posture`), its torso is pushed (an initial torso
  pitch rate ``push``, every other link at rest) and the LQR balance
  (:class:`~reorient.control.balance.BalanceController`) recovers it under the motors'
  torque-speed limits. It runs in MuJoCo with the wheel a cylinder on a plane with friction
  (:mod:`reorient.sim.mujoco_ground`) and, with the same controller and hold, in the rolling
  model (:class:`~reorient.models.biped_ground.RollingStance`); the result gives both torso
  pitches and their largest difference. :func:`largest_push` scans for the largest
  recoverable push.
* :func:`biped_jump` (scenario ``biped-jump``): takeoff by a knee stroke along the upright
  postures (a rest-to-rest quintic from ``crouch_knee`` to ``extended_knee``, its duration
  solved so that the predicted apex of the axle is ``height``, :func:`plan_takeoff`), flight
  (with ``flight_control`` the link pitches are driven to the landing posture,
  :class:`~reorient.control.balance.FlightPostureController`; without it the joints only move
  to the landing joint angles with the wheel locked to the shank, so the torso keeps the
  pitch rate it took off with), landing with the knee and hip as a spring-damper
  (:class:`~reorient.control.balance.LandingImpedance`), then balance. ``initial_pitch_rate`` is
  the torso pitch rate at the start of the takeoff stroke (a disturbance at takeoff).
  :func:`largest_takeoff_disturbance` scans for the largest one it lands from.

Phases are told from the state: flight begins when the axle is :data:`LIFTOFF_CLEARANCE`
above the wheel radius, touchdown when it is back within :data:`TOUCHDOWN_CLEARANCE`.

Predicted apex (:func:`plan_takeoff`): along the stroke's reference the rolling model gives the
floor's normal force; the wheel leaves when it reaches zero, the CoM then flies ballistically,
so the axle's apex above its standing height is
``y_G(t_lo) - r + v_G(t_lo)^2 / (2 g) - h_land`` with ``h_land`` the CoM's height above the axle
in the landing posture (the flight posture). The stroke is within the motors' limits when its
feedforward torque at each joint speed is inside :data:`TORQUE_MARGIN` of the motor's band up
to liftoff; the shortest such stroke gives the reachable maximum.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import bounded_fields, finite, instance, positive, typed_fields
from reorient.control.balance import (
    BalanceController,
    FlightPostureController,
    KneeStroke,
    LandingImpedance,
)
from reorient.control.computed_torque import FlightController
from reorient.errors import InvalidParameterError, SimulationFailedError
from reorient.models.biped import BipedParams, FlightModel, WheelParams, absolute_angles
from reorient.models.biped_ground import RollingStance, posture_joints, upright_posture
from reorient.motor import Motor
from reorient.results import PrimaryError, Result
from reorient.scenarios.biped import HIP_RANGE, KNEE_RANGE, default_motors
from reorient.scenarios.registry import register, step_count
from reorient.sim.core import Status, Trajectory, simulate
from reorient.sim.mujoco_ground import DEFAULT_FRICTION, ground_rollout
from reorient.verdict import Reason, Verdict

if TYPE_CHECKING:
    import pandas as pd

#: knee of the standing posture (rad) and the jump's crouch and extension (rad)
BALANCE_KNEE = 1.0
CROUCH_KNEE = 2.0
EXTENDED_KNEE = 0.4
#: a balance run has recovered when the torso is back within this of its posture (rad)
RECOVERY_TOL = math.radians(2.0)
#: a landing is upright when the torso stays within this of upright (rad) from
#: :data:`UPRIGHT_DELAY` (s) after touchdown on
UPRIGHT_TOL = math.radians(10.0)
UPRIGHT_DELAY = 0.5
#: axle height above the radius (m) that starts flight, and that ends it (touchdown)
LIFTOFF_CLEARANCE = 1e-3
TOUCHDOWN_CLEARANCE = 1e-4
#: the wheel counts as off the ground in balance past this clearance (m)
LIFT_TOL = 5e-3
#: fraction of each motor's torque band the takeoff feedforward may use (the rest is feedback's)
TORQUE_MARGIN = 0.9
#: samples of the stroke reference in :func:`plan_takeoff`, and the bisection's relative tolerance
PLAN_SAMPLES = 80
PLAN_RTOL = 1e-3
#: first torso slope tried (rad per rad of knee) and secant steps for the momentum-free takeoff
SLOPE_PROBE = -0.1
SLOPE_ITERATIONS = 2
#: passes of (duration for the apex, slope for the momentum) in :func:`plan_takeoff`
PLAN_PASSES = 2
#: shortest and longest stroke durations searched (s)
STROKE_BOUNDS = (0.03, 1.0)
#: the control period (s) of every run: the controller is sampled and held
CONTROL_PERIOD = 1e-3
#: most grid points a scan of the largest push or takeoff disturbance runs
MAX_SCAN = 10_000
#: phase names, in order
PHASES = ("takeoff", "flight", "landing", "balance")


def jump_motors() -> tuple[Motor, Motor, Motor]:
    """Wheel and hip of :func:`~reorient.scenarios.biped.default_motors`, and a jumping knee:
    250 N m stall, 40 rad/s no-load at the (lumped, both legs) knee output.

    A 0.3 m jump of the 9.6 kg default robot by a quintic knee stroke from 2.0 to 0.4 rad needs
    about 190 N m of knee torque near the crouch (:func:`plan_takeoff`); the 17 N m knee of
    ``default_motors`` reaches only a few centimetres (:func:`reachable_apex`).
    """
    wheel, _, hip = default_motors()
    return wheel, Motor.from_output(250.0, 40.0), hip


def _check_leg(field_name: str, posture: tuple[float, float, float]) -> None:
    q = posture_joints(posture)
    if not (KNEE_RANGE[0] <= q[1] <= KNEE_RANGE[1] and HIP_RANGE[0] <= q[2] <= HIP_RANGE[1]):
        raise InvalidParameterError(field_name, posture, f"knee in {KNEE_RANGE}, hip in {HIP_RANGE}")


def _fallen(x: np.ndarray) -> bool:
    """Any link pitched past horizontal."""
    return bool(np.any(np.abs(absolute_angles(x[:, 3:6], x[:, 2])) > np.pi / 2))


def _peaks(traj: Trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Largest ``|tau|``, ``|q_dot|`` and ``|tau q_dot|`` per joint (wheel, knee, hip)."""
    tau, rate = traj.u, traj.x[:, 9:12]
    return (np.max(np.abs(tau), axis=0), np.max(np.abs(rate), axis=0),
            np.max(np.abs(tau * rate), axis=0))


# ---------------------------------------------------------------------------------------
# balance


@dataclass(frozen=True)
class BalanceOptions:
    """Inputs of a balance run (read by :func:`biped_balance` and the CLI).

    ``push``: initial torso pitch rate (rad/s); ``duration`` (s); ``friction``: floor friction
    coefficient (> 0); ``knee``, ``torso_pitch``: the upright posture (rad); ``speed``: the
    wheel-speed command (m/s); ``params``, ``wheel``, ``motors`` None are the defaults; ``dt``
    the step of both simulators (s).
    """

    push: float = 0.0
    duration: float = 2.0
    friction: float = DEFAULT_FRICTION
    knee: float = BALANCE_KNEE
    torso_pitch: float = 0.0
    speed: float = 0.0
    params: BipedParams | None = None
    wheel: WheelParams | None = None
    motors: tuple[Motor, Motor, Motor] | None = None
    dt: float = 1e-3

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        object.__setattr__(self, "push", finite("push", self.push))
        object.__setattr__(self, "duration", positive("duration", self.duration))
        object.__setattr__(self, "friction", positive("friction", self.friction))
        object.__setattr__(self, "speed", finite("speed", self.speed))
        object.__setattr__(self, "dt", positive("dt", self.dt))
        bounded_fields(self, finite=("knee", "torso_pitch"))


@dataclass(frozen=True)
class BalanceResult(Result):
    """A push recovered (or not) in MuJoCo with contact, and the rolling model's run."""

    push: float
    posture: tuple[float, float, float]
    trajectory: Trajectory           # MuJoCo
    model_trajectory: Trajectory     # the rolling model, same controller and hold
    torso_pitch: np.ndarray          # MuJoCo (rad)
    model_torso_pitch: np.ndarray    # rolling model (rad)
    recovered: bool
    max_pitch_error: float           # max |torso pitch - posture| in MuJoCo (rad)
    model_agreement: float           # max |MuJoCo - model| torso pitch (rad)
    friction_ratio: float            # max |F| / N the rolling model asks of the floor
    peak_torque: np.ndarray
    peak_speed: np.ndarray
    peak_power: np.ndarray

    def primary_error(self) -> PrimaryError:
        """:attr:`max_pitch_error` (MuJoCo), the verdict's error."""
        return PrimaryError("largest torso pitch error (MuJoCo)", (self.max_pitch_error,), "rad",
                            ("pitch",))

    @property
    def verdict(self) -> Verdict:
        """Recovered from the push: in MuJoCo the torso ends within :data:`RECOVERY_TOL` of its
        posture, the wheels on the floor and the robot standing; the error is the largest
        torso pitch error of the run."""
        reasons = () if self.recovered else (Reason("fell", "not recovered from the push"),)
        return Verdict("recover from the push", self.recovered, self.max_pitch_error,
                       RECOVERY_TOL, reasons)

    def to_pandas(self) -> pd.DataFrame:
        df = self.trajectory.to_pandas()
        df["torso_pitch"] = self.torso_pitch
        df["model_torso_pitch"] = self.model_torso_pitch
        df["torso_pitch_error"] = self.torso_pitch - self.posture[2]
        return df

    def plot(self, axes: Any = None) -> Any:
        from reorient.plot.biped_ground import plot_balance

        return plot_balance(self, axes)

    def summary(self) -> str:
        return (f"balance after a {self.push:g} rad/s torso push (MuJoCo, contact): "
                f"{'recovered' if self.recovered else 'NOT recovered'}; max torso pitch error "
                f"{math.degrees(self.max_pitch_error):.3g} deg; MuJoCo vs rolling model "
                f"{math.degrees(self.model_agreement):.3g} deg; friction use {self.friction_ratio:.2f}; "
                f"peak torque (wheel, knee, hip) "
                f"{', '.join(f'{v:.3g}' for v in self.peak_torque)} N m")


def _balance_setup(options: BalanceOptions) -> tuple[RollingStance, FlightModel,
                                                       BalanceController, np.ndarray]:
    params = options.params or BipedParams.default()
    wheel = options.wheel or WheelParams.default()
    motors = options.motors or default_motors()
    posture = upright_posture(params, options.knee, options.torso_pitch)
    _check_leg("posture", posture)
    model = RollingStance(params, wheel)
    ctrl = BalanceController(model, posture, motors, speed=options.speed)
    x0 = model.state(ctrl.linearization.s, np.array([0.0, 0.0, 0.0, options.push]))
    return model, FlightModel(params, wheel), ctrl, x0


def _recovered(x: np.ndarray, pitch: np.ndarray, target: float, radius: float) -> bool:
    return (not _fallen(x) and bool(np.all(x[:, 1] < radius + LIFT_TOL))
            and abs(float(pitch[-1]) - target) < RECOVERY_TOL)


@register("biped-balance", BalanceOptions, "wheeled biped balances on the floor after a torso push "
          "(LQR, motor limits; MuJoCo with wheel-floor contact vs the rolling model)",
          steps=lambda o: 2 * step_count("duration", o.duration, o.duration, o.dt),  # both engines
          angles=("knee", "torso_pitch"), robots=("biped",))
def run_balance(options: BalanceOptions) -> BalanceResult:
    """The balance run ``options`` describes (:func:`biped_balance`)."""
    model, flight, ctrl, x0 = _balance_setup(options)
    ours = simulate(model, ctrl, x0, options.duration, dt=options.dt,
                    control_period=CONTROL_PERIOD, drift_tol=math.inf).check(
        f"biped balance after push = {options.push:g} rad/s, rolling model")
    mj = ground_rollout(flight, ctrl, x0, options.duration, options.friction, options.dt,
                        CONTROL_PERIOD).check(
        f"biped balance after push = {options.push:g} rad/s, MuJoCo")
    pitch, model_pitch = model.torso_pitch(mj.x), model.torso_pitch(ours.x)
    n = min(len(pitch), len(model_pitch))
    forces = np.array([model.contact_force(x, u) for x, u in zip(ours.x, ours.u, strict=True)])
    ratio = float(np.max(np.abs(forces[:, 0]) / np.maximum(forces[:, 1], 1e-12)))
    target = ctrl.posture[2]
    peaks = _peaks(mj)
    return BalanceResult(options.push, ctrl.posture, mj, ours, pitch, model_pitch,
                         _recovered(mj.x, pitch, target, model.wheel.radius),
                         float(np.max(np.abs(pitch - target))),
                         float(np.max(np.abs(pitch[:n] - model_pitch[:n]))), ratio, *peaks)


def biped_balance(push: float = 0.0, **options: Any) -> BalanceResult:
    """Balance after an initial torso pitch rate ``push`` (rad/s), in MuJoCo with contact;
    other inputs: :class:`BalanceOptions`. ``result.recovered``, ``result.max_pitch_error``
    (rad)."""
    return run_balance(BalanceOptions(push=push, **options))


def _sign(sign: object) -> float:
    """The direction of a scan: a finite nonzero number (only its sign is used)."""
    v = finite("sign", sign)
    if v == 0.0:
        raise InvalidParameterError("sign", sign, "nonzero (+1 or -1)")
    return v


def _first_failure(ok: Callable[[float], bool], upper: float, step: float) -> float:
    """Largest ``d`` on the grid ``0, step, 2 step, ... <= upper`` with ``ok`` true at every grid
    point up to it (a scan, not a bisection: success need not be monotone in ``d``)."""
    if upper / step > MAX_SCAN:
        raise InvalidParameterError("step", step, f">= upper / {MAX_SCAN} = {upper / MAX_SCAN:g} (at "
                                    f"most {MAX_SCAN} runs a scan)")
    best = 0.0
    for d in np.arange(step, upper + 0.5 * step, step):
        if not ok(float(d)):
            break
        best = float(d)
    return best


def largest_push(options: BalanceOptions | None = None, upper: float = 20.0, step: float = 0.25,
                 engine: str = "mujoco", sign: float = 1.0) -> float:
    """Largest torso push (rad/s, in the direction ``sign``) the balance recovers from with
    every smaller push on the grid of ``step`` also recovered (:func:`_first_failure`): in
    MuJoCo with contact (``engine="mujoco"``) or in the rolling model (``"model"``, which never
    slips). A run that fails counts as not recovered."""
    opts = BalanceOptions() if options is None else instance("options", options, BalanceOptions)
    if engine not in ("mujoco", "model"):
        raise InvalidParameterError("engine", engine, "'mujoco' or 'model'")
    sign = _sign(sign)

    def ok(push: float) -> bool:
        o = BalanceOptions(**{**opts.__dict__, "push": math.copysign(push, sign)})
        model, flight, ctrl, x0 = _balance_setup(o)
        if engine == "mujoco":
            traj = ground_rollout(flight, ctrl, x0, o.duration, o.friction, o.dt, CONTROL_PERIOD)
        else:
            traj = simulate(model, ctrl, x0, o.duration, dt=o.dt, control_period=CONTROL_PERIOD,
                            drift_tol=math.inf)
        if traj.status is Status.FAILED:
            return False
        return _recovered(traj.x, model.torso_pitch(traj.x), ctrl.posture[2], model.wheel.radius)

    return _first_failure(ok, positive("upper", upper), positive("step", step))


# ---------------------------------------------------------------------------------------
# jump


@dataclass(frozen=True)
class TakeoffPlan:
    """A knee stroke and what the rolling model predicts of it (module docstring)."""

    stroke: KneeStroke
    liftoff_time: float       # s after the stroke starts
    liftoff_speed: float      # CoM vertical speed at liftoff (m/s)
    predicted_apex: float     # axle above its standing height (m)
    max_apex: float           # the shortest stroke within the motor limits gives this (m)
    liftoff_momentum: float   # angular momentum at liftoff after the torso slope (kg m^2/s)

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("liftoff_time",), finite=(
            "liftoff_speed", "predicted_apex", "max_apex", "liftoff_momentum"))


def _stroke_prediction(model: RollingStance, motors: tuple[Motor, Motor, Motor], crouch: float,
                       extended: float, landing: tuple[float, float, float], duration: float,
                       slope: float = 0.0) -> tuple[float, float, float, bool, float]:
    """``(t_lo, v_lo, apex, within_limits, L_lo)`` of a stroke of ``duration`` with torso slope
    ``slope`` (module docstring); ``L_lo`` the angular momentum about the contact at liftoff."""
    stroke = KneeStroke(crouch, extended, duration, torso_slope=slope)
    ctrl = BalanceController(model, upright_posture(model.params, crouch), motors, stroke=stroke)
    r, g = model.wheel.radius, model.gravity
    ts = np.linspace(0.0, duration, PLAN_SAMPLES)
    within = True
    com = np.zeros((len(ts), 2))
    lo = len(ts) - 1
    for i, t in enumerate(ts):
        s, s_dot, tau = ctrl.reference(float(t))
        x = model.state(s, s_dot)
        com[i] = model.center_of_mass(x)
        for j, m in enumerate(motors):
            low, high = m.torque_bounds(s_dot[j + 1])
            within &= bool(TORQUE_MARGIN * low <= tau[j] <= TORQUE_MARGIN * high)
        if model.contact_force(x, tau)[1] <= 0.0:
            lo = i
            break
    v = np.gradient(com[: lo + 1, 1], ts[: lo + 1]) if lo > 0 else np.zeros(1)
    h_land = model.center_of_mass(model.state(np.concatenate([[0.0], posture_joints(landing)]),
                                              np.zeros(4)))[1] - r
    v_lo = max(float(v[-1]), 0.0)
    apex = float(com[lo, 1] - r + v_lo**2 / (2.0 * g) - h_land) if lo < len(ts) - 1 else 0.0
    return float(ts[lo]), v_lo, apex, within, model.momentum(x)


def _shortest_stroke(predict: Callable[[float], tuple[float, float, float, bool, float]]
                     ) -> tuple[float, float]:
    """Shortest stroke duration within the motor limits (feasibility grows with the duration,
    bisection on :data:`STROKE_BOUNDS`) and its predicted apex."""
    lo, hi = STROKE_BOUNDS
    if not predict(hi)[3]:
        raise InvalidParameterError("motors", "too weak", "able to hold the crouch and extend "
                                    f"the knee in {hi:g} s")
    if predict(lo)[3]:
        return lo, predict(lo)[2]
    while hi - lo > PLAN_RTOL * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if predict(mid)[3] else (mid, hi)
    return hi, predict(hi)[2]


@functools.lru_cache(maxsize=32)
def plan_takeoff(model: RollingStance, motors: tuple[Motor, Motor, Motor], height: float,
                 crouch: float = CROUCH_KNEE, extended: float = EXTENDED_KNEE,
                 landing: tuple[float, float, float] | None = None) -> TakeoffPlan:
    """The knee stroke whose predicted axle apex is ``height`` (m), within the motors' limits
    (module docstring); raises :class:`InvalidParameterError` on ``height`` with the reachable
    maximum if it is beyond it."""
    height = positive("height", height)
    landing = landing or upright_posture(model.params, BALANCE_KNEE)

    def predict(T: float, slope: float = 0.0) -> tuple[float, float, float, bool, float]:
        return _stroke_prediction(model, motors, crouch, extended, landing, T, slope)

    t_min, max_apex = _shortest_stroke(predict)
    if height > max_apex:
        raise InvalidParameterError("height", height, f"<= {max_apex:.3g} m, the reachable apex "
                                    "with these motors")
    slope, lo = 0.0, t_min
    for _ in range(PLAN_PASSES):
        lo, hi = t_min, STROKE_BOUNDS[1]   # the apex falls as the stroke lengthens
        while hi - lo > PLAN_RTOL * hi:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if predict(mid, slope)[2] >= height else (lo, mid)
        # the torso slope that leaves no angular momentum at liftoff (secant: L is near linear)
        slopes = [slope, slope + SLOPE_PROBE]
        moments = [predict(lo, s)[4] for s in slopes]
        for _ in range(SLOPE_ITERATIONS):
            if moments[-1] == moments[-2]:
                break
            slopes.append(slopes[-1] - moments[-1] * (slopes[-1] - slopes[-2])
                          / (moments[-1] - moments[-2]))
            moments.append(predict(lo, slopes[-1])[4])
        slope = slopes[-1]
    t_lo, v_lo, apex, _, _ = predict(lo, slope)
    return TakeoffPlan(KneeStroke(crouch, extended, lo, torso_slope=slope), t_lo, v_lo, apex,
                       max_apex, moments[-1])


def reachable_apex(model: RollingStance, motors: tuple[Motor, Motor, Motor],
                   crouch: float = CROUCH_KNEE, extended: float = EXTENDED_KNEE,
                   landing: tuple[float, float, float] | None = None) -> float:
    """The largest predicted axle apex (m) of a knee stroke within the motors' limits."""
    landing = landing or upright_posture(model.params, BALANCE_KNEE)
    return _shortest_stroke(
        lambda T: _stroke_prediction(model, motors, crouch, extended, landing, T))[1]


class JumpController:
    """Takeoff, flight, landing and balance, told from the state (module docstring).

    The only mutable part is the phase log (:attr:`switches`: the time each phase began), kept
    because the touchdown of a landing is the same state as standing: the controller must
    remember it has flown. Called at every control sample in order.
    """

    def __init__(self, model: RollingStance, motors: tuple[Motor, Motor, Motor],
                 plan: TakeoffPlan, landing: tuple[float, float, float], flight_control: bool,
                 stiffness: float, damping: float, landing_time: float) -> None:
        self.model, self.motors, self.landing = model, motors, landing
        self.flight_control = flight_control
        self.stiffness, self.damping, self.landing_time = stiffness, damping, landing_time
        self.takeoff = BalanceController(model, upright_posture(model.params, plan.stroke.start),
                                         motors, stroke=plan.stroke)
        self.flight_model = FlightModel(model.params, model.wheel, model.gravity)
        self.switches: dict[str, float] = {"takeoff": 0.0}
        self.touchdown_state: np.ndarray | None = None
        self._flight: Callable[[float, np.ndarray], np.ndarray] | None = None
        self._balance: BalanceController | None = None

    @property
    def phase(self) -> str:
        return [p for p in PHASES if p in self.switches][-1]

    def _begin_flight(self, t: float, x: np.ndarray) -> None:
        self.switches["flight"] = t
        if self.flight_control:
            self._flight = FlightPostureController(self.flight_model, self.landing, self.motors)
        else:  # joints to the landing angles, the wheel locked to the shank: no attitude feedback
            target = posture_joints(self.landing)
            target[0] = x[3]
            ref = (target, np.zeros(3), np.zeros(3))
            self._flight = FlightController(self.flight_model, lambda _t: ref, self.motors)

    def _begin_landing(self, t: float, x: np.ndarray) -> None:
        self.switches["landing"] = t
        self.touchdown_state = x.copy()
        self._balance = BalanceController(self.model, self.landing, self.motors, theta0=float(x[2]))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        r = self.model.wheel.radius
        phase = self.phase
        if phase == "takeoff" and x[1] > r + LIFTOFF_CLEARANCE:
            self._begin_flight(t, x)
        elif phase == "flight" and x[1] < r + TOUCHDOWN_CLEARANCE and x[7] <= 0.0:
            self._begin_landing(t, x)
        elif phase == "landing" and t >= self.switches["landing"] + self.landing_time:
            self.switches["balance"] = t
        phase = self.phase
        if phase == "takeoff":
            return self.takeoff(t, x)
        if phase == "flight":
            assert self._flight is not None
            return self._flight(t, x)
        assert self._balance is not None
        if phase == "landing":
            return LandingImpedance(self._balance, self.stiffness, self.damping)(t, x)
        return self._balance(t, x)


@dataclass(frozen=True)
class JumpOptions:
    """Inputs of a jump (read by :func:`biped_jump` and the CLI).

    ``height``: requested apex of the axle above its standing height (m); ``initial_pitch_rate``:
    torso pitch rate at the start of the takeoff (rad/s); ``flight_control``: drive the link
    pitches in flight (else the joints only go to the landing angles); ``crouch_knee``,
    ``extended_knee``, ``landing_knee``: knee angles of the stroke and of the landing posture
    (rad); ``stiffness`` (N m/rad), ``damping`` (N m s/rad), ``landing_time`` (s) of the landing
    impedance; ``settle``: time simulated after the touchdown (s); ``max_flight``: longest flight
    waited for (s); ``friction`` > 0; ``params``, ``wheel`` None are the defaults, ``motors`` None
    is :func:`jump_motors`; ``dt`` (s).
    """

    height: float = 0.3
    initial_pitch_rate: float = 0.0
    flight_control: bool = True
    crouch_knee: float = CROUCH_KNEE
    extended_knee: float = EXTENDED_KNEE
    landing_knee: float = BALANCE_KNEE
    stiffness: float = 150.0
    damping: float = 8.0
    landing_time: float = 0.3
    settle: float = 1.0
    max_flight: float = 1.5
    friction: float = DEFAULT_FRICTION
    params: BipedParams | None = None
    wheel: WheelParams | None = None
    motors: tuple[Motor, Motor, Motor] | None = None
    dt: float = 1e-3

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        object.__setattr__(self, "height", positive("height", self.height))
        object.__setattr__(self, "initial_pitch_rate",
                           finite("initial_pitch_rate", self.initial_pitch_rate))
        for name in ("stiffness", "landing_time", "settle", "max_flight", "friction", "dt"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        for name in ("crouch_knee", "extended_knee", "landing_knee", "damping"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))
        if not self.crouch_knee > self.extended_knee:
            raise InvalidParameterError("extended_knee", self.extended_knee,
                                        f"< crouch_knee = {self.crouch_knee:g} rad (a leg extension)")


@dataclass(frozen=True)
class JumpResult(Result):
    """A jump in MuJoCo with contact: the run, its phases and what it measured."""

    options: JumpOptions
    plan: TakeoffPlan
    trajectory: Trajectory
    torso_pitch: np.ndarray
    phases: dict[str, float]          # phase -> start time (s)
    apex_height: float                # axle above standing height (m)
    touchdown_pitch_error: float      # torso pitch at touchdown minus its target (rad)
    landed_upright: bool
    peak_torque: np.ndarray
    peak_speed: np.ndarray
    peak_power: np.ndarray

    def primary_error(self) -> PrimaryError:
        """:attr:`touchdown_pitch_error`, the verdict's error."""
        return PrimaryError("torso pitch error at touchdown", (self.touchdown_pitch_error,), "rad",
                            ("pitch",))

    @property
    def verdict(self) -> Verdict:
        """Landed upright: the torso within :data:`UPRIGHT_TOL` of upright from
        :data:`UPRIGHT_DELAY` after touchdown on; the error is the torso pitch at touchdown
        minus its target."""
        reasons = () if self.landed_upright else (Reason("fell", "did not land upright"),)
        return Verdict("land upright", self.landed_upright, self.touchdown_pitch_error,
                       UPRIGHT_TOL, reasons)

    def to_pandas(self) -> pd.DataFrame:
        df = self.trajectory.to_pandas()
        df["torso_pitch"] = self.torso_pitch
        starts = sorted(self.phases.items(), key=lambda kv: kv[1])
        df["phase"] = [next(p for p, s in reversed(starts) if t >= s) for t in df["t"]]
        return df

    def plot(self, axes: Any = None) -> Any:
        from reorient.plot.biped_ground import plot_jump

        return plot_jump(self, axes)

    def summary(self) -> str:
        mode = "with" if self.options.flight_control else "without"
        return (f"jump to {self.options.height:g} m (planned apex {self.plan.predicted_apex:.3g} m, "
                f"max {self.plan.max_apex:.3g} m) {mode} flight control, takeoff pitch rate "
                f"{self.options.initial_pitch_rate:g} rad/s: apex {self.apex_height:.3g} m, "
                f"touchdown pitch error {math.degrees(self.touchdown_pitch_error):.3g} deg, "
                f"{'landed upright' if self.landed_upright else 'did NOT land upright'}; peak torque "
                f"(wheel, knee, hip) {', '.join(f'{v:.3g}' for v in self.peak_torque)} N m, "
                f"peak mechanical power {', '.join(f'{v:.3g}' for v in self.peak_power)} W")


def _jump_setup(options: JumpOptions) -> tuple[RollingStance, tuple[Motor, Motor, Motor],
                                               TakeoffPlan, tuple[float, float, float]]:
    params = options.params or BipedParams.default()
    wheel = options.wheel or WheelParams.default()
    motors = options.motors or jump_motors()
    model = RollingStance(params, wheel)
    landing = upright_posture(params, options.landing_knee)
    for name, knee in (("crouch_knee", options.crouch_knee), ("extended_knee", options.extended_knee)):
        _check_leg(name, upright_posture(params, knee))
    _check_leg("landing_knee", landing)
    plan = plan_takeoff(model, motors, options.height, options.crouch_knee,
                        options.extended_knee, landing)
    return model, motors, plan, landing


def jump_steps(options: JumpOptions) -> int:
    """Integrator steps of the jump, at most: the longest stroke searched
    (:data:`STROKE_BOUNDS`), ``max_flight`` and ``settle`` at ``dt``."""
    seconds = STROKE_BOUNDS[1] + options.max_flight + options.settle
    longer = "max_flight" if options.max_flight > options.settle else "settle"
    return step_count(longer, getattr(options, longer), seconds, options.dt)


@register("biped-jump", JumpOptions, "wheeled biped jumps (knee stroke within motor limits), "
          "corrects its pitch in flight and lands compliantly (MuJoCo with wheel-floor contact)",
          steps=jump_steps, angles=("crouch_knee", "extended_knee", "landing_knee"),
          robots=("biped",))
def run_jump(options: JumpOptions) -> JumpResult:
    """The jump ``options`` describes (:func:`biped_jump`)."""
    model, motors, plan, landing = _jump_setup(options)
    ctrl = JumpController(model, motors, plan, landing, options.flight_control,
                          options.stiffness, options.damping, options.landing_time)
    x0 = model.state(ctrl.takeoff.linearization.s,
                     np.array([0.0, 0.0, 0.0, options.initial_pitch_rate]))
    t_final = plan.stroke.duration + options.max_flight + options.settle
    traj = ground_rollout(FlightModel(model.params, model.wheel), ctrl, x0, t_final,
                          options.friction, options.dt, CONTROL_PERIOD).check(
        f"biped jump (height = {options.height:g} m, initial_pitch_rate = "
        f"{options.initial_pitch_rate:g} rad/s), MuJoCo")
    pitch = model.torso_pitch(traj.x)
    r = model.wheel.radius
    phases = dict(ctrl.switches)
    td = phases.get("landing")
    if td is None:
        upright, td_error = False, float("nan")
    else:
        td_error = float(pitch[np.searchsorted(traj.t, td)])
        after = traj.t >= td + UPRIGHT_DELAY
        late = traj.x[traj.t >= td]
        upright = (bool(np.any(after)) and bool(np.all(np.abs(pitch[after]) < UPRIGHT_TOL))
                   and not _fallen(late) and bool(np.all(traj.x[after, 1] < r + LIFT_TOL)))
        keep = traj.t <= td + options.settle + 1e-12
        traj = replace(traj, t=traj.t[keep], x=traj.x[keep], u=traj.u[keep],
                       momentum=traj.momentum[keep])
        pitch = pitch[keep]
    apex = float(np.max(traj.x[:, 1]) - r)
    return JumpResult(options, plan, traj, pitch, phases, apex, td_error, upright, *_peaks(traj))


def biped_jump(height: float = 0.3, initial_pitch_rate: float = 0.0, flight_control: bool = True,
               **options: Any) -> JumpResult:
    """Jump to an axle apex ``height`` (m) above standing, with a torso pitch rate
    ``initial_pitch_rate`` (rad/s) at takeoff, with or without the flight correction, in MuJoCo
    with contact; other inputs: :class:`JumpOptions`. ``result.landed_upright``,
    ``result.touchdown_pitch_error`` (rad), ``result.apex_height`` (m)."""
    return run_jump(JumpOptions(height=height, initial_pitch_rate=initial_pitch_rate,
                                flight_control=flight_control, **options))


def largest_takeoff_disturbance(options: JumpOptions | None = None, upper: float = 10.0,
                                step: float = 0.25, sign: float = 1.0) -> float:
    """Largest takeoff torso pitch rate (rad/s, in the direction ``sign``) the jump lands upright
    from, with every smaller rate on the grid of ``step`` landing too (:func:`_first_failure`);
    a jump whose run fails does not land."""
    opts = JumpOptions() if options is None else instance("options", options, JumpOptions)
    sign = _sign(sign)

    def ok(rate: float) -> bool:
        o = JumpOptions(**{**opts.__dict__, "initial_pitch_rate": math.copysign(rate, sign)})
        try:
            return run_jump(o).landed_upright
        except SimulationFailedError:
            return False

    return _first_failure(ok, positive("upper", upper), positive("step", step))


__all__ = ["BALANCE_KNEE", "CROUCH_KNEE", "EXTENDED_KNEE", "BalanceOptions", "BalanceResult",
           "JumpController", "JumpOptions", "JumpResult", "TakeoffPlan", "biped_balance",
           "biped_jump", "jump_motors", "largest_push", "largest_takeoff_disturbance",
           "plan_takeoff", "reachable_apex", "run_balance", "run_jump"]

"""Falling robot: level the body before touchdown with its appendages (any robot).

Scenario ``fall``: inputs and defaults in :class:`FallOptions`, run by :func:`run_fall`
(:func:`falling` and :func:`fall_setup` take the same inputs as keywords).

A robot -- the hybrid tail + reaction-wheel robot of the hybrid-robot appendix (the hybrid robot appendix) by
default, or any :class:`~reorient.robot.RobotSpec` with appendage groups and motors (a builder
or a URDF) -- is dropped from height ``h``: its CoM falls for ``t_f = sqrt(2 h / g)`` while its
attitude about the CoM evolves under conserved angular momentum only (uniform gravity exerts no
torque about the CoM). It starts with an attitude error (default roll 60 deg, pitch -40 deg),
the appendages at rest at their initial shape (``initial_shape``; default each group's
admissible value nearest its reference ``phi = 0``, where each joint sits at its group offset,
so no joint starts outside its limits), and optionally a body angular velocity, i.e. a
nonzero momentum ``h^O = R A omega_0``; the goal is roll = pitch = 0 at touchdown with the initial yaw.

Plant: full multibody dynamics (Pinocchio ABA, :meth:`RobotSpec.plant`), attitude as a
quaternion, one DOF per driven joint (a URDF ``<mimic>`` follower held on its leader), motor
torques as inputs, inside compliant joint stops at
the joints' limits (:class:`~reorient.models.stops.JointStops`; the MuJoCo twin has the same
stops as soft joint limits), so an appendage driven into a stop rests on it in both engines. Controller
(:class:`~reorient.control.attitude.QPController`), sampled at ``control_period``: a
minimum-jerk reference from the initial to the level attitude over ``reference_fraction *
t_f`` with feedback, the QP (:class:`~reorient.control.qp.ReorientationQP`) choosing the
group rates, and the group servo turning them into joint torques clipped to the motors'
torque-speed bands. Near pitch ±90 deg the reference switches to body rates on SO(3), so a
release at gimbal lock is levelled like any other.

**Accuracy.** A fall's momentum drift is measured against the momentum its motion moves, the
appendages' own ``|B phi_dot|`` at its largest (:meth:`FallSetup.motion_momentum`; or ``|H_0|``
if larger), not against 1 kg m^2/s: an attitude error from a momentum error ``dh`` grows as
``dh / A`` over the flight and the motion as ``|B phi_dot| / A``, so the ratio is about the
attitude error relative to the motion. Over :data:`FALL_DRIFT_TOL` the run is INACCURATE,
with the RK4 step that would meet it. The step is the robot's unless given (:func:`fall_step`:
1 ms halved until its fastest stop has ``omega_n dt <=``
:data:`~reorient.models.stops.STOP_ACCURACY`), and every step is cut where a stop's contact
changes (:mod:`reorient.models.stops`, "Steps cut at contact"). Measured, every leg joint a
group: Go2 and A1 with their URDF motors (0.25 ms: their calves' stops ring at 1323 and 944
rad/s) and Solo12 with its real 2.7 N m motors COMPLETE within 3.4e-5, 9.5e-4 and 5e-8 deg
of an eighth of the step (before the cuts, at 1 ms: Go2 INACCURATE 0.0115 deg off, A1
INACCURATE 1.05 deg off and not converging down to 1/64 ms). A closed loop can still be
chaotic on its own: Solo12 given 1000 N m, 1000 rad/s motors (its file's placeholders) whirls
its legs at 790 rad/s and its body at 100 rad/s, a group turning ~1.6 rad per control period
where the QP predicts one period ahead; our engine and MuJoCo then part from 1e-11 to degrees
after 0.1 s (an open-loop replay of the same torques agrees to 2e-6 deg).
The placeholders are read as unknown (:data:`reorient.robot.urdf.PLACEHOLDER_POWER`).

A *configuration* is the same robot with only some groups used (the others held at zero
rate): named subsets, or group names joined with ``+`` (``"tail+wheel"``). Default: each group
alone and all together (``"all"``); for the hybrid robot the names ``tail``, ``wheels`` and
``hybrid`` of the seed. ``validate=True`` flies each configuration again in MuJoCo with the
same controller in the loop and reports the attitude difference at touchdown, twice: against
the MJCF of the description's own writer, and (a robot read from a URDF file) against MuJoCo's
own import of the raw file, so a flaw shared by the plant and the writer cannot pass
unnoticed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import (
    finite,
    in_interval,
    instance,
    nonnegative,
    positive,
    real_array,
    sequence_items,
    typed_args,
    typed_fields,
    whole_multiple,
)
from reorient.constants import G_EARTH
from reorient.control.attitude import AttitudeReference, QPController
from reorient.control.landing import (
    QP_STOP_INSET,
    LandingReport,
    PlanController,
    check_replan_period,
)
from reorient.control.qp import GroupServo, ReorientationQP
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.events import Event
from reorient.models.contracts import ReducedModel, nearest_admissible
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.models.multibody import FloatingBaseDynamics
from reorient.models.stops import JointStops, check_step, resolving_step
from reorient.motor import Motor
from reorient.results import PrimaryError, Result
from reorient.robot import RobotSpec, builders
from reorient.robot.stops import joint_torques, spec_limits
from reorient.rotations import (
    euler_to_quat,
    matrix_to_euler,
    quat_to_matrix,
    rotation_log,
    wrap_angle,
)
from reorient.scenarios.registry import register, step_count
from reorient.sim.core import Status, Trajectory, simulate
from reorient.sim.floating_loop import simulate_qp
from reorient.sim.loop import PlantEngine, Run, guard
from reorient.verdict import LEVEL_TOLERANCE, Verdict, attitude_verdict

if TYPE_CHECKING:
    import pandas as pd

#: the hybrid robot's configurations (the hybrid robot appendix): which groups each one uses
HYBRID_CONFIGURATIONS = {"tail": ("tail",), "wheels": ("wheel",), "hybrid": ("wheel", "tail")}
#: name of the configuration that uses every group of a robot description
ALL = "all"
#: the drift guard of a fall: the momentum's drift relative to the larger of ``|H_0|`` and the
#: momentum the motion moves (:meth:`FallSetup.motion_momentum`, ``|B phi_dot|``). An attitude
#: error from a momentum error ``dh`` grows as ``dh / A`` over the flight, the motion's as
#: ``|B phi_dot| / A``: this is about the attitude error relative to the motion (module docstring)
FALL_DRIFT_TOL = 1e-5
#: the longest step a fall takes unless given one (s): RK4 at 1 ms, halved for a robot whose
#: fastest stop needs it (:func:`fall_step`)
DEFAULT_STEP = 1e-3
#: the least motion momentum a drift is measured against (kg m^2/s): a fall that moves nothing
MOTION_FLOOR = 1e-12
#: how a fall is simulated: the compiled closed loop (:func:`reorient.sim.floating_loop.simulate_qp`)
#: or :func:`reorient.simulate` with the Python plant (Pinocchio) and controller
ENGINES = ("compiled", "python")
#: the fall's controllers: the per-step QP on a minimum-jerk reference, or plan-and-track
#: (:class:`~reorient.control.landing.PlanController`; flown with the Python engine)
CONTROLLERS = ("qp", "plan")
#: the part of the flight a landing plan takes (the rest is tracked level)
LANDING_FRACTION = 0.9


@dataclass(frozen=True)
class FallOptions:
    """Inputs of a fall and their defaults (the one place they are written; :func:`falling`,
    :func:`fall_setup` and the CLI read them from here).

    ``robot`` is a :class:`RobotSpec` with appendage groups (and motors on them), a
    :class:`HybridParams` (the hybrid robot; ``None`` is :meth:`HybridParams.default`).
    ``initial_attitude`` is ZYX ``[yaw, pitch, roll]`` (rad); ``initial_rate`` the initial body
    angular velocity ``omega^B`` (rad/s) with the appendages at rest; ``configurations`` the
    configuration names (module docstring; empty: the default set). ``dt`` is the RK4 step
    (s; None, the default: :data:`DEFAULT_STEP` halved until the robot's fastest stop resolves,
    :func:`fall_step`), ``control_period`` the sampling of the controller (s, a multiple of ``dt``), ``gain``
    the attitude feedback gain (1/s), ``reference_fraction`` the part of the flight the
    minimum-jerk reference takes, ``weights`` the QP's; ``validate`` adds a MuJoCo run of each
    configuration; ``engine`` is one of :data:`ENGINES` (:func:`falling`); ``initial_shape``
    each group's coordinate at release, one per group or ``{group: value}`` (rad or m; default
    each group's admissible value nearest 0, :func:`release_shape`; stored completed, one per
    group); ``tolerance`` (rad, > 0) the roll and pitch error a level landing accepts
    (:attr:`FallResult.verdict`); ``controller`` one of :data:`CONTROLLERS` (``"plan"``: a
    kinematic landing plan made at release and every ``replan_period`` s, a whole multiple of
    ``control_period``, done by :data:`LANDING_FRACTION` of the flight and tracked through the
    QP; :mod:`reorient.control.landing`). Sequences are stored as tuples.
    """

    robot: RobotSpec | HybridParams | None = None
    height: float = 1.0
    initial_attitude: Sequence[float] = (0.0, math.radians(-40.0), math.radians(60.0))
    initial_rate: Sequence[float] = (0.0, 0.0, 0.0)
    configurations: Sequence[str] = ()
    dt: float | None = None
    control_period: float = 2e-3
    gain: float = 15.0
    reference_fraction: float = 0.75
    weights: Sequence[float] = (0.02, 1.0, 1.0)
    validate: bool = False
    engine: str = "compiled"
    initial_shape: Sequence[float] | Mapping[str, float] | None = None
    tolerance: float = LEVEL_TOLERANCE
    controller: str = "qp"
    replan_period: float = 0.1

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        positive("tolerance", self.tolerance)
        if self.controller not in CONTROLLERS:
            raise InvalidParameterError("controller", self.controller, f"one of {CONTROLLERS}")
        if self.engine not in ENGINES:
            raise InvalidParameterError("engine", self.engine, f"one of {ENGINES}")
        if not (self.robot is None or isinstance(self.robot, RobotSpec | HybridParams)):
            raise InvalidParameterError("robot", self.robot, "a RobotSpec or HybridParams")
        positive("height", self.height)
        positive("control_period", self.control_period)
        if self.dt is not None:
            positive("dt", self.dt)
            if self.dt > self.control_period:  # the step is the one too long (a period holds whole steps)
                raise InvalidParameterError("dt", self.dt, f"<= control_period = {self.control_period:g} s")
        # the chosen step (fall_step) halves the longest one, so this covers it too
        _check_period(self.control_period, self.dt if self.dt is not None
                      else min(DEFAULT_STEP, self.control_period))
        in_interval("reference_fraction", self.reference_fraction, 0.0, 1.0, closed_lo=False)
        check_replan_period(self.replan_period, self.control_period)
        shortest = 0.5 * G_EARTH * self.control_period**2  # a flight of one control period
        if self.height < shortest:
            raise InvalidParameterError("height", self.height, f">= {shortest:.3g} m (a flight "
                                        f"of at least one control_period = {self.control_period:g} s)")
        theta0 = real_array("initial_attitude", self.initial_attitude, (3,))
        if not np.all(np.isfinite(theta0)):
            raise InvalidParameterError("initial_attitude", self.initial_attitude,
                                        "finite angles (rad)")
        omega0 = real_array("initial_rate", self.initial_rate, (3,))
        if not np.all(np.isfinite(omega0)):
            raise InvalidParameterError("initial_rate", self.initial_rate,
                                        "a finite body angular velocity [wx, wy, wz] (rad/s)")
        positive("gain", self.gain)
        if not self.spec.appendages:
            raise InvalidParameterError("robot", self.spec.name, "a robot with at least one appendage "
                                        "group (RobotSpec.from_urdf(..., appendages=[...]))")
        _check_actuation(self.spec)
        if isinstance(self.configurations, str):
            raise InvalidTypeError("configurations", self.configurations,
                                   f"a sequence of names among {tuple(configurations(self.spec))}")
        names = tuple(sequence_items("configurations", self.configurations))
        for i, name in enumerate(names):
            if not isinstance(name, str):
                raise InvalidTypeError(f"configurations[{i}]", name, "a configuration name among "
                                       f"{tuple(configurations(self.spec))}")
        object.__setattr__(self, "configurations", names)
        configurations(self.spec, self.configurations)  # names known
        object.__setattr__(self, "initial_attitude", tuple(float(v) for v in theta0))
        object.__setattr__(self, "initial_rate", tuple(float(v) for v in omega0))
        weights = sequence_items("weights", self.weights, 3)
        object.__setattr__(self, "weights", tuple(nonnegative(f"weights[{i}]", w)
                                                  for i, w in enumerate(weights)))
        if self.initial_shape is not None:
            object.__setattr__(self, "initial_shape",  # a mapping completed with the defaults
                               tuple(float(v) for v in release_shape(self.spec, self.initial_shape)))

    @property
    def params(self) -> HybridParams | None:
        """The hybrid robot's parameters, or None for another robot."""
        return _kit(self.robot).params

    @property
    def spec(self) -> RobotSpec:
        """The robot description (the hybrid robot's from its parameters)."""
        return _kit(self.robot).spec


@dataclass
class _Kit:
    """What a fall builds from its robot alone (the description, the QP's model, the plant and
    its stops, the QPs by configuration), kept for the next fall of the same robot object. The
    falls of one robot share them: a plant's Pinocchio model edited in place (``fall_setup(...)
    .plant.model``) would reach the next falls; build a new robot instead. A QP's workspace is
    not to be stepped from two threads at once (the sweep executors use processes)."""

    robot: RobotSpec | HybridParams | None
    params: HybridParams | None
    spec: RobotSpec
    _parts: tuple[ReducedModel, FloatingBaseDynamics, JointStops | None] | None = None
    qps: dict[tuple[Any, ...], ReorientationQP] = field(default_factory=dict)

    def parts(self) -> tuple[ReducedModel, FloatingBaseDynamics, JointStops | None]:
        """``(model, plant, stops)``: the hybrid robot's QP reads its mass matrix from an exact
        fitted table (fast path), any other robot's from its compiled tree."""
        if self._parts is None:
            p, spec = self.params, self.spec
            model: ReducedModel = HybridTailWheel(p) if p is not None else spec.reduced()
            plant = spec.plant()
            limits = spec_limits(spec)
            stops = JointStops(plant, limits, torques=joint_torques(spec)) if limits else None
            self._parts = model, plant, stops
        return self._parts


#: the kits of the last robots flown, by the identity of the ``robot`` option (a sweep's points
#: share their base's robot object; frozen descriptions, so a kept kit never goes stale)
_KITS: dict[int, _Kit] = {}
_KITS_KEPT = 4


def _kit(robot: RobotSpec | HybridParams | None) -> _Kit:
    kit = _KITS.pop(id(robot), None)  # re-inserted last: the least recently flown goes first
    if kit is not None and kit.robot is robot:
        _KITS[id(robot)] = kit
    else:
        params = HybridParams.default() if robot is None else (
            robot if isinstance(robot, HybridParams) else None)
        spec = robot if isinstance(robot, RobotSpec) else builders.hybrid(params)  # type: ignore[arg-type]
        kit = _KITS[id(robot)] = _Kit(robot, params, spec)
        while len(_KITS) > _KITS_KEPT:
            del _KITS[next(iter(_KITS))]
    return kit


def _check_period(control_period: float, dt: float) -> None:
    """``control_period`` a whole multiple of the step ``dt`` (s), or the typed error naming it."""
    whole_multiple("control_period", control_period, dt, f"dt = {dt:g} s")


def fall_step(options: FallOptions) -> float:
    """The RK4 step (s) of the fall ``options`` describes: its ``dt``, or when that is None
    :data:`DEFAULT_STEP` (or the control period if shorter) halved until every stop resolves
    (:func:`~reorient.models.stops.resolving_step`, ``omega_n dt <=``
    :data:`~reorient.models.stops.STOP_ACCURACY`)."""
    instance("options", options, FallOptions)
    if options.dt is not None:
        return options.dt
    stops = _kit(options.robot).parts()[2]
    return resolving_step(() if stops is None else stops.stops,
                          min(DEFAULT_STEP, options.control_period))


def _check_actuation(spec: RobotSpec) -> None:
    """Every group without a motor has a known speed bound from its joints' velocities (the
    QP's rate limit); a joint whose velocity is unknown (URDF's placeholder 0, or no
    ``<limit>``) leaves the group needing a motor, named with the joint and the key."""
    joints = {j.name: j for j in spec.joints}
    for g in spec.appendages:
        if g.motor is None and not math.isfinite(g.coordinate_speed(joints)):
            unknown = [n for n in g.joints if not math.isfinite(joints[n].velocity)]
            raise InvalidParameterError(
                f"appendage group {g.name!r} motor", None,
                f"a motor (motors.{g.name} in a scenario file): joint {unknown[0]!r} has no known "
                "<limit velocity> (0 or missing in the URDF), so nothing bounds the group's speed")


class InitialShapeError(InvalidParameterError):
    """A fall's initial shape has the wrong size, an unknown group, or a group outside its
    joints' limits."""


def release_shape(spec: RobotSpec, initial_shape: Sequence[float] | Mapping[str, float] | None = None
                  ) -> np.ndarray:
    """Each group's coordinate ``phi`` at release, in :attr:`RobotSpec.appendage_names` order:
    ``initial_shape`` gives one value per group (rad or m), or ``{group: value}`` for some of them;
    the others (all, for None) start at their admissible value nearest 0
    (:func:`~reorient.models.contracts.nearest_admissible`, as the planner rests), so no joint
    starts outside its limits. A value outside the range that keeps every joint of its group
    within its limits (:meth:`~reorient.robot.parts.AppendageGroup.coordinate_range`) raises
    :class:`InitialShapeError` naming the group."""
    instance("spec", spec, RobotSpec)
    joints = {j.name: j for j in spec.joints}
    groups = spec.appendages
    ranges = [g.coordinate_range(joints) for g in groups]
    empty = [g.name for g, (lo, hi) in zip(groups, ranges, strict=True) if lo > hi]
    if empty:
        raise InitialShapeError("appendage groups", empty, "groups whose ratios and offsets "
                                "admit a coordinate within every joint's limits")
    lower, upper = (np.array([r[i] for r in ranges]) for i in (0, 1))
    phi = nearest_admissible(lower, upper)
    names = [g.name for g in groups]
    shape = initial_shape
    if isinstance(shape, Mapping):
        unknown = sorted(str(k) for k in shape if k not in names)
        if unknown:
            raise InitialShapeError("initial_shape", unknown, f"group names among {names}")
        items = [(names.index(k), k, v) for k, v in shape.items()]
    elif shape is not None:
        if isinstance(shape, str | bytes) or not isinstance(shape, Sequence | np.ndarray) \
                or len(shape) != len(names):
            raise InitialShapeError("initial_shape", shape, f"{len(names)} values, one per group "
                                    f"{names} (rad or m), or {{group: value}}")
        items = [(k, n, v) for k, (n, v) in enumerate(zip(names, shape, strict=True))]
    else:
        items = []
    for k, name, value in items:
        try:
            v = finite(f"initial_shape {name!r}", value)
        except InvalidParameterError as exc:
            raise InitialShapeError(exc.field, value, exc.bound) from None
        if not lower[k] <= v <= upper[k]:
            raise InitialShapeError(f"initial_shape {name!r}", v, f"within [{lower[k]:.6g}, "
                                    f"{upper[k]:.6g}] (the group's joints' limits)")
        phi[k] = v
    return phi


def configurations(spec: RobotSpec, names: Sequence[str] = ()) -> dict[str, tuple[str, ...]]:
    """``{configuration: groups it uses}`` for ``names`` (empty: each group alone and all;
    the hybrid robot's ``tail``, ``wheels``, ``hybrid``). A name is a named configuration or
    group names joined with ``+``."""
    instance("spec", spec, RobotSpec)
    names = sequence_items("names", names)
    groups = spec.appendage_names
    named = (dict(HYBRID_CONFIGURATIONS) if set(groups) == {"wheel", "tail"}
             else {**{g: (g,) for g in groups}, ALL: groups})
    if not names:
        return named
    out = {}
    for i, name in enumerate(names):
        if not isinstance(name, str):
            raise InvalidTypeError(f"names[{i}]", name, "a configuration name")
        parts = named.get(name) or tuple(p.strip() for p in name.split("+"))
        unknown = [p for p in parts if p not in groups]
        if unknown:
            raise InvalidParameterError("configurations", name, f"one of {tuple(named)} or "
                                        f"group names joined with '+' (groups: {groups})")
        out[name] = tuple(g for g in groups if g in parts)
    return out


@dataclass(frozen=True)
class FallRun(Result):
    """One configuration's fall: trajectory, attitude and the figures of merit."""

    name: str
    groups: tuple[str, ...]
    """The appendage groups this configuration used."""
    trajectory: Trajectory
    theta: np.ndarray
    """ZYX angles ``[yaw, pitch, roll]`` at every sample (rad), shape (N, 3)."""
    theta_target: np.ndarray
    touchdown_error: np.ndarray
    """``theta(t_f) - theta_target`` per axis ``[yaw, pitch, roll]`` (rad)."""
    peak_torque: dict[str, float]
    """Largest joint ``|tau|`` in each group (N m): one motor of a coupled group."""
    peak_speed: dict[str, float]
    """Largest joint ``|q_dot|`` in each group (rad/s)."""
    peak_power: dict[str, float]
    """Largest joint ``|tau q_dot|`` in each group (W)."""
    limit_margin: dict[str, float]
    """Smallest distance of each limited group's coordinate to its stops over the run (rad);
    < 0 means it went past one."""
    counters: dict[str, int]
    """Control steps relaxed / clipped / past a stop / held / in body-rate mode
    (:class:`~reorient.control.attitude.QPController`)."""
    joints: dict[str, tuple[str, ...]]
    """The plant joints of every group of the robot, by group name."""
    mujoco_difference: float | None = None
    """Attitude difference at touchdown between this run and its MuJoCo twin (rad), if run."""
    raw_difference: float | None = None
    """The same against MuJoCo built from the robot's raw URDF file by MuJoCo's own import
    (rad; :func:`reorient.sim.mujoco.raw_urdf_mjcf`), if run and MuJoCo takes the file."""
    raw_note: str = ""
    """Why the raw-file replay did not run (no file, or MuJoCo's refusal), if asked for."""
    landing: LandingReport | None = None
    """The plan-and-track controller's account (``controller="plan"``): reachable or not, the
    planner's minimum time and the height that would suffice, the plans made."""

    @property
    def relaxed_steps(self) -> int:
        """Control steps where the torque rows were dropped to stay feasible."""
        return self.counters["relaxed"]

    @property
    def clipped_steps(self) -> int:
        """Control steps where the servo's requested torque left a motor's band and was clipped
        (the QP's torque rows keep this at zero unless they were relaxed)."""
        return self.counters["clipped"]

    @property
    def tail_margin(self) -> float:
        """:attr:`limit_margin` of the ``tail`` group (rad)."""
        return self.limit_margin["tail"]

    def figures(self) -> dict[str, float]:
        """The figures of merit, one row of :attr:`FallResult.table` (degrees and SI units)."""
        yaw, pitch, roll = np.degrees(self.touchdown_error)
        out: dict[str, float] = {"roll error (deg)": roll, "pitch error (deg)": pitch,
                                 "yaw error (deg)": yaw}
        for label, values in (("peak {} torque (N m)", self.peak_torque),
                              ("peak {} speed (rad/s)", self.peak_speed),
                              ("peak {} mechanical power (W)", self.peak_power)):
            out.update({label.format(g): v for g, v in values.items()})
        out.update({f"{g} limit margin (deg)": math.degrees(v) for g, v in self.limit_margin.items()})
        out["momentum drift (kg m^2/s)"] = self.trajectory.momentum_drift()
        out.update({f"{k} steps": v for k, v in self.counters.items()})
        if self.mujoco_difference is not None:
            out["MuJoCo attitude difference (deg)"] = math.degrees(self.mujoco_difference)
        if self.raw_difference is not None:
            out["raw-file MuJoCo attitude difference (deg)"] = math.degrees(self.raw_difference)
        if self.landing is not None:
            out["plan reachable"] = float(self.landing.reachable)
            out["plan minimum time (s)"] = (math.nan if self.landing.minimum_time is None
                                            else self.landing.minimum_time)
            out["plan sufficient height (m)"] = (math.nan if self.landing.sufficient_height is None
                                                 else self.landing.sufficient_height)
        return out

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
        margins = ", ".join(f"{g} {math.degrees(v):.3g} deg" for g, v in self.limit_margin.items())
        torques = ", ".join(f"{g} {v:.3g} N m" for g, v in self.peak_torque.items())
        counts = ", ".join(f"{v} {k}" for k, v in self.counters.items() if v)
        text = (f"{self.name}: touchdown error roll {roll:+.3g} deg, pitch {pitch:+.3g} deg, "
                f"yaw {yaw:+.3g} deg; peak torque {torques}")
        if margins:
            text += f"; stop margin {margins}"
        if counts:
            text += f"; steps: {counts}"
        if self.mujoco_difference is not None:
            text += f"; MuJoCo differs by {math.degrees(self.mujoco_difference):.3g} deg"
        if self.raw_difference is not None:
            text += f", MuJoCo from the raw file by {math.degrees(self.raw_difference):.3g} deg"
        elif self.raw_note:
            text += f" (no raw-file replay: {self.raw_note})"
        if self.landing is not None:
            text += f"; {self.landing.line()}"
        if self.trajectory.status is not Status.COMPLETED:  # the reader sees it first
            text = f"[{self.trajectory.status.name}: {self.trajectory.message}] {text}"
        return text


@dataclass(frozen=True)
class FallResult(Result):
    """All configurations of one fall. ``touchdown_error`` is the primary run's (the one using
    every group: ``hybrid`` or ``all`` when present)."""

    robot: RobotSpec
    params: HybridParams | None
    height: float
    flight_time: float
    h_world: np.ndarray
    runs: tuple[FallRun, ...]
    primary: str = field(default="hybrid")
    tolerance: float = LEVEL_TOLERANCE
    """Roll and pitch error a level landing accepts (rad, :attr:`verdict`)."""

    @property
    def verdict(self) -> Verdict:
        """Whether the primary run landed level within :attr:`tolerance` with no joint past a
        stop (:func:`reorient.verdict.attitude_verdict`)."""
        r = self.run(self.primary)
        return attitude_verdict(r.touchdown_error, self.tolerance, r.limit_margin,
                                f"land level (roll and pitch), configuration {r.name!r}")

    def run(self, name: str) -> FallRun:
        for r in self.runs:
            if r.name == name:
                return r
        raise KeyError(f"no run {name!r}; have {[r.name for r in self.runs]}")

    @property
    def touchdown_error(self) -> np.ndarray:
        """``[yaw, pitch, roll]`` error at touchdown of the primary run (rad)."""
        return self.run(self.primary).touchdown_error

    def named_runs(self) -> dict[str, FallRun]:
        """Every configuration's run by name."""
        return {r.name: r for r in self.runs}

    def primary_error(self) -> PrimaryError:
        """The primary run's :attr:`touchdown_error`."""
        return PrimaryError(f"touchdown attitude error ({self.primary})", tuple(self.touchdown_error),
                            "rad", ("yaw", "pitch", "roll"), attitude=True)

    def results_table(self) -> pd.DataFrame:
        """:attr:`table`."""
        return self.table

    def mujoco_differences(self) -> dict[str, float]:
        """Each replayed run's MuJoCo agreement; a fall from a URDF file also has
        ``"<run> (raw URDF)"``, MuJoCo's own import of the file (rad)."""
        out = {}
        for r in self.runs:
            if r.mujoco_difference is not None:
                out[r.name] = float(r.mujoco_difference)
            if r.raw_difference is not None:
                out[f"{r.name} (raw URDF)"] = float(r.raw_difference)
        return out

    def motor_runs(self) -> dict[str, tuple[Trajectory, Motor, str, str, str]]:
        """For the report's ``motor_use`` figure, each motor-driven group of the primary run by
        name: (trajectory, motor, torque input, speed state, angle state) of its first joint
        (one motor of a coupled group, as :attr:`FallRun.peak_torque`)."""
        r = self.run(self.primary)
        return {g.name: (r.trajectory, g.motor, f"tau_{g.joints[0]}", f"{g.joints[0]}_dot",
                         g.joints[0])
                for g in self.robot.appendages if g.motor is not None and g.name in r.groups}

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
        return "\n".join([self.verdict.line(), f"{self.robot.name} dropped from {self.height:g} m "
                          f"(t_f = {self.flight_time:.4g} s), "
                          f"momentum |h| = {np.linalg.norm(self.h_world):.3g} kg m^2/s:",
                          *(f"  {r.summary()}" for r in self.runs)])


@dataclass(frozen=True)
class FallSetup:
    """Everything a fall needs before it runs: the plant, its initial state, the flight time,
    the conserved momentum, the target attitude; :meth:`controller` builds the controller of
    one configuration and :meth:`run` simulates it (what :func:`falling` does)."""

    options: FallOptions
    spec: RobotSpec
    flight_time: float
    model: ReducedModel
    plant: FloatingBaseDynamics
    x0: np.ndarray
    h_world: np.ndarray
    theta0: np.ndarray
    theta_target: np.ndarray
    configurations: dict[str, tuple[str, ...]]
    stops: JointStops | None
    """The plant inside its compliant joint stops (None when no driven joint has limits)."""

    @property
    def params(self) -> HybridParams | None:
        return self.options.params

    @property
    def height(self) -> float:
        return self.options.height

    @property
    def dt(self) -> float:
        """The RK4 step (s): :func:`fall_step`."""
        return fall_step(self.options)

    @property
    def control_period(self) -> float:
        return self.options.control_period

    def controller(self, configuration: str) -> QPController | PlanController:
        """A fresh sampled QP + servo controller for ``configuration`` (or, with
        ``controller="plan"``, the plan-and-track one around the same QP); call it with
        ``control_period`` sampling."""
        if configuration not in self.configurations:
            raise InvalidParameterError("configurations", configuration,
                                        f"one of {tuple(self.configurations)}")
        o = self.options
        key = (o.weights, o.control_period, self.configurations[configuration], o.controller)
        qps = _kit(o.robot).qps
        qp = qps.get(key)
        if qp is None or qp.model is not self.model:
            if len(qps) >= _KITS_KEPT * 4:  # a sweep of the QP's own settings keeps a few
                qps.clear()
            # the plan's QP keeps QP_STOP_INSET inside the stops (room for the servo's lag)
            limits = None if o.controller == "qp" else tuple(
                (lo + min(QP_STOP_INSET, 0.25 * (hi - lo)), hi - min(QP_STOP_INSET, 0.25 * (hi - lo)))
                for lo, hi in self.model.coordinate_limits)
            qp = qps[key] = ReorientationQP(self.model, weights=o.weights, horizon=o.control_period,
                                            actuated=self.configurations[configuration],
                                            limits=limits)
        servo = GroupServo.for_plant(self.plant.joint_names, self.spec.plant_groups)
        if o.controller == "plan":
            used = self.configurations[configuration]
            planning = self.model if hasattr(self.model, "tree") else self.spec.reduced()
            return PlanController(self.plant.layout, qp, servo, planning,
                                  LANDING_FRACTION * self.flight_time, self.flight_time,
                                  o.replan_period, o.gain,
                                  tuple(g in used for g in self.spec.appendage_names))
        reference = AttitudeReference(self.theta0, self.theta_target,
                                      o.reference_fraction * self.flight_time, o.gain)
        return QPController(self.plant.layout, qp, servo, reference, self.h_world)

    def run(self, configuration: str) -> FallRun:
        """Simulate one configuration from release to touchdown (and in MuJoCo if asked)."""
        ctrl = self.controller(configuration)
        what = f"fall of {self.spec.name}, configuration {configuration!r}"
        if self.options.engine == "compiled" and isinstance(ctrl, QPController):
            traj = simulate_qp(self.stops or self.plant, ctrl, self.x0, self.flight_time, self.dt,
                               self.control_period, drift_tol=math.inf).check(what)
        else:  # the stop crossings are recorded as events (the compiled loop records states only)
            traj = simulate(self.stops or self.plant, ctrl, self.x0, self.flight_time, dt=self.dt,
                            control_period=self.control_period, events=self.stop_events(),
                            drift_tol=math.inf).check(what)
        traj = self._judged(traj)
        run = self._summarise(configuration, traj, dict(ctrl.counters))
        if isinstance(ctrl, PlanController):
            run = dataclasses.replace(run, landing=ctrl.report)
        if not self.options.validate:
            return run
        from reorient.sim.mujoco import RawImportError

        R_ours = quat_to_matrix(self.plant.layout.block(traj.x[-1], "quat"))

        def difference(twin: Trajectory) -> float:
            twin.check(f"MuJoCo replay of the {what}")  # a failed replay is an error, not a number
            R_mj = quat_to_matrix(self.plant.layout.block(twin.x[-1], "quat"))
            return float(np.linalg.norm(rotation_log(R_ours.T @ R_mj)))

        diff = difference(self.mujoco(configuration))
        try:
            raw, note = difference(self.mujoco(configuration, raw=True)), ""
        except RawImportError as exc:
            raw, note = None, exc.bound
        return dataclasses.replace(run, mujoco_difference=diff, raw_difference=raw, raw_note=note)

    def mujoco(self, configuration: str, raw: bool = False) -> Trajectory:
        """The same fall in MuJoCo (its own integrator and contact-free dynamics) with a fresh
        controller of ``configuration`` in the loop: the MJCF of the description's writer, or
        with ``raw`` the robot's own URDF file through MuJoCo's own import
        (:func:`reorient.sim.mujoco.raw_urdf_engine`, which raises
        :class:`~reorient.sim.mujoco.RawImportError` when there is none or MuJoCo refuses it).
        A robot with mimic joints steps MuJoCo :data:`~reorient.robot.mjcf.MIMIC_SUBSTEPS`
        times per step of ours."""
        from reorient.robot.mjcf import MIMIC_SUBSTEPS
        from reorient.sim.mujoco import floating_rollout, raw_urdf_engine
        from reorient.sim.mujoco_engine import FloatingTree

        stops = self.stops or False
        # a mimic follower's joint equality leaks less at a finer MuJoCo step: each of our
        # steps is MIMIC_SUBSTEPS of MuJoCo's then (MujocoEngine._advance)
        mj_dt = self.dt / (MIMIC_SUBSTEPS if self.spec.followers else 1)
        engine = (raw_urdf_engine(self.spec, mj_dt, stops) if raw else
                  FloatingTree(self.spec.to_mjcf(mj_dt, stops=stops), self.spec.plant_joints))
        return floating_rollout(engine, self.controller(configuration), self.x0, self.flight_time,
                                self.dt, self.control_period)

    def stop_events(self) -> tuple[Event, ...]:
        """One non-terminal event per group with a limit, ``"<group> stop"``: its coordinate
        ``phi_g`` as the servo reads it from the plant's joints
        (:meth:`~reorient.control.qp.GroupServo.coordinates`: the least-squares fit over the
        group's ratios and offsets, mimic followers moving with their leaders) leaving the
        group's coordinate range."""
        layout = self.plant.layout
        servo = GroupServo.for_plant(self.plant.joint_names, self.spec.plant_groups)
        events = []
        for k, (g, (lo, hi)) in enumerate(zip(self.spec.plant_groups, self.model.coordinate_limits,
                                              strict=True)):
            if not (math.isfinite(lo) or math.isfinite(hi)):
                continue

            def margin(t: float, x: np.ndarray, k: int = k, lo: float = lo, hi: float = hi) -> float:
                _, joints, _, rates = layout.split(x)
                phi = float(servo.coordinates(joints, rates)[0][k])
                return min(phi - lo, hi - phi)

            events.append(Event(f"{g.name} stop", margin, terminal=False, direction=-1.0))
        return tuple(events)

    def motion_momentum(self, traj: Trajectory) -> float:
        """The momentum the run's motion moves (kg m^2/s): the largest ``|B(phi) phi_dot|``, the
        appendages' own momentum in the body (the hybrid robot appendix, eq. 11), over its
        samples; the drift guard's scale (:data:`FALL_DRIFT_TOL`)."""
        _, joints, _, rates = self.plant.layout.split(traj.x)
        phi, phi_dot = GroupServo.for_plant(self.plant.joint_names,
                                            self.spec.plant_groups).coordinates(joints, rates)
        return max(float(np.linalg.norm(self.model.momentum_matrices(p)[1] @ v))
                   for p, v in zip(phi.T, phi_dot.T, strict=True))

    def _judged(self, traj: Trajectory) -> Trajectory:
        """``traj`` (run with the guard off) held to :data:`FALL_DRIFT_TOL` of the larger of
        its initial momentum and :meth:`motion_momentum` (module docstring)."""
        scale = max(self.motion_momentum(traj), MOTION_FLOOR)
        run = Run(traj.t, traj.x, traj.u, traj.momentum, traj.status, traj.events, "")
        return guard(PlantEngine(self.stops or self.plant), run, self.dt, FALL_DRIFT_TOL, "flag",
                     scale)

    def _summarise(self, name: str, traj: Trajectory, counters: dict[str, int]) -> FallRun:
        layout = self.plant.layout
        theta = matrix_to_euler(quat_to_matrix(layout.block(traj.x, "quat")))
        err = wrap_angle(theta[-1] - self.theta_target)
        torque, speed, power, margin = {}, {}, {}, {}
        _, joints, _, rates = layout.split(traj.x)
        # the group coordinates the controller read, at every sample (one formula: the servo's)
        phi, _ = GroupServo.for_plant(self.plant.joint_names, self.spec.plant_groups).coordinates(
            joints, rates)
        limits = self.model.coordinate_limits
        for k, (g, (lo, hi)) in enumerate(zip(self.spec.plant_groups, limits, strict=True)):
            idx = [self.plant.joint_names.index(j) for j in g.joints]
            tau, q_dot = traj.u[:, idx], rates[:, idx]
            torque[g.name] = float(np.abs(tau).max())
            speed[g.name] = float(np.abs(q_dot).max())
            power[g.name] = float(np.abs(tau * q_dot).max())
            if math.isfinite(lo) or math.isfinite(hi):
                margin[g.name] = float(np.min(np.minimum(phi[k] - lo, hi - phi[k])))
        return FallRun(name, self.configurations[name], traj, theta, self.theta_target, err,
                       torque, speed, power, margin, counters,
                       {g.name: g.joints for g in self.spec.appendages})

    @classmethod
    def from_options(cls, options: FallOptions) -> FallSetup:
        """The plant, initial state and configurations of the fall ``options`` describes."""
        spec = options.spec
        model, plant, stops = _kit(options.robot).parts()
        if stops is not None and options.dt is not None:  # a stop that holds its motor may
            check_step(stops.stops, options.dt)              # ring too fast for the step
        theta0 = np.array(options.initial_attitude)
        omega0 = np.array(options.initial_rate)
        t_f = free_fall_time(options.height)
        quat0 = euler_to_quat(theta0)
        phi0 = release_shape(spec, options.initial_shape)
        A0, _ = model.momentum_matrices(phi0)
        h_world = quat_to_matrix(quat0) @ A0 @ omega0
        q0 = np.zeros(len(plant.joint_names))
        for g, p in zip(spec.plant_groups, phi0, strict=True):
            for j, r, o in zip(g.joints, g.ratios, g.offsets, strict=True):
                q0[plant.joint_names.index(j)] = r * p + o
        x0 = plant.initial_state(quat0, q0, np.zeros_like(q0), h_world)
        theta_target = np.array([theta0[0], 0.0, 0.0])
        return cls(options, spec, t_f, model, plant, x0, h_world, theta0, theta_target,
                   configurations(spec, options.configurations), stops)


def fall_setup(robot: RobotSpec | HybridParams | None = None, height: float = FallOptions.height,
               initial_attitude: Sequence[float] = FallOptions.initial_attitude,
               initial_rate: Sequence[float] = FallOptions.initial_rate,
               dt: float | None = FallOptions.dt,
               control_period: float = FallOptions.control_period, gain: float = FallOptions.gain,
               reference_fraction: float = FallOptions.reference_fraction,
               weights: Sequence[float] = FallOptions.weights,
               configurations: Sequence[str] = (), validate: bool = False,
               engine: str = FallOptions.engine,
               initial_shape: Sequence[float] | Mapping[str, float] | None = None,
               controller: str = FallOptions.controller,
               replan_period: float = FallOptions.replan_period) -> FallSetup:
    """Validate a fall's inputs and build its :class:`FallSetup` (arguments as :func:`falling`)."""
    return FallSetup.from_options(FallOptions(robot, height, initial_attitude, initial_rate,
                                              configurations, dt, control_period, gain,
                                              reference_fraction, weights, validate, engine,
                                              initial_shape, controller=controller,
                                              replan_period=replan_period))


def free_fall_time(height: float) -> float:
    """The time (s) a body dropped from rest falls ``height`` (m): ``sqrt(2 h / g)``."""
    return math.sqrt(2.0 * positive("height", height) / G_EARTH)


@typed_args
def fall_steps(options: FallOptions) -> int:
    """Integrator steps of the fall ``options`` describes: every configuration's
    :func:`free_fall_time` at its step (:func:`fall_step`)."""
    instance("options", options, FallOptions)
    runs = len(configurations(options.spec, options.configurations))
    return step_count("height", options.height, free_fall_time(options.height),
                      fall_step(options)) * runs


#: a fall's scenario-file keys (:data:`~reorient.scenarios.registry.Schema`)
FALL_KEYS = {
    "task": {"height": ("height", "float"), "yaw_deg": ("initial_attitude[0]", "deg"),
             "pitch_deg": ("initial_attitude[1]", "deg"), "roll_deg": ("initial_attitude[2]", "deg"),
             "rate_deg_s": ("initial_rate", "degs"), "configurations": ("configurations", "strs"),
             "initial_shape": ("initial_shape", "floats"),
             "initial_shape_deg": ("initial_shape", "degs"), "tolerance_deg": ("tolerance", "deg")},
    "controller": {"gain": ("gain", "float"), "reference_fraction": ("reference_fraction", "float"),
                   "weights": ("weights", "floats"), "control_period": ("control_period", "float"),
                   "replan_period": ("replan_period", "float")},
    "simulation": {"dt": ("dt", "float"), "engine": ("engine", "str")},
}


@register("fall", FallOptions, "a robot dropped and levelled by touchdown with its appendages, "
          "each group alone and all together (default: the hybrid tail + wheel robot)",
          steps=fall_steps, schema=FALL_KEYS, controllers=CONTROLLERS, angles=("initial_attitude",),
          robots=("hybrid", "two_axis_tail", "urdf"))
def run_fall(options: FallOptions) -> FallResult:
    """One run per configuration of ``options`` (:func:`falling`)."""
    s = FallSetup.from_options(options)
    runs = tuple(s.run(name) for name in s.configurations)
    return FallResult(s.spec, s.params, s.height, s.flight_time, s.h_world, runs,
                      primary_configuration(s.spec, s.configurations), options.tolerance)


def primary_configuration(spec: RobotSpec, named: dict[str, tuple[str, ...]] | None = None) -> str:
    """The configuration a fall reports first: the first of ``named`` (default: the robot's
    default set, :func:`configurations`) that uses every group, else the last one."""
    instance("spec", spec, RobotSpec)
    named = configurations(spec) if named is None else instance("named", named, Mapping)
    if not named:
        raise InvalidParameterError("named", named, "at least one configuration")
    full = [n for n, g in named.items() if len(g) == len(spec.appendages)]
    return full[0] if full else list(named)[-1]


def falling(robot: RobotSpec | HybridParams | None = None, height: float = FallOptions.height,
            initial_attitude: Sequence[float] = FallOptions.initial_attitude,
            initial_rate: Sequence[float] = FallOptions.initial_rate,
            configurations: Sequence[str] = FallOptions.configurations,
            dt: float | None = FallOptions.dt,
            control_period: float = FallOptions.control_period,
            gain: float = FallOptions.gain, reference_fraction: float = FallOptions.reference_fraction,
            weights: Sequence[float] = FallOptions.weights, validate: bool = False,
            engine: str = FallOptions.engine,
            initial_shape: Sequence[float] | Mapping[str, float] | None = None,
            controller: str = FallOptions.controller,
            replan_period: float = FallOptions.replan_period) -> FallResult:
    """Drop ``robot`` from ``height`` (m) and level it by touchdown; one run per configuration.

    ``robot`` is a :class:`RobotSpec` with appendage groups and motors, or the hybrid robot's
    :class:`HybridParams` (default). ``initial_attitude`` is ZYX ``[yaw, pitch, roll]`` (rad);
    ``initial_rate`` the initial body angular velocity ``omega^B`` (rad/s) with the appendages
    at rest, which sets the conserved momentum ``h^O = R A omega_0``. The target keeps the
    initial yaw with roll = pitch = 0. ``engine`` is :data:`ENGINES`: ``"compiled"`` (default,
    the whole closed loop in one compiled call) or ``"python"`` (:func:`reorient.simulate`
    with Pinocchio's ABA and the Python controller, which also records the stop crossings as
    events); they agree to round-off. ``initial_shape`` is each group's coordinate at release
    (:func:`release_shape`; default: its admissible value nearest 0). ``controller`` is
    ``"qp"`` (default: the per-step QP on a minimum-jerk reference) or ``"plan"``
    (plan-and-track, :mod:`reorient.control.landing`: a kinematic landing plan from the
    measured state at release and every ``replan_period`` s, tracked through the same QP; run
    with the Python engine whatever ``engine`` says, the compiled loop taking the QP
    controller only); a release it cannot land says so in :attr:`FallRun.landing`. Defaults:
    :class:`FallOptions`.
    """
    return run_fall(FallOptions(robot, height, initial_attitude, initial_rate, configurations,
                                dt, control_period, gain, reference_fraction, weights, validate,
                                engine, initial_shape, controller=controller,
                                replan_period=replan_period))

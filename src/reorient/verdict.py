"""Whether a run did its task: :class:`Verdict` (met or missed, by how much, and why).

Every result a scenario returns states a verdict (its ``verdict`` property), or states that it
has no task to verify (:meth:`Verdict.no_task`); the run's summary, its report's banner and its
``summary.json`` begin with it, and ``reorient run`` exits 1 when the task is missed.

A verdict's reasons (:class:`Reason`) are the checks a task failed, each of one kind of
:data:`REASONS`. The planar checks (:func:`planar_verdict`, a body rotation in a given time):

* ``short`` / ``over``: ``|theta(end) - rotation| > tolerance``, the body short of its target
  or past it;
* ``turning``: the body still turning at the end, ``|theta_dot(end)| duration > tolerance``
  (at the rate it still has, it would leave the tolerance within one more task duration: the
  task is rest to rest);
* ``stop``: the joint touched or passed a stop (an event crossing whose name contains
  ``"stop"``, or ``q`` within :data:`STOP_MARGIN` of the ``stops`` given);

and, when the task is missed, the context that explains it: ``saturated``, the fraction of the
stroke (``t <= duration``) the applied torque spent on the motor's torque-speed limit
(:meth:`Motor.torque_bounds`, within :data:`SATURATION_RTOL` of the current-limited torque),
and whether mostly at the current limit or on the voltage line (:func:`saturation`).
A new check adds a kind to :data:`REASONS` and a function returning its :class:`Reason` or None.

The fall's task (:func:`attitude_verdict`) is to land level: ``|roll|`` and ``|pitch|`` errors at
touchdown within the tolerance (default :data:`LEVEL_TOLERANCE`, the one the robustness sweep
counts a landing level with) and no joint past its stop (a negative stop margin).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from reorient._validate import finite, finite_array, flag, instance, label, positive, typed_fields
from reorient.errors import InvalidParameterError

if TYPE_CHECKING:  # imported where checked (the command line's help loads no numpy)
    from reorient.motor import Motor
    from reorient.trajectory import Trajectory

#: the kinds of reason a task can be missed for (module docstring)
REASONS = ("short", "over", "turning", "stop", "saturated", "level", "fell")
#: default tolerance of a planar body rotation (rad): 1 deg
ROTATION_TOLERANCE = math.radians(1.0)
#: default tolerance of a level landing (rad): 5 deg on roll and on pitch (the robustness
#: sweep's, :func:`reorient.sweep.montecarlo.fall_success`)
LEVEL_TOLERANCE = math.radians(5.0)
#: a joint this close to a stop (rad) has touched it
STOP_MARGIN = 1e-6
#: relative tolerance (of the motor's current-limited torque) of a torque on the band's edge
SATURATION_RTOL = 1e-9


@dataclass(frozen=True)
class Reason:
    """One reason a task was missed: its ``kind`` (one of :data:`REASONS`) and one phrase."""

    kind: str
    text: str

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or self.kind not in REASONS:
            raise InvalidParameterError("kind", self.kind, f"one of {REASONS}")
        label("text", self.text)


@dataclass(frozen=True)
class Verdict:
    """Whether a run did its ``task`` (one phrase): ``met`` (None: nothing to verify), the
    ``error`` (rad; the planar rotation's ``theta(end) - rotation``, the fall's largest level
    error) against ``tolerance`` (rad), and the ``reasons`` it was missed for."""

    task: str
    met: bool | None
    error: float = math.nan
    tolerance: float = math.nan
    reasons: tuple[Reason, ...] = ()

    def __post_init__(self) -> None:
        typed_fields(self)
        label("task", self.task)
        if self.met is not None:
            flag("met", self.met)

    @classmethod
    def no_task(cls, why: str) -> Verdict:
        """A run with no task to verify, ``why`` saying what it is instead."""
        return cls(why, None)

    @property
    def error_deg(self) -> float:
        return math.degrees(self.error)

    @property
    def reason(self) -> str:
        """The reasons as one phrase ("" when met or nothing to verify)."""
        return "; ".join(r.text for r in self.reasons)

    def line(self) -> str:
        """One line: ``task MISSED: short by 12.7 deg (tolerance 1 deg); ...``, ``task met:
        ...`` or ``no task to verify: ...``."""
        if self.met is None:
            return f"no task to verify: {self.task}"
        if self.met:
            return (f"task met: {self.task}, error {self.error_deg:+.3g} deg within "
                    f"{math.degrees(self.tolerance):.3g} deg")
        return (f"task MISSED: {self.task}: {self.reason} (tolerance "
                f"{math.degrees(self.tolerance):.3g} deg)")

    def fields(self) -> dict[str, object]:
        """The keys ``summary.json`` and ``reorient run --json`` hold: ``task_met``,
        ``task_error_deg``, ``task_tolerance_deg``, ``task_reason``, ``task``."""
        return {"task_met": self.met, "task_error_deg": self.error_deg,
                "task_tolerance_deg": math.degrees(self.tolerance), "task_reason": self.reason,
                "task_reasons": [{"kind": r.kind, "text": r.text} for r in self.reasons],
                "task": self.task}


def _run(traj: object, motor: object = None) -> None:
    """``traj`` a :class:`~reorient.trajectory.Trajectory` and ``motor`` (if given) a
    :class:`~reorient.motor.Motor`, else :class:`~reorient.errors.InvalidTypeError` naming it."""
    from reorient.motor import Motor
    from reorient.trajectory import Trajectory

    instance("traj", traj, Trajectory)
    if motor is not None:
        instance("motor", motor, Motor)


def _names(traj: Trajectory, **names: str) -> None:
    """Each of ``names`` (an input ``torque``, else a state) one the run has, else raise naming it."""
    for arg, name in names.items():
        label(arg, name)
        known = traj.input_names if arg == "torque" else traj.state_names
        if name not in known:
            kind = "inputs" if arg == "torque" else "states"
            raise InvalidParameterError(arg, name, f"one of the run's {kind} {list(known)}")


def _stops(stops: object) -> tuple[float, float]:
    lo, hi = finite_array("stops", stops, (2,)).tolist()
    if not lo < hi:
        raise InvalidParameterError("stops", stops, "(lo, hi) with lo < hi (rad)")
    return lo, hi


def _deg(value: float) -> str:
    return f"{math.degrees(value):.3g} deg"


def saturation(traj: Trajectory, motor: Motor, until: float, torque: str = "tau",
               speed: str = "q_dot") -> tuple[float, float]:
    """The fractions of the samples with ``t <= until`` whose applied ``torque`` lies on
    ``motor``'s torque-speed limit at the run's ``speed`` (module docstring), and of those on
    its current limit ``|tau| = beta G tau_s`` (the rest are on the voltage line: back-EMF)."""
    if motor is None:
        raise InvalidParameterError("motor", motor, "a Motor")
    _run(traj, motor)
    _names(traj, torque=torque, speed=speed)
    keep = traj.t <= finite("until", until)
    tau = traj.u[keep, traj.input_names.index(torque)]
    lo, hi = motor.torque_bounds(traj.state(speed)[keep])
    edge = SATURATION_RTOL * motor.torque_limit
    on = (tau >= hi - edge) | (tau <= lo + edge)
    if not on.any():
        return 0.0, 0.0
    current = on & (np.abs(tau) >= motor.torque_limit - edge)
    return float(np.mean(on)), float(np.sum(current) / np.sum(on))


def saturated_fraction(traj: Trajectory, motor: Motor, until: float, torque: str = "tau",
                       speed: str = "q_dot") -> float:
    """The fraction of the samples with ``t <= until`` on the motor's limit
    (:func:`saturation`)."""
    return saturation(traj, motor, until, torque, speed)[0]


def stop_reason(traj: Trajectory, joint: str = "q",
                stops: Sequence[float] | None = None) -> Reason | None:
    """``stop`` when the run recorded an event crossing named ``*stop*`` or its ``joint`` came within
    :data:`STOP_MARGIN` of ``stops`` ``(lo, hi)`` (rad), else None."""
    _run(traj)
    _names(traj, joint=joint)
    lo, hi = (-math.inf, math.inf) if stops is None else _stops(stops)
    for e in traj.events:
        if "stop" in e.name:
            return Reason("stop", f"a stop hit ({e.name} at t = {e.t:.3g} s)")
    if stops is None:
        return None
    q = traj.state(joint)
    if np.min(q) <= lo + STOP_MARGIN:
        return Reason("stop", f"a stop hit (the joint reached its stop at {_deg(lo)})")
    if np.max(q) >= hi - STOP_MARGIN:
        return Reason("stop", f"a stop hit (the joint reached its stop at {_deg(hi)})")
    return None


def planar_verdict(traj: Trajectory, rotation: float, duration: float, tolerance: float,
                   motor: Motor | None = None, stops: Sequence[float] | None = None,
                   task: str | None = None) -> Verdict:
    """The verdict on a planar body ``rotation`` (rad) in ``duration`` (s) within
    ``tolerance`` (rad) of the run ``traj`` (states ``theta``, ``q``, ``theta_dot``, input
    ``tau``); ``motor`` adds the saturation, ``stops`` ``(lo, hi)`` (rad) of the joint the stop
    check (module docstring)."""
    _run(traj, motor)
    positive("tolerance", tolerance)
    rotation, duration = finite("rotation", rotation), positive("duration", duration)
    if task is not None:
        label("task", task)
    if stops is not None:
        _stops(stops)
    theta, rate = traj.state("theta"), traj.state("theta_dot")
    error = float(theta[-1] - rotation)
    task = task or f"turn the body {_deg(rotation)} in {duration:g} s"
    reasons = []
    if abs(error) > tolerance:
        short = error * math.copysign(1.0, rotation) < 0.0
        reasons.append(Reason("short", f"short by {_deg(abs(error))}") if short else
                       Reason("over", f"past the target by {_deg(abs(error))}"))
    if abs(float(rate[-1])) * duration > tolerance:
        reasons.append(Reason("turning", f"still turning at the end "
                              f"({math.degrees(float(rate[-1])):+.3g} deg/s)"))
    stop = stop_reason(traj, "q", stops)
    if stop is not None:
        reasons.append(stop)
    met = not reasons
    if not met and motor is not None:
        frac, current = saturation(traj, motor, duration)
        if frac > 0.0:
            whole = "for the whole stroke" if frac >= 1.0 else f"for {frac:.0%} of the stroke"
            which = ("mostly at its current limit" if current >= 0.5 else
                     "mostly on its voltage line, too fast for its gearing")
            reasons.append(Reason("saturated", f"the motor saturated {whole} ({which})"))
    return Verdict(task, met, error, tolerance, tuple(reasons))


def attitude_verdict(touchdown_error: Sequence[float], tolerance: float,
                     limit_margin: Mapping[str, float] | None = None,
                     task: str = "land level (roll and pitch)") -> Verdict:
    """The verdict on a level landing: ``touchdown_error`` ``[yaw, pitch, roll]`` (rad) with
    ``|roll|``, ``|pitch|`` within ``tolerance`` (rad) and no stop margin (rad, by group)
    negative. The error is the larger of ``|roll|``, ``|pitch|``."""
    positive("tolerance", tolerance)
    _, pitch, roll = finite_array("touchdown_error", touchdown_error, (3,)).tolist()
    label("task", task)
    if limit_margin is not None and not isinstance(limit_margin, Mapping):
        raise InvalidParameterError("limit_margin", limit_margin, "a mapping of group -> margin (rad)")
    limit_margin = {label("limit_margin", g): finite(f"limit_margin.{g}", m)
                    for g, m in (limit_margin or {}).items()}
    reasons = []
    for axis, err in (("roll", roll), ("pitch", pitch)):
        if abs(err) > tolerance:
            reasons.append(Reason("level", f"{axis} off level by {err * 180.0 / math.pi:+.3g} deg"))
    for group, margin in (limit_margin or {}).items():
        if margin < 0.0:
            reasons.append(Reason("stop", f"a stop hit ({group} {_deg(-margin)} past its stop)"))
    return Verdict(task, not reasons, max(abs(roll), abs(pitch)), tolerance, tuple(reasons))


__all__ = ["LEVEL_TOLERANCE", "REASONS", "ROTATION_TOLERANCE", "Reason", "Verdict",
           "attitude_verdict", "planar_verdict", "saturated_fraction", "saturation",
           "stop_reason"]

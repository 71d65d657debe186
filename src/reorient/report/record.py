"""What a report says about one run: the scenario, the result, how it was made, and the
numbers drawn from the result (:class:`RunRecord`).

The numbers are what the result declares (:class:`~reorient.results.Result`): its primary
error (:meth:`Result.primary_error`: a fall's touchdown error ``[yaw, pitch, roll]`` in rad, a
planar maneuver's final body-angle error, ...), its table (:meth:`Result.results_table`), its
MuJoCo agreement and motor-driven joints; the trajectories are those of its runs
(:meth:`Result.named_runs`: one per run, configuration or strategy) with each run's own columns
(:meth:`Result.to_pandas` of a run that is a result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from reorient._validate import bounded_fields, label, typed_args, typed_fields
from reorient.electrical import MotorUse, motor_use
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.results import PrimaryError, Result, jsonable
from reorient.trajectory import Status, Trajectory
from reorient.verdict import Verdict

if TYPE_CHECKING:
    import pandas as pd


class ScenarioLike(Protocol):
    """What a report reads of a scenario (:class:`reorient.scenarios.files.ScenarioFile`)."""

    name: str
    description: str
    text: str
    path: Path | None
    options: Any
    scenario: Any

#: units of option and table fields by name (SI; a name ending in ``_deg`` is in degrees)
UNITS = {
    "height": "m", "dt": "s", "control_period": "s", "gain": "1/s", "duration": "s", "settle": "s",
    "flight_time": "s", "initial_attitude": "rad", "initial_rate": "rad/s", "rotation": "rad",
    "q0": "rad", "q_end": "rad", "kp": "1/s^2", "kv": "1/s", "initial_momentum": "kg m^2/s",
    "body_mass": "kg", "tail_mass": "kg", "wheel_mass": "kg", "yoke_mass": "kg", "appendage_mass": "kg",
    "body_inertia": "kg m^2", "tail_inertia": "kg m^2", "wheel_inertia": "kg m^2",
    "yoke_inertia": "kg m^2", "appendage_inertia": "kg m^2", "l_B": "m", "l_T": "m", "a": "m",
    "b": "m", "c": "m", "d": "m", "hinge_offset": "m", "appendage_length": "m",
    "tail_limits": "rad", "yaw_limits": "rad", "pitch_limits": "rad", "posture": "rad",
    "stall_torque": "N m", "no_load_speed": "rad/s", "stroke": "rad", "center": "rad",
    "speed": "m/s", "accel": "m/s^2", "decel": "m/s^2", "cruise": "s",
    "wheel_stroke": "rad", "knee_stroke": "rad", "hip_stroke": "rad", "delta_pitch": "rad",
    "correction": "rad", "correction_deg": "deg", "max_tracking_error": "rad",
    "final_joint_speed": "rad/s", "momentum_drift": "kg m^2/s", "peak_torque": "N m",
    "peak_speed": "rad/s", "peak_power": "W", "final_error": "rad", "mujoco_difference": "rad",
    "t": "s", "theta": "rad", "q": "rad", "theta_dot": "rad/s", "q_dot": "rad/s", "tau": "N m",
    "q_reached": "rad", "peak_mechanical_power": "W", "mechanical_power": "W", "current": "A",
    "terminal_voltage": "V", "back_emf": "V", "electrical_power": "W", "copper_loss": "W",
    "energy": "J", "copper_energy": "J", "mechanical_work": "J", "peak_current": "A",
    "current_bound": "A", "peak_voltage": "V", "voltage": "V", "rotor_inertia": "kg m^2",
}


@typed_args
def unit(name: str) -> str:
    """The unit of field or column ``name`` ("" if unknown or already in the name)."""
    if not name:
        raise InvalidParameterError("name", name, "a field or column name (not empty)")
    base = name.rsplit(".", 1)[-1]
    if "(" in base:
        return ""
    if base.endswith("_deg"):
        return "deg"
    return UNITS.get(base, "")


@typed_args
def header(name: str) -> str:
    """A column header with its unit: ``flight_time (s)``."""
    u = unit(name)
    return f"{name} ({u})" if u else name


@dataclass(frozen=True)
class RunRecord:
    """One run for its report: the validated :attr:`scenario`, its :attr:`result`, the
    :attr:`command` that made it, the package :attr:`version`, the UTC :attr:`date` (ISO
    8601) and the wall time :attr:`elapsed` (s)."""

    scenario: ScenarioLike
    result: Result
    command: str
    version: str
    date: str
    elapsed: float

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("elapsed",))
        for attr in ("name", "description"):  # what a record reads of every scenario
            if not hasattr(self.scenario, attr):
                raise InvalidTypeError("scenario", self.scenario,
                                       f"a scenario file (ScenarioFile), not {type(self.scenario).__name__}")
        label("scenario.name", self.scenario.name)

    @property
    def name(self) -> str:
        return self.scenario.name

    def trajectories(self) -> dict[str, Trajectory]:
        """The result's trajectories by run name (module docstring)."""
        return {name: traj for name, (traj, _) in _runs(self.result).items()}

    def statuses(self) -> dict[str, Status]:
        return {name: traj.status for name, traj in self.trajectories().items()}

    @property
    def verdict(self) -> Verdict:
        """Whether the run did its task: the result's ``verdict`` (:mod:`reorient.verdict`), or
        no task to verify when its class states none."""
        verdict = getattr(self.result, "verdict", None)
        if isinstance(verdict, Verdict):
            return verdict
        return Verdict.no_task(f"{type(self.result).__name__} states no task")

    @property
    def failed(self) -> bool:
        """The task was missed or a run is not to be trusted (:attr:`flagged`): ``reorient run``
        exits 1."""
        return self.verdict.met is False or bool(self.flagged)

    @property
    def flagged(self) -> dict[str, str]:
        """Runs whose status is not to be trusted (INACCURATE or FAILED) and why."""
        return {name: f"{traj.status.name}: {traj.message}" for name, traj in self.trajectories().items()
                if traj.status in (Status.INACCURATE, Status.FAILED)}

    def primary_error(self) -> PrimaryError | None:
        """The error the result reports first (:meth:`Result.primary_error`)."""
        return self.result.primary_error()

    def final_attitude_error(self) -> list[float]:
        """The attitude error at the end of the primary run (rad): ``[yaw, pitch, roll]`` for
        a fall, ``[theta]`` for a planar maneuver or the demo; empty when the result's primary
        error is not an attitude error (:attr:`PrimaryError.attitude`)."""
        error = self.primary_error()
        return list(error.values) if error is not None and error.attitude else []

    def mujoco_difference(self) -> dict[str, float]:
        """The MuJoCo agreement of each run that was replayed (rad; :meth:`Result.mujoco_differences`):
        a fall from a URDF file also has ``"<run> (raw URDF)"``, MuJoCo's own import of the file."""
        return dict(self.result.mujoco_differences())

    def motor_runs(self) -> dict[str, tuple[Trajectory, Any, str, str, str]]:
        """The result's motor-driven joints (:meth:`Result.motor_runs`: name -> (trajectory,
        motor, torque input, speed state, angle state)); empty when it reports none."""
        return dict(self.result.motor_runs())

    def motor_uses(self) -> dict[str, MotorUse]:
        """What each motor-driven joint's run asked of its motor (:func:`motor_use`)."""
        return {name: motor_use(*run) for name, run in self.motor_runs().items()}

    def motor_summary(self) -> dict[str, dict[str, Any]]:
        """Per motor-driven joint: the energy drawn and lost (J), the mechanical work (J), the
        peak current and its limit (A), or ``"electrical": "unknown ..."`` without a voltage."""
        out: dict[str, dict[str, Any]] = {}
        for name, use in self.motor_uses().items():
            if use.electrical is None:
                out[name] = {"mechanical_work_J": use.mechanical_work,
                             "electrical": "unknown: the motor has no supply voltage"}
            else:
                out[name] = {f"{k}_{unit(k).replace(' ', '')}": v for k, v in use.figures().items()}
                out[name]["supply_voltage_V"] = use.supply_voltage
        return out

    def trajectory_table(self) -> pd.DataFrame:
        """Every run's samples, one row per sample, the run's name in column ``run``; a run of a
        motor-driven joint (:meth:`motor_runs`) whose own table has no motor columns gets them as
        ``JOINT.current`` (A), ``JOINT.mechanical_power`` (W), ... (:meth:`MotorUse.columns`)."""
        import pandas as pd

        frames = []
        motors = self.motor_runs()
        for name, (traj, df) in _runs(self.result).items():
            df = df.copy()
            df.insert(0, "run", name)
            if "mechanical_power" not in df.columns:
                for joint, run in motors.items():
                    if run[0] is traj:
                        for column, values in motor_use(*run).columns().items():
                            df[f"{joint}.{column}"] = values
            frames.append(df)
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame({"run": []})

    def results_table(self) -> pd.DataFrame | None:
        """The result's table of figures (:meth:`Result.results_table`: one row per run,
        configuration, strategy or variant), each column headed with its unit, or None when
        its table is its trajectory."""
        df = self.result.results_table()
        return None if df is None else df.rename(columns={c: header(str(c)) for c in df.columns})

    def parameters(self) -> list[tuple[str, str, str]]:
        """The resolved options, flattened: ``(key, value, unit)`` rows."""
        rows: list[tuple[str, str, str]] = []
        _flatten(jsonable(self.scenario.options), "", rows)
        return rows

    def summary(self) -> dict[str, Any]:
        """The contents of ``summary.json`` (JSON types, NaN as null): the verdict first
        (:meth:`Verdict.fields`: ``task_met``, ``task_error_deg``, ``task_reason``, ...)."""
        return jsonable({
            **self.verdict.fields(),
            "scenario": self.name, "description": self.scenario.description,
            "runs": self.scenario.scenario.name,
            "source": None if self.scenario.path is None else str(self.scenario.path),
            "primary_error": self.primary_error(),
            "final_attitude_error": self.final_attitude_error(),
            "final_attitude_error_deg": [math.degrees(v) for v in self.final_attitude_error()],
            "status": {k: v.name for k, v in self.statuses().items()},
            "flagged": self.flagged,
            "mujoco_difference": self.mujoco_difference(),
            "motor": self.motor_summary(),
            "summary": self.result.summary(),
            "version": self.version, "command": self.command, "date": self.date,
            "elapsed_s": self.elapsed,
        })


def _flatten(value: Any, key: str, rows: list[tuple[str, str, str]]) -> None:
    if isinstance(value, dict):
        kind = value.get("type")
        if kind and key:
            rows.append((key, str(kind), ""))
        for k, v in value.items():
            if k != "type":
                _flatten(v, f"{key}.{k}" if key else k, rows)
        return
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for i, v in enumerate(value):
            _flatten(v, f"{key}[{i}]", rows)
        return
    text = "null" if value is None else (f"{value:.6g}" if isinstance(value, float) else
                                         str(np.round(np.array(value, dtype=float), 9).tolist())
                                         if isinstance(value, list) and _numeric(value) else str(value))
    rows.append((key, text, unit(key)))


def _numeric(value: list[Any]) -> bool:
    try:
        np.array(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _runs(result: Result) -> dict[str, tuple[Trajectory, pd.DataFrame]]:
    """Each run's trajectory and table (a run that is a result with time samples of its own
    gives its own columns)."""
    out = {}
    for name, run in result.named_runs().items():
        traj = run if isinstance(run, Trajectory) else getattr(run, "trajectory", None)
        if not isinstance(traj, Trajectory):
            continue
        df = run.to_pandas() if isinstance(run, Result) else None
        out[name] = (traj, df if df is not None and "t" in df.columns else traj.to_pandas())
    return out

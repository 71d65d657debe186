"""Reproductions of the planar tail paper's simulation studies (scenario ``machairas``).

The planar tail paper (Machairas & Papadopoulos), sec. 5: a body turns by ``delta_theta`` in ``t_f``
with a tail, the body-angle controller (eq. (12)) tracking a rest-to-rest quintic
(eq. (13)) from zero angular momentum, while one parameter is varied. Parameters are
those of the figure captions (Figs. 1-5); the base case is
``m0 = 30 kg, I0 = 2 kg m², m1 = 1.5 kg, I1 = 0, l = r = 0.4 m``
(:func:`reorient.models.presets.machairas_quadruped`). Study 5 takes its body-inertia
range from the caption of Fig. 5 (1.5-3.5 kg m²); the text of sec. 5.5 says 1.6-2.4
(docs/errata.md, the planar tail paper). The tail starts at ``q0 = 0`` (stretched straight out); the
paper does not state its initial tail angle.

One call regenerates everything: :func:`save_machairas` writes a CSV table and a PNG
figure per study.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import finite, flag, label, positive, real_array, typed_fields
from reorient.analysis.holonomy import body_rotation
from reorient.control import BodyAngleController, Quintic, motor_peaks
from reorient.errors import InfeasibleError, InvalidParameterError
from reorient.files import write_csv
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.results import PrimaryError, Result
from reorient.scenarios.registry import register
from reorient.sim.core import Status, Trajectory, simulate
from reorient.verdict import Verdict

if TYPE_CHECKING:
    import pandas as pd

#: error-dynamics gains of eq. (12) (critically damped at 20 rad/s); with zero initial
#: error and the exact model they do not change the run
STUDY_KP = 400.0
STUDY_KV = 40.0
#: RK4 steps per maneuver (tracking stays exact; peaks are sampled on this grid): 200 drifted
#: 1.4-2.3e-9 (over the 1e-9 guard), 400 left study 4 at 7.3e-10
STUDY_STEPS = 500
#: most RK4 steps per maneuver a study takes (200 times the default: a figure needs no more)
MAX_STUDY_STEPS = 100_000


@dataclass(frozen=True)
class StudySpec:
    """One of the planar tail paper's five studies: which parameter varies, over which values, for which task.

    ``parameter`` is a keyword of :func:`~reorient.models.presets.machairas_quadruped`
    or ``"maneuver_time"``; ``delta_theta`` (rad) and ``maneuver_time`` (s) are the task.
    """

    number: int
    parameter: str
    values: tuple[float, ...]
    delta_theta: float
    maneuver_time: float
    caption: str
    unit: str

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        for name in ("parameter", "caption", "unit"):
            label(name, getattr(self, name))
        finite("delta_theta", self.delta_theta)
        positive("maneuver_time", self.maneuver_time)
        for v in self.values:
            finite(f"values ({self.parameter})", v)

    def case(self, value: float) -> tuple[PlanarTwoBody, float]:
        """Model and maneuver time of the variant with the varied parameter at ``value``."""
        if self.parameter == "maneuver_time":
            return machairas_quadruped(), value
        return machairas_quadruped(**{self.parameter: value}), self.maneuver_time


#: the planar tail paper, sec. 5, Figs. 1-5 (captions)
MACHAIRAS_STUDIES: Mapping[int, StudySpec] = MappingProxyType({
    1: StudySpec(1, "appendage_mass", (0.5, 1.0, 1.5, 2.0, 3.0, 4.0), np.radians(3.0), 0.15,
                 "Fig. 1: tail mass m1 from 0.5 to 4 kg, 3 deg in 0.15 s", "kg"),
    2: StudySpec(2, "appendage_length", (0.2, 0.3, 0.4, 0.5), np.radians(3.0), 0.15,
                 "Fig. 2: tail length l from 0.2 to 0.5 m, 3 deg in 0.15 s", "m"),
    3: StudySpec(3, "hinge_offset", (0.0, 0.1, 0.2, 0.3, 0.4, 0.45), np.radians(10.0), 0.2,
                 "Fig. 3: hinge offset r from 0 to 0.45 m, 10 deg in 0.2 s", "m"),
    # study 4 varies the maneuver time itself; 0.2 s is the nominal of study 3
    4: StudySpec(4, "maneuver_time", (0.15, 0.2, 0.25, 0.3, 0.35, 0.4), np.radians(10.0), 0.2,
                 "Fig. 4: maneuver time from 0.15 to 0.4 s, 10 deg", "s"),
    5: StudySpec(5, "body_inertia", (1.5, 2.0, 2.5, 3.0, 3.5), np.radians(3.0), 0.15,
                 "Fig. 5: body inertia I0 from 1.5 to 3.5 kg m², 3 deg in 0.15 s", "kg m²"),
})


@dataclass(frozen=True)
class StudyOptions:
    """Which study (1-5) to run, from the tail angle ``q0`` (rad), with ``steps`` RK4 steps per
    maneuver; the defaults of :func:`run_study`."""

    study: int = 1
    q0: float = 0.0
    steps: int = STUDY_STEPS

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        if not (isinstance(self.steps, int) and 2 <= self.steps <= MAX_STUDY_STEPS):
            raise InvalidParameterError("steps", self.steps, f"an integer in [2, {MAX_STUDY_STEPS}]")
        _spec(self.study)
        finite("q0", self.q0)


@dataclass(frozen=True)
class StudyResult(Result):
    """The runs of one study, in the order of ``spec.values``."""

    spec: StudySpec
    runs: tuple[Trajectory, ...]
    references: tuple[Quintic, ...] = field(repr=False)

    def named_runs(self) -> dict[str, Trajectory]:
        """Each variant's run, named by its value of the varied parameter."""
        return {f"{self.spec.parameter}={v:g}": r for v, r in zip(self.spec.values, self.runs, strict=True)}

    def primary_error(self) -> PrimaryError:
        """The largest body tracking error over the variants (:meth:`table`)."""
        return PrimaryError("largest body tracking error over the variants",
                            (float(self.table()["tracking_error"].max()),), "rad", ("body",))

    def results_table(self) -> pd.DataFrame:
        """:meth:`table`."""
        return self.table()

    def table(self) -> pd.DataFrame:
        """One row per variant: the varied parameter, peaks (SI) and run diagnostics.

        Columns: ``<parameter>``, ``peak_torque`` (N m), ``peak_speed`` (rad/s),
        ``peak_power`` (W), ``tail_stroke`` (rad, final minus initial ``q``),
        ``tracking_error`` (rad, max ``|theta - theta_d|``), ``momentum_drift``
        (kg m²/s) and ``asymmetry`` (:func:`profile_asymmetry` of the motor speed).
        """
        import pandas as pd

        rows = []
        for value, traj, ref in zip(self.spec.values, self.runs, self.references, strict=True):
            peaks = motor_peaks(traj)
            q = traj.state("q")
            rows.append({
                self.spec.parameter: value,
                "peak_torque": peaks.peak_torque,
                "peak_speed": peaks.peak_speed,
                "peak_power": peaks.peak_power,
                "tail_stroke": float(q[-1] - q[0]),
                "tracking_error": float(np.max(np.abs(traj.state("theta") - ref(traj.t)[0]))),
                "momentum_drift": traj.momentum_drift(),
                "asymmetry": profile_asymmetry(traj.state("q_dot")),
            })
        return pd.DataFrame(rows)

    @property
    def verdict(self) -> Verdict:
        """No task to verify (:meth:`~reorient.verdict.Verdict.no_task`)."""
        return Verdict.no_task("a study of the peak motor demands as a parameter varies")

    def to_pandas(self) -> pd.DataFrame:
        """:meth:`table`."""
        return self.table()

    def plot(self) -> Any:
        from reorient.plot.studies import plot_study

        return plot_study(self)

    def summary(self) -> str:
        df = self.table()
        lines = [f"the planar tail paper, study {self.spec.number}: {self.spec.caption}"]
        for _, row in df.iterrows():
            lines.append(f"  {self.spec.parameter} = {row[self.spec.parameter]:g} {self.spec.unit}: "
                         f"peak torque {row['peak_torque']:.4g} N m, speed "
                         f"{row['peak_speed']:.4g} rad/s, mechanical power {row['peak_power']:.4g} W")
        return "\n".join(lines)


def profile_asymmetry(samples: np.ndarray, odd: bool = False) -> float:
    """Mirror defect of a profile on a uniform grid spanning the maneuver.

    ``max |y(t) - y(t_f - t)| / max |y|``, or with ``odd`` ``max |y(t) + y(t_f - t)| / max |y|``.
    Both vanish for a tail hinged at the body CoM (the planar tail paper, sec. 5.3): its motor speed is
    symmetric about the middle of the maneuver, its torque and power antisymmetric.
    """
    y = real_array("samples", samples, (None,))
    if y.size < 2 or not np.all(np.isfinite(y)) or not np.any(y):
        raise InvalidParameterError("samples", samples, "two or more finite samples, not all zero")
    mirror = -y[::-1] if flag("odd", odd) else y[::-1]
    return float(np.max(np.abs(y - mirror)) / np.max(np.abs(y)))


def _spec(study: int) -> StudySpec:
    if study not in MACHAIRAS_STUDIES:
        raise InvalidParameterError("study", study, f"one of {tuple(MACHAIRAS_STUDIES)}")
    return MACHAIRAS_STUDIES[study]


def _check_stroke(model: PlanarTwoBody, q0: float, delta_theta: float, label: str) -> None:
    """Raise unless zero-momentum motion from ``q0`` reaches ``delta_theta`` before ``M01 = 0``.

    ``M01(q) = d11 + mu r l cos q`` vanishes at ``q = ±q*``, ``cos q* = -d11 / (mu r l)``, only
    when ``mu r l >= d11``; there the tail cannot move the body (eq. (11) is singular). The
    tail turns opposite to the body while ``M01 > 0`` (connection ``-M01/M00``); the rotation
    available up to the first singular angle on its way is eq. (7).
    """
    if delta_theta == 0.0:
        return
    m01 = model.mass_matrix(q0)[0, 1]
    step = -np.sign(delta_theta) * np.sign(m01)  # direction of the tail stroke
    ahead = model.uncoupled_angles(q0, q0 + step * 2.0 * np.pi)
    if ahead.size == 0:
        return
    q_stop = float(ahead[0])
    reach = float(body_rotation(model, q0, q_stop))
    if abs(delta_theta) >= abs(reach):
        raise InfeasibleError(
            f"{label}: from q0 = {q0:g} rad the tail reaches M01(q) = 0 at q = {q_stop:.4g} rad, "
            f"where it can no longer move the body, after {np.degrees(reach):.3g} deg of the "
            f"{np.degrees(delta_theta):.3g} deg asked")


@register("machairas", StudyOptions, "one of the planar tail paper's five tail studies (sec. 5): peak motor "
          "torque, speed and power as a parameter varies", angles=("q0",),
          steps=lambda o: o.steps * len(_spec(o.study).values))  # each variant's RK4 steps
def run_machairas(options: StudyOptions) -> StudyResult:
    """Simulate every variant of the study ``options`` names (:func:`run_study`).

    Raises :class:`~reorient.errors.InfeasibleError` before simulating if the maneuver needs
    the tail to sweep through ``M01(q) = 0`` (the body-angle law is singular there), and if a
    run fails.
    """
    spec = _spec(options.study)
    runs, refs = [], []
    for value in spec.values:
        model, t_f = spec.case(value)
        label = f"study {options.study}, {spec.parameter} = {value:g}"
        _check_stroke(model, options.q0, spec.delta_theta, label)
        ref = Quintic.rest_to_rest(t_f, 0.0, spec.delta_theta)
        controller = BodyAngleController(model, ref, STUDY_KP, STUDY_KV, h0=0.0)
        traj = simulate(model, controller, [0.0, options.q0, 0.0, 0.0], t_f,
                        dt=t_f / options.steps).check(label)
        if traj.status not in (Status.COMPLETED, Status.INACCURATE):  # INACCURATE: flagged
            raise InfeasibleError(f"{label}: {traj.message} at t = {traj.t[-1]:.4g} s")
        runs.append(traj)
        refs.append(ref)
    return StudyResult(spec, tuple(runs), tuple(refs))


def run_study(study: int, q0: float = StudyOptions.q0, steps: int = StudyOptions.steps
              ) -> StudyResult:
    """Simulate every variant of the planar tail paper, study ``study`` (1-5) from rest at ``q0`` (rad);
    ``steps`` RK4 steps span each maneuver (:func:`run_machairas`)."""
    return run_machairas(StudyOptions(study, q0, steps))


def machairas(study: int) -> pd.DataFrame:
    """Peak motor torque, speed and power per variant of the planar tail paper, study ``study`` (1-5).

    See :meth:`StudyResult.table` for the columns.
    """
    return run_study(study).table()


#: units of the columns of :meth:`StudyResult.table`, written into the CSV headers
TABLE_UNITS = {"peak_torque": "N m", "peak_speed": "rad/s", "peak_power": "W",
               "tail_stroke": "rad", "tracking_error": "rad", "momentum_drift": "kg m²/s",
               "asymmetry": "-"}


def save_machairas(directory: str | Path, studies: tuple[int, ...] = (1, 2, 3, 4, 5)
                   ) -> list[Path]:
    """Write ``machairas_study<N>.csv`` and ``.png`` for each study into ``directory``; the CSV
    headers carry their units (``peak_torque (N m)``, :data:`TABLE_UNITS`)."""
    from reorient.plot import save

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for n in studies:
        result = run_study(n)
        csv = out / f"machairas_study{n}.csv"
        units = {**TABLE_UNITS, result.spec.parameter: result.spec.unit}
        table = result.table()
        write_csv(table.rename(columns={c: f"{c} ({units[c]})" for c in table.columns}), csv,
                  index=False)
        paths += [csv, save(result.plot(), out / f"machairas_study{n}.png")]
    return paths

"""Monte-Carlo robustness of the fall: random releases as a sweep (same store, same resume).

:func:`fall_releases` is the sweep of scenario ``fall`` over the release roll and pitch
(``initial_attitude`` items 2 and 1, rad), body rate (``initial_rate`` items 0 and 1, rad/s)
and height (m), one configuration of the robot, and optionally parameter uncertainty: key
paths of the robot (masses, inertias, motor constants) drawn within a relative tolerance of
their value in the scenario (a scenario file that spells the robot out, e.g. the built-in
``hybrid-fall``); :func:`fall_success` marks the points that
landed level: roll and pitch errors at touchdown within ``tolerance`` and no joint past its
stop (every ``limit margin`` >= 0), the run itself feasible; :func:`robustness` runs the
sweep (resumable, any executor), counts the successes and draws the success rate over release
roll x pitch (``DIR/_success.png``): the ``reorient robustness`` command.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from reorient._validate import finite, instance, positive, real, sequence_items
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.sweep.runner import SweepReport, run_sweep
from reorient.sweep.spec import Axis, SweepSpec, get_path
from reorient.verdict import LEVEL_TOLERANCE

if TYPE_CHECKING:
    import pandas as pd

#: the success-rate figure a robustness run writes into its folder
SUCCESS_FIGURE = "_success.png"

ROLL, PITCH = "initial_attitude.2", "initial_attitude.1"


def _range(field: str, value: object) -> tuple[float, float]:
    """``(low, high)``: two finite numbers, ``low <= high``, else an error naming ``field``."""
    low, high = (finite(f"{field}[{i}]", v) for i, v in enumerate(sequence_items(field, value, 2)))
    if low > high:
        raise InvalidParameterError(field, value, "(low, high) with low <= high")
    return low, high


def fall_releases(n: int, seed: int = 0, roll: tuple[float, float] = (-math.pi / 3, math.pi / 3),
                  pitch: tuple[float, float] = (-math.pi / 4, math.pi / 4),
                  rate: tuple[float, float] = (-1.0, 1.0), height: tuple[float, float] = (0.6, 1.4),
                  configuration: str | None = None, method: str = "sobol", chunk: int = 16,
                  scenario: str = "fall", uncertainty: Mapping[str, float] | None = None
                  ) -> SweepSpec:
    """``n`` releases drawn by ``method`` over the ranges given (rad, rad/s, m) of
    ``scenario`` (a fall: the registered ``fall`` or a scenario file running it) in
    ``configuration`` (default: the one using every group, ``hybrid`` for the hybrid robot),
    each key path of ``uncertainty`` drawn uniformly within ``value (1 -+ tolerance)``."""
    from reorient.scenarios.fall import configurations, primary_configuration

    roll, pitch, rate, height = (_range(k, v) for k, v in (("roll", roll), ("pitch", pitch),
                                                           ("rate", rate), ("height", height)))
    if configuration is not None and not isinstance(configuration, str):
        raise InvalidTypeError("configuration", configuration, "a configuration name or None")
    if uncertainty is not None:
        instance("uncertainty", uncertainty, Mapping)
    axes = [Axis(ROLL, low=roll[0], high=roll[1]), Axis(PITCH, low=pitch[0], high=pitch[1]),
            Axis("initial_rate.0", low=rate[0], high=rate[1]),
            Axis("initial_rate.1", low=rate[0], high=rate[1]),
            Axis("height", low=height[0], high=height[1])]
    _, base = SweepSpec(scenario, method, tuple(axes), n, seed, chunk).base()  # read once
    spec = getattr(base, "spec", None)
    if spec is None:
        raise InvalidParameterError("scenario", scenario, "a fall (its options name a robot)")
    if configuration is None:
        configuration = primary_configuration(spec)
    try:
        configurations(spec, (configuration,))
    except InvalidParameterError as exc:
        raise InvalidParameterError("configuration", configuration, exc.bound) from None
    fixed = (("configurations", (configuration,)),)
    metric = f"{configuration}: roll error (deg)"
    if uncertainty:
        for path, tol in uncertainty.items():
            value = float(get_path(base, path))
            tol = real(f"uncertainty[{path!r}]", tol)
            if not 0.0 <= tol < 1.0:
                raise InvalidParameterError(f"uncertainty[{path!r}]", tol, "in [0, 1)")
            axes.append(Axis(path, low=value * (1.0 - tol), high=value * (1.0 + tol)))
    return SweepSpec(scenario, method, tuple(axes), n, seed, chunk, fixed, metric)


def fall_success(table: pd.DataFrame, configuration: str = "hybrid",
                 tolerance: float = LEVEL_TOLERANCE) -> pd.Series:
    """Per row: landed level (``|roll|``, ``|pitch|`` errors <= ``tolerance`` rad) with every
    joint within its stops, and the point feasible."""
    tol = math.degrees(positive("tolerance", tolerance))
    ok = table["status"] == "ok"
    level = ((table[f"{configuration}: roll error (deg)"].abs() <= tol)
             & (table[f"{configuration}: pitch error (deg)"].abs() <= tol))
    margins = [c for c in table.columns
               if c.startswith(f"{configuration}: ") and c.endswith("limit margin (deg)")]
    within = (table[margins] >= 0.0).all(axis=1) if margins else True
    return (ok & level & within).rename("success")


@dataclass(frozen=True)
class Robustness:
    """What :func:`robustness` found: ``successes`` of ``n`` releases landed level (within
    ``tolerance`` rad, no joint past its stop), ``infeasible`` points failed to run, the
    sweep's :class:`~reorient.sweep.runner.SweepReport` and the success figure's path."""

    configuration: str
    tolerance: float
    n: int
    successes: int
    infeasible: int
    report: SweepReport
    figure: Path

    @property
    def success_rate(self) -> float:
        return self.successes / self.n

    def summary(self) -> str:
        text = (f"{self.successes} of {self.n} releases landed level within "
                f"{math.degrees(self.tolerance):g} deg ({self.success_rate:.1%}), configuration "
                f"{self.configuration!r}; success rate over roll x pitch: {self.figure}")
        if self.infeasible:  # the reader sees it first
            text = f"[{self.infeasible} releases failed to run] {text}"
        return f"{text}\n{self.report.summary()}"


def robustness(out: str | Path, n: int = 256, seed: int = 0, configuration: str | None = None,
               tolerance: float = LEVEL_TOLERANCE, scenario: str = "fall",
               uncertainty: Mapping[str, float] | None = None, executor_name: str = "inprocess",
               workers: int | None = None, scheduler: str | None = None, progress: bool = False,
               command: str = "", chunk: int = 16) -> Robustness:
    """Fly ``n`` releases of :func:`fall_releases` into the sweep folder ``out`` (resumed if it
    holds them), mark :func:`fall_success` and draw its rate over release roll x pitch."""
    from reorient.plot.sweep import plot_success
    from reorient.plot.trajectory import save
    from reorient.sweep.store import Store

    tolerance = positive("tolerance", tolerance)
    spec = fall_releases(n, seed, configuration=configuration, chunk=chunk, scenario=scenario,
                         uncertainty=uncertainty)
    configuration = dict(spec.fixed)["configurations"][0]
    report = run_sweep(spec, out, executor_name, workers, scheduler, progress, command)
    table = Store(out).read()
    ok = fall_success(table, configuration, tolerance)
    figure = save(plot_success(table, ok, ROLL, PITCH, names=("roll", "pitch")),
                  Path(out) / SUCCESS_FIGURE)
    return Robustness(configuration, tolerance, len(table), int(ok.sum()),
                      int((table["status"] != "ok").sum()), report, figure)

"""The landing envelope of a fall: which releases (roll x pitch, at each height) each controller
lands level, one grid sweep per controller on the same releases (same store, same resume).

:func:`envelope_spec` is the grid sweep of a fall scenario (the registered ``fall`` or a
scenario file running it) over release roll and pitch (``initial_attitude`` items 2 and 1,
rad) and height (m) for one controller (``"qp"`` or ``"plan"``,
:data:`reorient.scenarios.fall.CONTROLLERS`) in one configuration; :func:`envelope` runs one
per controller into ``DIR/<controller>`` (each resumable), marks the releases that landed
within the scenario's ``task.tolerance_deg`` of level with no joint past its stop
(:func:`~reorient.sweep.montecarlo.fall_success`), and draws the success maps side by side
(``DIR/_envelope.png``): the ``reorient envelope`` command.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reorient._validate import integer, positive
from reorient.errors import InvalidParameterError
from reorient.sweep.montecarlo import PITCH, ROLL, fall_success
from reorient.sweep.runner import SweepReport, run_sweep
from reorient.sweep.spec import Axis, SweepSpec

#: the envelope figure an envelope run writes into its folder
ENVELOPE_FIGURE = "_envelope.png"
#: default release grid (deg): roll and pitch ranges and the number of values on each
ROLL_RANGE, PITCH_RANGE, ROLL_STEPS, PITCH_STEPS = (-180.0, 180.0), (-90.0, 90.0), 9, 5


def _grid(name: str, lo_hi: Sequence[float], steps: object) -> tuple[float, ...]:
    n = integer(f"{name}_steps", steps)
    if n < 1:
        raise InvalidParameterError(f"{name}_steps", steps, ">= 1 (an envelope grid with no points)")
    if len(lo_hi) != 2:
        raise InvalidParameterError(f"{name}_deg", lo_hi, "[low, high] (deg)")
    lo, hi = (float(v) for v in lo_hi)
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise InvalidParameterError(f"{name}_deg", lo_hi, "finite low <= high (deg)")
    return tuple(float(v) for v in np.radians(np.linspace(lo, hi, n) if n > 1 else [0.5 * (lo + hi)]))


def envelope_spec(scenario: str, controller: str, rolls: tuple[float, ...],
                  pitches: tuple[float, ...], heights: tuple[float, ...],
                  configuration: str, chunk: int = 8) -> SweepSpec:
    """The grid sweep of ``scenario`` over ``rolls`` x ``pitches`` (rad) x ``heights`` (m)
    with ``controller`` in ``configuration``."""
    axes = (Axis(ROLL, values=rolls), Axis(PITCH, values=pitches), Axis("height", values=heights))
    fixed = (("configurations", (configuration,)), ("controller", controller))
    return SweepSpec(scenario, "grid", axes, None, 0, chunk, fixed,
                     f"{configuration}: roll error (deg)")


@dataclass(frozen=True)
class Envelope:
    """What :func:`envelope` found: per controller the releases flown, landed (within
    ``tolerance`` rad of level, no joint past its stop) and failed to run, its sweep's
    :class:`~reorient.sweep.runner.SweepReport`; the figure's path."""

    robot: str
    configuration: str
    tolerance: float
    heights: tuple[float, ...]
    n: dict[str, int]
    successes: dict[str, int]
    infeasible: dict[str, int]
    reports: dict[str, SweepReport]
    figure: Path

    @property
    def success_rate(self) -> dict[str, float]:
        return {c: self.successes[c] / self.n[c] for c in self.n}

    def to_dict(self) -> dict[str, Any]:
        return {"robot": self.robot, "configuration": self.configuration,
                "tolerance_deg": math.degrees(self.tolerance), "heights": list(self.heights),
                "success_rate": self.success_rate, "successes": self.successes, "n": self.n,
                "infeasible": self.infeasible, "figure": str(self.figure),
                "folders": {c: str(r.out) for c, r in self.reports.items()}}

    def summary(self) -> str:
        heights = ", ".join(f"{h:g}" for h in self.heights)
        lines = [f"landing envelope of {self.robot} ({self.configuration!r}), level within "
                 f"{math.degrees(self.tolerance):g} deg, heights {heights} m:"]
        for c in self.n:
            text = (f"  {c}: {self.successes[c]} of {self.n[c]} releases landed "
                    f"({self.success_rate[c]:.1%})")
            if self.infeasible[c]:
                text += f" [{self.infeasible[c]} failed to run]"
            lines.append(text)
        lines.append(f"  maps: {self.figure}")
        return "\n".join(lines)


def envelope(scenario: str, out: str | Path, roll_deg: Sequence[float] = ROLL_RANGE,
             pitch_deg: Sequence[float] = PITCH_RANGE, roll_steps: int = ROLL_STEPS,
             pitch_steps: int = PITCH_STEPS, heights: Sequence[float] | None = None,
             controllers: Sequence[str] = ("qp", "plan"), configuration: str | None = None,
             executor_name: str = "inprocess", workers: int | None = None,
             scheduler: str | None = None, progress: bool = False, command: str = "") -> Envelope:
    """Fly every release of the grid (``roll_steps`` values over ``roll_deg``, ``pitch_steps``
    over ``pitch_deg``, each of ``heights`` m; default the scenario's height) with each of
    ``controllers`` into ``out/<controller>`` (resumed if it holds them), mark the landings
    (the scenario's tolerance) and draw the maps (module docstring)."""
    from reorient.plot.sweep import plot_envelope
    from reorient.plot.trajectory import save
    from reorient.scenarios.fall import CONTROLLERS, primary_configuration
    from reorient.sweep.store import Store

    rolls, pitches = _grid("roll", roll_deg, roll_steps), _grid("pitch", pitch_deg, pitch_steps)
    if isinstance(controllers, str) or not controllers:
        raise InvalidParameterError("controllers", controllers, f"a non-empty list among {CONTROLLERS}")
    for c in controllers:
        if c not in CONTROLLERS:
            raise InvalidParameterError("controllers", c, f"one of {CONTROLLERS}")
    _, base = SweepSpec(scenario, "grid", (Axis(ROLL, values=rolls),)).base()
    spec = getattr(base, "spec", None)
    if spec is None or not hasattr(base, "controller"):
        raise InvalidParameterError("scenario", scenario, "a fall (its options name a robot)")
    if heights is None:
        heights = (base.height,)
    if isinstance(heights, str) or len(heights) < 1:
        raise InvalidParameterError("heights", heights, ">= 1 height (an envelope grid with no points)")
    heights = tuple(positive("heights", h) for h in heights)
    configuration = primary_configuration(spec) if configuration is None else configuration
    tolerance = float(base.tolerance)
    out = Path(out)
    n, successes, infeasible, reports, tables = {}, {}, {}, {}, {}
    for c in dict.fromkeys(controllers):
        folder = out / c
        reports[c] = run_sweep(envelope_spec(scenario, c, rolls, pitches, heights, configuration),
                               folder, executor_name, workers, scheduler, progress, command, False)
        table = Store(folder).read()
        ok = fall_success(table, configuration, tolerance)
        tables[c] = (table, ok)
        n[c], successes[c] = len(table), int(ok.sum())
        infeasible[c] = int((table["status"] != "ok").sum())
    title = f"{spec.name}, level within {math.degrees(tolerance):g} deg"
    figure = save(plot_envelope(tables, ROLL, PITCH, "height", title), out / ENVELOPE_FIGURE)
    return Envelope(spec.name, configuration, tolerance, heights, n, successes, infeasible,
                    reports, figure)

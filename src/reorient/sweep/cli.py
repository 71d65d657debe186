"""``reorient sweep SPEC --out DIR`` (run or resume a sweep) and ``reorient robustness --out DIR``
(Monte-Carlo releases of a fall); one line on bad input, exit 2."""

from __future__ import annotations

import math
import shlex
import sys
from collections.abc import Callable

import click

from reorient.errors import ReorientError
from reorient.sweep.envelope import PITCH_RANGE, PITCH_STEPS, ROLL_RANGE, ROLL_STEPS
from reorient.sweep.envelope import envelope as run_envelope
from reorient.sweep.executors import EXECUTORS
from reorient.sweep.montecarlo import robustness as run_robustness
from reorient.sweep.runner import run_sweep
from reorient.sweep.spec import MAX_POINTS, SweepSpec


def _executor_options(command: Callable[..., None]) -> Callable[..., None]:
    """``--executor``, ``--workers``, ``--scheduler``, ``--progress`` of both commands."""
    for option in reversed((
            click.option("--executor", "executor_name", type=click.Choice(EXECUTORS),
                         default="inprocess", show_default=True, help="Where the chunks run."),
            click.option("--workers", type=click.IntRange(min=1), default=None,
                         help="Processes or Dask workers (default: the cores available)."),
            click.option("--scheduler", default=None,
                         help="Dask scheduler ADDRESS (default: a LocalCluster)."),
            click.option("--progress/--no-progress", default=None,
                         help="Progress bar (default: when stderr is a terminal)."))):
        command = option(command)
    return command


@click.command("sweep")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--out", "out", required=True, type=click.Path(file_okay=False),
              help="Folder of the Parquet dataset (resumed if it holds this sweep).")
@_executor_options
@click.option("--figure/--no-figure", default=True, show_default=True,
              help="Write the sweep's figure DIR/_sweep.png.")
@click.option("--max-points", type=click.IntRange(min=1), default=MAX_POINTS, show_default=True,
              help="Refuse a spec spanning more design points than this, before any work.")
def sweep(spec: str, out: str, executor_name: str, workers: int | None, scheduler: str | None,
          progress: bool | None, figure: bool, max_points: int) -> None:
    """Run (or resume) the sweep of the TOML file SPEC into DIR.

    Killed and restarted with the same SPEC and DIR, it computes only the points DIR lacks;
    ``pandas.read_parquet(DIR)`` reads the rows (one per design point). Exits 1 when any
    point failed (its row's status says why)."""
    try:
        report = run_sweep(SweepSpec.load(spec, max_points), out, executor_name, workers, scheduler,
                           sys.stderr.isatty() if progress is None else progress,
                           shlex.join(["reorient", *sys.argv[1:]]), figure)
    except ReorientError as exc:  # one line, exit 2, standalone or under reorient.cli.main
        click.echo(f"error: {' '.join(str(exc).split())}", err=True)
        raise click.exceptions.Exit(2) from None
    click.echo(report.summary())
    _exit_on_failures(report.failed, report.n_points, report.first_failure)


def _exit_on_failures(failed: int, total: int, first: str) -> None:
    """One line on stderr and exit 1 when ``failed`` of ``total`` points failed."""
    if failed:
        click.echo(f"error: {failed} of {total} points failed (first: {first})", err=True)
        raise click.exceptions.Exit(1)


@click.command("robustness")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False),
              help="Folder of the releases' Parquet dataset (resumed if it holds this run).")
@click.option("--n", "n", type=click.IntRange(min=1), default=256, show_default=True,
              help="Number of releases (Sobol points).")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--scenario", default="fall", show_default=True,
              help="The fall to release: 'fall' (the hybrid robot) or a scenario file / name "
                   "that runs it (e.g. hybrid-fall, urdf-fall).")
@click.option("--configuration", default=None,
              help="Which appendage groups the controller uses (default: every group; 'hybrid' "
                   "for the hybrid robot).")
@click.option("--tolerance-deg", type=float, default=5.0, show_default=True,
              help="Largest roll and pitch error at touchdown that counts as level.")
@click.option("--uncertain", "uncertain", multiple=True, metavar="KEY=TOL",
              help="Draw robot key path KEY within value (1 -+ TOL), e.g. robot.tail.mass=0.1 "
                   "(a scenario file that spells the robot out).")
@_executor_options
def robustness(out: str, n: int, seed: int, scenario: str, configuration: str | None,
               tolerance_deg: float, uncertain: tuple[str, ...], executor_name: str,
               workers: int | None, scheduler: str | None, progress: bool | None) -> None:
    """Count the random releases that land level.

    Drops the robot from N random releases (roll, pitch, body rate, height) and reports how
    many land level; writes DIR (one row per release), DIR/_success.png (success rate over
    release roll x pitch) and DIR/_sweep.png. Resumes after a kill like ``reorient sweep``."""
    try:
        tolerances = {}
        for text in uncertain:
            key, sep, value = text.partition("=")
            try:
                tolerances[key.strip()] = float(value)
            except ValueError:
                sep = ""
            if not sep or not key.strip():
                raise click.BadParameter(f"{text!r} is not KEY=TOL", param_hint="--uncertain")
        result = run_robustness(out, n, seed, configuration, math.radians(tolerance_deg), scenario,
                                tolerances or None, executor_name, workers, scheduler,
                                sys.stderr.isatty() if progress is None else progress,
                                shlex.join(["reorient", *sys.argv[1:]]))
    except ReorientError as exc:
        click.echo(f"error: {' '.join(str(exc).split())}", err=True)
        raise click.exceptions.Exit(2) from None
    click.echo(result.summary())
    _exit_on_failures(result.report.failed, result.report.n_points, result.report.first_failure)


@click.command("envelope")
@click.argument("scenario")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False),
              help="Folder of the sweeps, one per controller (DIR/qp, DIR/plan; resumed).")
@click.option("--roll-deg", nargs=2, type=float, default=ROLL_RANGE, show_default=True,
              help="Release roll range LO HI (deg).")
@click.option("--pitch-deg", nargs=2, type=float, default=PITCH_RANGE, show_default=True,
              help="Release pitch range LO HI (deg).")
@click.option("--roll-steps", type=int, default=ROLL_STEPS, show_default=True,
              help="Roll values on the grid.")
@click.option("--pitch-steps", type=int, default=PITCH_STEPS, show_default=True,
              help="Pitch values on the grid.")
@click.option("--height", "heights", type=float, multiple=True,
              help="Drop height (m), repeatable (default: the scenario's).")
@click.option("--controller", "controllers", multiple=True, default=("qp", "plan"),
              show_default=True, help="Controller to map, repeatable: qp, plan.")
@click.option("--configuration", default=None,
              help="Which appendage groups the controller uses (default: every group).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (success_rate per "
              "controller, ...).")
@_executor_options
def envelope(scenario: str, out: str, roll_deg: tuple[float, float], pitch_deg: tuple[float, float],
             roll_steps: int, pitch_steps: int, heights: tuple[float, ...],
             controllers: tuple[str, ...], configuration: str | None, as_json: bool,
             executor_name: str, workers: int | None, scheduler: str | None,
             progress: bool | None) -> None:
    """Map which releases of the fall SCENARIO land level.

    SCENARIO is a scenario file or a built-in name. Flies the grid of release roll x pitch (at
    each height) with each controller, one resumable sweep per controller in DIR/<controller>; a
    release lands when its roll and pitch at touchdown are within the scenario's
    task.tolerance_deg and no joint went past its stop. Writes DIR/_envelope.png (the maps side
    by side).
    """
    import json

    try:
        result = run_envelope(scenario, out, roll_deg, pitch_deg, roll_steps, pitch_steps,
                              heights or None, controllers, configuration, executor_name, workers,
                              scheduler, sys.stderr.isatty() if progress is None else progress,
                              shlex.join(["reorient", *sys.argv[1:]]))
    except ReorientError as exc:
        click.echo(f"error: {' '.join(str(exc).split())}", err=True)
        raise click.exceptions.Exit(2) from None
    click.echo(json.dumps(result.to_dict()) if as_json else result.summary())
    failed = sum(r.failed for r in result.reports.values())
    total = sum(r.n_points for r in result.reports.values())
    first = next((r.first_failure for r in result.reports.values() if r.failed), "")
    _exit_on_failures(failed, total, first)

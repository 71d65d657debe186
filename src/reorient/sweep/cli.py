"""``reorient sweep SPEC --out DIR``: run (or resume) a sweep; one line on bad input, exit 2."""

from __future__ import annotations

import shlex
import sys

import click

from reorient.errors import ReorientError
from reorient.sweep.executors import EXECUTORS
from reorient.sweep.runner import run_sweep
from reorient.sweep.spec import SweepSpec


@click.command("sweep")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--out", "out", required=True, type=click.Path(file_okay=False),
              help="Folder of the Parquet dataset (resumed if it holds this sweep).")
@click.option("--executor", "executor_name", type=click.Choice(EXECUTORS), default="inprocess",
              show_default=True, help="Where the chunks run.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes or Dask workers (default: the cores available).")
@click.option("--scheduler", default=None, help="Dask scheduler ADDRESS (default: a LocalCluster).")
@click.option("--progress/--no-progress", default=None,
              help="Progress bar (default: when stderr is a terminal).")
@click.option("--figure/--no-figure", default=True, show_default=True,
              help="Write the sweep's figure DIR/_sweep.png.")
def sweep(spec: str, out: str, executor_name: str, workers: int | None, scheduler: str | None,
          progress: bool | None, figure: bool) -> None:
    """Run (or resume) the sweep of the TOML file SPEC into DIR.

    Killed and restarted with the same SPEC and DIR, it computes only the points DIR lacks;
    ``pandas.read_parquet(DIR)`` reads the rows (one per design point)."""
    try:
        report = run_sweep(SweepSpec.load(spec), out, executor_name, workers, scheduler,
                           sys.stderr.isatty() if progress is None else progress,
                           shlex.join(["reorient", *sys.argv[1:]]), figure)
    except ReorientError as exc:  # one line, exit 2, standalone or under reorient.cli.main
        click.echo(f"error: {exc}", err=True)
        raise click.exceptions.Exit(2) from None
    click.echo(report.summary())

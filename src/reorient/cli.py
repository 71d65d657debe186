"""The ``reorient`` command: a thin layer over library calls.

Bad input prints one line (``error: ...``) and exits with status 2; no traceback. With no
command it prints its help and exits 0. Commands that run simulations show a one-line spinner
on a terminal's stderr while they work (:func:`_working`, with ``rich``).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TypeVar

import click

from reorient.errors import DriftError, ReorientError, SimulationFailedError
from reorient.files import atomic_path, write_csv
from reorient.scenarios.biped import FlightOptions
from reorient.scenarios.fall import FallOptions

T = TypeVar("T")


@contextmanager
def _working(message: str) -> Iterator[None]:
    """A spinner with ``message`` on stderr while the block runs, when stderr is a terminal
    (the first run also compiles the numba kernels, a few seconds); silent otherwise."""
    if not sys.stderr.isatty():
        yield
        return
    from rich.console import Console

    with Console(stderr=True).status(message):
        yield


def _progress(items: Sequence[T], label: str) -> Iterator[T]:
    """``items`` one by one, with a progress bar on stderr when it is a terminal."""
    if not sys.stderr.isatty():
        yield from items
        return
    from rich.console import Console
    from rich.progress import track

    yield from track(items, description=label, console=Console(stderr=True), transient=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]},
             invoke_without_command=True)
@click.pass_context
def cli(ctx: click.Context) -> None:
    """Inertial reorientation of robots: tails, reaction wheels and limbs.

    Run `reorient COMMAND --help` for a command's options; `reorient demo` is the quickest
    look. Documents cited: the planar tail paper, the motor template report, the hybrid tail +
    wheel robot appendix and the wheeled biped appendix (see the README).
    """
    if ctx.invoked_subcommand is None:
        click.echo(ctx.get_help())


@cli.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for figures and tables")
def demo(out: Path) -> None:
    """Planar tail stroke vs its closed form, then the hybrid fall.

    A planar tail stroke (the planar tail paper) checked against its closed form, then the
    hybrid tail + wheel robot's fall (the hybrid robot appendix) with tail, wheels and both.
    """
    from reorient.scenarios.demo import FIGURE, planar_demo

    with _working("planar tail stroke ..."):
        result = planar_demo(out)
    click.echo(result.summary())
    click.echo(f"figure: {out / FIGURE}\n")
    click.echo(_fall_report(FallOptions(), out))


@cli.command()
@click.option("--study", "-s", "studies", type=int, multiple=True,
              help="study number 1-5 (repeatable; default: all five)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("out/studies"), show_default=True, help="folder for CSV + PNG")
def studies(studies: tuple[int, ...], out: Path) -> None:
    """Reproduce the planar tail paper's five simulation studies.

    Section 5 of the planar tail paper: peak motor torque, speed and power per variant, as a
    CSV table and a six-panel figure per study.
    """
    import pandas as pd

    from reorient.scenarios.studies import save_machairas

    for number in _progress(studies or (1, 2, 3, 4, 5), "studies"):
        for path in save_machairas(out, (number,)):
            if path.suffix == ".csv":
                table = pd.read_csv(path)
                click.echo(f"{path.stem}:")
                click.echo(table[list(table.columns[:4])].to_string(
                    index=False, float_format=lambda v: f"{v:.4g}"))
            click.echo(f"wrote {path}")


def _table(df: object) -> str:
    return df.to_string(float_format=lambda v: f"{v:.4g}")  # type: ignore[attr-defined]


@cli.command(name="design")
@click.option("--angle-deg", type=float, default=10.0, show_default=True,
              help="required body rotation (deg)")
@click.option("--duration", type=float, default=0.2, show_default=True, help="time allowed (s)")
@click.option("--body-mass", type=float, default=30.0, show_default=True, help="kg")
@click.option("--body-inertia", type=float, default=2.0, show_default=True, help="kg m²")
@click.option("--length", type=float, default=0.4, show_default=True,
              help="hinge to tail CoM (m)")
@click.option("--hinge-offset", type=float, default=0.4, show_default=True,
              help="body CoM to hinge (m)")
@click.option("--q-min-deg", type=float, default=-90.0, show_default=True, help="tail stop (deg)")
@click.option("--q-max-deg", type=float, default=90.0, show_default=True, help="tail stop (deg)")
@click.option("--beta", type=float, default=1.0, show_default=True,
              help="current limit as a fraction of stall torque")
def design_cmd(angle_deg: float, duration: float, body_mass: float, body_inertia: float,
               length: float, hinge_offset: float, q_min_deg: float, q_max_deg: float,
               beta: float) -> None:
    """Size a tail and its motor for a rotation in a given time.

    Design principles of the planar tail paper (sec. 4) with the optimally geared motor of the
    motor template report (sec. I): tail mass, rated motor power, gearing, and the power the
    simulated manoeuvre draws.
    """
    import math

    from reorient.design import design

    with _working("sizing and simulating the tail ..."):
        report = design(math.radians(angle_deg), duration, body_mass, body_inertia, length,
                        hinge_offset, math.radians(q_min_deg), math.radians(q_max_deg),
                        beta=beta)
    click.echo(_table(report.to_pandas()))


@cli.command()
@click.option("--angle-deg", type=float, default=10.0, show_default=True, help="body rotation (deg)")
@click.option("--duration", type=float, default=0.2, show_default=True, help="time allowed (s)")
@click.option("--beta", type=float, default=1.0, show_default=True, help="current limit fraction")
def compare(angle_deg: float, duration: float, beta: float) -> None:
    """Tail vs reaction wheels vs legs at the same mass budget.

    On the quadruped of the planar tail paper, each appendage reduced to the template of the
    motor template report (secs. I and V).
    """
    import math

    from reorient.design import compare_appendages

    click.echo(_table(compare_appendages(math.radians(angle_deg), duration, beta=beta).to_pandas()))


@cli.command()
@click.option("--flight-time", type=float, default=FlightOptions.flight_time, show_default=True,
              help="s")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for figures")
def biped(flight_time: float, out: Path) -> None:
    """Wheeled biped: braking in stance, pitch correction in flight.

    The wheeled biped of the wheeled biped appendix: stance braking with motor limits, and the
    torso pitch each leg strategy corrects in flight.
    """
    from reorient.plot import save
    from reorient.scenarios import run

    with _working("biped stance ..."):
        stance = run("biped-stance")
    click.echo(stance.summary())
    with _working("biped flight ..."):
        flight = run("biped-flight", flight_time=flight_time)
    cols = ["strategy", "flight_time", "correction_deg"]
    click.echo(flight.to_pandas()[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    click.echo(f"figures: {save(stance.plot(), out / 'biped_stance.png')}, "
               f"{save(flight.plot(), out / 'biped_flight.png')}")


def _deg(value: float) -> str:
    return f"{math.degrees(value):g}"


_FALL = FallOptions()


@cli.command()
@click.option("--height", type=float, default=_FALL.height, show_default=True,
              help="drop height (m)")
@click.option("--roll-deg", type=float, default=None, show_default=_deg(_FALL.initial_attitude[2]),
              help="initial roll")
@click.option("--pitch-deg", type=float, default=None,
              show_default=_deg(_FALL.initial_attitude[1]), help="initial pitch")
@click.option("--rate-deg", type=(float, float, float), default=None,
              show_default=" ".join(_deg(w) for w in _FALL.initial_rate),
              help="initial body angular velocity (deg/s, body x y z)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for the figure and table")
def fall(height: float, roll_deg: float | None, pitch_deg: float | None,
         rate_deg: tuple[float, float, float] | None, out: Path) -> None:
    """Drop the tail + wheel robot; level it before touchdown.

    The hybrid tail + reaction-wheel robot of the hybrid robot appendix, levelled with the
    tail, the wheels, or both.
    """
    yaw, pitch, roll = _FALL.initial_attitude
    attitude = (yaw, pitch if pitch_deg is None else math.radians(pitch_deg),
                roll if roll_deg is None else math.radians(roll_deg))
    rate = _FALL.initial_rate if rate_deg is None else tuple(math.radians(r) for r in rate_deg)
    click.echo(_fall_report(FallOptions(height=height, initial_attitude=attitude,
                                        initial_rate=rate), out))


def _fall_report(options: FallOptions, out: Path) -> str:
    from reorient.plot import save
    from reorient.scenarios import run

    with _working("falling robot: tail, wheels, hybrid ..."):
        result = run("fall", options)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(result.table, out / "fall.csv")
    cols = ["roll error (deg)", "pitch error (deg)", "yaw error (deg)", "tail limit margin (deg)"]
    _, pitch, roll = options.initial_attitude
    return "\n".join([
        f"hybrid robot dropped from {options.height:g} m, roll {_deg(roll)} deg, "
        f"pitch {_deg(pitch)} deg:",
        _table(result.table[cols]),
        f"table: {out / 'fall.csv'}; figure: {save(result.plot(), out / 'fall.png')}",
    ])


@cli.command(name="scenarios")
def scenarios_cmd() -> None:
    """List the scenarios and the options `reorient run` can set.

    Options are in SI units.
    """
    from reorient.scenarios import SCENARIOS

    for name in sorted(SCENARIOS):
        sc = SCENARIOS[name]
        click.echo(f"{name}: {sc.description}")
        for key, value in sc.settable().items():
            click.echo(f"    {key} = {_show(value)}")


def _show(value: object) -> str:
    if isinstance(value, tuple):
        return ",".join(_show(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


@cli.command(name="run")
@click.argument("name")
@click.option("--set", "-s", "assignments", multiple=True, metavar="KEY=VALUE",
              help="set an option (repeatable; SI units, tuples comma-separated)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for NAME.csv, NAME.json and NAME.png")
def run_cmd(name: str, assignments: tuple[str, ...], out: Path) -> None:
    """Run a registered scenario: summary, CSV, JSON and figure.

    NAME is one of `reorient scenarios`.
    """
    from reorient.plot import save
    from reorient.scenarios import scenario

    sc = scenario(name)
    pairs = dict(_assignment(a) for a in assignments)
    with _working(f"running {name} ..."):
        result = sc.run(sc.parse(pairs))
    out.mkdir(parents=True, exist_ok=True)
    click.echo(result.summary())
    write_csv(result.to_pandas(), out / f"{name}.csv")
    with atomic_path(out / f"{name}.json") as tmp:
        tmp.write_text(json.dumps(result.to_dict(), allow_nan=False))
    figure = save(result.plot(), out / f"{name}.png")
    click.echo(f"table: {out / f'{name}.csv'}; data: {out / f'{name}.json'}; figure: {figure}")


def _assignment(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise click.BadParameter(f"{text!r} is not KEY=VALUE", param_hint="--set")
    return key.strip(), value


class _Terminated(Exception):
    """SIGTERM, raised in the main thread so files being written are discarded whole."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise _Terminated


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status: 0 ok, 1 a run failed or drifted, 2 bad input or
    usage, 130 interrupted (SIGINT), 143 terminated (SIGTERM). Errors are one line; set
    ``REORIENT_DEBUG=1`` for the traceback of an unexpected one."""
    import os
    import signal

    previous = signal.getsignal(signal.SIGTERM)
    try:
        signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave SIGTERM alone
        previous = None
    try:
        cli.main(args=argv, prog_name="reorient", standalone_mode=False)
    except (SimulationFailedError, DriftError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except ReorientError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: no partial files were left", file=sys.stderr)
        return 130
    except _Terminated:
        print("terminated: no partial files were left", file=sys.stderr)
        return 143
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        print(f"error: {exc.format_message()}", file=sys.stderr)
        return 2
    except click.exceptions.Abort:  # click's own Ctrl-C
        print("interrupted: no partial files were left", file=sys.stderr)
        return 130
    except Exception as exc:
        if os.environ.get("REORIENT_DEBUG"):
            raise
        print(f"error: unexpected {type(exc).__name__}: {exc} (REORIENT_DEBUG=1 shows the "
              "traceback; please report it)", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


def run() -> None:
    """Console-script wrapper: exit with :func:`main`'s status."""
    raise SystemExit(main())


if __name__ == "__main__":
    run()

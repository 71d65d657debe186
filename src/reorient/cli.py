"""The ``reorient`` command: a thin layer over library calls.

Bad input prints one line (``error: ...``) and exits with status 2; no traceback.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click

from reorient.errors import ReorientError
from reorient.scenarios.biped import FlightOptions
from reorient.scenarios.fall import FallOptions


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
def cli() -> None:
    """Inertial reorientation of robots: tails, reaction wheels and limbs."""


@cli.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for figures and tables")
def demo(out: Path) -> None:
    """Run the built-in default job: a planar tail stroke (seed 001) checked against its closed
    form, then the hybrid robot's fall (seed 000) with tail, wheels and both."""
    from reorient.scenarios.demo import FIGURE, planar_demo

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
    """Reproduce seed 001's simulation studies (section 5): peak motor torque, speed, power."""
    import pandas as pd

    from reorient.scenarios.studies import save_machairas

    for path in save_machairas(out, studies or (1, 2, 3, 4, 5)):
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
@click.option("--body-inertia", type=float, default=2.0, show_default=True, help="kg m^2")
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
    """Size a tail and its motor for a task (seed 001 section 4, seed 002 section I)."""
    import math

    from reorient.design import design

    report = design(math.radians(angle_deg), duration, body_mass, body_inertia, length,
                    hinge_offset, math.radians(q_min_deg), math.radians(q_max_deg), beta=beta)
    click.echo(_table(report.to_pandas()))


@cli.command()
@click.option("--angle-deg", type=float, default=10.0, show_default=True, help="body rotation (deg)")
@click.option("--duration", type=float, default=0.2, show_default=True, help="time allowed (s)")
@click.option("--beta", type=float, default=1.0, show_default=True, help="current limit fraction")
def compare(angle_deg: float, duration: float, beta: float) -> None:
    """Tail vs reaction wheels vs legs on the seed 001 quadruped, same mass budget."""
    import math

    from reorient.design import compare_appendages

    click.echo(_table(compare_appendages(math.radians(angle_deg), duration, beta=beta).to_pandas()))


@cli.command()
@click.option("--flight-time", type=float, default=FlightOptions.flight_time, show_default=True,
              help="s")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for figures")
def biped(flight_time: float, out: Path) -> None:
    """Wheeled biped (seed 003): stance braking with motor limits; flight pitch correction."""
    from reorient.plot import save
    from reorient.scenarios import run

    stance = run("biped-stance")
    click.echo(stance.summary())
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
    """Drop the hybrid tail + wheel robot (seed 000) and level it: tail vs wheels vs hybrid."""
    yaw, pitch, roll = _FALL.initial_attitude
    attitude = (yaw, pitch if pitch_deg is None else math.radians(pitch_deg),
                roll if roll_deg is None else math.radians(roll_deg))
    rate = _FALL.initial_rate if rate_deg is None else tuple(math.radians(r) for r in rate_deg)
    click.echo(_fall_report(FallOptions(height=height, initial_attitude=attitude,
                                        initial_rate=rate), out))


def _fall_report(options: FallOptions, out: Path) -> str:
    from reorient.plot import save
    from reorient.scenarios import run

    result = run("fall", options)
    out.mkdir(parents=True, exist_ok=True)
    result.table.to_csv(out / "fall.csv")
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
    """List the registered scenarios and the options `reorient run` can set (SI units)."""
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
    """Run a registered scenario (see `reorient scenarios`): summary, table, JSON and figure."""
    from reorient.plot import save
    from reorient.scenarios import scenario

    sc = scenario(name)
    pairs = dict(_assignment(a) for a in assignments)
    result = sc.run(sc.parse(pairs))
    out.mkdir(parents=True, exist_ok=True)
    click.echo(result.summary())
    result.to_pandas().to_csv(out / f"{name}.csv")
    (out / f"{name}.json").write_text(json.dumps(result.to_dict(), allow_nan=False))
    figure = save(result.plot(), out / f"{name}.png")
    click.echo(f"table: {out / f'{name}.csv'}; data: {out / f'{name}.json'}; figure: {figure}")


def _assignment(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise click.BadParameter(f"{text!r} is not KEY=VALUE", param_hint="--set")
    return key.strip(), value


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 ok, 2 bad input or usage)."""
    try:
        cli.main(args=argv, prog_name="reorient", standalone_mode=False)
    except ReorientError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        print(f"error: {exc.format_message()}", file=sys.stderr)
        return 2
    except click.exceptions.Abort:
        print("aborted", file=sys.stderr)
        return 1
    return 0


def run() -> None:
    """Console-script wrapper: exit with :func:`main`'s status."""
    raise SystemExit(main())


if __name__ == "__main__":
    run()

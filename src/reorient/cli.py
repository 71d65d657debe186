"""The ``reorient`` command: a thin layer over library calls.

Bad input prints one line (``error: ...``) and exits with status 2; no traceback. With no
command it prints its help and exits 0. Commands that run simulations show a one-line spinner
on a terminal's stderr while they work (:func:`_working`, with ``rich``).
"""

from __future__ import annotations

import json
import math
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

from reorient.errors import DriftError, InvalidParameterError, ReorientError, SimulationFailedError
from reorient.files import write_csv
from reorient.plausible import PlausibilityWarning

if TYPE_CHECKING:
    from reorient.design.sizing import DesignReport
    from reorient.report import RunRecord
    from reorient.scenarios.fall import FallOptions
    from reorient.scenarios.files import ScenarioFile

T = TypeVar("T")


def jsonable(value: Any) -> Any:
    """:func:`reorient.results.jsonable`, imported when a command prints JSON (numpy with it)."""
    from reorient.results import jsonable as to_json

    return to_json(value)


class _Shown(click.Option):
    """An option whose default is read from the library when it is needed (``default`` a
    callable) and whose help shows that value, or ``shown()`` when given: building the command
    imports no scenario, so ``reorient --help`` loads no numba, Pinocchio or MuJoCo."""

    def __init__(self, *args: Any, shown: Callable[[], str] | None = None, **kwargs: Any) -> None:
        super().__init__(*args, show_default=True, **kwargs)
        self._shown = shown

    def get_help_record(self, ctx: click.Context) -> tuple[str, str] | None:
        if self._shown is not None:
            self.show_default = self._shown()
            return super().get_help_record(ctx)
        lazy = self.default
        self.default = lazy() if callable(lazy) else lazy
        try:
            return super().get_help_record(ctx)
        finally:
            self.default = lazy


class _LazyChoice(click.Choice):  # type: ignore[type-arg]
    """A :class:`click.Choice` whose choices are read from the library on first use."""

    def __init__(self, choices: Callable[[], Sequence[str]]) -> None:
        self._read = choices
        super().__init__(())

    @property  # type: ignore[override]
    def choices(self) -> Sequence[str]:
        return tuple(self._read())

    @choices.setter
    def choices(self, value: Sequence[str]) -> None:
        pass


def _fall_options() -> FallOptions:
    from reorient.scenarios.fall import FallOptions

    return FallOptions()


def _engines() -> Sequence[str]:
    from reorient.scenarios.fall import ENGINES

    return ENGINES


def _flight_time() -> float:
    from reorient.scenarios.biped import FlightOptions

    return FlightOptions.flight_time


def _task_tolerance() -> float:
    from reorient.design.sizing import TASK_TOLERANCE

    return TASK_TOLERANCE


@contextmanager
def _working(message: str) -> Iterator[None]:
    """A spinner with ``message`` on stderr while the block runs, when stderr is a terminal
    (a run before ``reorient compile`` also compiles the numba kernels it needs: tens of
    seconds); silent otherwise."""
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


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("reorient")
    except PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


#: the environment variable that makes :func:`main` show tracebacks (``--debug`` sets it)
DEBUG_ENV = "REORIENT_DEBUG"


def _debug(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    if value:
        import os

        os.environ[DEBUG_ENV] = "1"


#: commands defined in other modules, imported when run: name -> (module, attribute, the
#: one-line help ``reorient --help`` shows; a test checks it is the command's own)
LAZY_COMMANDS: dict[str, tuple[str, str, str]] = {
    "sweep": ("reorient.sweep.cli", "sweep", "Run (or resume) the sweep of the TOML file SPEC into DIR."),
    "robustness": ("reorient.sweep.cli", "robustness", "Count the random releases that land level."),
    "envelope": ("reorient.sweep.cli", "envelope",
                 "Map which releases of the fall SCENARIO land level."),
}


class _Group(click.Group):
    """The ``reorient`` group: the commands of :data:`LAZY_COMMANDS` are imported only when
    one of them runs (or shows its own help), so ``reorient --help`` stays light."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*super().list_commands(ctx), *LAZY_COMMANDS})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name in LAZY_COMMANDS and cmd_name not in self.commands:
            self.add_command(_out_checked(*LAZY_COMMANDS[cmd_name][:2]), cmd_name)
        return super().get_command(ctx, cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = []
        for name in self.list_commands(ctx):
            if name in LAZY_COMMANDS and name not in self.commands:
                rows.append((name, LAZY_COMMANDS[name][2]))
                continue
            command = self.get_command(ctx, name)
            if command is not None and not command.hidden:
                rows.append((name, command.get_short_help_str(formatter.width - 6 - len(name))))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


def _out_checked(module: str, attribute: str) -> click.Command:
    """Command ``module.attribute`` (:mod:`reorient.sweep.cli`'s ``sweep``, ``robustness``),
    its ``--out`` folder checked first (:func:`_check_out`) as every command's is."""
    import copy
    import importlib

    original = getattr(importlib.import_module(module), attribute)
    command = copy.copy(original)

    def checked(run: Any = original.callback, **kwargs: object) -> object:
        _check_out(Path(str(kwargs["out"])))
        return run(**kwargs)

    command.callback = checked
    return command  # type: ignore[no-any-return]


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]},
             invoke_without_command=True)
@click.version_option(_version(), "--version", prog_name="reorient",
                      message="%(prog)s %(version)s")
@click.option("--debug", is_flag=True, expose_value=False, is_eager=True, callback=_debug,
              help="show the traceback of an error (as REORIENT_DEBUG=1 does)")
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
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def demo(out: Path, as_json: bool) -> None:
    """Planar tail stroke vs its closed form, then the hybrid fall.

    A planar tail stroke (the planar tail paper) checked against its closed form, then the
    hybrid tail + wheel robot's fall (the hybrid robot appendix) with tail, wheels and both.
    """
    from reorient.scenarios.demo import FIGURE, planar_demo

    _check_out(out)
    with _working("planar tail stroke ..."):
        result = planar_demo(out)
    text, fall_data = _fall_report(_fall_options(), out)
    if as_json:
        _echo_json({"command": "demo", "simulated_rotation": result.simulated_rotation,
                    "closed_form_rotation": result.closed_form_rotation,
                    "momentum_drift": result.momentum_drift, "figure": str(out / FIGURE),
                    "fall": fall_data})
        return
    click.echo(result.summary())
    click.echo(f"figure: {out / FIGURE}\n")
    click.echo(text)


@cli.command()
@click.option("--study", "-s", "studies", type=int, multiple=True,
              help="study number 1-5 (repeatable; default: all five)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("out/studies"), show_default=True, help="folder for CSV + PNG")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def studies(studies: tuple[int, ...], out: Path, as_json: bool) -> None:
    """Reproduce the planar tail paper's five simulation studies.

    Section 5 of the planar tail paper: peak motor torque, speed and power per variant, as a
    CSV table and a six-panel figure per study.
    """
    import pandas as pd

    from reorient.scenarios.studies import StudyOptions, save_machairas

    numbers = studies or (1, 2, 3, 4, 5)
    for number in numbers:  # every study number checked before the first runs
        StudyOptions(study=number)
    _check_out(out)
    data: dict[str, object] = {}
    for number in _progress(numbers, "studies"):
        for path in save_machairas(out, (number,)):
            if path.suffix == ".csv":
                table = pd.read_csv(path)
                data[path.stem] = {"table": table.to_dict(orient="records"), "csv": str(path)}
                if not as_json:
                    click.echo(f"{path.stem}:")
                    click.echo(table[list(table.columns[:4])].to_string(
                        index=False, float_format=lambda v: f"{v:.4g}"))
            if not as_json:
                click.echo(f"wrote {path}")
    if as_json:
        _echo_json({"command": "studies", "studies": data})


def _table(df: object) -> str:
    return df.to_string(float_format=lambda v: f"{v:.4g}")  # type: ignore[attr-defined]


@cli.command(name="design")
@click.option("--angle-deg", type=float, default=10.0, show_default=True,
              help="required body rotation (deg)")
@click.option("--duration", type=float, default=0.2, show_default=True, help="time allowed (s)")
@click.option("--body-mass", type=float, default=30.0, show_default=True, help="kg")
@click.option("--body-inertia", type=float, default=2.0, show_default=True,
              help="kg m², about the body's CoM")
@click.option("--length", type=float, default=0.4, show_default=True,
              help="hinge to tail CoM (m)")
@click.option("--hinge-offset", type=float, default=0.4, show_default=True,
              help="body CoM to the tail's hinge (m)")
@click.option("--q-min-deg", type=float, default=-90.0, show_default=True,
              help="tail stop (deg; 0 = tail straight out)")
@click.option("--q-max-deg", type=float, default=90.0, show_default=True, help="tail stop (deg)")
@click.option("--radius-of-gyration", type=float, default=0.0, show_default=True,
              help="tail's radius of gyration about its CoM (m): its inertia is mass × radius²; "
                   "0 = a point mass")
@click.option("--mass-margin", type=float, default=None,
              help="factor (>= 1) on the minimum tail mass, so the tail stops short of its stop  "
                   "[default: reorient.design.sizing.MASS_MARGIN, 10 % more]")
@click.option("--mass-max", type=float, default=None,
              help="heaviest tail considered, with its margin (kg)  [default: the body mass]")
@click.option("--motor-no-load-speed", type=float, default=None,
              help="the motor's shaft no-load speed before the gearbox (rad/s; rpm × π/30): "
                   "gives the gear ratio  [default: a motor at the joint]")
@click.option("--beta", type=float, default=1.0, show_default=True,
              help="current limit as a fraction of stall torque")
@click.option("--tolerance", type=float, default=_task_tolerance, cls=_Shown,
              help="shortfall of the simulated rotation, and overrun of its halting time, "
                   "accepted (fraction of the task)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="folder for the designed manoeuvre's trajectory (Parquet + CSV), the table "
                   "and the figures")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def design_cmd(angle_deg: float, duration: float, body_mass: float, body_inertia: float,
               length: float, hinge_offset: float, q_min_deg: float, q_max_deg: float,
               radius_of_gyration: float, mass_margin: float | None, mass_max: float | None,
               motor_no_load_speed: float | None, beta: float, tolerance: float, out: Path | None,
               as_json: bool) -> None:
    """Size a tail and its motor for a task; verify it by simulation.

    Design principles of the planar tail paper (sec. 4) with the optimally geared motor of the
    motor template report (sec. I): tail mass, rated motor power, gearing, and the power the
    simulated manoeuvre draws. The design is simulated on the nonlinear tail; when the
    simulation falls short of the task (--tolerance) the first line says so and the exit
    status is 1.
    """
    from reorient.design import design

    if not 0.0 <= tolerance < 1.0:
        raise InvalidParameterError("--tolerance", tolerance, "in [0, 1)")
    if out is not None:
        _check_out(out)
    given = {"rotation": ("--angle-deg", angle_deg), "q_min": ("--q-min-deg", q_min_deg),
             "q_max": ("--q-max-deg", q_max_deg)}
    with _working("sizing and simulating the tail ..."), _as_given(given):
        report = design(math.radians(angle_deg), duration, body_mass, body_inertia, length,
                        hinge_offset, math.radians(q_min_deg), math.radians(q_max_deg),
                        beta=beta, radius_of_gyration=radius_of_gyration,
                        motor_no_load_speed=motor_no_load_speed, mass_max=mass_max,
                        **({} if mass_margin is None else {"mass_margin": mass_margin}))
    flags = report.shortfalls(tolerance)
    written = {} if out is None else _write_design(report, out)
    table = report.to_pandas()
    if as_json:
        click.echo(json.dumps(jsonable({
            "verified": not flags, "flags": flags, "verification": report.verification,
            "design": {r.quantity: {"value": r.value, "unit": r.unit} for r in table.itertuples()},
            "files": {k: str(v) for k, v in written.items()}}), allow_nan=False))
    else:
        click.echo(report.summary(tolerance))  # shortfalls first, as "FLAGGED: ..." lines
        click.echo(_table(table))
        for what, path in written.items():
            click.echo(f"{what}: {path}")
    if flags:
        print(f"error: the design falls short of the task: {flags[0]}", file=sys.stderr)
        raise click.exceptions.Exit(1)


def _write_design(report: DesignReport, out: Path) -> dict[str, Path]:
    """The designed manoeuvre's trajectory (``trajectory.parquet``, ``trajectory.csv``), the
    report's table (``design.csv``) and figures (``design.png``: the motor band and the peaks;
    ``motor_use.png``: what the run asks of the motor), each written atomically."""
    from reorient.files import atomic_path
    from reorient.plot import plot_design, plot_motor_use, save

    run = report.maneuver()
    samples = run.to_pandas()
    with atomic_path(out / "trajectory.parquet") as tmp:
        samples.to_parquet(tmp, index=False)
    return {"trajectory": out / "trajectory.parquet",
            "trajectory (CSV)": write_csv(samples, out / "trajectory.csv", index=False),
            "table": write_csv(report.to_pandas(), out / "design.csv", index=False),
            "figure": save(plot_design(report), out / "design.png"),
            "motor use": save(plot_motor_use(run, report.motor), out / "motor_use.png")}


@cli.command()
@click.option("--angle-deg", type=float, default=10.0, show_default=True, help="body rotation (deg)")
@click.option("--duration", type=float, default=0.2, show_default=True, help="time allowed (s)")
@click.option("--beta", type=float, default=1.0, show_default=True, help="current limit fraction")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def compare(angle_deg: float, duration: float, beta: float, as_json: bool) -> None:
    """Tail vs reaction wheels vs legs at the same mass budget.

    On the quadruped of the planar tail paper, each appendage reduced to the template of the
    motor template report (secs. I and V).
    """
    import math

    from reorient.design import compare_appendages

    table = compare_appendages(math.radians(angle_deg), duration, beta=beta).to_pandas()
    if as_json:
        _echo_json({"command": "compare", "appendages": table.to_dict(orient="records")})
        return
    click.echo(_table(table))


@cli.command()
@click.option("--flight-time", type=float, default=_flight_time, cls=_Shown, help="s")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for figures")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def biped(flight_time: float, out: Path, as_json: bool) -> None:
    """Wheeled biped: braking in stance, pitch correction in flight.

    The wheeled biped of the wheeled biped appendix: stance braking with motor limits, and the
    torso pitch each leg strategy corrects in flight.
    """
    from reorient.plot import save
    from reorient.scenarios import run
    from reorient.scenarios.biped import FlightOptions
    from reorient.scenarios.files import check_size

    options = FlightOptions(flight_time=flight_time)  # checked before the stance runs
    check_size("biped-flight", options)
    _check_out(out)
    with _working("biped stance ..."):
        stance = run("biped-stance")
    with _working("biped flight ..."):
        flight = run("biped-flight", options)
    cols = ["strategy", "flight_time", "correction_deg"]
    figures = [save(stance.plot(), out / "biped_stance.png"),
               save(flight.plot(), out / "biped_flight.png")]
    if as_json:
        _echo_json({"command": "biped", "stance": stance.summary(),
                    "flight": flight.to_pandas()[cols].to_dict(orient="records"),
                    "figures": [str(f) for f in figures]})
        return
    click.echo(stance.summary())
    click.echo(flight.to_pandas()[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    click.echo(f"figures: {figures[0]}, {figures[1]}")


def _deg(value: float) -> str:
    return f"{math.degrees(value):g}"


@cli.command()
@click.option("--height", type=float, default=lambda: _fall_options().height, cls=_Shown,
              help="drop height (m)")
@click.option("--roll-deg", type=float, default=None, cls=_Shown,
              shown=lambda: _deg(_fall_options().initial_attitude[2]), help="initial roll")
@click.option("--pitch-deg", type=float, default=None, cls=_Shown,
              shown=lambda: _deg(_fall_options().initial_attitude[1]), help="initial pitch")
@click.option("--rate-deg", type=(float, float, float), default=None, cls=_Shown,
              shown=lambda: " ".join(_deg(w) for w in _fall_options().initial_rate),
              help="initial body angular velocity (deg/s, body x y z)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True, help="folder for the figure and table")
@click.option("--engine", type=_LazyChoice(_engines), default=lambda: _fall_options().engine,
              cls=_Shown,
              help="compiled closed loop, or reorient.simulate with Pinocchio (the reference)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def fall(height: float, roll_deg: float | None, pitch_deg: float | None,
         rate_deg: tuple[float, float, float] | None, out: Path, engine: str,
         as_json: bool) -> None:
    """Drop the tail + wheel robot; level it before touchdown.

    The hybrid tail + reaction-wheel robot of the hybrid robot appendix, levelled with the
    tail, the wheels, or both.
    """
    from reorient.scenarios.fall import FallOptions
    from reorient.scenarios.files import check_size

    default = _fall_options()
    yaw, pitch, roll = default.initial_attitude
    attitude = (yaw, pitch if pitch_deg is None else math.radians(pitch_deg),
                roll if roll_deg is None else math.radians(roll_deg))
    rate = default.initial_rate if rate_deg is None else tuple(math.radians(r) for r in rate_deg)
    options = FallOptions(height=height, initial_attitude=attitude, initial_rate=rate, engine=engine)
    check_size("fall", options)
    _check_out(out)
    text, data = _fall_report(options, out)
    if as_json:
        _echo_json(data)
    else:
        click.echo(text)


def _echo_json(data: object) -> None:
    """One JSON object on stdout (the ``--json`` of every command that prints results)."""
    click.echo(json.dumps(jsonable(data), allow_nan=False))


def _fall_report(options: FallOptions, out: Path) -> tuple[str, dict[str, object]]:
    from reorient.plot import save
    from reorient.scenarios import run

    with _working("falling robot: tail, wheels, hybrid ..."):
        result = run("fall", options)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(result.table, out / "fall.csv")
    cols = ["roll error (deg)", "pitch error (deg)", "yaw error (deg)", "tail limit margin (deg)"]
    _, pitch, roll = options.initial_attitude
    figure = save(result.plot(), out / "fall.png")
    text = "\n".join([
        f"hybrid robot dropped from {options.height:g} m, roll {_deg(roll)} deg, "
        f"pitch {_deg(pitch)} deg:",
        _table(result.table[cols]),
        f"table: {out / 'fall.csv'}; figure: {figure}",
    ])
    data = {"command": "fall", "touchdown_error": result.touchdown_error,
            "table": result.table.to_dict(orient="index"),
            "files": {"table": str(out / "fall.csv"), "figure": str(figure)}}
    return text, data


@cli.command(name="scenarios")
@click.option("--show", "show", metavar="NAME", default=None,
              help="print a scenario file (a built-in one, or a registered scenario's defaults)")
@click.option("--json", "as_json", is_flag=True, help="print a JSON list")
def scenarios_cmd(show: str | None, as_json: bool) -> None:
    """List the scenarios and the built-in scenario files.

    Options are in SI units. Each registered scenario lists the built-in scenario files that
    run it (`reorient run NAME`; `reorient scenarios --show NAME` prints one to start from).
    """
    from reorient.scenarios import SCENARIOS
    from reorient.scenarios.files import builtin, describe, load

    files = {name: load(name) for name in builtin()}
    if show is not None:
        click.echo(_show_scenario(show, files), nl=False)
        return
    if as_json:
        listing = [{"name": n, "kind": "file", "scenario": f.scenario.name,
                    "description": describe(n), "path": str(f.path)} for n, f in files.items()]
        listing += [{"name": n, "kind": "registered", "scenario": n,
                     "description": SCENARIOS[n].description,
                     "options": jsonable(SCENARIOS[n].settable())} for n in sorted(SCENARIOS)]
        click.echo(json.dumps(listing, indent=2, allow_nan=False))
        return
    for name in sorted(SCENARIOS):
        sc = SCENARIOS[name]
        click.echo(f"{name}: {sc.description}")
        for key, value in sc.settable().items():
            click.echo(f"    {key} = {_show(value)}")
        for fname, f in files.items():
            if f.scenario.name == name:
                click.echo(f"    file {fname}: {describe(fname)}")


def _show_scenario(name: str, files: dict[str, object]) -> str:
    """A built-in file's text, or a registered scenario's defaults as a scenario file."""
    from reorient.scenarios import SCENARIOS, scenario
    from reorient.scenarios.files import builtin, defaults_text

    if name in files:
        return builtin()[name].read_text(encoding="utf-8")
    if name not in SCENARIOS:
        raise InvalidParameterError("scenario", name, f"one of {sorted(files) + sorted(SCENARIOS)}")
    return defaults_text(scenario(name))


def _show(value: object) -> str:
    if isinstance(value, tuple):
        return ",".join(_show(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _resolve(name: str, assignments: tuple[str, ...]) -> ScenarioFile:
    """A scenario file (a path or a built-in name), or a registered scenario's defaults
    (:func:`~reorient.scenarios.files.defaults_text`), with ``--set`` keys applied, checked
    before any work starts. The keys are the file's key paths (``task.flight_time``,
    ``task.posture_deg``); a registered scenario also takes an option's bare name
    (``duration=0.2``, tuples comma-separated)."""
    from reorient.scenarios import SCENARIOS, scenario
    from reorient.scenarios.files import builtin, defaults_text, load, loads

    path = Path(name)
    pairs = dict(_assignment(a) for a in assignments)
    if name in builtin() or path.is_file():
        return load(name, pairs)
    if path.suffix == ".toml" or len(path.parts) > 1:
        raise InvalidParameterError("scenario file", name, "an existing file")
    if name not in SCENARIOS:
        raise InvalidParameterError("scenario", name, f"one of {sorted(builtin()) + sorted(SCENARIOS)}"
                                    " or a scenario file")
    sc = scenario(name)
    settings = dict(_key_path(sc, k, v) for k, v in pairs.items())
    return loads(defaults_text(sc, omit=tuple(settings)), name=name, settings=settings)


def _key_path(sc: Any, key: str, text: str) -> tuple[str, str]:
    """``--set`` ``key=text`` of a registered scenario as a file key path and a TOML value: a
    bare option name goes to the key that sets it (radians), ``a,b`` to a TOML list."""
    if "." in key or "[" in key:
        return key, text
    path = sc.key_path(key)
    if path is None:
        return f"task.{key}", text  # refused by the reader, naming the table's keys
    import tomllib

    try:
        tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        if "," in text or (key in sc.settable() and isinstance(sc.settable()[key], tuple)):
            from reorient.scenarios.files import written

            items = []
            for item in (v.strip() for v in text.split(",") if v.strip()):
                try:
                    items.append(tomllib.loads(f"v = {item}")["v"])
                except tomllib.TOMLDecodeError:
                    items.append(item)
            text = written(items)
    return path, text


def _check_out(out: Path) -> None:
    """Refuse, before any work, an output folder that cannot be created or written."""
    import tempfile

    if out.exists() and not out.is_dir():
        raise InvalidParameterError("--out", str(out), "a folder (it is a file)")
    probe = out.absolute()
    while not probe.exists():
        probe = probe.parent
    try:  # a real write where the folder will be made, removed at once
        tempfile.TemporaryDirectory(dir=probe, prefix=".reorient-probe-").cleanup()
    except OSError as exc:
        import errno

        why = exc.strerror
        if exc.errno == errno.ENOENT:  # the folder exists but takes no new entries (/proc)
            why = "it exists but takes no new folders (a virtual file system such as /proc)"
        raise InvalidParameterError("--out", str(out), f"a folder that can be created and written "
                                    f"(cannot create a folder in {probe}: {why})") from None


def _record(sf: ScenarioFile, argv: Sequence[str] | None) -> RunRecord:
    import datetime
    import shlex
    import time

    from reorient.report import RunRecord

    command = shlex.join(["reorient", *(sys.argv[1:] if argv is None else argv)])
    start = time.perf_counter()
    with _working(f"running {sf.name} ..."):
        result = sf.run()
    return RunRecord(sf, result, command, _version(),
                     datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                     time.perf_counter() - start)


@cli.command(name="run")
@click.argument("name", metavar="FILE|NAME")
@click.option("--set", "-s", "assignments", multiple=True, metavar="KEY=VALUE",
              help="set a key by the path `reorient scenarios --show NAME` prints "
                   "(task.rotation_deg=20, controller.kind=bang-bang; values as in TOML), of a "
                   "file or of a registered scenario (which also takes an option's bare name, "
                   "SI units, tuples comma-separated); repeatable")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="report folder  [default: out/NAME]")
@click.option("--csv", "with_csv", is_flag=True, help="also write trajectory.csv")
@click.option("--animate", "with_animation", is_flag=True,
              help="also write NAME.gif (the maneuver, to scale) and embed it in the report")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@click.pass_context
def run_cmd(ctx: click.Context, name: str, assignments: tuple[str, ...], out: Path | None,
            with_csv: bool, with_animation: bool, as_json: bool) -> None:
    """Run a scenario (a file or a name) and write its report folder.

    FILE is a scenario file (TOML), NAME a built-in scenario file or a registered scenario
    (`reorient scenarios`). The folder holds report.html (open it in a browser),
    summary.json, trajectory.parquet, and NAME.csv, NAME.json, NAME.png. The first line is
    the task's verdict; the exit status is 1 when the task is missed or a run is flagged
    (INACCURATE), with the report written.
    """
    from reorient.files import file_stem
    from reorient.report import write_report

    sf = _resolve(name, assignments)
    stem = file_stem(sf.name)
    out = Path("out") / stem if out is None else out
    _check_out(out)
    record = _record(sf, ctx.obj)
    try:
        report = write_report(record, out, csv=with_csv, animation=with_animation)
    except OSError as exc:
        raise InvalidParameterError("--out", str(out), f"a writable folder ({exc})") from None
    error = record.final_attitude_error()
    verdict = record.verdict
    if as_json:
        click.echo(json.dumps(jsonable({**verdict.fields(), "scenario": sf.name,
                                        "primary_error": record.primary_error(),
                                        "final_attitude_error": error,
                                        "report": str(report), "flagged": record.flagged,
                                        "status": {k: v.name for k, v in record.statuses().items()},
                                        "mujoco_difference": record.mujoco_difference()}),
                              allow_nan=False))
        _run_failed(record)
        return
    summary = record.result.summary()
    click.echo(verdict.line())  # the verdict first, said once
    for run, why in record.flagged.items():
        click.echo(f"FLAGGED {run}: {why}")
    click.echo(summary.removeprefix(verdict.line()).lstrip("\n"))
    primary = record.primary_error()
    if error:
        axes = ("yaw", "pitch", "roll") if len(error) == 3 else ("body",) * len(error)
        click.echo("final attitude error: " + ", ".join(f"{a} {math.degrees(v):+.4g} deg"
                                                        for a, v in zip(axes, error, strict=True)))
    elif primary is not None:
        shown = [f"{math.degrees(v):+.4g} deg" if primary.unit == "rad" else f"{v:+.4g} {primary.unit}"
                 for v in primary.values]
        click.echo(f"{primary.name}: {', '.join(shown)}".rstrip())
    click.echo(f"table: {out / f'{stem}.csv'}; data: {out / f'{stem}.json'}; "
               f"figure: {out / f'{stem}.png'}")
    click.echo(f"report: {report}")
    _run_failed(record)


def _run_failed(record: RunRecord) -> None:
    """Exit 1, after the report is written, when the task was missed or a run is flagged
    (:attr:`RunRecord.failed`), the reason on stderr."""
    if not record.failed:
        return
    why = (record.verdict.line() if record.verdict.met is False else
           "; ".join(f"{k}: {v}" for k, v in record.flagged.items()))
    print(f"error: {record.name}: {why}", file=sys.stderr)
    raise click.exceptions.Exit(1)


@cli.command(name="validate")
@click.argument("name", metavar="FILE|NAME")
@click.option("--set", "-s", "assignments", multiple=True, metavar="KEY=VALUE",
              help="set a key by its path, as `reorient run -s` does (repeatable)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def validate_cmd(name: str, assignments: tuple[str, ...], as_json: bool) -> None:
    """Run a scenario in our engine and in MuJoCo; compare.

    The bound is the file's validation.bound_deg; the exit status is 1 when a run misses it.
    """
    sf = _resolve(name, assignments).validating()
    with _working(f"running {sf.name} in both engines ..."):
        result = sf.run()
    from reorient.report import RunRecord

    diffs = RunRecord(sf, result, "", "", "", 0.0).mujoco_difference()
    bound = math.degrees(sf.bound)
    rows = [{"run": k, "difference (deg)": math.degrees(v), "bound (deg)": bound,
             "agrees": math.degrees(v) <= bound} for k, v in diffs.items()]
    passed = bool(rows) and all(r["agrees"] for r in rows)
    if as_json:
        click.echo(json.dumps({"scenario": sf.name, "runs": rows, "passed": passed}, allow_nan=False))
    else:
        import pandas as pd

        click.echo(f"{sf.name}: our engine vs MuJoCo, body attitude")
        click.echo(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    if not passed:
        print(f"error: {sf.name}: MuJoCo agreement misses the bound of {bound:g} deg", file=sys.stderr)
        raise click.exceptions.Exit(1)


@cli.command(name="gearing")
@click.argument("name", metavar="FILE|NAME")
@click.option("--set", "-s", "assignments", multiple=True, metavar="KEY=VALUE",
              help="change a key of the file (repeatable)")
@click.option("--ratios", type=(float, float, int), default=None, metavar="LO HI N",
              help="sweep N gear ratios log-spaced from LO to HI (default: 200 over a decade "
                   "either side of the rotorless optimum)")
@click.option("--no-check", is_flag=True, help="skip the minimum-time planner at the optimum")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="write gearing.csv and gearing.png here")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def gearing_cmd(name: str, assignments: tuple[str, ...], ratios: tuple[float, float, int] | None,
                no_check: bool, out: Path | None, as_json: bool) -> None:
    """Which gear ratio is best for the file's motor, robot and task.

    The motor template report's time to the rotation against gear ratio (the motor's rotor
    and gearbox efficiency included), the optimal ratio with and without the rotor, the band of
    ratios that meet the duration, and the minimum-time planner's check at the optimum. Unlike
    `reorient design`, which sizes a tail and a motor, this keeps your motor. A planar scenario
    file with a [motors.tail].
    """
    import numpy as np

    from reorient.design.gearing import gearing
    from reorient.scenarios.planar import PlanarOptions

    sf = _resolve(name, assignments)
    o = sf.options
    if not isinstance(o, PlanarOptions) or o.motor is None:
        raise InvalidParameterError("scenario", sf.name, "a planar scenario with a motor "
                                    "([task] scenario = \"planar\" and [motors.tail])")
    grid = None
    if ratios is not None:
        lo, hi, n = ratios
        if not (0.0 < lo < hi < math.inf) or n < 2:
            raise InvalidParameterError("--ratios", ratios, "LO HI N with 0 < LO < HI and N >= 2")
        grid = np.geomspace(lo, hi, n)
    if out is not None:
        _check_out(out)
    with _working("sweeping gear ratios ..."):
        study = gearing(o.model, o.motor, o.rotation, o.duration, q0=o.q0, ratios=grid,
                        check=not no_check)
    written: dict[str, Path] = {}
    if out is not None:
        from reorient.plot import save

        written = {"table": write_csv(study.to_pandas(), out / "gearing.csv", index=False),
                   "figure": save(study.plot(), out / "gearing.png")}
    band = study.feasible_gear_ratios
    if as_json:
        click.echo(json.dumps(jsonable({
            "scenario": sf.name, "optimal_gear_ratio": study.optimal_gear_ratio,
            "minimum_time": study.minimum_time, "feasible_gear_ratios": None if band is None else list(band),
            "rotorless_optimal_gear_ratio": study.rotorless_optimal_gear_ratio,
            "rotorless_minimum_time": study.rotorless_minimum_time, "duration": study.duration,
            "planner_time": study.planner_time, "planner_feasible": study.planner_feasible,
            "files": {k: str(v) for k, v in written.items()}}), allow_nan=False))
    else:
        click.echo(study.summary())
        rows = study.to_pandas().iloc[:: max(1, len(study.ratios) // 10)]
        click.echo(_table(rows))
        for what, path in written.items():
            click.echo(f"{what}: {path}")


@cli.command(name="export")
@click.argument("name", metavar="FILE|NAME")
@click.option("--urdf", "fmt", flag_value="urdf", help="write URDF (Pinocchio, ROS tools)")
@click.option("--mjcf", "fmt", flag_value="mjcf", help="write MJCF (MuJoCo)")
@click.argument("out", metavar="OUT", type=click.Path(dir_okay=False, path_type=Path))
def export_cmd(name: str, fmt: str | None, out: Path) -> None:
    """Write a scenario's robot as URDF or MJCF to OUT.

    FILE is a scenario file, NAME a built-in one. The MJCF is the model the scenario's
    MuJoCo check runs; open it with `python -m mujoco.viewer --mjcf OUT`.
    """
    from reorient.explore.export import export

    if fmt is None:
        raise click.UsageError("give --urdf or --mjcf")
    if out.exists() and out.is_dir():
        raise InvalidParameterError("OUT", str(out), "a file path (it is a folder)")
    sf = _resolve(name, ())
    try:
        path = export(sf, fmt, out)
    except OSError as exc:
        raise InvalidParameterError("OUT", str(out), f"a writable file ({exc.strerror})") from None
    click.echo(f"{fmt.upper()} of {sf.name}: {path}")
    if fmt == "mjcf":
        click.echo(f"open it in MuJoCo's viewer: python -m mujoco.viewer --mjcf {path}")


@cli.command(name="explore")
@click.argument("name", metavar="[FILE|NAME]", required=False)
@click.option("--port", type=click.IntRange(1, 65535), default=None,
              help="port on 127.0.0.1  [default: a free one]")
@click.option("--no-browser", is_flag=True, help="do not open a browser")
@click.option("--dir", "folder", type=click.Path(file_okay=False, path_type=Path), default=Path("."),
              show_default=True, help="the only folder 'Save as scenario file' writes into")
def explore_cmd(name: str | None, port: int | None, no_browser: bool, folder: Path) -> None:
    """Explore a planar design in the browser.

    Live template prediction on every control change, the simulated manoeuvre on request,
    "Save as scenario file" into --dir. FILE|NAME is a planar scenario file with a tail
    motor (default: the README's robot). The page is served on 127.0.0.1 until Ctrl-C.
    """
    import time

    start = time.perf_counter()
    if not folder.is_dir():
        raise InvalidParameterError("--dir", str(folder), "an existing folder")
    from reorient.explore.app import serve

    def ready(url: str) -> None:
        click.echo(f"reorient explore: {url} (started in {time.perf_counter() - start:.2f} s; "
                   "Ctrl-C stops)")

    try:
        serve(name, folder, port, not no_browser, ready=ready)
    except KeyboardInterrupt:
        pass  # Ctrl-C: the server is stopped (serve's finally); nothing was being written
    click.echo("stopped")


@cli.command(name="replay")
@click.argument("name", metavar="FILE|NAME")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="the HTML file to write (self-contained; open it in a browser)")
@click.option("--run", "run_name", default=None, help="which run of a fall  [default: the primary]")
def replay_cmd(name: str, out: Path, run_name: str | None) -> None:
    """Run a scenario and write its 3-D replay (HTML).

    Every link of the robot at each sample, as its inertia-equivalent box, with a play button
    and a time slider. FILE|NAME is a fall or a planar scenario file.
    """
    from reorient.explore.export import scenario_robot
    from reorient.explore.replay import result_run, write_replay

    if out.exists() and out.is_dir():
        raise InvalidParameterError("--out", str(out), "a file path (it is a folder)")
    sf = _resolve(name, ())
    scenario_robot(sf)  # a scenario with a robot of its own, before the run
    with _working(f"running {sf.name} ..."):
        result = sf.run()
    try:
        spec, traj, height, title = result_run(result, run_name)
    except KeyError as exc:
        raise InvalidParameterError("--run", run_name, f"a run of the scenario ({exc.args[0]})") from None
    try:
        path = write_replay(spec, traj, out, height, title=title)
    except OSError as exc:
        raise InvalidParameterError("--out", str(out), f"a writable file ({exc.strerror})") from None
    click.echo(f"3-D replay of {sf.name} ({title}): {path}")


@cli.command("compile")
@click.option("--processes", type=click.IntRange(min=1), default=None,
              help="processes compiling at once (default: the machine's CPUs)")
def compile_cmd(processes: int | None) -> None:
    """Compile every numba kernel into the disk cache.

    So no later run pauses to compile: runs each built-in scenario file, the fall's Python
    engine and every controller kind of the planar batch in fresh processes, then says what
    was compiled, how long it took and where the cache is. Run once after installing or
    changing the package (make demo and make test do).
    """
    from reorient.scenarios.warm import compile_kernels, describe

    click.echo("compiling the numba kernels (every built-in scenario, the batch kinds) ...",
               err=True)
    click.echo(describe(compile_kernels(processes)))


def _assignment(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise click.BadParameter(f"{text!r} is not KEY=VALUE", param_hint="--set")
    return key.strip(), value



@contextmanager
def _as_given(given: dict[str, tuple[str, float]]) -> Iterator[None]:
    """Errors on a converted argument name the option and quote the value as the user gave it
    (``--q-max-deg = 1e300``, not ``q_max`` in radians)."""
    try:
        yield
    except InvalidParameterError as exc:
        names = [n.strip() for n in str(exc.field).split(",")]
        if not any(n in given for n in names):
            raise
        if len(names) == 1:
            option, value = given[exc.field]
            raise InvalidParameterError(option, value, f"a value whose {exc.field} (rad) is "
                                        f"{exc.bound}") from exc
        # several quantities together (``rotation, mass_max``): each converted one by its option
        values = list(exc.value) if isinstance(exc.value, tuple) and len(exc.value) == len(names) \
            else None
        for i, n in enumerate(names):
            if n in given and values is not None:
                values[i] = given[n][1]
        raise InvalidParameterError(", ".join(given[n][0] if n in given else n for n in names),
                                    exc.value if values is None else tuple(values),
                                    f"{exc.bound} (radians where converted)") from exc


class _Terminated(Exception):
    """SIGTERM, raised in the main thread so files being written are discarded whole."""


#: the signal that interrupted this call, if any: an interrupt raised inside a library's
#: C code can surface as another exception, which must still end as an interruption
_SIGNALLED: list[int] = []


def _on_sigterm(signum: int, frame: object) -> None:
    _SIGNALLED.append(signum)
    raise _Terminated


def _on_sigint(signum: int, frame: object) -> None:
    _SIGNALLED.append(signum)
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status: 0 ok, 1 a run failed or drifted, 2 bad input or
    usage, 130 interrupted (SIGINT), 143 terminated (SIGTERM). Errors are one line; ``--debug``
    (or ``REORIENT_DEBUG=1``) adds the traceback, and re-raises an unexpected error."""
    import os
    import signal

    debug_before = os.environ.get(DEBUG_ENV)
    _SIGNALLED.clear()
    previous = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGTERM, _on_sigterm)
        signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not the main thread: leave the signals alone
        previous = None
    caught = warnings.catch_warnings(record=True)
    try:
        with caught as seen:
            warnings.simplefilter("default")
            warnings.simplefilter("always", PlausibilityWarning)  # every value that looks off
            try:
                code = cli.main(args=argv, prog_name="reorient", standalone_mode=False,
                                obj=None if argv is None else list(argv))
            except BaseException:
                if os.environ.get(DEBUG_ENV):
                    _warned(seen)
                raise
        _warned(seen)  # a command that succeeded: its warnings, one line each, after its output
        if isinstance(code, int) and not isinstance(code, bool):  # a command's Exit(code)
            return code
    except (SimulationFailedError, DriftError) as exc:
        _traceback()
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return 1
    except ReorientError as exc:
        _traceback()
        print(f"error: {one_line(exc)}", file=sys.stderr)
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
        if _SIGNALLED:  # the interrupt surfaced through a library as another exception
            name = "terminated" if _SIGNALLED[0] == signal.SIGTERM else "interrupted"
            print(f"{name}: no partial files were left", file=sys.stderr)
            return 143 if _SIGNALLED[0] == signal.SIGTERM else 130
        if os.environ.get(DEBUG_ENV):
            raise
        print(f"error: unexpected {type(exc).__name__}: {one_line(exc)} (--debug shows the "
              "traceback; please report it)", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])
        if debug_before is None:
            os.environ.pop(DEBUG_ENV, None)  # --debug lasts one call
    return 0


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (runs of whitespace, newlines included, made one space)."""
    return " ".join(str(exc).split())


def _warned(seen: list[warnings.WarningMessage] | None) -> None:
    """The warnings a command raised, each distinct one once, on one line of stderr (a
    :class:`~reorient.plausible.PlausibilityWarning` as a ``note:``): after an error none is
    shown (the error is the one line), except with ``--debug``."""
    shown = set()
    for w in seen or ():
        if issubclass(w.category, PlausibilityWarning):
            text = f"note: {one_line(w.message)}"  # type: ignore[arg-type]
        else:
            text = f"warning: {w.category.__name__}: {one_line(w.message)}"  # type: ignore[arg-type]
        if text not in shown:
            shown.add(text)
            print(text, file=sys.stderr)


def _traceback() -> None:
    """With ``--debug`` (or ``REORIENT_DEBUG``), the traceback of the error being handled."""
    import os
    import traceback

    if os.environ.get(DEBUG_ENV):
        traceback.print_exc()


def run() -> None:
    """Console-script wrapper: exit with :func:`main`'s status."""
    raise SystemExit(main())


if __name__ == "__main__":
    run()

"""Report folders: what one run of a scenario wrote, readable without running anything.

:func:`write_report` writes, for a :class:`RunRecord`:

* ``report.html``: self-contained (:mod:`reorient.report.html`);
* ``summary.json``: :meth:`RunRecord.summary`;
* ``trajectory.parquet``: every run's samples (:meth:`RunRecord.trajectory_table`), and
  ``trajectory.csv`` on request;
* ``NAME.csv``, ``NAME.json``, ``NAME.png``: the result's table, its fields as JSON and its
  figure, ``NAME`` the scenario's name as a file stem (:func:`reorient.files.file_stem`: no
  ``/``, no leading dot, so nothing is written outside the folder);
* ``motor_use.png`` (``motor_use_JOINT.png`` for several), for a result with motor-driven
  joints (:meth:`RunRecord.motor_runs`): the torque-speed band, the run's path, the current
  against its limit and the power drawn (:func:`reorient.plot.plot_motor_use`);
* ``NAME.gif``, on request (``animation=True``) and when the result's class has one
  (:data:`reorient.plot.animate.ANIMATIONS`): the maneuver's animation, embedded in the page too.

The folder is written whole or not at all: everything goes into a hidden sibling folder first,
which is renamed into place (a new folder) or whose files replace the old ones one rename each
(an existing folder); on an error the sibling is deleted.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from reorient._validate import flag, instance
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.files import file_stem
from reorient.report.html import REPLAY
from reorient.report.record import RunRecord, header, unit

#: the page of a report folder
REPORT = "report.html"
SUMMARY = "summary.json"
TRAJECTORY = "trajectory.parquet"


def _png(result: object) -> bytes:
    from reorient.plot.report import png_bytes

    return png_bytes(result.plot())  # type: ignore[attr-defined]


def _motor_pngs(record: RunRecord) -> dict[str, tuple[str, bytes]]:
    """Per motor-driven joint: the file name and PNG bytes of its ``motor_use`` figure."""
    from reorient.plot import plot_motor_use
    from reorient.plot.report import png_bytes

    runs = record.motor_runs()
    out = {}
    for joint, (traj, motor, torque, speed, angle) in runs.items():
        axes = plot_motor_use(traj, motor, torque, speed, angle=angle)
        name = "motor_use.png" if len(runs) == 1 else f"motor_use_{joint}.png"
        out[joint] = (name, png_bytes(axes))
    return out


def _replay(result: object, path: Path) -> bool:
    """The 3-D replay of ``result`` (a fall or a planar manoeuvre, every link of its robot) written
    at ``path``; False when the result has none or drawing it fails (a warning says why: the
    run's other outputs are kept)."""
    import warnings

    from reorient.explore.replay import result_run, write_replay

    try:
        spec, traj, height, title = result_run(result)
    except InvalidParameterError:
        return False  # a result without a robot to replay
    try:
        write_replay(spec, traj, path, height, title=title)
    except Exception as exc:  # a replay never costs the report
        path.unlink(missing_ok=True)
        warnings.warn(f"no 3-D replay in the report: {type(exc).__name__}: {exc}", stacklevel=2)
        return False
    return True


def _gif(result: object, path: Path) -> bytes | None:
    """The animation of ``result`` written at ``path`` and its bytes, or None when its class
    has none or drawing it fails (a warning says why: the run's other outputs are kept)."""
    import warnings

    from reorient.plot.animate import animate, can_animate

    if not can_animate(result):
        return None
    try:
        return animate(result, path).read_bytes()
    except Exception as exc:  # an animation never costs the report
        path.unlink(missing_ok=True)
        warnings.warn(f"animation not written ({type(exc).__name__}: {exc}); the report is "
                      "written without it", RuntimeWarning, stacklevel=2)
        return None


def write_report(record: RunRecord, out: str | Path, csv: bool = False,
                 animation: bool = False) -> Path:
    """Write ``record``'s report folder ``out`` (module docstring); returns the path of
    ``report.html``. ``csv`` adds ``trajectory.csv``, ``animation`` the GIF of the maneuver
    (when the result has one)."""
    instance("record", record, RunRecord)
    csv, animation = flag("csv", csv), flag("animation", animation)
    if not isinstance(out, str | Path):
        raise InvalidTypeError("out", out, f"a folder path, not {type(out).__name__}")
    from reorient.report.html import render

    name = file_stem(record.name)  # before any work: a name no file can carry is refused
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    stage.chmod(0o777 & ~umask)  # a folder as mkdir makes it, not mkdtemp's private one
    try:
        png = _png(record.result)
        (stage / f"{name}.png").write_bytes(png)
        record.result.to_pandas().to_csv(stage / f"{name}.csv")
        (stage / f"{name}.json").write_text(json.dumps(record.result.to_dict(), allow_nan=False))
        traj = record.trajectory_table()
        files = [REPORT, SUMMARY, f"{name}.png", f"{name}.csv", f"{name}.json"]
        title = f"{record.name}: {record.scenario.scenario.name}"
        figures = {title: png}
        for joint, (fname, motor_png) in _motor_pngs(record).items():
            (stage / fname).write_bytes(motor_png)
            files.append(fname)
            figures[f"motor use: {joint}"] = motor_png
        gif = _gif(record.result, stage / f"{name}.gif") if animation else None
        if gif is not None:
            files.append(f"{name}.gif")
        if _replay(record.result, stage / REPLAY):
            files.append(REPLAY)
        if len(traj):
            traj.to_parquet(stage / TRAJECTORY, index=False)
            files.append(TRAJECTORY)
            if csv:
                traj.to_csv(stage / "trajectory.csv", index=False)
                files.append("trajectory.csv")
        summary = record.summary()
        summary["report"] = str(out / REPORT)
        (stage / SUMMARY).write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        _inside(stage, files)
        (stage / REPORT).write_text(render(record, figures, files,
                                           {title: gif} if gif is not None else None),
                                    encoding="utf-8")
        _publish(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return out / REPORT


def _inside(stage: Path, files: list[str]) -> None:
    """Assert that every file listed and every file in ``stage`` lies directly in it (the
    boundary :func:`file_stem` keeps; checked, not assumed)."""
    for f in [*files, *(p.name for p in stage.iterdir())]:
        if (stage / f).resolve().parent != stage.resolve():
            raise AssertionError(f"report file {f!r} is outside the report folder")


def _publish(stage: Path, out: Path) -> None:
    """Move the staged folder into place: one rename for a new (or empty) folder, else one
    rename per file."""
    if out.is_dir() and not any(out.iterdir()):
        out.rmdir()
    if not out.exists():
        os.replace(stage, out)
        return
    for path in stage.iterdir():
        os.replace(path, out / path.name)
    with contextlib.suppress(OSError):
        stage.rmdir()


__all__ = ["REPORT", "SUMMARY", "TRAJECTORY", "RunRecord", "header", "unit", "write_report"]

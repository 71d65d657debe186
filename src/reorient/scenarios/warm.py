"""``reorient compile``: every compiled kernel built into the disk cache, in parallel processes.

numba compiles a kernel on its first call, for the argument types of that call, and keeps the
machine code in the package's cache folder (:mod:`reorient._numba`, keyed by the kernel
modules' sources). :data:`JOBS` are the calls that reach every kernel the built-in scenarios,
the batch rollouts and the sweeps run: each built-in scenario file as written (its MuJoCo
replay included where the file asks for one, which drives the controller step from Python),
the fall's Python engine, the QP's tick from Python, and each controller kind of the compiled
planar batch (one parallel kernel per kind). :func:`compile_kernels` runs them in fresh
processes (a kernel shared by several jobs is compiled by the first group that reaches it:
the groups of :data:`GROUPS` run their jobs in order), so afterwards no run pauses to compile;
a job whose kernels are cached takes well under a second; a complete run leaves :data:`STAMP`
in the folder, and :func:`ensure_compiled` (called before a sweep starts its worker processes)
runs the jobs only without it. :func:`describe` is the one-line account the command prints: what
was built, how long it took (wall and CPU), how many cache files were written and where.
"""

from __future__ import annotations

import os
import resource
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

from reorient._validate import bounded_fields, instance, typed_fields


def _builtin(name: str, validate: bool = False) -> Callable[[], None]:
    def job() -> None:
        from reorient.scenarios.files import load

        sf = load(name)
        (sf.validating() if validate else sf).run()
    return job


def _fall_python() -> None:
    from reorient.scenarios.fall import falling

    falling(height=0.3, engine="python")


def _tick() -> None:
    import numpy as np

    from reorient.control.qp import ReorientationQP
    from reorient.models.hybrid import HybridParams, HybridTailWheel
    from reorient.robot.tail2 import two_axis_tail

    for model in (HybridTailWheel(HybridParams.default()), two_axis_tail().reduced()):
        n = model.n_appendages
        ReorientationQP(model).tick(np.zeros(3), np.zeros(n), np.zeros(n), np.zeros(3))


def _batch(kind: str) -> Callable[[], None]:
    def job() -> None:
        import numpy as np

        from reorient.control.feedback import BodyAngleController, TailAngleController
        from reorient.control.quintic import Quintic
        from reorient.control.switched import EventSwitchedBangBang, TimeSwitchedBangBang, saturated_pd
        from reorient.models.presets import machairas_quadruped
        from reorient.motor import Motor
        from reorient.sim.batch import rollout_metrics

        model = machairas_quadruped()
        motor = Motor.from_output(6.0, 25.0, current_limit=0.8)
        ref = Quintic.rest_to_rest(0.1, 0.0, 0.2)
        law = {"pd": lambda: saturated_pd(motor, 300.0, 20.0, 0.4),
               "time-bang": lambda: TimeSwitchedBangBang(motor, 0.05),
               "event-bang": lambda: EventSwitchedBangBang(motor, 0.05),
               "tail": lambda: TailAngleController(model, ref, kp=400.0, kv=40.0),
               "body": lambda: BodyAngleController(model, ref, 400.0, 40.0, h0=0.0)}[kind]()
        x0 = np.zeros((3, 4))
        rollout_metrics(model, law, x0, 0.01, 1e-3)
        rollout_metrics(model, law, x0, 0.01, 1e-3, record=True)
    return job


#: what compiles which kernels: name -> the call
JOBS: dict[str, Callable[[], None]] = {
    "hybrid-fall": _builtin("hybrid-fall"),  # the compiled fall loop (table and tree paths)
    "tail2-fall": _builtin("tail2-fall"),  # and its MuJoCo replay: the step from Python
    "urdf-fall": _builtin("urdf-fall"),
    "hybrid-fall --validate": _builtin("hybrid-fall", validate=True),  # the table step from Python
    "fall, Python engine": _fall_python,  # the compiled plant and step called from Python
    "QP tick": _tick,  # ReorientationQP.tick's two entries (the table and a tree)
    "quadruped-tail": _builtin("quadruped-tail"),
    "biped-flight-pitch": _builtin("biped-flight-pitch"),
    **{f"planar batch: {k}": _batch(k) for k in ("pd", "time-bang", "event-bang", "tail", "body")},
}
#: the jobs each process runs in order (jobs sharing a kernel share a process)
GROUPS: tuple[tuple[str, ...], ...] = (
    ("hybrid-fall", "tail2-fall", "urdf-fall"),
    ("hybrid-fall --validate", "fall, Python engine", "QP tick", "quadruped-tail",
     "biped-flight-pitch"),
    ("planar batch: pd", "planar batch: time-bang", "planar batch: event-bang"),
    ("planar batch: tail", "planar batch: body"),
)


def _run_group(names: Sequence[str]) -> list[tuple[str, float]]:
    import warnings

    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a job's notes (an INACCURATE run) are not the point
        for name in names:
            t0 = time.perf_counter()
            JOBS[name]()
            out.append((name, time.perf_counter() - t0))
    return out


@dataclass(frozen=True)
class CompileReport:
    """What :func:`compile_kernels` did: each job's wall time (s, in its process), the whole
    wall and CPU time (s, every process), the processes, the cache files written, the folder."""

    jobs: tuple[tuple[str, float], ...]
    wall: float
    cpu: float
    processes: int
    new_files: int
    folder: Path

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("wall", "cpu"))


#: the file :func:`compile_kernels` leaves in the cache folder when every job ran
STAMP = "reorient-compiled.txt"


def _cache_files(folder: Path) -> int:
    return sum(1 for _ in folder.rglob("*.nb[ic]")) if folder.is_dir() else 0


def cache_folder() -> Path:
    """The folder the kernels compile into (the user's ``NUMBA_CACHE_DIR`` if set)."""
    from reorient import _numba

    given = os.environ.get("NUMBA_CACHE_DIR")
    return Path(given) if given else _numba.cache_folder()


def compile_kernels(processes: int | None = None,
                    groups: Sequence[Sequence[str]] = GROUPS) -> CompileReport:
    """Run :data:`JOBS` by ``groups`` in up to ``processes`` fresh processes (default: the
    machine's CPUs), filling the kernel cache (module docstring)."""
    _processes(processes)
    workers = min(len(groups), (os.cpu_count() or 1) if processes is None else processes)
    folder = cache_folder()
    before = _cache_files(folder)
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        done = [job for result in pool.map(_run_group, groups) for job in result]
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    report = CompileReport(tuple(done), wall, cpu, workers, _cache_files(folder) - before, folder)
    if {name for g in groups for name in g} == set(JOBS):  # every job ran: the folder is complete
        from reorient.files import atomic_path

        with atomic_path(folder / STAMP) as tmp:
            tmp.write_text(describe(report) + "\n", encoding="utf-8")
    return report


def ensure_compiled(processes: int | None = None) -> CompileReport | None:
    """:func:`compile_kernels` unless it already ran to the end for these kernel sources (the
    cache folder holds its :data:`STAMP`); what the sweeps' process and Dask workers rely on,
    so that they load the kernels instead of each compiling them at once. None: nothing to do."""
    _processes(processes)
    return None if (cache_folder() / STAMP).is_file() else compile_kernels(processes)


def _processes(processes: int | None) -> int | None:
    """``processes`` checked: None or a whole number >= 1."""
    from reorient._validate import integer
    from reorient.errors import InvalidParameterError

    if processes is not None and integer("processes", processes) < 1:
        raise InvalidParameterError("processes", processes, "a whole number >= 1")
    return processes


def describe(report: CompileReport) -> str:
    """The command's account: ``compiled ...`` when cache files were written, else ``kernels
    already compiled ...``; each job's time follows."""
    instance("report", report, CompileReport)
    head = (f"compiled the kernels of {len(report.jobs)} jobs in {report.wall:.1f} s "
            f"({report.cpu:.0f} CPU-s on {report.processes} processes), {report.new_files} "
            f"cache files written" if report.new_files else
            f"kernels already compiled: {len(report.jobs)} jobs ran from the cache in "
            f"{report.wall:.1f} s ({report.processes} processes)")
    jobs = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in report.jobs)
    return f"{head}; cache {report.folder}\n  {jobs}"

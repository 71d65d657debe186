"""Run a sweep: evaluate its missing chunks on an executor and write them to the store.

Each design point runs the spec's scenario (:meth:`reorient.scenarios.Scenario.run`) at its
options and becomes one row: ``point`` (its index), the swept key paths, ``status`` (``"ok"``
or the error that made the point fail, on one line: a typed error of an infeasible point, or
any other exception, which is a point that errored all the same) and the result's metrics
(:func:`metrics_of`). The :class:`SweepReport` counts the failed points of the whole store and
``reorient sweep`` exits 1 when there are any. Chunks are independent pure functions of
``(spec, k)``, so a resumed sweep computes only the chunks the store lacks (:meth:`Store.missing
<reorient.sweep.store.Store.missing>`) and every executor writes the same rows.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import bounded_fields, instance, typed_fields
from reorient.sweep.executors import check_executor, executor
from reorient.sweep.spec import SweepSpec
from reorient.sweep.store import Store

if TYPE_CHECKING:
    import pandas as pd

#: the figure a finished sweep writes into its folder
FIGURE = "_sweep.png"


def package_version() -> str:
    """The installed ``reorient`` version (recorded with every chunk)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("reorient")
    except PackageNotFoundError:
        return "unknown"


def metrics_of(result: Any) -> dict[str, float]:
    """A result's numbers: its scalar numeric fields, and each numeric cell of its ``table``
    (a method or property giving a DataFrame, if it has one) as ``"row: column"``."""
    from reorient.results import Result

    instance("result", result, Result)
    out: dict[str, float] = {}
    if dataclasses.is_dataclass(result):
        for f in dataclasses.fields(result):
            v = getattr(result, f.name)
            if isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool):
                out[f.name] = float(v)
    import pandas as pd

    df = getattr(result, "table", None)
    df = df() if callable(df) else df  # a method or a property
    if isinstance(df, pd.DataFrame):
        for row, values in df.iterrows():
            for col, v in values.items():
                if isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool):
                    out[f"{row}: {col}"] = float(v)
    return out


def evaluate_chunk(spec: Mapping[str, Any], k: int) -> tuple[int, list[dict[str, Any]]]:
    """The rows of chunk ``k`` of ``spec`` (a :meth:`SweepSpec.to_dict`), in point order."""
    s = SweepSpec.from_mapping(spec, max_points=sys.maxsize)  # the runner held it to its limit
    start = k * s.chunk
    runner, base = s.base()
    rows = []
    for i, point in enumerate(s.points(start, start + s.chunk), start):
        row: dict[str, Any] = {"point": i, **point}
        try:
            result = runner.run(s.options(point, base))
            row["status"] = "ok"
            row.update(metrics_of(result))
        except Exception as exc:  # a failed point is a row (module docstring), not a lost sweep
            row["status"] = " ".join(f"{type(exc).__name__}: {exc}".split())
        rows.append(row)
    return k, rows



@dataclass(frozen=True)
class SweepReport:
    """What a run of :func:`run_sweep` did: ``computed`` chunks (this run), ``skipped`` (already
    complete), ``corrupted`` (found damaged and recomputed), ``seconds`` of wall time and
    ``points_per_second`` over the points computed; ``failed`` points of the whole store
    (a status other than ``"ok"``) and the status of the first of them."""

    out: Path
    n_points: int
    n_chunks: int
    computed: tuple[int, ...]
    skipped: tuple[int, ...]
    corrupted: tuple[int, ...]
    seconds: float
    points_per_second: float
    failed: int = 0
    first_failure: str = ""

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("seconds", "points_per_second"))

    def summary(self) -> str:
        text = (f"{self.n_points} points in {self.n_chunks} chunks under {self.out}: computed "
                f"{len(self.computed)}, already done {len(self.skipped)}")
        if self.corrupted:
            text += f", corrupted and recomputed {list(self.corrupted)}"
        text += f" ({self.seconds:.2f} s, {self.points_per_second:.3g} points/s)"
        if self.failed:  # the reader sees it first
            text = (f"[{self.failed} of {self.n_points} points failed; first: "
                    f"{self.first_failure}] {text}")
        return text


def _progress(total: int, enabled: bool) -> Any:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeRemainingColumn,
    )

    class Rate(TextColumn):
        def render(self, task: Any) -> Any:
            from rich.text import Text

            return Text(f"{task.speed or 0:.3g} points/s")

    return Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TaskProgressColumn(),
                    Rate(""), TimeRemainingColumn(), disable=not enabled, transient=False)


def run_sweep(spec: SweepSpec, out: str | Path, executor_name: str = "inprocess",
              workers: int | None = None, scheduler: str | None = None,
              progress: bool = False, command: str = "", figure: bool = True) -> SweepReport:
    """Compute what ``out`` lacks of ``spec`` on the executor (:func:`~reorient.sweep.
    executors.executor`), write each chunk as it finishes, and draw the sweep's figure."""
    start = time.perf_counter()
    instance("spec", spec, SweepSpec)
    check_executor("executor_name", executor_name)  # before the folder is opened
    n_points = spec.n_points  # counted, not drawn: each chunk draws its own points
    chunks = {k: range(k * spec.chunk, min(n_points, (k + 1) * spec.chunk))
              for k in range(math.ceil(n_points / spec.chunk))}
    store = Store(out)
    store.open({"digest": spec.digest, "spec": spec.to_dict(), "version": package_version(),
                "command": command, "n_points": n_points})
    missing = store.missing(chunks)
    for k in missing.corrupted:
        store.discard(k)
    todo = missing.chunks
    meta = {"reorient.sweep": json.dumps({"spec": spec.to_dict(), "digest": spec.digest,
                                          "version": package_version(), "command": command})}
    payload = spec.to_dict()
    with _progress(sum(len(chunks[k]) for k in todo), progress) as bar:
        task = bar.add_task("sweep", total=sum(len(chunks[k]) for k in todo))
        if todo:
            with executor(executor_name, workers, scheduler) as mapper:
                for k, rows in mapper(evaluate_chunk, [(payload, k) for k in todo]):
                    store.write(k, _table(rows), meta)
                    bar.advance(task, len(rows))
    _harmonize(store, chunks, meta)
    seconds = time.perf_counter() - start
    done = sum(len(chunks[k]) for k in todo)
    if figure:
        _draw(store, spec)
    failed, first = _failures(store)
    return SweepReport(store.root, n_points, len(chunks), tuple(sorted(todo)),
                       tuple(k for k in chunks if k not in todo), missing.corrupted, seconds,
                       done / seconds if seconds > 0 else math.inf, failed, first)


def _failures(store: Store) -> tuple[int, str]:
    """How many rows of the store failed, and the status of the first (by point)."""
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    table = pq.read_table(store.root, columns=["point", "status"])
    bad = table.filter(pc.not_equal(table.column("status"), "ok"))
    if not bad.num_rows:
        return 0, ""
    first = bad.take([pc.index(bad.column("point"), pc.min(bad.column("point"))).as_py()])
    return bad.num_rows, str(first.column("status")[0].as_py())


def _table(rows: list[dict[str, Any]]) -> pd.DataFrame:
    import pandas as pd

    return pd.DataFrame(rows)


def _harmonize(store: Store, chunks: Mapping[int, range], meta: Mapping[str, str]) -> None:
    """Give every chunk the same columns: a metric a chunk lacks (all its points infeasible)
    becomes NaN there, since the Parquet dataset reader takes its schema from one file."""
    import pyarrow.parquet as pq

    from reorient.sweep.store import chunk_name

    names = {k: pq.read_schema(store.root / chunk_name(k)).names for k in chunks}
    union = list(dict.fromkeys(n for cols in names.values() for n in cols))
    for k, cols in names.items():
        if cols != union:
            df = pq.read_table(store.root / chunk_name(k)).to_pandas()
            for name in union:
                if name not in df:
                    df[name] = np.nan  # only metrics can be absent, and they are numbers
            store.write(k, df[union], meta)


def _draw(store: Store, spec: SweepSpec) -> None:
    from reorient.plot.sweep import plot_sweep
    from reorient.plot.trajectory import save

    df = store.read()
    save(plot_sweep(df, [a.path for a in spec.axes], spec.metric), store.root / FIGURE)

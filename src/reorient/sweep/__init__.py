"""Design sweeps at scale: a TOML spec, chunks on an executor, a resumable Parquet store.

* :mod:`.spec`: :class:`SweepSpec` (scenario, key paths, grid / random / sobol / lhs points);
* :mod:`.store`: :class:`Store`, the folder of atomically written, checked Parquet chunks;
* :mod:`.executors`: in-process, local processes, Dask;
* :mod:`.runner`: :func:`run_sweep`, which computes only what the store lacks;
* :mod:`.cli`: the ``reorient sweep`` command.
"""

from reorient.sweep.runner import SweepReport, evaluate_chunk, metrics_of, run_sweep
from reorient.sweep.spec import METHODS, Axis, SweepSpec, get_path, set_path
from reorient.sweep.store import Missing, Store

__all__ = ["METHODS", "Axis", "Missing", "Store", "SweepReport", "SweepSpec", "evaluate_chunk",
           "get_path", "metrics_of", "run_sweep", "set_path"]

"""numba for the package's kernels, with its disk cache keyed by the kernel modules' sources.

numba's ``cache=True`` checks only the file that defines a function, yet a compiled kernel
freezes into its machine code the kernels it calls from other files and the module constants
it reads (the compiled fall calls the QP step of ``control/qp.py``, the plant of
``models/floating_kernel.py``, ...). Edit a callee and the caller's cached copy would go on
running the old code. So every kernel module imports numba from here, which first points
numba's cache at ``<package>/__pycache__/numba-<key>``, ``key`` a digest of the sources of
:data:`KERNEL_MODULES`, the explicit list of every module that compiles code, holds a function
compiled elsewhere or a constant a kernel reads: a change to any of them gives a fresh folder
and nothing stale is ever loaded (the first run after a change compiles again), while an edit
anywhere else (a docstring of the CLI) keeps the compiled code. ``tests/test_numba_cache.py``
checks the list against the package (every module importing this one, every compiled function's
module). A folder the user set (``NUMBA_CACHE_DIR``) is left alone; an unwritable package folder
falls back to the system's temporary folder; only the :data:`KEPT` newest cache folders are
kept. (numba has one cache setting per process: other cached numba code in the same process is
kept there too.) ``reorient compile`` (:mod:`reorient.scenarios.warm`) fills the folder.
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from pathlib import Path

#: package folder
_ROOT = Path(__file__).resolve().parent
#: cache folders kept beside the current one's (older ones are removed)
KEPT = 2
#: every module (path in the package) whose source the compiled code depends on: the modules
#: that compile kernels, the modules whose plain functions a kernel compiles (the planar model's
#: formulas) and those whose constants a kernel reads
KERNEL_MODULES = (
    "_kernels/__init__.py",
    "_kernels/scalar.py",
    "_numba.py",
    "constants.py",
    "control/attitude.py",
    "control/qp.py",
    "control/qp2.py",
    "control/qp_table.py",
    "control/qpsolve.py",
    "control/shape_pd.py",
    "models/floating_kernel.py",
    "models/planar.py",
    "models/tree_kernel.py",
    "rotation_kernels.py",
    "sim/batch_kernels.py",
    "sim/compose.py",
    "sim/floating_loop.py",
)


def source_key() -> str:
    """Digest of the sources of :data:`KERNEL_MODULES` (what compiled code depends on)."""
    digest = hashlib.sha256()
    for name in sorted(KERNEL_MODULES):
        path = _ROOT / name
        data = path.read_bytes() if path.is_file() else b""
        digest.update(name.encode() + b"\0" + data)
    return digest.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=folder, delete=True)
        probe.close()
        return True
    except OSError:
        return False


def cache_folder() -> Path:
    """Where the kernels' compiled code is kept (module docstring)."""
    name = f"numba-{source_key()}"
    folder = _ROOT / "__pycache__" / name
    if not _writable(folder):
        folder = Path(tempfile.gettempdir()) / "reorient-numba" / name
    return folder


def _prune(folder: Path) -> None:
    """Remove all but the :data:`KEPT` most recent sibling cache folders (best effort)."""
    siblings = sorted((p for p in folder.parent.glob("numba-*") if p != folder and p.is_dir()),
                      key=lambda p: p.stat().st_mtime, reverse=True)
    for old in siblings[KEPT:]:
        shutil.rmtree(old, ignore_errors=True)


def _configure() -> None:
    import numba

    if numba.config.CACHE_DIR:  # the user's NUMBA_CACHE_DIR
        return
    folder = cache_folder()
    _prune(folder)
    numba.config.CACHE_DIR = str(folder)  # read by numba whenever a cached kernel is set up


_configure()

import numba  # noqa: E402

__all__ = ["numba"]

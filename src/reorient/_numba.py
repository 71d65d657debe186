"""numba for the package's kernels, with its disk cache keyed by every kernel source.

numba's ``cache=True`` checks only the file that defines a function, yet a compiled kernel
freezes into its machine code the kernels it calls from other files and the module constants
it reads (the compiled fall calls the QP step of ``control/qp.py``, the plant of
``models/floating_kernel.py``, ...). Edit a callee and the caller's cached copy would go on
running the old code. So every kernel module imports numba from here, which first points
numba's cache at ``<package>/__pycache__/numba-<key>``, ``key`` a digest of every package source
that uses numba and of ``constants.py``: a change to any of them gives a fresh folder and
nothing stale is ever loaded (the first run after a change compiles again). A folder the user
set (``NUMBA_CACHE_DIR``) is left alone; an unwritable package folder falls back to the system's
temporary folder; only the :data:`KEPT` newest cache folders are kept. (numba has one cache
setting per process: other cached numba code in the same process is kept there too.)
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


def source_key() -> str:
    """Digest of the package sources that compiled code depends on."""
    digest = hashlib.sha256()
    for path in sorted(_ROOT.rglob("*.py")):
        data = path.read_bytes()
        if b"numba" in data or path.name == "constants.py":
            digest.update(path.relative_to(_ROOT).as_posix().encode() + b"\0" + data)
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

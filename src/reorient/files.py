"""Files a user can trust: every file is written under a temporary name and renamed into place.

:func:`atomic_path` yields a temporary path next to the target; when the block finishes the
temporary file replaces the target in one rename (``os.replace``, atomic on POSIX), and when
it raises -- including ``KeyboardInterrupt`` (SIGINT) and the CLI's SIGTERM -- the temporary
file is deleted, so an interrupted command leaves neither a truncated file nor a mix of old
and new results.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path in ``path``'s folder (created if needed), renamed to ``path`` when
    the block succeeds and deleted when it raises."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}",
                               dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_csv(table: object, path: str | Path, **kwargs: object) -> Path:
    """``table.to_csv(path, **kwargs)`` (a pandas DataFrame) through :func:`atomic_path`."""
    with atomic_path(path) as tmp:
        table.to_csv(tmp, **kwargs)  # type: ignore[attr-defined]
    return Path(path)

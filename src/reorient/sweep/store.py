"""The embedded store of a sweep: a folder of Parquet chunks, one row per design point.

``DIR/chunk-00000.parquet`` ... hold the rows of chunk ``k`` (points ``k c .. (k+1) c - 1``);
``pandas.read_parquet(DIR)`` reads them all (names starting with ``_`` or ``.`` are skipped by
the Parquet dataset reader). Beside them:

* ``_sweep.json``: the spec, its digest, the package version and the command that made the
  store (a folder holds one sweep; another spec is refused);
* ``_chunk-00000.sha256``: the SHA-256 of the chunk file as written.

Writes are atomic: a chunk is written to a hidden temporary file, flushed to disk, its digest
written (same way), then both renamed into place, digest first (``os.replace``). A kill at any
moment leaves either the previous state or a complete chunk, never a partial one that counts;
an interrupted write deletes its temporary file, and the temporary file of a SIGKILLed writer
(its pid in the name) is deleted by the next :meth:`Store.open`.
A chunk whose file, digest or rows do not check is *corrupted*: :meth:`Store.missing` reports
it and the runner recomputes it.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from reorient._validate import integer, typed_fields
from reorient.errors import InvalidParameterError, InvalidTypeError

if TYPE_CHECKING:
    import pandas as pd

MANIFEST = "_sweep.json"


def chunk_name(k: int) -> str:
    """The file of chunk ``k`` (an integer >= 0)."""
    return f"chunk-{_index(k):05d}.parquet"


def _index(k: object) -> int:
    k = integer("k", k)
    if k < 0:
        raise InvalidParameterError("k", k, "a chunk index >= 0")
    return k


def _digest_name(k: int) -> str:
    return f"_chunk-{_index(k):05d}.sha256"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:  # an interrupt (SIGINT, the CLI's SIGTERM) included: no temporary left
        tmp.unlink(missing_ok=True)
        raise


@dataclass(frozen=True)
class Missing:
    """Chunks a store lacks: ``absent`` (never completed) and ``corrupted`` (present but not
    checking: unreadable, digest mismatch or wrong rows), both sorted."""

    absent: tuple[int, ...]
    corrupted: tuple[int, ...]

    def __post_init__(self) -> None:
        typed_fields(self)  # tuples of chunk numbers

    @property
    def chunks(self) -> tuple[int, ...]:
        return tuple(sorted(self.absent + self.corrupted))


class Store:
    """The folder ``root`` of one sweep (module docstring)."""

    def __init__(self, root: str | Path) -> None:
        if not isinstance(root, str | Path) or not str(root):
            raise InvalidTypeError("root", root, "a folder path (str or Path)")
        self.root = Path(root)

    def open(self, manifest: Mapping[str, Any]) -> None:
        """Create the folder, or check that it holds the sweep of ``manifest["digest"]`` (and
        remove the temporary files a killed writer left behind)."""
        self.root.mkdir(parents=True, exist_ok=True)
        for tmp in self.root.glob(".*.tmp"):
            pid = tmp.name.rsplit(".", 2)[-2]
            if pid.isdigit() and not _alive(int(pid)):
                tmp.unlink(missing_ok=True)
        path = self.root / MANIFEST
        if path.exists():
            try:
                held = json.loads(path.read_text())["digest"]
            except (ValueError, KeyError):
                held = None
            if held != manifest["digest"]:
                raise InvalidParameterError("out", str(self.root), "an empty folder or one "
                                            "holding this same sweep (its _sweep.json differs)")
            return
        if any(p.name.startswith("chunk-") for p in self.root.iterdir()):
            raise InvalidParameterError("out", str(self.root), "an empty folder or one holding "
                                        "this same sweep (chunks without _sweep.json)")
        _atomic_write(path, json.dumps(dict(manifest), indent=1, sort_keys=True).encode())

    def manifest(self) -> dict[str, Any]:
        return json.loads((self.root / MANIFEST).read_text())

    def write(self, k: int, table: pd.DataFrame, metadata: Mapping[str, str]) -> None:
        """Write chunk ``k`` atomically (module docstring), ``metadata`` in its Parquet schema."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrow = pa.Table.from_pandas(table, preserve_index=False)
        arrow = arrow.replace_schema_metadata({**(arrow.schema.metadata or {}),
                                               **{k_: v.encode() for k_, v in metadata.items()}})
        sink = pa.BufferOutputStream()
        pq.write_table(arrow, sink)
        data = sink.getvalue().to_pybytes()
        _atomic_write(self.root / _digest_name(k), hashlib.sha256(data).hexdigest().encode())
        _atomic_write(self.root / chunk_name(k), data)

    def check(self, k: int, points: range) -> bool:
        """Chunk ``k`` is complete: its digest matches and it holds exactly ``points``."""
        import pyarrow.parquet as pq

        path, digest = self.root / chunk_name(k), self.root / _digest_name(k)
        if not (path.exists() and digest.exists()):
            return False
        try:
            if digest.read_text().strip() != _sha256(path):
                return False
            rows = pq.read_table(path, columns=["point"]).column("point").to_pylist()
        except (OSError, ValueError):  # pyarrow raises ArrowInvalid (a ValueError) on bad bytes
            return False
        return rows == list(points)

    def missing(self, chunks: Mapping[int, range]) -> Missing:
        """Which of ``chunks`` (``{k: its points}``) are absent or corrupted."""
        absent, corrupted = [], []
        for k, pts in chunks.items():
            if self.check(k, pts):
                continue
            (corrupted if (self.root / chunk_name(k)).exists() else absent).append(k)
        return Missing(tuple(absent), tuple(corrupted))

    def discard(self, k: int) -> None:
        """Remove chunk ``k`` (a corrupted one, before it is recomputed)."""
        for name in (chunk_name(k), _digest_name(k)):
            (self.root / name).unlink(missing_ok=True)

    def read(self) -> pd.DataFrame:
        """Every row, sorted by point."""
        import pandas as pd

        return pd.read_parquet(self.root).sort_values("point", ignore_index=True)

"""Files a user can trust: every file is written under a temporary name and renamed into place.

:func:`atomic_path` yields a temporary path next to the target; when the block finishes the
temporary file replaces the target in one rename (``os.replace``, atomic on POSIX), and when
it raises -- including ``KeyboardInterrupt`` (SIGINT) and the CLI's SIGTERM -- the temporary
file is deleted, so an interrupted command leaves neither a truncated file nor a mix of old
and new results.

:func:`file_stem` turns a user's name (a scenario's ``name``) into the stem of the files named
after it: a slug of ASCII letters, digits, ``.``, ``_`` and ``-`` that cannot leave its folder
(no ``/``, no leading dot, so no ``..``) and that every file system holds.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import tempfile
from collections.abc import Iterator
from pathlib import Path

from reorient.errors import InvalidParameterError, InvalidTypeError

#: longest file stem :func:`file_stem` gives (bytes): a file system's 255-byte name less room
#: for a suffix and for the hidden temporary names (``.NAME.XXXXXXXX.tmp.json``,
#: ``.NAME.XXXXXXXX.partial``) files are staged under
MAX_STEM = 200

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
#: the signals an interrupted command gets (the CLI turns both into a clean exit)
_INTERRUPTS = {signal.SIGINT, signal.SIGTERM}


def file_stem(name: object, field: str = "name") -> str:
    """The file stem of ``name``: every run of characters other than ASCII letters, digits,
    ``.``, ``_`` and ``-`` replaced by one ``-``, runs of ``-`` made one, leading and trailing ``.`` and ``-``
    stripped (``"../escaped"`` -> ``"escaped"``, ``"</script>"`` -> ``"script"``). Raises
    :class:`~reorient.errors.InvalidParameterError` naming ``field`` when ``name`` is not a
    string, has no letter or digit, or gives a stem longer than :data:`MAX_STEM` bytes."""
    if not isinstance(field, str) or not field:
        raise InvalidTypeError("field", field, "the name of the field the name is given in")
    if not isinstance(name, str):
        raise InvalidTypeError(field, name, "a string")
    stem = re.sub(r"-{2,}", "-", _UNSAFE.sub("-", name)).strip(".-")
    if not any(c.isalnum() for c in stem):
        raise InvalidParameterError(field, name, "a name with a letter or a digit (it names the "
                                    "report's files)")
    if len(stem) > MAX_STEM:
        raise InvalidParameterError(field, f"{name[:40]}... ({len(name.encode())} bytes)",
                                    f"at most {MAX_STEM} characters of letters, digits, '.', '_' "
                                    f"and '-' (it names the report's files)")
    return stem


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path in ``path``'s folder (created if needed), renamed to ``path`` when
    the block succeeds and deleted when it raises."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    # SIGINT/SIGTERM held while the temporary file is made and named, so an interrupt never
    # falls between its creation and the cleanup below
    held = signal.pthread_sigmask(signal.SIG_BLOCK, _INTERRUPTS)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}",
                                   dir=target.parent)
        os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # the file as open() makes it, not mkstemp's private one
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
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


def urdf_text(path_or_text: str | Path) -> str:
    """URDF text as given, or the text of the UTF-8 file at that path; anything else (another
    type, a NUL byte, a name the file system refuses, a missing or binary file) is an
    :class:`InvalidParameterError` naming ``urdf``."""
    if not isinstance(path_or_text, str | os.PathLike):
        raise InvalidTypeError("urdf", path_or_text, "URDF text or the path of a URDF file")
    if isinstance(path_or_text, str) and "<robot" in path_or_text:
        return path_or_text
    want = "URDF text or the path of a URDF file"
    if "\0" in str(path_or_text):
        raise InvalidParameterError("urdf", path_or_text, f"{want} (a path has no NUL byte)")
    path = Path(path_or_text)
    try:
        if not path.is_file():
            raise InvalidParameterError("urdf", str(path_or_text), want)
        data = path.read_bytes()
    except OSError as exc:  # a name too long, a folder not readable, ...
        raise InvalidParameterError("urdf", str(path_or_text), f"{want} ({exc.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidParameterError("urdf", str(path_or_text), f"a UTF-8 text file (byte {exc.start} "
                                    f"is not UTF-8: a binary file?)") from None

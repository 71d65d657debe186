"""Input checks shared by every parameter dataclass (one helper, plain messages).

Every check returns the validated value (a Python ``float`` for a scalar, a float array for an
array) so a constructor stores that and never the raw object. Nothing is converted blindly:

* a *scalar* is a real number: ``int``, ``float``, a numpy integer or floating scalar, or a
  0-d real array. ``bool`` (``True`` is not a mass), ``str``, ``None``, ``complex``, lists and
  arrays of more than zero dimensions raise :class:`~reorient.errors.InvalidTypeError`
  naming the field;
* a *real array* (:func:`real_array`) is anything numpy reads as an array of integers or
  floats; complex, boolean, string, object and ragged input is refused, never truncated.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import numbers
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from reorient.errors import InvalidParameterError, InvalidTypeError

#: numpy dtype kinds of a real array (signed, unsigned integers and floats)
REAL_KINDS = "iuf"


def real(field: str, value: object) -> float:
    """``value`` as a Python float if it is a real scalar (module docstring), else raise
    :class:`InvalidTypeError` naming ``field``. NaN and infinities pass (see :func:`finite`)."""
    if isinstance(value, bool | np.bool_):
        raise InvalidTypeError(field, value, "a real number, not a bool")
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in REAL_KINDS:
        return float(value)
    raise InvalidTypeError(field, value, f"a real number, not {type(value).__name__}")


def real_array(field: str, value: object, shape: tuple[int | None, ...] | None = None) -> np.ndarray:
    """``value`` as a new float array if numpy reads it as integers or floats (of ``shape``
    if given, ``None`` standing for any length on that axis), else raise naming ``field``."""
    if isinstance(value, str | bytes) or value is None:
        raise InvalidTypeError(field, value, "an array of real numbers")
    try:
        a = np.array(value)
    except (ValueError, TypeError):  # ragged nesting
        raise InvalidTypeError(field, value, "a rectangular array of real numbers") from None
    if a.dtype.kind not in REAL_KINDS:
        raise InvalidTypeError(field, value, f"an array of real numbers, not of {a.dtype}")
    if shape is not None and (a.ndim != len(shape) or any(
            n is not None and n != m for n, m in zip(shape, a.shape, strict=True))):
        want = ", ".join("N" if n is None else str(n) for n in shape)
        raise InvalidParameterError(field, a.shape, f"an array of shape ({want})")
    return a.astype(float)


def finite_array(field: str, value: object, shape: tuple[int | None, ...] | None = None) -> np.ndarray:
    """:func:`real_array` whose every entry is finite, else :class:`InvalidParameterError`
    naming ``field`` (a public entry's array; kernels may propagate NaN, entries may not)."""
    a = real_array(field, value, shape)
    if not np.all(np.isfinite(a)):
        raise InvalidParameterError(field, value, "finite entries")
    return a


def finite(field: str, value: object) -> float:
    """Return ``value`` as float, raising if it is not a real number, NaN or infinite."""
    v = real(field, value)
    if not math.isfinite(v):
        raise InvalidParameterError(field, value, "a finite number")
    return v


def positive(field: str, value: object) -> float:
    """Return ``value`` as float, raising unless it is finite and > 0."""
    v = finite(field, value)
    if v <= 0.0:
        raise InvalidParameterError(field, value, "> 0")
    return v


def whole_multiple(field: str, value: object, base: float, what: str) -> float:
    """``value`` as float if it is :func:`positive` and a whole number (>= 1) of ``base``
    (within 1e-9 of the ratio), else :class:`InvalidParameterError` naming ``field`` and
    asking for "a whole multiple of ``what``" (e.g. ``"dt = 0.001 s"``)."""
    v = positive(field, value)
    ratio = v / base
    if not math.isfinite(ratio) or abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise InvalidParameterError(field, value, f"a whole multiple of {what}")
    return v


def nonnegative(field: str, value: object) -> float:
    """Return ``value`` as float, raising unless it is finite and >= 0."""
    v = finite(field, value)
    if v < 0.0:
        raise InvalidParameterError(field, value, ">= 0")
    return v


def in_interval(field: str, value: object, lo: float, hi: float, *, closed_lo: bool = True,
                closed_hi: bool = True) -> float:
    """Return ``value`` as float, raising unless it lies in the stated interval."""
    v = finite(field, value)
    ok_lo = v >= lo if closed_lo else v > lo
    ok_hi = v <= hi if closed_hi else v < hi
    if not (ok_lo and ok_hi):
        lb = "[" if closed_lo else "("
        hb = "]" if closed_hi else ")"
        raise InvalidParameterError(field, value, f"in {lb}{lo}, {hi}{hb}")
    return v


def spd_matrix(field: str, value: object, n: int = 3) -> np.ndarray:
    """Return ``value`` as a read-only symmetric positive-definite ``n x n`` array."""
    a = real_array(field, value)
    if a.shape != (n, n):
        raise InvalidParameterError(field, value, f"a {n}x{n} matrix")
    if not np.all(np.isfinite(a)):
        raise InvalidParameterError(field, value, "finite")
    if not np.allclose(a, a.T, rtol=1e-12, atol=1e-14 * max(1.0, float(np.abs(a).max()))):
        raise InvalidParameterError(field, value, "symmetric")
    if np.linalg.eigvalsh(a).min() <= 0.0:
        raise InvalidParameterError(field, value, "positive definite")
    a.setflags(write=False)
    return a


def psd_matrix(field: str, value: object, n: int = 3) -> np.ndarray:
    """Return ``value`` as a read-only symmetric positive semi-definite ``n x n`` array (an
    inertia that may vanish, e.g. a point-mass tail's)."""
    a = real_array(field, value)
    if a.shape != (n, n) or not np.all(np.isfinite(a)):
        raise InvalidParameterError(field, value, f"a finite {n}x{n} matrix")
    if not np.allclose(a, a.T, rtol=1e-12, atol=1e-15) or np.linalg.eigvalsh(a).min() < -1e-15:
        raise InvalidParameterError(field, value, "symmetric positive semi-definite")
    a.setflags(write=False)
    return a


#: principal moments may break ``I_1 + I_2 >= I_3`` by this fraction of ``I_3`` (round-off of a
#: balanced inertia, e.g. a thin disc) plus :data:`INERTIA_ATOL`
INERTIA_RTOL = 1e-12
#: absolute slack of the same test (kg m^2), for inertias at round-off level
INERTIA_ATOL = 1e-15


def inertia_matrix(field: str, value: object, definite: bool = False) -> np.ndarray:
    """Return ``value`` as the read-only inertia of a real body: symmetric positive
    semi-definite (definite if asked) with principal moments obeying the triangle inequality
    ``I_1 + I_2 >= I_3`` (to :data:`INERTIA_RTOL` of ``I_3`` plus :data:`INERTIA_ATOL`)."""
    a = spd_matrix(field, value) if definite else psd_matrix(field, value)
    w = np.linalg.eigvalsh(a)
    if w[0] + w[1] < w[2] - (INERTIA_RTOL * abs(w[2]) + INERTIA_ATOL):
        raise InvalidParameterError(field, a.tolist(), f"a physical inertia: principal moments "
                                    f"{w.tolist()} break the triangle inequality I_1 + I_2 >= I_3")
    return a


def positive_array(field: str, value: object) -> np.ndarray:
    """``value`` as a float array, raising :class:`InvalidParameterError` unless all finite > 0."""
    a = real_array(field, value)
    if a.size and not (a.min() > 0.0 and a.max() < np.inf):  # NaN fails both comparisons
        raise InvalidParameterError(field, value, "finite and > 0")
    return a


def nonzero_array(field: str, value: object) -> np.ndarray:
    """``value`` as a float array, raising unless all entries are finite and nonzero."""
    a = real_array(field, value)
    if not np.all(np.isfinite(a)) or not np.all(a != 0.0):
        raise InvalidParameterError(field, value, "finite and nonzero")
    return a


def instance(field: str, value: object, cls: type | tuple[type, ...]) -> Any:
    """``value`` if it is an instance of ``cls``, else :class:`InvalidTypeError` naming
    ``field`` (an object argument: a model, a motor, an options dataclass)."""
    if not isinstance(value, cls):
        names = " or ".join(c.__name__ for c in (cls if isinstance(cls, tuple) else (cls,)))
        raise InvalidTypeError(field, value, f"a {names}, not {type(value).__name__}")
    return value


def sequence_of(field: str, value: object, cls: type | tuple[type, ...]) -> tuple[Any, ...]:
    """``value`` as a tuple if it is a list or tuple (not a string) of instances of ``cls``,
    else :class:`InvalidTypeError` naming ``field`` (``field[i]`` for an item)."""
    if not isinstance(value, list | tuple):
        raise InvalidTypeError(field, value, f"a sequence, not {type(value).__name__}")
    return tuple(instance(f"{field}[{i}]", v, cls) for i, v in enumerate(value))


def mapping(field: str, value: object) -> Mapping[Any, Any]:
    """``value`` if it is a mapping (a dict), else :class:`InvalidTypeError` naming ``field``."""
    if not isinstance(value, Mapping):
        raise InvalidTypeError(field, value, f"a mapping, not {type(value).__name__}")
    return value
def sequence_items(field: str, value: object, n: int | None = None) -> list[Any]:
    """The items of ``value`` as a list if it is a sequence of them (a list, a tuple, a 1-d
    array; of ``n`` items if given), else :class:`InvalidTypeError` naming ``field`` (a string,
    a number, ``None`` or a mapping is not a sequence of items; a wrong length is an
    :class:`InvalidParameterError`)."""
    if isinstance(value, np.ndarray):
        if value.ndim != 1:
            raise InvalidTypeError(field, value, f"a sequence, not a {value.ndim}-d array")
        out = list(value)
    elif isinstance(value, list | tuple):
        out = list(value)
    else:
        raise InvalidTypeError(field, value, f"a sequence, not {type(value).__name__}")
    if n is not None and len(out) != n:
        raise InvalidParameterError(field, value, f"{n} items, not {len(out)}")
    return out


def flag(field: str, value: object) -> bool:
    """``value`` as a bool if it is one (``True``/``False``, a numpy bool), else
    :class:`InvalidTypeError` naming ``field``: ``"no"``, ``2`` or ``None`` is not a flag."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise InvalidTypeError(field, value, f"True or False, not {type(value).__name__}")


def label(field: str, value: object) -> str:
    """``value`` if it is a non-empty string (a name, a key, a phrase), else
    :class:`InvalidTypeError` (not a string) or :class:`InvalidParameterError` (empty) naming
    ``field``."""
    if not isinstance(value, str):
        raise InvalidTypeError(field, value, f"a string, not {type(value).__name__}")
    if not value:
        raise InvalidParameterError(field, value, "a non-empty string")
    return value


def integer(field: str, value: object) -> int:
    """``value`` as an int if it is an integer (a numpy integer too; not a bool, not ``2.0``),
    else :class:`InvalidTypeError` naming ``field``."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise InvalidTypeError(field, value, f"an integer, not {type(value).__name__}")
    return int(value)


#: the bounds :func:`bounded_fields` knows, tightest first
_FIELD_BOUNDS = (("positive", positive), ("nonnegative", nonnegative), ("finite", finite))


def bounded_fields(obj: Any, **bounds: tuple[str, ...]) -> None:
    """Check number fields of the dataclass ``obj`` by bound, ``positive=(names)`` (finite,
    > 0), ``nonnegative=(names)`` (finite, >= 0), ``finite=(names)`` (not NaN or infinite),
    storing each as a float; the first that fails raises naming its field (a result's or an
    options class's numbers, after :func:`typed_fields`)."""
    unknown = set(bounds) - {k for k, _ in _FIELD_BOUNDS}
    if unknown:
        raise TypeError(f"unknown bounds {sorted(unknown)}")
    for key, check in _FIELD_BOUNDS:
        for name in bounds.get(key, ()):
            object.__setattr__(obj, name, check(name, getattr(obj, name)))


@functools.cache
def _field_hints(cls: type) -> dict[str, Any]:
    """The resolved annotations of ``cls`` (none if a name is only imported for type checking)."""
    try:
        return typing.get_type_hints(cls)
    except NameError:
        return {}


def typed_fields(obj: Any) -> None:
    """Check every init field of the dataclass ``obj`` against its annotation and store the
    validated value (the one set of type checks of every options and result dataclass):

    * ``float``: :func:`real` (a Python float; NaN and infinities are the class's to bound);
    * ``int``: :func:`integer`; ``bool``: :func:`flag`; ``str``: a string;
    * ``tuple[X, ...]`` / ``tuple[X, Y]``: a sequence (not a string) of that length, each item
      checked as its annotation, stored as a tuple; ``np.ndarray``: :func:`real_array`;
    * ``X | None``: None, or checked as ``X``; ``Literal[...]``: one of the values;
    * a class: an instance of it; anything else (``Any``, callables, mappings) is left.

    A wrong kind raises :class:`InvalidTypeError` naming the field (``field[i]`` for an item)."""
    hints = _field_hints(type(obj))
    for f in dataclasses.fields(obj):
        if not f.init or f.name not in hints:
            continue
        value = getattr(obj, f.name)
        checked = _conform(f.name, value, hints[f.name])
        if checked is not value:
            object.__setattr__(obj, f.name, checked)


def _conform(field: str, value: Any, tp: Any) -> Any:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        members = [a for a in args if a is not type(None)]
        if len(members) == 1:
            return _conform(field, value, members[0])
        for m in members:  # the first kind that holds it
            try:
                return _conform(field, value, m)
            except InvalidParameterError:
                continue
        raise InvalidTypeError(field, value, " or ".join(getattr(m, "__name__", str(m)) for m in members))
    if origin is typing.Literal:
        if value not in args or isinstance(value, bool) != isinstance(args[0], bool):
            raise InvalidParameterError(field, value, f"one of {list(args)}")
        return value
    if tp is float:
        return real(field, value)
    if tp is int:
        return integer(field, value)
    if tp is bool:
        return flag(field, value)
    if tp is str:
        if not isinstance(value, str):
            raise InvalidTypeError(field, value, f"a string, not {type(value).__name__}")
        return value
    if tp is np.ndarray:
        if isinstance(value, np.ndarray) and value.dtype.kind == "f":
            return value
        return real_array(field, value)
    if origin is tuple:
        if isinstance(value, str | bytes) or not isinstance(value, tuple | list | np.ndarray) or (
                isinstance(value, np.ndarray) and value.ndim != 1):
            raise InvalidTypeError(field, value, "a sequence")
        items = list(value)
        if len(args) == 2 and args[1] is Ellipsis:
            kinds = [args[0]] * len(items)
        elif args == ((),) or not args:
            return tuple(items)
        else:
            if len(items) != len(args):
                raise InvalidParameterError(field, value, f"{len(args)} items")
            kinds = list(args)
        out = tuple(_conform(f"{field}[{i}]", v, k)
                    for i, (v, k) in enumerate(zip(items, kinds, strict=True)))
        same = isinstance(value, tuple) and all(a is b for a, b in zip(out, value, strict=True))
        return value if same else out
    if isinstance(tp, type) and origin is None and tp not in (object, Any):
        try:
            ok = isinstance(value, tp)
        except TypeError:  # a special form that is a class (typing.Any, a protocol)
            return value
        if not ok:
            raise InvalidTypeError(field, value, f"a {tp.__name__}, not {type(value).__name__}")
    return value


#: annotations :func:`typed_args` checks (a number's or an array's checks stay the function's:
#: it may broadcast)
_ARG_KINDS = (bool, int, str)


def typed_args(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Decorator: check the arguments of ``fn`` whose annotation is a class of this package
    (a model, a motor, parameters), ``bool``, ``int`` or ``str`` (``X | None`` included), as
    :func:`typed_fields` checks a field, before the call; a wrong kind is an
    :class:`InvalidTypeError` naming the argument. Numbers and arrays are left to ``fn``."""
    sig = inspect.signature(fn)
    names = list(sig.parameters)
    checks: dict[str, Any] | None = None

    def plan() -> dict[str, Any]:
        try:
            hints = typing.get_type_hints(fn)
        except NameError:
            return {}
        out = {}
        for name in names:
            tp = hints.get(name)
            members = typing.get_args(tp) if typing.get_origin(tp) in (typing.Union, types.UnionType) \
                else (tp,)
            real = [m for m in members if m is not type(None)]
            if len(real) == 1 and (real[0] in _ARG_KINDS or (
                    isinstance(real[0], type) and real[0].__module__.startswith("reorient."))):
                out[name] = tp
        return out

    @functools.wraps(fn)
    def checked(*args: Any, **kwargs: Any) -> Any:
        nonlocal checks
        if checks is None:
            checks = plan()
        for name, value in zip(names, args, strict=False):
            if name in checks:
                _conform(name, value, checks[name])
        for name, value in kwargs.items():
            if name in checks:
                _conform(name, value, checks[name])
        return fn(*args, **kwargs)

    return checked

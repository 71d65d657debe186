"""The one base of every result object: a table, a figure, a short text and a JSON-ready dict.

A result is a frozen dataclass of arrays and numbers deriving from :class:`Result`; it writes
:meth:`~Result.to_pandas` and :meth:`~Result.summary`, and inherits :meth:`~Result.plot` (the
figure :mod:`reorient.plot` registers for its type; a result may forward to its own instead)
and :meth:`~Result.to_dict`, which turns its fields into plain JSON types with :func:`jsonable`.

It also declares what a report reads of it (:mod:`reorient.report.record` asks, never probes):
its runs by name (:meth:`~Result.named_runs`), the error it reports first
(:meth:`~Result.primary_error`, a :class:`PrimaryError`), its table of figures
(:meth:`~Result.results_table`), its MuJoCo agreement (:meth:`~Result.mujoco_differences`) and
its motor-driven joints (:meth:`~Result.motor_runs`).
"""

from __future__ import annotations

import abc
import dataclasses
import enum
import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd


def jsonable(value: Any) -> Any:
    """``value`` as JSON types: dataclasses and mappings as dicts (dataclasses under their
    field names, with ``"type"`` naming the class), sequences and arrays as lists, enums by
    value, paths as text, numpy scalars as Python numbers, and non-finite floats as ``None``
    (so ``json.dumps(..., allow_nan=False)`` accepts the result)."""
    if value is None or isinstance(value, bool | str | int):
        return value
    if isinstance(value, float | np.floating):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.bool_ | np.integer):
        return value.item()
    if isinstance(value, enum.Enum):
        return jsonable(value.value)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biu" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            return value.tolist()  # already plain numbers
        return jsonable(value.tolist())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"type": type(value).__name__,
                **{f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [jsonable(v) for v in value]
    raise TypeError(f"{type(value).__name__} has no JSON form")


@dataclasses.dataclass(frozen=True)
class PrimaryError:
    """The error a result reports first: what it measures (:attr:`name`), its :attr:`values`
    (one per item of :attr:`axes`) in :attr:`unit` (``"rad"``; ``""`` for a fraction), and
    whether it is the attitude error at the end of the primary run (:attr:`attitude`: the
    ``final_attitude_error`` of ``reorient run --json``)."""

    name: str
    values: tuple[float, ...]
    unit: str = "rad"
    axes: tuple[str, ...] = ()
    attitude: bool = False

    def __post_init__(self) -> None:
        from reorient._validate import label, typed_fields
        from reorient.errors import InvalidParameterError

        typed_fields(self)
        label("name", self.name)
        if not self.values:
            raise InvalidParameterError("values", self.values, "at least one value")
        if self.axes and len(self.axes) != len(self.values):
            raise InvalidParameterError("axes", self.axes, f"one axis per value "
                                        f"({len(self.values)}), or none")


class Result(abc.ABC):
    """What every run returns: its table, its figure, a short text and a JSON-ready dict.

    Subclasses are frozen dataclasses of arrays, numbers and other dataclasses; one holding
    anything else overrides :meth:`to_dict`. Every field is checked against its annotation
    when the result is made (:func:`reorient._validate.typed_fields`; a subclass with its own
    ``__post_init__`` calls it there), so a result never holds a string as a number.
    """

    def __post_init__(self) -> None:
        from reorient._validate import typed_fields

        typed_fields(self)

    @abc.abstractmethod
    def to_pandas(self) -> pd.DataFrame:
        """The result's main table (SI units unless a column name says otherwise)."""

    def plot(self, *args: Any, **kwargs: Any) -> Any:
        """Draw the result: the figure :mod:`reorient.plot` registers for its type
        (:func:`reorient.plot.figure`), so a layer that may not plot (design) still returns
        results that can; returns the figure or axes."""
        from reorient.plot import figure

        return figure(self, *args, **kwargs)

    @abc.abstractmethod
    def summary(self) -> str:
        """A few lines of plain text stating what ran and what it measured."""

    def named_runs(self) -> dict[str, Any]:
        """The result's runs by name, each a :class:`~reorient.trajectory.Trajectory` or
        an object with a ``trajectory`` (and its own ``to_pandas`` when it has columns of its
        own): one run, the result itself, unless a result of several says otherwise."""
        return {"run": self}

    def primary_error(self) -> PrimaryError | None:
        """The error the result reports first, or None when it measures none."""
        return None

    def results_table(self) -> pd.DataFrame | None:
        """The result's table of figures (one row per run, configuration, strategy or
        variant), or None when its table is its trajectory (``to_pandas`` has a ``t``)."""
        df = self.to_pandas()
        return None if "t" in df.columns else df

    def mujoco_differences(self) -> dict[str, float]:
        """The MuJoCo agreement of each run that was replayed there (rad), by run name."""
        return {}

    def motor_runs(self) -> dict[str, tuple[Any, Any, str, str, str]]:
        """The motor-driven joints: name -> (trajectory, motor, torque input, speed state,
        angle state); none unless the result says."""
        return {}

    def to_dict(self) -> dict[str, Any]:
        """Every field as JSON types, ``"type"`` naming the class (:func:`jsonable`)."""
        if not dataclasses.is_dataclass(self):
            raise TypeError(f"{type(self).__name__} is not a dataclass; override to_dict")
        return jsonable(self)


__all__ = ["PrimaryError", "Result", "jsonable"]

"""A sweep spec: a base scenario, swept key paths and the design points they span.

TOML form::

    scenario = "fall"            # a registered scenario, or a scenario file (path or built-in)
    method = "sobol"             # grid | random | sobol | lhs
    n = 64                       # points (grid: points per {low, high} axis)
    seed = 0
    chunk = 16                   # optional: points per chunk of the store
    metric = "hybrid: roll error (deg)"   # optional: the metric of the sweep's figure

    [fixed]                      # optional: key paths set at every point
    "task.configurations" = ["hybrid"]

    [parameters]
    "task.height" = { low = 0.5, high = 1.5 }
    "task.pitch_deg" = { low = -45, high = 45 }         # degrees, as in a scenario file
    "controller.gain" = { values = [10.0, 15.0, 20.0] }

A *key path* is a scenario file's (the paths ``reorient scenarios --show NAME`` prints and
``reorient run -s`` takes: ``task.flight_time``, ``task.pitch_deg`` in degrees,
``controller.control_period``), or names an option of the scenario (a field of its options
dataclass), then fields of nested dataclasses or indices of tuples and arrays, joined by dots
(``height``, ``initial_attitude.1``, ``robot.tail_motor.stall_torque``,
``robot.body_inertia.1.1``): the robot's parameters are reached this way. ``grid`` is the Cartesian product
of every ``values`` list and ``n`` evenly spaced points of every ``{low, high}`` range;
``random`` draws uniform points from ``numpy.random.default_rng(seed)``; ``sobol`` (scrambled)
and ``lhs`` use :mod:`scipy.stats.qmc` seeded with ``seed``. A ``values`` axis of a sampled
method takes item ``floor(u * len)`` of the unit coordinate ``u``. Points are a pure function
of the spec, so a resumed sweep recomputes exactly the points it lacks.

A spec is counted before anything is drawn (:attr:`SweepSpec.n_points`, a product of Python
integers): more than ``max_points`` (default :data:`MAX_POINTS`; ``reorient sweep
--max-points`` lifts it) is refused at construction, naming ``n`` (or ``parameters`` for a
grid of ``values`` lists only). A chunk draws only its own points (:meth:`SweepSpec.points`
with ``start``/``stop``): the grid by index, ``random`` and ``sobol`` by skipping ahead in
their streams; ``lhs`` has no stream and draws all ``n`` coordinates (``n x d`` floats).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reorient._validate import finite, instance, label, real
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.scenarios.registry import OPTION_TABLES, SCENARIOS, Scenario, scenario

#: sampling methods of a spec
METHODS = ("grid", "random", "sobol", "lhs")
#: points per chunk when the spec does not say
DEFAULT_CHUNK = 16
#: most design points a spec may span unless its ``max_points`` says otherwise: a million runs
#: of the fastest scenario take hours, and the store holds one row per point
MAX_POINTS = 10**6
_KEYS = frozenset({"scenario", "method", "n", "seed", "chunk", "parameters", "fixed", "metric"})


@dataclass(frozen=True)
class Axis:
    """One swept key path: either ``values`` (a list) or the range ``[low, high]``."""

    path: str
    values: tuple[Any, ...] | None = None
    low: float | None = None
    high: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.path, str) or not self.path:
            raise InvalidTypeError("path", self.path, "a key path (text)")
        if self.values is not None:
            if not isinstance(self.values, tuple):
                raise InvalidTypeError(f"parameters.{self.path}", self.values, "a tuple of values")
            if self.low is not None or self.high is not None or not self.values:
                raise InvalidParameterError(f"parameters.{self.path}", self.values,
                                            "a non-empty { values = [...] } or { low, high }")
            return
        if self.low is None or self.high is None:
            raise InvalidParameterError(f"parameters.{self.path}", (self.low, self.high),
                                        "{ values = [...] } or { low = ..., high = ... }")
        lo, hi = real(f"parameters.{self.path}.low", self.low), real(f"parameters.{self.path}.high",
                                                                     self.high)
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise InvalidParameterError(f"parameters.{self.path}", (self.low, self.high),
                                        "finite low <= high")

    def pick(self, u: np.ndarray) -> list[Any]:
        """The axis's values at unit coordinates ``u`` in [0, 1)."""
        if self.values is not None:
            idx = np.minimum((u * len(self.values)).astype(int), len(self.values) - 1)
            return [self.values[i] for i in idx]
        return list(self.low + (self.high - self.low) * u)  # type: ignore[operator]

    def grid(self, n: int) -> list[Any]:
        if self.values is not None:
            return list(self.values)
        return list(np.linspace(self.low, self.high, n))  # type: ignore[arg-type]


def option_path(sc: Scenario[Any], path: str) -> tuple[str, Any]:
    """The options key path that key path ``path`` names, and the conversion of its value: a
    scenario file's key path (its table one of ``task``, ``controller``, ``simulation``) through
    the scenario's keys (:func:`reorient.scenarios.files.option_path`: ``task.pitch_deg`` is
    ``initial_attitude.1``, its value in degrees), any other path as it is."""
    instance("sc", sc, Scenario)
    label("path", path)
    if "." in path and path.split(".")[0] in OPTION_TABLES:
        from reorient.scenarios.files import option_path as file_option

        return file_option(sc, path)
    return path, _same


def _same(value: Any) -> Any:
    return value


@functools.lru_cache(maxsize=16)
def _scenario_of(name: str) -> Scenario[Any]:
    """The scenario a spec's ``scenario`` runs: a registered name's, or its file's."""
    if name in SCENARIOS:
        return scenario(name)
    from reorient.scenarios import files

    return files.load(name).scenario


def get_path(options: Any, path: str) -> Any:
    """The value at key path ``path`` of ``options`` (module docstring)."""
    _check_path(path)
    obj = options
    for part in path.split("."):
        obj = _child(obj, part, path)
    return obj


def _check_path(path: object) -> None:
    if not isinstance(path, str) or not path:
        raise InvalidTypeError("path", path, "a key path (str) of the scenario's options")


def _child(obj: Any, part: str, path: str) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if part in {f.name for f in dataclasses.fields(obj) if f.init}:
            return getattr(obj, part)
    elif (isinstance(obj, tuple | list | np.ndarray) and np.ndim(obj) > 0 and part.isdigit()
          and int(part) < len(obj)):
        return obj[int(part)]
    raise InvalidParameterError("parameters", path, "a key path of the scenario's options "
                                f"(no {part!r} in {type(obj).__name__})")


def set_path(options: Any, path: str, value: Any) -> Any:
    """A copy of ``options`` with the key path ``path`` set to ``value`` (cast to the kind of
    the value it replaces: an int stays an int), validated by the options' own constructor."""
    _check_path(path)
    head, _, rest = path.partition(".")
    current = _child(options, head, path)
    new = set_path(current, rest, value) if rest else _cast(current, value, path)
    if isinstance(options, np.ndarray):
        items = options.copy()
        items[int(head)] = new
        return items
    if isinstance(options, tuple | list):
        items = list(options)
        items[int(head)] = new
        return type(options)(items)
    return dataclasses.replace(options, **{head: new})


def _cast(current: Any, value: Any, path: str) -> Any:
    if isinstance(current, bool) or isinstance(value, str | bool):
        return value
    if isinstance(current, tuple) and isinstance(value, list | tuple):
        return tuple(value)
    if isinstance(current, int | np.integer):
        return round(finite(f"value at {path}", value))
    if isinstance(current, float | np.floating) or current is None:
        return real(f"value at {path}", value)
    raise InvalidParameterError("parameters", path, f"a number or text option, not a "
                                f"{type(current).__name__}")


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (module docstring); :meth:`points` are its design points."""

    scenario: str
    method: str
    axes: tuple[Axis, ...]
    n: int | None = None
    seed: int = 0
    chunk: int = DEFAULT_CHUNK
    fixed: tuple[tuple[str, Any], ...] = ()
    metric: str | None = None
    #: the most points this spec may span (module docstring); not part of the spec's digest
    max_points: int = dataclasses.field(default=MAX_POINTS, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, str):
            raise InvalidTypeError("scenario", self.scenario, "a scenario name or file")
        if not isinstance(self.method, str) or self.method not in METHODS:
            raise InvalidParameterError("method", self.method, f"one of {METHODS}")
        if not isinstance(self.axes, tuple) or not all(isinstance(a, Axis) for a in self.axes):
            raise InvalidTypeError("axes", self.axes, "a tuple of Axis")
        if not self.axes:
            raise InvalidParameterError("parameters", {}, "at least one swept key path")
        for key in ("n", "seed", "chunk", "max_points"):
            v = getattr(self, key)
            if isinstance(v, bool) or not (isinstance(v, int) or (v is None and key == "n")):
                raise InvalidTypeError(key, v, "an integer")
        if self.metric is not None and not isinstance(self.metric, str):
            raise InvalidTypeError("metric", self.metric, "a column name")
        if self.max_points < 1:
            raise InvalidParameterError("max_points", self.max_points, "an integer >= 1")
        if not isinstance(self.fixed, tuple) or not all(
                isinstance(f, tuple) and len(f) == 2 and isinstance(f[0], str) for f in self.fixed):
            raise InvalidTypeError("fixed", self.fixed, "a tuple of (key path, value) pairs")
        paths = [a.path for a in self.axes]
        if len(set(paths)) != len(paths):
            raise InvalidParameterError("parameters", paths, "distinct key paths")
        both = sorted(set(paths) & {p for p, _ in self.fixed})
        if both:
            raise InvalidParameterError("fixed", both, "key paths not also swept in [parameters]")
        ranged = any(a.values is None for a in self.axes)
        if self.n is None and (self.method != "grid" or ranged):
            raise InvalidParameterError("n", None, "the number of points (grid: per range axis)")
        if self.n is not None and (self.n < 1 or (self.method == "grid" and ranged and self.n < 2)):
            raise InvalidParameterError("n", self.n, "an integer >= 1 (>= 2 per grid range axis)")
        if self.chunk < 1:
            raise InvalidParameterError("chunk", self.chunk, "an integer >= 1")
        if self.n_points > self.max_points:
            key = "n" if self.method != "grid" or ranged else "parameters"
            raise InvalidParameterError(key, self.n if key == "n" else [a.path for a in self.axes],
                                        f"a spec of at most {self.max_points} points (it spans "
                                        f"{self.n_points}; max_points, reorient sweep "
                                        f"--max-points, lifts the limit)")
        sc, base = self.base()
        for path, value in self.fixed:
            key, convert = option_path(sc, path)
            base = set_path(base, key, convert(value))
        for a in self.axes:
            get_path(base, option_path(sc, a.path)[0])

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], max_points: int = MAX_POINTS) -> SweepSpec:
        """The spec of the TOML keys ``data`` (module docstring), spanning at most
        ``max_points`` points."""
        if not isinstance(data, Mapping):
            raise InvalidTypeError("spec", data, "a table of the spec's keys")
        unknown = set(data) - _KEYS
        if unknown:
            raise InvalidParameterError("spec", sorted(unknown), f"keys among {sorted(_KEYS)}")
        if "scenario" not in data:
            raise InvalidParameterError("scenario", None, "a registered scenario name")
        params = data.get("parameters", {})
        if not isinstance(params, Mapping):
            raise InvalidParameterError("parameters", params, "a table of key path = {...}")
        axes = []
        for path, axis in params.items():
            if not isinstance(axis, Mapping) or set(axis) - {"values", "low", "high"}:
                raise InvalidParameterError(f"parameters.{path}", axis,
                                            "{ values = [...] } or { low = ..., high = ... }")
            values = axis.get("values")
            axes.append(Axis(path, None if values is None else tuple(values), axis.get("low"),
                             axis.get("high")))
        fixed = data.get("fixed", {})
        if not isinstance(fixed, Mapping):
            raise InvalidParameterError("fixed", fixed, "a table of key path = value")
        return cls(data["scenario"], data.get("method", "grid"), tuple(axes), data.get("n"),
                   data.get("seed", 0), data.get("chunk", DEFAULT_CHUNK),
                   tuple((str(k), v) for k, v in fixed.items()), data.get("metric"), max_points)

    @classmethod
    def load(cls, path: str | Path, max_points: int = MAX_POINTS) -> SweepSpec:
        """The spec in the TOML file ``path`` (at most ``max_points`` points)."""
        try:
            text = Path(path).read_text()
        except OSError as exc:
            raise InvalidParameterError("spec", str(path), f"a readable TOML file ({exc.strerror})"
                                        ) from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InvalidParameterError("spec", str(path), f"valid TOML ({exc})") from None
        name = data.get("scenario")
        if isinstance(name, str) and name not in SCENARIOS and name.endswith(".toml"):
            data["scenario"] = str((Path(path).parent / name).resolve())  # beside the spec
        return cls.from_mapping(data, max_points)

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain data (the TOML keys), what the store records."""
        params = {a.path: ({"values": list(a.values)} if a.values is not None
                           else {"low": a.low, "high": a.high}) for a in self.axes}
        return {"scenario": self.scenario, "method": self.method, "n": self.n, "seed": self.seed,
                "chunk": self.chunk, "parameters": params, "fixed": dict(self.fixed),
                "metric": self.metric}

    @property
    def digest(self) -> str:
        """SHA-256 of the spec's canonical JSON: a store holds the points of one digest."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    @property
    def n_points(self) -> int:
        """How many design points the spec spans, counted without drawing them."""
        if self.method == "grid":
            return math.prod(len(a.values) if a.values is not None else int(self.n or 0)
                             for a in self.axes)
        return int(self.n or 0)

    def points(self, start: int = 0, stop: int | None = None) -> list[dict[str, Any]]:
        """The design points ``start .. stop - 1`` (default: all), each ``{key path: value}``,
        in a fixed order; a slice draws only its own points (module docstring)."""
        total = self.n_points
        stop = total if stop is None else min(stop, total)
        start = max(0, min(start, stop))
        if self.method == "grid":
            grids = [a.grid(self.n or 0) for a in self.axes]
            sizes = [len(g) for g in grids]
            out = []
            for i in range(start, stop):  # row-major, as itertools.product enumerates
                combo, rest = [], i
                for g, m in zip(reversed(grids), reversed(sizes), strict=True):
                    rest, j = divmod(rest, m)
                    combo.append(g[j])
                out.append({a.path: _plain(v) for a, v in zip(self.axes, reversed(combo),
                                                               strict=True)})
            return out
        d, n = len(self.axes), stop - start
        if self.method == "random":
            rng = np.random.default_rng(self.seed)
            rng.bit_generator.advance(start * d)  # one 64-bit draw per double
            u = rng.random((n, d))
        else:
            from scipy.stats import qmc

            if self.method == "sobol":
                engine = qmc.Sobol(d, scramble=True, seed=self.seed)
                if start:
                    engine.fast_forward(start)
                with warnings.catch_warnings():  # a chunk's slice need not be a power of 2
                    if (start, stop) != (0, total):
                        warnings.simplefilter("ignore", UserWarning)
                    u = engine.random(n)
            else:
                u = qmc.LatinHypercube(d, seed=self.seed).random(total)[start:stop]
        cols = [a.pick(u[:, j]) for j, a in enumerate(self.axes)]
        return [{a.path: _plain(cols[j][i]) for j, a in enumerate(self.axes)} for i in range(n)]

    def base(self) -> tuple[Scenario[Any], Any]:
        """The scenario and its base options: a registered name's defaults, or what a
        scenario file (:func:`reorient.scenarios.files.load`, a path or a built-in file
        name) fills in."""
        if self.scenario in SCENARIOS:
            sc = scenario(self.scenario)
            return sc, sc.options()
        try:
            from reorient.scenarios import files
        except ImportError:  # pragma: no cover - the scenario files are part of the package
            scenario(self.scenario)  # raises, naming the registered scenarios
            raise
        loaded = files.load(self.scenario)
        return loaded.scenario, loaded.options

    def options(self, point: Mapping[str, Any], base: Any = None) -> Any:
        """The scenario's options at ``point``: ``base`` (default: :meth:`base`'s) with the
        fixed and swept key paths set."""
        opts = self.base()[1] if base is None else base
        sc = _scenario_of(self.scenario)
        for path, value in (*self.fixed, *point.items()):
            key, convert = option_path(sc, path)
            opts = set_path(opts, key, convert(value))
        return opts

    def n_chunks(self) -> int:
        return math.ceil(self.n_points / self.chunk)


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v

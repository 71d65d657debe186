"""The one registry of runnable scenarios: name -> runner, options dataclass, description,
and what a scenario file and the step guard read of it.

Each scenario module registers its runner with :func:`register`; the runner takes one frozen
options dataclass (the single source of the scenario's defaults) and returns a
:class:`~reorient.results.Result`. The entry also states the scenario's file keys
(:attr:`Scenario.schema`, or the keys generated from its options), its controller kinds, the
options that are angles (``NAME_deg`` keys), the robot builders it takes and how many
integrator steps a run takes (:attr:`Scenario.steps`, which every scenario must give: the
step guard of :func:`reorient.scenarios.files.check_size` has no per-name table). The CLI,
scenario files, sweeps and the key reference read scenarios from :data:`SCENARIOS` only; it
imports every module of :mod:`reorient.scenarios` on first use, so a new scenario is one new
module there::

    from reorient.scenarios import run, scenario
    result = run("fall", height=0.5)           # FallOptions(height=0.5)
    scenario("fall").options                    # FallOptions
"""

from __future__ import annotations

import collections.abc
import dataclasses
import functools
import importlib
import math
import pkgutil
import typing
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from reorient._validate import instance, label, real
from reorient.errors import InvalidParameterError
from reorient.results import Result

O = TypeVar("O")
R = TypeVar("R", bound=Result)

#: a scenario's file keys: table -> {key: (options field, reader kind)}; a field ``NAME[i]``
#: is item ``i`` of the tuple option ``NAME`` (``yaw_deg`` -> ``initial_attitude[0]``)
Schema = Mapping[str, Mapping[str, tuple[str, str]]]
#: the tables whose keys fill a scenario's options (the rest describe the robot and the run)
OPTION_TABLES = ("task", "controller", "simulation")


@dataclass(frozen=True)
class Scenario(Generic[O]):
    """A registered scenario: ``runner(options) -> Result`` with ``options`` an instance of
    the dataclass :attr:`options`; :attr:`description` is one line; :attr:`steps` counts the
    integrator steps a run of given options takes (every configuration or strategy), the
    number the step guard refuses above its limit.

    :attr:`schema` gives the scenario's file keys (default: :meth:`keys` generates them from
    the text-settable options, :attr:`angles` also as ``NAME_deg``); :attr:`controllers` are
    the values ``[controller] kind`` takes, the first the default (filling the option
    ``controller`` when the options have one; empty: one controller, no ``kind``);
    :attr:`robots` the ``[robot] builder`` values the scenario takes (empty: no ``[robot]``)."""

    name: str
    runner: Callable[[O], Result]
    options: type[O]
    description: str
    steps: Callable[[O], int]
    schema: Schema | None = None
    controllers: tuple[str, ...] = ()
    angles: frozenset[str] = field(default_factory=frozenset)
    robots: tuple[str, ...] = ()

    @property
    def twin(self) -> bool:
        """Whether the scenario replays in MuJoCo (its options have ``validate``)."""
        return "validate" in {f.name for f in dataclasses.fields(self.options)}  # type: ignore[arg-type]

    def keys(self) -> Schema:
        """The scenario's file keys (:data:`Schema`): :attr:`schema`, or its text-settable
        options (:meth:`settable`) with ``dt`` and ``steps`` under ``[simulation]`` and the
        rest under ``[task]``, each option of :attr:`angles` (rad) also as ``NAME_deg``."""
        if self.schema is not None:
            return self.schema
        hints = typing.get_type_hints(self.options)
        schema: dict[str, dict[str, tuple[str, str]]] = {"task": {}, "simulation": {}}
        for name, default in self.settable().items():
            kind = {int: "int", float: "float", str: "str"}.get(hints[name])
            if kind is None:  # a tuple of one of them
                kind = "strs" if default and isinstance(default[0], str) else "floats"
            section = "simulation" if name in ("dt", "steps") else "task"
            schema[section][name] = (name, kind)
            if name in self.angles:
                schema[section][f"{name}_deg"] = (name, "deg" if kind == "float" else "degs")
        return schema

    def key_path(self, option: str) -> str | None:
        """The file key path that sets ``option`` (``control_period`` ->
        ``controller.control_period``; the radian key where there are two), or None."""
        base = option.split(".")[0].split("[")[0]
        for section, keys in self.keys().items():
            for key, (fieldname, kind) in keys.items():
                if fieldname.split("[")[0] == base and kind not in ("deg", "degs"):
                    return f"{section}.{key}"
        for section, keys in self.keys().items():
            for key, (fieldname, _) in keys.items():
                if fieldname.split("[")[0] == base:
                    return f"{section}.{key}"
        if option == "controller" and self.controllers:
            return "controller.kind"
        return None

    def run(self, options: O | None = None, /, **overrides: Any) -> Result:
        """Run with ``options`` (default: the options dataclass's defaults), fields replaced
        by ``overrides``."""
        opts = self.options() if options is None else options
        instance("options", opts, self.options)
        return self.runner(dataclasses.replace(opts, **overrides) if overrides else opts)  # type: ignore[type-var]

    def settable(self) -> dict[str, Any]:
        """The options a text value can set (numbers, text and tuples of them), with their
        defaults."""
        hints = typing.get_type_hints(self.options)
        return {f.name: getattr(self.options(), f.name) for f in dataclasses.fields(self.options)
                if f.init and _parser(hints[f.name]) is not None}

    def parse(self, assignments: Mapping[str, str]) -> O:
        """Options from ``{field: text}`` (the CLI edge): ``"0.5"``, ``"tail,hybrid"``,
        ``"0.1,0.2,0.3"``; SI units. Fields not given keep their defaults."""
        hints = typing.get_type_hints(self.options)
        names = {f.name for f in dataclasses.fields(self.options) if f.init}
        values = {}
        for key, text in assignments.items():
            if key not in names:
                raise InvalidParameterError("option", key, f"one of {sorted(names)} "
                                            f"(options of scenario {self.name!r})")
            parse = _parser(hints[key])
            if parse is None:
                raise InvalidParameterError(key, text, "set from Python, not from text")
            try:
                values[key] = parse(text)
            except ValueError:
                raise InvalidParameterError(key, text, f"of type {hints[key]}") from None
        return self.options(**values)


def _scalar_parser(tp: Any) -> Callable[[str], Any] | None:
    return (lambda text: tp(text.strip())) if tp in (int, float, str) else None


def _parser(tp: Any) -> Callable[[str], Any] | None:
    """Text -> value for ``int``, ``float``, ``str`` or a tuple (sequence) of one of them, its
    items comma-separated; None for any other type (a model, a union with None)."""
    if typing.get_origin(tp) in (tuple, collections.abc.Sequence):
        kinds = {a for a in typing.get_args(tp) if a is not Ellipsis}
        item = _scalar_parser(kinds.pop()) if len(kinds) == 1 else None
        if item is None:
            return None
        return lambda text: tuple(item(v) for v in text.split(",") if v.strip())
    return _scalar_parser(tp)


_REGISTRY: dict[str, Scenario[Any]] = {}
_LOADED: list[bool] = []


def _load() -> dict[str, Scenario[Any]]:
    """The registry, every module of :mod:`reorient.scenarios` imported first (once): each
    registers its scenarios as it is imported."""
    if not _LOADED:
        _LOADED.append(True)
        import reorient.scenarios as package

        for module in pkgutil.iter_modules(package.__path__):
            if not module.name.startswith("_"):
                importlib.import_module(f"{package.__name__}.{module.name}")
    return _REGISTRY


class _Scenarios(Mapping[str, Scenario[Any]]):
    """Every registered scenario by name, read-only, loaded on first use (:func:`_load`)."""

    def __getitem__(self, name: str) -> Scenario[Any]:
        return _load()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(_load())

    def __len__(self) -> int:
        return len(_load())

    def __repr__(self) -> str:
        return f"SCENARIOS({sorted(_load())})"


#: every registered scenario by name (read-only)
SCENARIOS: Mapping[str, Scenario[Any]] = _Scenarios()


def step_count(option: str, value: float, seconds: float, dt: float) -> int:
    """``ceil(seconds / dt)``, the steps of a run of ``seconds`` at step ``dt``, or a typed
    error naming ``option`` (whose ``value`` makes it) when it is not finite; a step
    ``dt <= 0`` is an error naming ``dt``."""
    label("option", option)
    value, seconds, dt = real("value", value), real("seconds", seconds), real("dt", dt)
    if not dt > 0.0:
        raise InvalidParameterError("dt", dt, "> 0")
    ratio = seconds / dt
    if not math.isfinite(ratio):
        raise InvalidParameterError(option, value, f"small enough that the run takes a finite "
                                    f"number of steps of dt = {dt:g} s")
    return math.ceil(ratio)


def register(name: str, options: type[O], description: str, *, steps: Callable[[O], int],
             schema: Schema | None = None, controllers: tuple[str, ...] = (),
             angles: collections.abc.Iterable[str] = (), robots: tuple[str, ...] = ()
             ) -> Callable[[Callable[[O], R]], Callable[[O], R]]:
    """Decorator: register ``runner(options) -> Result`` as scenario ``name``; the keywords
    are the fields of :class:`Scenario` (``steps`` is required)."""
    if not (dataclasses.is_dataclass(options) and isinstance(options, type)):
        raise InvalidParameterError("options", options, "a dataclass type")
    if "\n" in description or not description:
        raise InvalidParameterError("description", description, "one line of text")
    if not callable(steps):
        raise InvalidParameterError("steps", steps, "a function options -> integrator steps")
    fields = {f.name for f in dataclasses.fields(options)}
    unknown = sorted(set(angles) - fields)
    if unknown:
        raise InvalidParameterError("angles", unknown, f"options of {options.__name__}")

    kind = options  # the wrapper's argument takes the runner's name, ``options``

    def add(runner: Callable[[O], R]) -> Callable[[O], R]:
        if name in _REGISTRY:
            raise InvalidParameterError("name", name, "a scenario name not yet registered")

        @functools.wraps(runner)
        def checked(options: O) -> R:  # called directly too: the options' kind checked here
            instance("options", options, kind)
            return runner(options)

        _REGISTRY[name] = Scenario(name, checked, kind, description, steps, schema,
                                   tuple(controllers), frozenset(angles), tuple(robots))
        return checked

    return add


def scenario(name: str) -> Scenario[Any]:
    """The registered scenario ``name``."""
    try:
        return _load()[name]
    except (KeyError, TypeError):  # unknown, or not a name at all (unhashable)
        raise InvalidParameterError("scenario", name, f"one of {tuple(_REGISTRY)}") from None


def run(name: str, options: Any = None, /, **overrides: Any) -> Result:
    """Run scenario ``name`` (:meth:`Scenario.run`)."""
    return scenario(name).run(options, **overrides)


__all__ = ["OPTION_TABLES", "SCENARIOS", "Scenario", "Schema", "register", "run", "scenario",
           "step_count"]

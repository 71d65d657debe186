"""The one registry of runnable scenarios: name -> runner, options dataclass, description.

Each scenario module registers its runner with :func:`register`; the runner takes one frozen
options dataclass (the single source of the scenario's defaults) and returns a
:class:`~reorient.results.Result`. The CLI lists and runs scenarios from :data:`SCENARIOS`
only::

    from reorient.scenarios import run, scenario
    result = run("fall", height=0.5)           # FallOptions(height=0.5)
    scenario("fall").options                    # FallOptions
"""

from __future__ import annotations

import collections.abc
import dataclasses
import functools
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Generic, TypeVar

from reorient._validate import instance
from reorient.errors import InvalidParameterError
from reorient.results import Result

O = TypeVar("O")
R = TypeVar("R", bound=Result)


@dataclass(frozen=True)
class Scenario(Generic[O]):
    """A registered scenario: ``runner(options) -> Result`` with ``options`` an instance of
    the dataclass :attr:`options`; :attr:`description` is one line."""

    name: str
    runner: Callable[[O], Result]
    options: type[O]
    description: str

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
#: every registered scenario by name (read-only)
SCENARIOS: Mapping[str, Scenario[Any]] = MappingProxyType(_REGISTRY)


def register(name: str, options: type[O], description: str
             ) -> Callable[[Callable[[O], R]], Callable[[O], R]]:
    """Decorator: register ``runner(options) -> Result`` as scenario ``name``."""
    if not (dataclasses.is_dataclass(options) and isinstance(options, type)):
        raise InvalidParameterError("options", options, "a dataclass type")
    if "\n" in description or not description:
        raise InvalidParameterError("description", description, "one line of text")

    kind = options  # the wrapper's argument takes the runner's name, ``options``

    def add(runner: Callable[[O], R]) -> Callable[[O], R]:
        if name in _REGISTRY:
            raise InvalidParameterError("name", name, "a scenario name not yet registered")

        @functools.wraps(runner)
        def checked(options: O) -> R:  # called directly too: the options' kind checked here
            instance("options", options, kind)
            return runner(options)

        _REGISTRY[name] = Scenario(name, checked, kind, description)
        return checked

    return add


def scenario(name: str) -> Scenario[Any]:
    """The registered scenario ``name``."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):  # unknown, or not a name at all (unhashable)
        raise InvalidParameterError("scenario", name, f"one of {tuple(_REGISTRY)}") from None


def run(name: str, options: Any = None, /, **overrides: Any) -> Result:
    """Run scenario ``name`` (:meth:`Scenario.run`)."""
    return scenario(name).run(options, **overrides)


__all__ = ["SCENARIOS", "Scenario", "register", "run", "scenario"]

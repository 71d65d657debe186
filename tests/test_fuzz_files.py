"""Mutated scenario files (issue 26): every number of every built-in scenario file replaced by
a bad or extreme value, through ``--set`` as a user would, is read (:func:`loads`: parsed,
built, its steps counted) to a typed error that names the key, or accepted. Counted, like
:mod:`fuzz_walk`: ``named`` (the error's field is the key), ``wrong`` (another key),
``untyped`` (any other exception) and ``ok`` (accepted: the values a run then judges)."""

from __future__ import annotations

import collections
import tomllib
import warnings

import pytest

from reorient.errors import ReorientError
from reorient.scenarios.files import BUILTIN_DIR, loads

#: untyped findings left: "file key = value" -> where (none: FallOptions' round() of an infinite
#: control_period / dt, the last one, is checked finite first)
KNOWN: dict[str, str] = {}
#: values put in place of a number, as TOML text
BAD = ("1e308", "-1e308", "0", "-1", "1e-308", "nan", "inf", '"abc"', "true", "[1.0, 2.0]")


def _numbers(table: dict, path: str = "") -> list[str]:
    keys = []
    for k, v in table.items():
        key = f"{path}.{k}" if path else k
        if isinstance(v, dict):
            keys += _numbers(v, key)
        elif isinstance(v, int | float) and not isinstance(v, bool):
            keys.append(key)
    return keys


def _judge(text: str, key: str, value: str) -> str:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loads(text, base=BUILTIN_DIR, settings={key: value})
    except ReorientError as exc:
        field = str(getattr(exc, "field", ""))
        return "named" if field == key or field.startswith(f"{key}[") else "wrong"
    except Exception as exc:
        return f"untyped {type(exc).__name__}: {exc}"[:160]
    return "ok"


@pytest.mark.parametrize("path", sorted(BUILTIN_DIR.glob("*.toml")), ids=lambda p: p.stem)
def test_every_number_of_a_scenario_file_mutated_is_typed_or_accepted(path):
    text = path.read_text()
    keys = _numbers(tomllib.loads(text))
    assert keys, "a scenario file with no numbers"
    counts: collections.Counter = collections.Counter()
    untyped = []
    for key in keys:
        for value in BAD:
            verdict = _judge(text, key, value)
            counts[verdict.split(" ")[0]] += 1
            if verdict.startswith("untyped") and f"{path.stem} {key} = {value}" not in KNOWN:
                untyped.append(f"{key} = {value}: {verdict}")
    print(f"{path.stem}: {sum(counts.values())} inputs, {dict(counts)}")
    assert not untyped, "\n".join(untyped[:10])
    # a value of the wrong kind or a NaN is never accepted
    for key in keys:
        for value in ('"abc"', "true", "nan"):
            assert _judge(text, key, value) != "ok", (key, value)

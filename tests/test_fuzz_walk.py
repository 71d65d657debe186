"""The whole public API, found by walking the package, fuzzed (issue 26; :mod:`fuzz_walk`).

Every public class and function of every public module is found (not listed), given a valid
call built from its signature, and called with one argument replaced by a bad value of that
argument's kind. A bad value must give a typed error naming the argument (``named``); the
other outcomes (``wrong`` field, ``untyped``, ``silent``) are counted per target and may not
exceed what :data:`ALLOWANCE` records (the findings this change leaves, by target): a target
that does worse, or a new target with any untyped or silent input, fails. ``tools/fuzz_counts.py
--walk`` prints the counts per package with a bigger budget and rewrites the allowance with
``--write-allowance``.
"""

from __future__ import annotations

import json
from pathlib import Path

import fuzz_walk

ALLOWANCE = Path(__file__).with_name("fuzz_allowance.json")
#: hypothesis examples per target in the suite
EXAMPLES = 8
#: a valid call slower than this (s) is left to tools/fuzz_counts.py
BASELINE_TIMEOUT = 1.0


def test_every_public_callable_is_found_and_sorted():
    found, excluded = fuzz_walk.discover()
    names = {name for _, name, _ in found}
    assert len(names) == len(found) > 300
    # one of each sort, from modules no list names: a function, a class, a nested package's
    for name in ("reorient.sim.core.simulate", "reorient.models.planar.PlanarTwoBody",
                 "reorient.sweep.spec.SweepSpec", "reorient.control.attitude.QPController",
                 "reorient.files.file_stem"):
        assert name in names, name
    assert ("reorient.errors.InvalidParameterError", "an exception") in excluded
    assert {m.__name__ for m in fuzz_walk.modules()} >= {"reorient.models.contracts", "reorient.sim.hold"}


def test_bad_inputs_do_no_worse_than_the_allowance():
    walked, _ = fuzz_walk.walk(BASELINE_TIMEOUT)
    failures: dict[str, list[str]] = {}
    counts = fuzz_walk.fuzz(walked, EXAMPLES, fuzz_walk.FAST, failures)
    assert len(counts) > 100, "too few targets were fuzzed"
    allowance = json.loads(ALLOWANCE.read_text())
    worse = []
    for name, c in counts.items():
        bad = c["untyped"] + c["silent"]
        if bad > allowance.get(name, 0):
            worse.append(f"{name}: {bad} untyped/silent (allowed {allowance.get(name, 0)}): "
                         + "; ".join(failures.get(name, [])[:3]))
    assert not worse, "\n".join(worse)

"""Fuzz the public API (issue 14): every bad input gets a typed error or a valid result.

One test per public callable of :mod:`fuzz_api` (constructors and functions of ``reorient``,
``reorient.models``, ``reorient.analysis``, ``reorient.design``, ``reorient.motor``,
``reorient.robot`` parts, the ``reorient.control`` constructors and ``simulate``): hypothesis
replaces one argument of a valid call by a bad value of that argument's kind (strings,
``None``, bools, complex numbers, lists and arrays where a scalar belongs, NaN and
infinities, negative, zero, huge and tiny numbers, wrong shapes). A call must raise a
:class:`~reorient.errors.ReorientError`, or succeed with a finite, valid result when the value
is merely extreme; an untyped exception, a hang (per-call alarm), a blown memory cap or a
silently accepted value fails. ``tools/fuzz_counts.py`` runs the same harness with a bigger
budget and prints the counts per package.

Targets whose remaining findings live in modules outside this change are marked ``xfail``
with the finding (:data:`KNOWN`); the mark goes when the module validates.
"""

from __future__ import annotations

import warnings

import pytest
from hypothesis import HealthCheck, given, settings

import fuzz_api

#: examples per target (scaled by the target's budget): ~4,000 calls, ~15 s on an idle core
EXAMPLES = 60

#: findings in modules this change does not own (control/, sim/): target -> what is left
KNOWN: dict[str, str] = {}


def _param(target: fuzz_api.Target):
    key = f"{target.package}.{target.name}"
    marks = [pytest.mark.xfail(reason=KNOWN[key], strict=False)] if key in KNOWN else []
    return pytest.param(target, id=key, marks=marks)


@pytest.mark.parametrize("target", [_param(t) for t in fuzz_api.TARGETS])
def test_bad_input_is_typed_error_or_valid_result(target: fuzz_api.Target) -> None:
    fn, args = target.get()
    # the valid call itself succeeds with a valid result (else every verdict below is vacuous)
    with fuzz_api.guarded(target.timeout):
        result = fn(**{k: a.value for k, a in args.items()})
    assert fuzz_api.invalid_result(result) is None

    @settings(max_examples=max(5, int(EXAMPLES * target.budget)), deadline=None, database=None,
              derandomize=True, suppress_health_check=list(HealthCheck))
    @given(fuzz_api.inputs(target))
    def probe(case: tuple[str, str, object]) -> None:
        arg, tag, value = case
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = fuzz_api.classify(target, arg, tag, value)
        assert out.verdict in ("typed", "ok"), (
            f"{target.name}({arg}={value!r:.80}) [{tag}]: {out.verdict}: {out.detail}")

    probe()


def test_harness_catches_untyped_silent_and_hang() -> None:
    """The verdicts themselves, on stand-in callables: an untyped error, a value stored raw,
    a NaN result and a hang are each caught; a typed error and a valid result pass."""
    import math
    import time
    from dataclasses import dataclass

    from reorient.errors import InvalidParameterError

    @dataclass(frozen=True)
    class Raw:
        mass: float

    def typed(x: object) -> float:
        raise InvalidParameterError("x", x, "a number")

    def untyped(x: object) -> float:
        return float(x) + 1.0  # type: ignore[arg-type]

    def sleepy(x: object) -> float:
        time.sleep(5.0)
        return 1.0

    def make(fn):
        return fuzz_api.Target("test", fn.__name__, lambda: (fn, {"x": fuzz_api.Arg(1.0)}))

    assert fuzz_api.classify(make(typed), "x", "str", "a").verdict == "typed"
    assert fuzz_api.classify(make(untyped), "x", "str", "a").verdict == "untyped"
    assert fuzz_api.classify(make(untyped), "x", "str", "2").verdict == "silent"
    assert fuzz_api.classify(make(untyped), "x", "neg", -3.0).verdict == "ok"
    assert fuzz_api.classify(make(untyped), "x", "huge", math.inf).verdict == "silent"
    assert fuzz_api.classify(make(sleepy), "x", "neg", -1.0, timeout=0.2).verdict == "untyped"
    raw = fuzz_api.Target("test", "Raw", lambda: (Raw, {"mass": fuzz_api.Arg(1.0)}))
    assert fuzz_api.classify(raw, "mass", "real", 2.0).verdict == "ok"
    assert "holds str" in fuzz_api.classify(raw, "mass", "edge_list", "2").detail


def test_a_result_built_on_a_failed_run_is_not_a_valid_result():
    # issue 26: the harness accepted any result holding a FAILED run; now only the bare run
    # (simulate's trajectory, its status saying it failed) passes, never a result built on it
    import dataclasses

    import numpy as np

    from reorient import simulate
    from reorient.models.presets import machairas_quadruped
    from reorient.sim import Status

    ok = simulate(machairas_quadruped(), lambda t, x: 0.01, np.zeros(4), 0.02)
    assert fuzz_api.invalid_result(ok) is None
    failed = simulate(machairas_quadruped(), lambda t, x: 1e300 if t > 0.005 else 0.0, np.zeros(4), 0.02)
    assert failed.status is Status.FAILED and fuzz_api.invalid_result(failed) is None

    @dataclasses.dataclass(frozen=True)
    class Summary:
        final_error: float
        trajectory: object

    assert fuzz_api.invalid_result(Summary(0.0, ok)) is None
    assert fuzz_api.invalid_result(Summary(0.0, failed)).startswith("trajectory: a FAILED run")
    assert fuzz_api.invalid_result([failed]).startswith("a FAILED run")

"""Fuzz the public API with a bigger budget and print counts per package (issue 14).

    .venv/bin/python tools/fuzz_counts.py [--examples N] [--details]

Inputs tried, and how they ended: ``typed`` (a ReorientError), ``ok`` (an edge value accepted
with a valid result), ``untyped`` (another exception, a hang, a blown memory cap), ``silent`` (a
bad value accepted, or a non-finite / raw result). The targets and the verdicts are
``tests/fuzz_api.py``; set ``PYTHONPATH`` to measure another tree (targets it lacks are
listed as skipped).
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from hypothesis import HealthCheck, given, settings

import fuzz_api

VERDICTS = ("typed", "ok", "untyped", "silent")


def _prober(target, counts, failures):
    """One fuzz call of ``target`` per example, counted once per distinct input."""
    seen: set[tuple[str, str, str]] = set()

    def probe(case: tuple[str, str, object]) -> None:
        arg, tag, value = case
        key = (arg, tag, repr(value)[:80])
        if key in seen:
            return
        seen.add(key)
        out = fuzz_api.classify(target, arg, tag, value)
        counts[target.package][out.verdict] += 1
        if out.verdict in ("untyped", "silent"):
            failures[f"{target.package}.{target.name}"][
                f"{out.verdict} {arg}={tag}: {out.detail[:110]}"] += 1

    return probe


def run(examples: int, details: bool) -> int:
    counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    failures: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    skipped = []
    t0 = time.perf_counter()
    for target in fuzz_api.TARGETS:
        try:
            target.get()
        except Exception as e:
            skipped.append(f"{target.package}.{target.name} ({type(e).__name__})")
            continue
        probe = _prober(target, counts, failures)
        probe = settings(max_examples=max(5, int(examples * target.budget)), deadline=None, database=None,
                         derandomize=True, suppress_health_check=list(HealthCheck))(
            given(fuzz_api.inputs(target))(probe))
        probe()
    width = max(len(p) for p in counts) + 2
    print(f"{'package':<{width}}{'tried':>7}" + "".join(f"{v:>9}" for v in VERDICTS))
    total: collections.Counter = collections.Counter()
    for package, c in counts.items():
        total.update(c)
        print(f"{package:<{width}}{sum(c.values()):>7}" + "".join(f"{c[v]:>9}" for v in VERDICTS))
    print(f"{'total':<{width}}{sum(total.values()):>7}" + "".join(f"{total[v]:>9}" for v in VERDICTS))
    print(f"targets: {len(fuzz_api.TARGETS) - len(skipped)} run, {len(skipped)} skipped; "
          f"{time.perf_counter() - t0:.0f} s")
    for s in skipped:
        print(f"  skipped {s}")
    if details:
        for name, c in failures.items():
            print(f"\n{name}")
            for line, n in c.most_common(12):
                print(f"  {n:3d} x {line}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=150, help="examples per target (scaled by its budget)")
    ap.add_argument("--details", action="store_true", help="list the failing inputs per target")
    a = ap.parse_args()
    warnings.simplefilter("ignore")  # numpy/scipy warnings of bad inputs: the verdicts count them
    return run(a.examples, a.details)


if __name__ == "__main__":
    raise SystemExit(main())

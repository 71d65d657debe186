"""Fuzz the public API with a bigger budget and print counts per package (issues 14, 26).

    .venv/bin/python tools/fuzz_counts.py [--examples N] [--details]
    .venv/bin/python tools/fuzz_counts.py --walk [--examples N] [--all] [--details] [--write-allowance]

``--walk`` fuzzes every public callable found by walking the package (``tests/fuzz_walk.py``)
and counts ``named`` (a typed error naming the argument), ``wrong`` (a typed error naming
another field), ``untyped``, ``silent`` and ``ok`` (an edge value with a valid result) per
package; ``--all`` includes the targets whose valid call is slow; ``--write-allowance``
rewrites ``tests/fuzz_allowance.json`` (what ``tests/test_fuzz_walk.py`` holds each target to)
from this run.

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


def run_walk(examples: int, every: bool, details: bool, write: bool) -> int:
    import json

    import fuzz_walk

    t0 = time.perf_counter()
    walked, excluded = fuzz_walk.walk(None if every else 1.0)
    failures: dict[str, list[str]] = {}
    # every target whose valid call finished within the walk's alarm: a superset of what the suite
    # fuzzes (its FAST targets, which vary with the load), so the allowance covers them all
    counts = fuzz_walk.fuzz(walked, examples, None, failures)
    per: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for name, c in counts.items():
        per[name.split(".")[1] if name.count(".") > 1 else "reorient"].update(c)
    width = max(len(p) for p in per) + 2
    print(f"{'package':<{width}}{'inputs':>7}" + "".join(f"{v:>9}" for v in fuzz_walk.VERDICTS))
    total: collections.Counter = collections.Counter()
    for package, c in sorted(per.items()):
        total.update(c)
        print(f"{package:<{width}}{sum(c.values()):>7}" + "".join(f"{c[v]:>9}" for v in fuzz_walk.VERDICTS))
    print(f"{'total':<{width}}{sum(total.values()):>7}"
          + "".join(f"{total[v]:>9}" for v in fuzz_walk.VERDICTS))
    bad = sum(total.values()) - total["ok"]
    print(f"bad inputs (ok edges excluded): {bad}, named {total['named'] / max(bad, 1):.1%}")
    unbuilt = [w for w in walked if w.target is None and w.why != "slow"]
    slow = [w for w in walked if w.why == "slow" or (w.target is not None and w.name not in counts)]
    print(f"callables found: {len(walked)} ({len(excluded)} classes not callables to fuzz); fuzzed "
          f"{len(counts)}, slow {len(slow)}, no valid call built {len(unbuilt)}; "
          f"{time.perf_counter() - t0:.0f} s")
    if details:
        for w in unbuilt:
            print(f"  unbuilt {w.name}: {w.why}")
        for name, lines in failures.items():
            print(f"\n{name}")
            for line, n in collections.Counter(lines).most_common(8):
                print(f"  {n:3d} x {line}")
    if write:
        path = Path(__file__).resolve().parents[1] / "tests" / "fuzz_allowance.json"
        allowance = {n: c["untyped"] + c["silent"] for n, c in sorted(counts.items())
                     if c["untyped"] + c["silent"]}
        path.write_text(json.dumps(allowance, indent=1, sort_keys=True) + "\n")
        print(f"wrote {path} ({len(allowance)} targets with findings)")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=150, help="examples per target (scaled by its budget)")
    ap.add_argument("--details", action="store_true", help="list the failing inputs per target")
    ap.add_argument("--walk", action="store_true", help="every public callable found by walking")
    ap.add_argument("--all", action="store_true", help="with --walk: the slow targets too")
    ap.add_argument("--write-allowance", action="store_true",
                    help="with --walk: rewrite tests/fuzz_allowance.json from this run")
    a = ap.parse_args()
    warnings.simplefilter("ignore")  # numpy/scipy warnings of bad inputs: the verdicts count them
    if a.walk:
        return run_walk(a.examples, a.all, a.details, a.write_allowance)
    return run(a.examples, a.details)


if __name__ == "__main__":
    raise SystemExit(main())

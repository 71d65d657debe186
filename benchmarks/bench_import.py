"""Start-up: the median wall time of ``import reorient`` in a fresh interpreter.

Each sample is a new ``python -c ...`` process (a warm OS file cache, no warm interpreter), so
the figure is what a user waits for. Peers measured in the same run: the bare interpreter
(``pass``, the floor) and ``import numpy`` (the cheapest scientific import). Also timed: the
names a first script reaches for (``simulate``, ``PlanarTwoBody``), the CLI module and
``reorient --help`` itself (its target is 0.3 s too: it imports no scenario, numba, Pinocchio
or MuJoCo). The self time of ``import reorient`` (interpreter start-up subtracted) is reported
next to the 0.3 s target. To time another tree in the same way (the before of a change), run
the benchmark with ``PYTHONPATH=<that tree>/src``: the processes inherit it.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

#: fresh processes per statement
REPEATS = 9
#: the start-up budget of ``import reorient`` (s), interpreter start-up included
TARGET = 0.3
STATEMENTS = {
    "python (pass)": "pass",
    "import numpy": "import numpy",
    "import reorient": "import reorient",
    "from reorient import simulate, PlanarTwoBody": "from reorient import simulate, PlanarTwoBody",
    "import reorient.cli": "import reorient.cli",
    "reorient --help": "import sys; sys.argv = ['reorient', '--help']; from reorient.cli import main; "
                       "import contextlib, io; f = io.StringIO(); "
                       "contextlib.redirect_stdout(f).__enter__(); main()",
}


def process_time(statement: str, repeats: int = REPEATS) -> float:
    """Median wall time (s) of ``python -c statement`` over ``repeats`` fresh processes."""
    subprocess.run([sys.executable, "-c", statement], check=True)  # warm the file cache
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", statement], check=True)
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def main() -> None:
    times = {label: process_time(stmt) for label, stmt in STATEMENTS.items()}
    floor = times["python (pass)"]
    for label, t in times.items():
        print(f"{label:<46} {t * 1e3:7.1f} ms (median of {REPEATS} processes), "
              f"{(t - floor) * 1e3:7.1f} ms above the bare interpreter")
    ours = times["import reorient"]
    print(f"  ratios: import reorient / import numpy = {ours / times['import numpy']:.2f}x; "
          f"import reorient {ours:.3f} s against the {TARGET} s target: "
          f"{'met' if ours <= TARGET else 'MISSED'}; reorient --help {times['reorient --help']:.3f} s "
          f"against the {TARGET} s target: {'met' if times['reorient --help'] <= TARGET else 'MISSED'}")


if __name__ == "__main__":
    main()

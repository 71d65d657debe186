"""The table of every ``example-robot-data`` URDF falling (issue 21's closing note).

    PYTHONPATH=src python tools/robot_table.py [OUT.md]

For each file of ``tests/example_robots.py``: loaded (with how many description warnings) or
refused for a stated reason; a default fall (1 m, RK4 at the robot's default step, the QP with
every group, the robot's picked groups and URDF motors) with ``validate=True``; its status and
step, touchdown error (the norm of roll and pitch at touchdown, from level), the attitude
difference to its MuJoCo twin from the description's writer, and to MuJoCo's own import of the
raw file (or why that did not run).
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from example_robots import case, files
from reorient.robot import DescriptionWarning
from reorient.scenarios.fall import fall_setup


def row(path: Path) -> str:
    c = case(path)
    if c.spec is None:
        return f"| {c.name} | refused | {c.refusal} | | | | | |"
    t0 = time.perf_counter()
    load = f"loads ({c.warnings} warnings)" if c.warnings else "loads"
    groups = ", ".join(g.name for g in c.spec.appendages) + (" (user motor)" if c.user_motor else "")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        try:
            setup = fall_setup(c.spec, configurations=("all",), validate=True)
            run = setup.run("all")
        except Exception as exc:  # a finding for the table, not a crash of the tool
            return (f"| {c.name} | {load} | | {groups} | fall raised {type(exc).__name__}: "
                    f"{str(exc)[:120]} | | | |")
    err = math.degrees(float(np.hypot(*run.touchdown_error[1:])))
    mj = "" if run.mujoco_difference is None else f"{math.degrees(run.mujoco_difference):.2g}"
    raw = (f"{math.degrees(run.raw_difference):.2g}" if run.raw_difference is not None
           else "MuJoCo refuses the file: " + run.raw_note.split("(Error: ")[-1].rstrip(")")[:80])
    step = f"{setup.dt * 1e3:g} ms"
    print(f"  ({time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)
    return (f"| {c.name} | {load} | | {groups} | {run.trajectory.status.name} ({step}) | {err:.3g} "
            f"| {mj} | {raw} |")


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else None
    lines = ["| URDF | load | refusal reason | groups | status (step) | touchdown error (deg) "
             "| engine vs MuJoCo (deg) | vs raw-file MuJoCo (deg) |",
             "|---|---|---|---|---|---|---|---|"]
    for path in files():
        lines.append(row(path))
        print(lines[-1], flush=True)
    if out is not None:
        head = out.read_text().split("| URDF |")[0] if out.exists() else ""
        out.write_text(head + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

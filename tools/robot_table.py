"""The table of every ``example-robot-data`` URDF falling (issue 21's closing note).

    PYTHONPATH=src python tools/robot_table.py [OUT.md]

For each file of ``tests/example_robots.py``: loaded (with how many description warnings) or
refused for a stated reason; a default fall (1 m, RK4 1 ms, the QP with every group, the robot's
picked groups and URDF motors) with ``validate=True``; its status, touchdown error (the norm of
roll and pitch at touchdown), the attitude difference to its MuJoCo twin from the description's
writer, and to MuJoCo's own import of the raw file (or why that did not run).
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
from reorient.scenarios import falling


def row(path: Path) -> str:
    c = case(path)
    if c.spec is None:
        return f"| {c.name} | refused | {c.refusal} | | | | |"
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        try:
            result = falling(c.spec, configurations=("all",), validate=True, dt=c.dt)
        except Exception as exc:  # a finding for the table, not a crash of the tool
            return f"| {c.name} | loads | fall raised {type(exc).__name__}: {str(exc)[:120]} | | | | |"
    run = result.run("all")
    err = math.degrees(float(np.hypot(*run.touchdown_error[1:])))
    mj = "" if run.mujoco_difference is None else f"{math.degrees(run.mujoco_difference):.2g}"
    raw = (f"{math.degrees(run.raw_difference):.2g}" if run.raw_difference is not None
           else "MuJoCo refuses the file: " + run.raw_note.split("(Error: ")[-1].rstrip(")")[:80])
    groups = ", ".join(g.name for g in c.spec.appendages) + (" (user motor)" if c.user_motor else "")
    load = f"loads ({c.warnings} warnings)" if c.warnings else "loads"
    step = "" if c.dt == 1e-3 else f" (dt {c.dt * 1e3:g} ms)"
    return (f"| {c.name} | {load} | {groups} | {run.trajectory.status.name}{step} | {err:.3g} | {mj} |"
            f" {raw} | {time.perf_counter() - t0:.1f} s")


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else None
    lines = ["| URDF | load | groups / refusal | status | touchdown error (deg) | engine vs MuJoCo "
             "(deg) | vs raw-file MuJoCo (deg) |", "|---|---|---|---|---|---|---|"]
    for path in files():
        lines.append(row(path))
        print(lines[-1], flush=True)
    if out is not None:
        out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

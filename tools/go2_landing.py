"""Go2 (example-robot-data, URDF ranges and motors) landing with the per-step QP and with
plan-and-track: the issue-23 release (3 m, roll 90 deg) in our engine and in MuJoCo, and a
coarse landing envelope over release roll x pitch at 1 m and 3 m (each release flown with
reorient.scenarios.falling, dt = 1/3000 s, the step at which Go2's falls meet the drift
guard). Usage: PYTHONPATH=src python tools/go2_landing.py [ROLL_STEPS PITCH_STEPS [HEIGHT ...]]"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.test_fall_any_robot import go2

from reorient.scenarios import falling

DT = 1 / 3000


def main() -> None:
    robot = go2()
    n_roll, n_pitch = (int(a) for a in sys.argv[1:3]) if len(sys.argv) > 2 else (5, 3)
    for controller in ("qp", "plan"):
        start = time.perf_counter()
        r = falling(robot, height=3.0, initial_attitude=(0.0, 0.0, math.pi / 2),
                    configurations=("all",), controller=controller, dt=DT, validate=True)
        run = r.runs[0]
        print(f"3 m, roll 90 deg, {controller}: {r.verdict.line()}; MuJoCo "
              f"{math.degrees(run.mujoco_difference):.2g} deg, raw URDF "
              f"{math.degrees(run.raw_difference):.2g} deg from ours; "
              f"{time.perf_counter() - start:.1f} s", flush=True)
    rolls = np.linspace(-180.0, 180.0, n_roll)
    pitches = np.linspace(-90.0, 90.0, n_pitch)
    for height in [float(h) for h in sys.argv[3:]] or (1.0, 3.0):
        for controller in ("qp", "plan"):
            start = time.perf_counter()
            landed, unreachable = [], 0
            for pitch in pitches:
                for roll in rolls:
                    r = falling(robot, height=height, configurations=("all",), dt=DT,
                                initial_attitude=(0.0, math.radians(pitch), math.radians(roll)),
                                controller=controller)
                    landed.append(r.verdict.met)
                    rep = r.runs[0].landing
                    unreachable += rep is not None and not rep.reachable
            grid = np.array(landed).reshape(len(pitches), len(rolls))
            print(f"envelope {height:g} m, {controller}: {int(grid.sum())} of {grid.size} landed "
                  f"({grid.mean():.0%}); plan unreachable at release {unreachable}; "
                  f"{time.perf_counter() - start:.0f} s", flush=True)
            for p, row in zip(pitches, grid, strict=True):
                print(f"  pitch {p:+6.1f}: " + " ".join("#" if v else "." for v in row))


if __name__ == "__main__":
    main()

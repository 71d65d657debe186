"""Run the design sweep of design_sweep.toml (tail mass x gear ratio of the tailed robot) and
pick the lightest tail that makes the turn within 0.01 deg, with its least peak power.

Run: ``python examples/design_sweep.py`` (the same as ``reorient sweep
examples/design_sweep.toml --out DIR``, then reading DIR with pandas).
"""

import math
import tempfile
from pathlib import Path

import pandas as pd

from reorient.sweep import SweepSpec, run_sweep

spec = SweepSpec.load(Path(__file__).with_name("design_sweep.toml"))
with tempfile.TemporaryDirectory() as out:
    run_sweep(spec, out, figure=False)
    rows = pd.read_parquet(out).sort_values("point")

rows["final error (deg)"] = rows["final_error"].map(math.degrees)
print(rows[["model.appendage_mass", "motor.gear_ratio", "final error (deg)", "peak_torque",
            "peak_power"]].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
good = rows[rows["final error (deg)"].abs() < 0.01]
best = good.sort_values(["model.appendage_mass", "peak_power"]).iloc[0]
print(f"lightest tail within 0.01 deg: {best['model.appendage_mass']:g} kg at gear ratio "
      f"{best['motor.gear_ratio']:g}, peak power {best['peak_power']:.4g} W")

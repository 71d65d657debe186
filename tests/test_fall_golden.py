"""The default fall's table (reorient.falling(): the hybrid robot from 1 m, tail only, wheels only,
both) against the table main's compiled fall produced before the composed loop replaced it
(tests/golden/fall_table.csv, written by commit 78d5189's code with %.17g): a refactor of the
compiled path that changes a digit of the fall shows here. The momentum drift is round-off
itself (1e-12 of kg m^2/s), held to an absolute 1e-14; the other columns to 1e-12 relative (1e-10
absolute, for the entries that are round-off: a wheels-only run's tail torque)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from reorient.scenarios.fall import falling

GOLDEN = Path(__file__).parent / "golden" / "fall_table.csv"


def test_the_default_fall_table_is_the_golden_one():
    want = pd.read_csv(GOLDEN, index_col=0)
    got = falling().table
    assert list(got.index) == list(want.index) and list(got.columns) == list(want.columns)
    drift = "momentum drift (kg m^2/s)"
    rest = [c for c in want.columns if c != drift]
    np.testing.assert_allclose(got[rest].to_numpy(), want[rest].to_numpy(), rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(got[drift].to_numpy(), want[drift].to_numpy(), rtol=0, atol=1e-14)
    steps = [c for c in want.columns if c.endswith("steps")]
    assert (got[steps].to_numpy() == want[steps].to_numpy()).all()

"""Start-up: ``import reorient`` loads no heavy engine; every front-door name still resolves.

Checked in a fresh interpreter (a subprocess), since this test session has imported them all.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("mujoco", "pinocchio", "numba", "matplotlib", "pandas", "scipy")


def _loaded_after(statement: str) -> set[str]:
    code = f"import json, sys\n{statement}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_import_reorient_loads_no_heavy_module():
    loaded = _loaded_after("import reorient")
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}
    assert "numpy" not in loaded


@pytest.mark.parametrize("names", ["PlanarTwoBody, Motor", "HybridTailWheel, WheeledBipedSagittal",
                                   "simulate, Trajectory"])
def test_model_and_simulate_names_load_no_engine(names):
    loaded = {m.split(".")[0] for m in _loaded_after(f"from reorient import {names}")}
    assert not loaded & {"mujoco", "pinocchio", "numba", "matplotlib"}


def test_every_public_name_resolves_to_its_module():
    import importlib

    import reorient

    for name in reorient.__all__:
        value = getattr(reorient, name)
        if name in reorient._LAZY:
            assert value is getattr(importlib.import_module(reorient._LAZY[name]), name)
    assert set(reorient.__all__) <= set(dir(reorient))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        reorient.nope  # noqa: B018

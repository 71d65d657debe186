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


def test_cli_help_loads_no_heavy_module():
    """``reorient --help`` builds every command without importing a scenario (their defaults
    are read when a command runs or shows its own help): no engine, not even numpy."""
    loaded = _loaded_after("from reorient.cli import main\nimport contextlib, io\n"
                           "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
                           "    assert main(['--help']) == 0\n"
                           "assert 'sweep' in out.getvalue() and 'robustness' in out.getvalue()")
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}
    assert "numpy" not in loaded
    assert not {m for m in loaded if m.startswith(("reorient.scenarios.", "reorient.sweep."))}


def test_the_hubs_are_front_door_names_and_load_nothing_heavy():
    import reorient
    from reorient import errors

    hubs = {"RobotSpec", "falling", "run", "design", "ReorientationQP", "rollout_batch"}
    every_error = {n for n, v in vars(errors).items()
                   if isinstance(v, type) and issubclass(v, errors.ReorientError)}
    assert hubs | every_error <= set(reorient.__all__)
    for name in every_error:  # loaded with the package, no lookup
        assert vars(reorient)[name] is getattr(errors, name)
    assert not {m for m in _loaded_after("import reorient") if m.startswith("reorient.")} - {
        "reorient", "reorient.errors"}


def test_design_is_the_sizing_function_whichever_is_imported_first():
    code = ("import reorient.design.gearing, reorient\n"  # the package bound first
            "import numpy as np\n"
            "r = reorient.design(np.radians(10), 0.2, 30.0, 2.0, 0.4, 0.4)\n"
            "from reorient.design.sizing import DesignReport\n"
            "assert isinstance(r, DesignReport)\n"
            "print('ok')")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "ok"


def test_lazy_commands_show_their_own_help_line():
    import click

    from reorient.cli import LAZY_COMMANDS, cli

    ctx = click.Context(cli)
    for name, (_, _, line) in LAZY_COMMANDS.items():
        assert cli.get_command(ctx, name).get_short_help_str(limit=200) == line


def test_every_public_name_resolves_to_its_module():
    import importlib

    import reorient

    for name in reorient.__all__:
        value = getattr(reorient, name)
        if name == "design":  # the hub or the package of the same name, which calls it
            assert callable(value) and reorient.design.__call__ is not None
            continue
        if name in reorient._LAZY:
            assert value is getattr(importlib.import_module(reorient._LAZY[name]), name), name
    assert set(reorient.__all__) <= set(dir(reorient))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        reorient.nope  # noqa: B018

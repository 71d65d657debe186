"""The package's layers hold (tools/check_layers.py, also run by ``make lint``), and the checker
itself finds what it is meant to find on small synthetic packages."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load_checker():
    spec = importlib.util.spec_from_file_location("check_layers", ROOT / "tools" / "check_layers.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


layers = _load_checker()


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    """A package ``reorient`` under ``tmp_path/src`` with the given modules (and every
    ``__init__.py`` on their way)."""
    src = tmp_path / "src"
    for name, text in {"reorient/__init__.py": "", **files}.items():
        path = src / name
        path.parent.mkdir(parents=True, exist_ok=True)
        for parent in path.relative_to(src).parents[:-1]:
            (src / parent / "__init__.py").touch()
        path.write_text(text)
    return src


def _messages(src: Path) -> list[str]:
    return [f"{v.path.relative_to(src)}:{v.line}: {v.message}" for v in layers.check(src)]


def test_the_package_obeys_its_layers() -> None:
    violations = layers.check(ROOT / "src")
    assert not violations, "\n".join(map(str, violations))


def test_every_runner_module_is_found_in_the_package() -> None:
    # the checker sees the real tree: the runners under scenarios/, the CLI importing them
    found = layers.imports(ROOT / "src")
    modules = layers.module_names(ROOT / "src")
    for name in ("fall", "biped", "template_tail", "studies", "demo", "registry"):
        assert f"reorient.scenarios.{name}" in modules
    assert any(i.source == "reorient.cli" and i.target.startswith("reorient.scenarios")
               for i in found)


def test_a_model_importing_analysis_in_a_function_is_caught(tmp_path: Path) -> None:
    src = _package(tmp_path, {
        "reorient/analysis/uses.py": "X = 1\n",
        "reorient/models/body.py": "import math\n\n\ndef f():\n    from reorient.analysis import uses\n"
                                   "    return uses.X\n",
    })
    assert _messages(src) == ["reorient/models/body.py:5: reorient.models.body imports "
                              "reorient.analysis.uses: models may not import analysis"]


def test_matplotlib_outside_plot_and_plotting_from_design_are_caught(tmp_path: Path) -> None:
    src = _package(tmp_path, {
        "reorient/plot/fig.py": "import matplotlib.pyplot as plt\n",
        "reorient/design/size.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                   "    from reorient.plot import fig\n",
        "reorient/sim/run.py": "def g():\n    from matplotlib import pyplot\n",
    })
    assert _messages(src) == [
        "reorient/design/size.py:3: reorient.design.size imports reorient.plot.fig: design may "
        "not import plot",
        "reorient/sim/run.py:2: reorient.sim.run imports matplotlib: only reorient.plot imports "
        "matplotlib",
    ]


def test_a_cycle_through_relative_and_function_level_imports_is_caught(tmp_path: Path) -> None:
    src = _package(tmp_path, {
        "reorient/control/a.py": "from . import b\n",
        "reorient/control/b.py": "def h():\n    from .c import Z\n    return Z\n",
        "reorient/control/c.py": "from reorient.control.a import *\nZ = 0\n",
        "reorient/control/d.py": "from reorient.control import a\n",  # into the cycle, not on it
    })
    assert _messages(src) == [
        "reorient/control/a.py:1: import cycle: reorient.control.a -> reorient.control.b -> "
        "reorient.control.c -> reorient.control.a",
        "reorient/control/b.py:2: import cycle: reorient.control.b -> reorient.control.c -> "
        "reorient.control.a -> reorient.control.b",
        "reorient/control/c.py:1: import cycle: reorient.control.c -> reorient.control.a -> "
        "reorient.control.b -> reorient.control.c",
    ]


def test_a_type_only_back_reference_is_not_a_cycle(tmp_path: Path) -> None:
    # a writer annotating with the type of the module that imports it never imports it
    src = _package(tmp_path, {
        "reorient/robot/spec.py": "from reorient.robot import writer\n",
        "reorient/robot/writer.py": "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n"
                                    "    from reorient.robot.spec import Spec\nelse:\n"
                                    "    from reorient.analysis import oops\n",
        "reorient/analysis/oops.py": "",
    })
    assert _messages(src) == ["reorient/robot/writer.py:6: reorient.robot.writer imports "
                              "reorient.analysis.oops: robot may not import analysis"]


def test_lower_layers_may_not_reach_the_runners_and_stale_imports_fail(tmp_path: Path) -> None:
    src = _package(tmp_path, {
        "reorient/scenarios/fall.py": "from reorient.sim import core\n",
        "reorient/sim/core.py": "def k():\n    from reorient.scenarios.fall import run\n",
        "reorient/cli.py": "from reorient.scenarios import fall\nfrom reorient import name\n\n\n"
                           "def f():\n    from reorient.demo import planar_demo\n",
    })
    msgs = _messages(src)
    assert ("reorient/sim/core.py:2: reorient.sim.core imports reorient.scenarios.fall: sim may "
            "not import scenarios") in msgs
    assert any(m.startswith("reorient/sim/core.py:2: import cycle") for m in msgs)
    # the CLI may import the runners and names of the front door, not a module that is gone
    assert [m for m in msgs if m.startswith("reorient/cli.py")] == [
        "reorient/cli.py:6: reorient.cli imports reorient.demo, which does not exist"]


@pytest.mark.parametrize(("argv_src", "status"), [("clean", 0), ("dirty", 1)])
def test_main_exit_status(tmp_path: Path, capsys, argv_src: str, status: int) -> None:
    body = "X = 1\n" if argv_src == "clean" else "import matplotlib\n"
    src = _package(tmp_path, {"reorient/analysis/x.py": body})
    assert layers.main([str(src)]) == status
    out = capsys.readouterr().out
    assert (out == "") == (status == 0)


def test_the_allow_list_covers_every_package_and_root_module() -> None:
    modules = layers.module_names(ROOT / "src")
    assert {layers.layer(m) for m in modules} <= set(layers.ALLOWED)
    for allowed in layers.ALLOWED.values():
        assert allowed <= set(layers.ALLOWED)  # no rule names a layer that has none


def test_a_new_layer_without_a_rule_fails(tmp_path: Path) -> None:
    src = _package(tmp_path, {"reorient/gadgets/tool.py": "from reorient import errors\n",
                              "reorient/errors.py": ""})
    assert _messages(src) == ["reorient/gadgets/tool.py:1: reorient.gadgets.tool: layer 'gadgets' "
                              "has no rule in ALLOWED (tools/check_layers.py)"]


def test_importlib_strings_and_lazy_tables_are_followed(tmp_path: Path) -> None:
    src = _package(tmp_path, {
        "reorient/scenarios/fall.py": "X = 1\n",
        "reorient/models/lazy.py": "import importlib\n\n\ndef f():\n"
                                   "    return importlib.import_module('reorient.scenarios.fall')\n",
        "reorient/robot/table.py": "_LAZY = {'fall': 'reorient.scenarios.fall'}\n",
        "reorient/control/dunder.py": "def g():\n    return __import__(f'reorient.scenarios.{1}')\n",
    })
    assert _messages(src) == [
        "reorient/control/dunder.py:2: reorient.control.dunder imports reorient.scenarios: control "
        "may not import scenarios",
        "reorient/models/lazy.py:5: reorient.models.lazy imports reorient.scenarios.fall: models may "
        "not import scenarios",
        "reorient/robot/table.py:1: reorient.robot.table imports reorient.scenarios.fall: robot may "
        "not import scenarios",
    ]


def test_the_contracts_sit_below_control_and_sim() -> None:
    found = [i for i in layers.imports(ROOT / "src") if i.target.startswith("reorient.")]
    for low in ("control", "models", "robot", "analysis"):
        assert not [i for i in found if layers.layer(i.source) == low and layers.layer(i.target) == "sim"]
    assert not [i for i in found if layers.layer(i.source) == "models"
                and layers.layer(i.target) == "robot"]

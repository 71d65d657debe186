"""The kernels' disk cache is keyed by the listed kernel modules (reorient._numba): a compiled
kernel freezes the kernels it calls from other files, which numba's own cache check does not see;
the list covers every module that compiles, and numpy-level modules load no numba."""

from __future__ import annotations

import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import reorient._numba as jit

ROOT = Path(jit.__file__).parent


def test_the_cache_folder_is_named_by_the_kernel_sources():
    assert jit.cache_folder().name == f"numba-{jit.source_key()}"
    assert len(jit.source_key()) == 16 and int(jit.source_key(), 16) >= 0


def test_the_key_follows_the_listed_kernel_modules_only(tmp_path, monkeypatch):
    """A listed module's edit gives a fresh folder; an edit anywhere else keeps it."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "sub" / "callee.py").write_text("X = 1\n")
    (pkg / "plain.py").write_text("import numba  # a mention of numba in a module not listed\n")
    monkeypatch.setattr(jit, "_ROOT", pkg)
    monkeypatch.setattr(jit, "KERNEL_MODULES", ("sub/callee.py",))
    before = jit.source_key()
    (pkg / "plain.py").write_text("import numba\nY = 2\n")
    assert jit.source_key() == before
    (pkg / "sub" / "callee.py").write_text("X = 2\n")
    assert jit.source_key() != before


def _package_sources() -> dict[str, str]:
    return {p.relative_to(ROOT).as_posix(): p.read_text() for p in sorted(ROOT.rglob("*.py"))
            if "__pycache__" not in p.parts}


def test_every_module_that_imports_numba_is_a_listed_kernel_module():
    importing = {name for name, text in _package_sources().items()
                 if re.search(r"^\s*(from reorient\._numba import|import numba|from numba)", text,
                              re.MULTILINE)}
    assert importing <= set(jit.KERNEL_MODULES), importing - set(jit.KERNEL_MODULES)
    assert all((ROOT / name).is_file() for name in jit.KERNEL_MODULES)


def test_every_compiled_function_comes_from_a_listed_module():
    """Each numba dispatcher in the package's kernel modules compiles a function of a listed
    module (the planar batch kernel compiles models/planar.py's formulas: listed)."""
    from numba.core.registry import CPUDispatcher

    seen = 0
    for name in jit.KERNEL_MODULES:
        if not name.endswith(".py") or name == "_numba.py":
            continue
        module = importlib.import_module("reorient." + name[:-3].replace("/", ".")
                                         .removesuffix(".__init__"))
        for value in vars(module).values():
            if isinstance(value, CPUDispatcher):
                seen += 1
                source = value.py_func.__module__.removeprefix("reorient.").replace(".", "/")
                assert f"{source}.py" in jit.KERNEL_MODULES or f"{source}/__init__.py" in \
                    jit.KERNEL_MODULES, (name, value.py_func.__qualname__)
    assert seen > 50


@pytest.mark.parametrize("statement", [
    "from reorient.control import Quintic, MotorLimited, BodyPD",
    "import reorient.rotations as r, numpy as np; r.matrix_to_quat(np.eye(3)); "
    "r.rotation_log(r.euler_to_matrix(np.array([0.1, 0.2, 0.3])))",
    "import reorient.models.stops",
])
def test_numpy_level_modules_load_no_numba(statement):
    code = f"import sys\n{statement}\nprint('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split()[-1] == "False"


def test_kernels_compile_into_that_folder_unless_the_user_chose_one(tmp_path):
    code = "import reorient.control.qp, numba; print(numba.config.CACHE_DIR)"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True).stdout.strip()
    assert Path(out).name == f"numba-{jit.source_key()}"
    mine = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          env={**env, "NUMBA_CACHE_DIR": str(tmp_path)}).stdout.strip()
    assert mine == str(tmp_path)

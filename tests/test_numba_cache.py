"""The kernels' disk cache is keyed by every kernel source (reorient._numba): a compiled kernel
freezes the kernels it calls from other files, which numba's own cache check does not see."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import reorient._numba as jit


def test_the_cache_folder_is_named_by_the_kernel_sources():
    folder = jit.cache_folder()
    assert folder.name == f"numba-{jit.source_key()}"
    assert jit.source_key() == jit.source_key()  # deterministic


def test_a_changed_kernel_source_gets_a_fresh_cache_folder(tmp_path, monkeypatch):
    """The key covers every file that uses numba (and constants.py), and nothing else."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "kernel.py").write_text("import numba\n")
    (pkg / "sub" / "callee.py").write_text("from reorient._numba import numba\nX = 1\n")
    (pkg / "plain.py").write_text("Y = 1\n")
    monkeypatch.setattr(jit, "_ROOT", pkg)
    before = jit.source_key()
    (pkg / "plain.py").write_text("Y = 2\n")
    assert jit.source_key() == before
    (pkg / "sub" / "callee.py").write_text("from reorient._numba import numba\nX = 2\n")
    assert jit.source_key() != before


def test_kernels_compile_into_that_folder_unless_the_user_chose_one(tmp_path):
    code = "import reorient.control.qp, numba; print(numba.config.CACHE_DIR)"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True).stdout.strip()
    assert Path(out).name == f"numba-{jit.source_key()}"
    mine = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          env={**env, "NUMBA_CACHE_DIR": str(tmp_path)}).stdout.strip()
    assert mine == str(tmp_path)

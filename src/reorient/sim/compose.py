"""One compiled closed loop, composed from a compiled plant step and a compiled controller step.

:func:`loop` is the loop factory: given a plant step and a controller step
(:class:`~reorient.models.contracts.CompiledStep`, each named by module and function), it
returns the compiled closed loop

    normalise x0;  for each sample k of times:  record x;  if due[k]: status = step(c, t, x, starts, u)
                   record u and the momentum;  advance(p, starts, x, u, h) to the next sample

the loop of :func:`reorient.sim.loop.drive` with the sample-and-hold rule (``due`` from
:func:`reorient.sim.hold.sample_times`); the plant's ``advance`` is its integrator step (the
floating plant's: RK4 written once compiled, :func:`reorient._kernels.scalar.rk4_stage` and
:func:`~reorient._kernels.scalar.rk4_combine`, held to :func:`reorient.sim.integrators.rk4_step`
bit for bit, its steps cut where a stop's contact changes). The loop's body is
:data:`_TEMPLATE`, written once; the factory writes it, with the two steps' imports, as a real
module into a folder named after the numba cache folder (in the system's temporary folder) and
imports it, so numba's disk cache keeps
every composed loop like any other kernel (a closure over other kernels would compile again in
every process). The cache folder is keyed by the kernel modules' sources
(:mod:`reorient._numba`); a step's module must be one of them.

A new controller usable in both loops is one file: its ``__call__(t, x)`` for the Python
loops and a ``compiled_step()`` naming its compiled step
(:mod:`reorient.control.shape_pd` is the example).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path

from reorient.errors import InvalidParameterError

#: the loop's exit code for a state that turned non-finite (a controller's statuses are > 0)
NONFINITE_STATE = -1

_TEMPLATE = '''"""Composed by reorient.sim.compose (generated: do not edit)."""
import numpy as np

from reorient._numba import numba
from {plant_module} import {plant}_advance as advance
from {plant_module} import {plant}_momentum as momentum
from {plant_module} import {plant}_normalize as normalize
from {step_module} import {step} as step


@numba.njit(cache=True)
def loop(p, c, starts, times, due, x0, X, U, H):
    u = np.zeros(U.shape[1])
    h_k = np.empty(H.shape[1])
    x = x0.copy()
    normalize(starts, x)
    T = times.shape[0]
    for k in range(T):
        t = times[k]
        X[k] = x
        if due[k]:
            status = step(c, t, x, starts, u)
            if status != 0:
                return status, k
        U[k] = u
        momentum(p, starts, x, h_k)
        H[k] = h_k
        if k == T - 1:
            break
        if not advance(p, starts, x, u, times[k + 1] - t):
            return {nonfinite}, k + 1
    return 0, T - 1
'''


def _folder() -> Path:
    """Where the composed loops' sources are written: beside the package, never inside it (its
    source tree is read by the docs and the layer check), one folder per cache folder."""
    import os
    import tempfile

    from reorient._numba import numba

    key = Path(numba.config.CACHE_DIR).name
    return Path(tempfile.gettempdir()) / f"reorient-composed-{os.getuid()}" / key


def _name(part: str) -> str:
    if not part.replace("_", "a").replace(".", "a").isalnum():
        raise InvalidParameterError("step", part, "a module path or function name")
    return part


@functools.cache
def loop(plant_module: str, plant: str, step_module: str, step: str) -> Callable[..., tuple[int, int]]:
    """The compiled closed loop of plant ``plant_module.plant_*`` (``_rhs``, ``_momentum``,
    ``_normalize``) under controller step ``step_module.step`` (module docstring):
    ``loop(p, c, starts, times, due, x0, X, U, H) -> (code, k)`` fills the samples ``X``,
    ``U``, ``H`` and returns ``(0, last)`` for a complete run, ``(status, k)`` when the step
    returned ``status`` at sample ``k`` (its state written, not its input), or
    ``(NONFINITE_STATE, k)``."""
    text = _TEMPLATE.format(plant_module=_name(plant_module), plant=_name(plant),
                            step_module=_name(step_module), step=_name(step),
                            nonfinite=NONFINITE_STATE)
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    module = f"reorient_composed_{digest}"
    path = _folder() / f"{module}.py"
    if not path.is_file() or path.read_text(encoding="utf-8") != text:  # unchanged: cache kept
        from reorient.files import atomic_path

        with atomic_path(path) as tmp:
            tmp.write_text(text, encoding="utf-8")
    if module not in sys.modules:
        spec = importlib.util.spec_from_file_location(module, path)
        assert spec is not None and spec.loader is not None
        loaded = importlib.util.module_from_spec(spec)
        sys.modules[module] = loaded
        spec.loader.exec_module(loaded)
    return sys.modules[module].loop  # type: ignore[no-any-return]

"""The hybrid robot's locked inertia as a fitted table: the QP step's plug-in for
:class:`~reorient.models.hybrid.HybridTailWheel` (the hybrid robot appendix).

:class:`~reorient.control.qp.ReorientationQP` takes its locked inertia ``M(phi)`` from one of
three sources: this table (:func:`table_for` gives one for the coupled two-coordinate hybrid
model, None otherwise), a rigid-body tree's compiled kernel
(:func:`reorient.models.tree_kernel.locked_inertia`), or the model's own ``mass_matrix``.
The table is the model side (fitted once, exactly, :func:`_mass_table`); :func:`_table_matrix`
evaluates it inside the compiled step.
"""

from __future__ import annotations

import math

import numpy as np

from reorient._numba import numba
from reorient.errors import NotApplicableError
from reorient.models.contracts import ReducedModel
from reorient.models.hybrid import HybridTailWheel

#: number of configurations used to fit (and then verify) the mass-matrix table
_FIT_POINTS = 16

_jit = numba.njit(cache=True)


def table_for(model: ReducedModel) -> np.ndarray | None:
    """The fitted table of ``model`` if it is the two-coordinate hybrid robot, else None."""
    return _mass_table(model) if isinstance(model, HybridTailWheel) and model.n_appendages == 2 \
        else None


@_jit
def _basis(phi_w: float, phi_t: float) -> tuple[float, ...]:
    """``(1, s, c, s^2, s c, cos 2 phi_w, sin 2 phi_w)`` with ``s, c = sin, cos phi_T``."""
    s, c = math.sin(phi_t), math.cos(phi_t)
    return (1.0, s, c, s * s, s * c, math.cos(2.0 * phi_w), math.sin(2.0 * phi_w))


@_jit
def _mass_entries(coef: np.ndarray, phi_w: float, phi_t: float) -> np.ndarray:
    """``coef @ basis(phi)``: the 15 entries ``(A00 A01 A02 Bw0 Bt0 A11 A12 Bw1 Bt1 A22 Bw2
    Bt2 Cww Cwt Ctt)`` of the upper triangle of ``[[A, B], [B^T, C]]`` (:func:`_mass_table`)."""
    b = _basis(phi_w, phi_t)
    out = np.empty(coef.shape[0])
    for k in range(coef.shape[0]):
        acc = 0.0
        for j in range(len(b)):
            acc += coef[k, j] * b[j]
        out[k] = acc
    return out


def _mass_table(model: HybridTailWheel) -> np.ndarray:
    """Table ``coef`` (15 x 7) of :func:`_mass_entries`, fitted to
    :meth:`HybridTailWheel.mass_matrix` and verified.

    Every entry of the coupled model's locked inertia is a quadratic form in
    ``(1, sin phi_T, cos phi_T)`` plus, for wheels with ``(I_W)_xx != (I_W)_zz``, terms in
    ``(cos 2 phi_w, sin 2 phi_w)`` (``Rot_y I_W Rot_y^T``), so a least-squares fit on that
    basis (:func:`_basis`) is exact. Coefficients below ``1e-14`` of the largest (the fit's
    round-off) are set to zero, and the table is checked against the model's kernel at fresh
    configurations to ``1e-12``.
    """
    rng = np.random.default_rng(0)
    pts = rng.uniform(-np.pi, np.pi, (2 * _FIT_POINTS, 2))
    iu = np.triu_indices(5)
    entries = np.array([model.mass_matrix(p)[iu] for p in pts])
    basis = np.array([_basis(*p) for p in pts])
    fit = slice(0, _FIT_POINTS)
    coef = np.linalg.lstsq(basis[fit], entries[fit], rcond=None)[0].T.copy()
    coef[np.abs(coef) <= 1e-14 * np.abs(coef).max()] = 0.0
    got = np.array([_mass_entries(coef, *p) for p in pts[_FIT_POINTS:]])
    err = np.abs(got - entries[_FIT_POINTS:]).max()
    if err > 1e-12 * np.abs(entries).max():
        raise NotApplicableError(f"mass matrix is not in the fitted basis (error {err:.3g})")
    return coef


@_jit
def _table_matrix(coef: np.ndarray, phi_w: float, phi_t: float) -> np.ndarray:
    """The 5 x 5 locked inertia of the coupled hybrid model from :func:`_mass_entries`."""
    e = _mass_entries(coef, phi_w, phi_t)
    M = np.empty((5, 5))
    k = 0
    for i in range(5):
        for j in range(i, 5):
            M[i, j] = M[j, i] = e[k]
            k += 1
    return M

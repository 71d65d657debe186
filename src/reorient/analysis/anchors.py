"""Anchoring the template to real appendages: effective inertia ``I_d`` and ``xi``.

Writing the angular momentum with absolute rates, ``H = H_b theta_b_dot + H_t theta_t_dot``,
the joint torque ``tau`` (on the appendage) gives ``H_b theta_b_dd = -tau`` and
``H_t theta_t_dd = tau`` wherever ``H_b, H_t`` do not depend on the shape, and at zero
momentum ``theta_b_dot = -xi theta_r_dot`` with ``xi = H_t / (H_b + H_t)``. So the template
of the motor template report, sec. I has ``I_d = H_b`` and this ``xi``.

* Planar body + tail or wheel (the planar tail paper, eq. (1)): ``H_b = d00 + d10``, ``H_t = d11 + d10``,
  evaluated where ``d10 = mu r l cos q = 0`` (``q = pi/2``): ``I_d = I0 + mu r^2`` and
  ``xi = xi_t`` of the motor template report (the ``eta`` term vanishes there).
* Over a finite tail stroke ``q0 -> q1`` the shape dependence (``eta != 0``) matters:
  :func:`stroke_anchor` uses the stroke-averaged connection, ``xi = |Delta theta| / |Delta q|``
  (``Delta theta`` from the planar tail paper, eq. (7)), and the stroke-averaged body inertia
  ``I_d = mean(-D*(q))`` of the reduced body dynamics (the planar tail paper, eq. (11): ``D* theta_dd + C* =
  tau``, ``-D* = d00`` where ``d10 = 0``).
* Assemblage of limbs (the motor template report, eqs. (78)-(84)): ``(H_b, H_t)`` at ``theta_r = pi/2`` from
  :meth:`~reorient.models.limbs.LimbAssemblage.momentum_coefficients`; exact when (79) holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from scipy.integrate import quad

from reorient._validate import bounded_fields, in_interval, typed_fields
from reorient.analysis.holonomy import body_rotation
from reorient.errors import InvalidParameterError, InvalidTypeError, SingularityError
from reorient.models.planar import MAX_ANGLE, PlanarTwoBody, check_planar


@dataclass(frozen=True)
class TemplateAnchor:
    """Template parameters of an appendage.

    Attributes
    ----------
    effective_inertia
        ``I_d`` (kg m²): body-side inertia the joint torque accelerates.
    xi
        Body rotation per unit appendage stroke at zero momentum (dimensionless, in (0, 1)).
    eta
        The motor template report's shape-dependence measure (0 when the connection is constant).
    """

    effective_inertia: float
    xi: float
    eta: float

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("effective_inertia",), finite=("xi", "eta"))


@runtime_checkable
class Anchorable(Protocol):
    """What :func:`anchor` needs of a model: the template's ``I_d`` and the motor template report's ``xi``,
    ``eta`` (:class:`~reorient.models.planar.PlanarTwoBody` and
    :class:`~reorient.models.limbs.LimbAssemblage` provide them)."""

    @property
    def anchor_inertia(self) -> float: ...

    @property
    def xi(self) -> float: ...

    @property
    def eta(self) -> float: ...


@runtime_checkable
class StrokeAnchorable(Anchorable, Protocol):
    """What :func:`stroke_anchor` needs besides :class:`Anchorable`: the reduced body dynamics
    (the planar tail paper, eq. (11)) and the angles where it is singular (a planar body + appendage)."""

    def first_uncoupled_angle(self, q0: float, q1: float) -> float | None: ...

    def reduced_body_dynamics(self, q: float, q_dot: float, theta_dot: float
                              ) -> tuple[np.ndarray, np.ndarray]: ...


def anchor(model: Anchorable) -> TemplateAnchor:
    """``(I_d, xi, eta)`` of a model that provides them (module docstring)."""
    if not isinstance(model, Anchorable):
        raise InvalidTypeError("model", model, f"a model with a template anchor (anchor_inertia, "
                               f"xi and eta), not {type(model).__name__}")
    return TemplateAnchor(float(model.anchor_inertia), float(model.xi), float(model.eta))


def stroke_anchor(model: PlanarTwoBody, q0: float, q1: float) -> TemplateAnchor:
    """Template parameters of a planar tail averaged over the stroke ``q0 -> q1`` (rad).

    ``xi = |body_rotation(q0, q1)| / |q1 - q0|`` (the planar tail paper, eq. (7)) and
    ``I_d = (1 / |q1 - q0|) |integral_{q0}^{q1} -D*(q) dq|`` (the planar tail paper, eq. (11)). The
    stroke must avoid the singularity ``d11 + mu r l cos q = 0`` of ``D*``, and its ends lie
    within :data:`~reorient.models.planar.MAX_ANGLE`.
    """
    check_planar("model", model)
    a = in_interval("q0", q0, -MAX_ANGLE, MAX_ANGLE)
    b = in_interval("q1", q1, -MAX_ANGLE, MAX_ANGLE)
    if a == b:
        raise InvalidParameterError("q1", q1, f"!= q0 = {q0}")
    blind = model.first_uncoupled_angle(a, b)
    if blind is not None:
        raise SingularityError(f"the stroke {a:.6g} -> {b:.6g} rad passes q = {blind:.6g} rad, "
                               "where D*(q) of the planar tail paper, eq. (11) is singular (M01 = 0)")
    xi = abs(float(body_rotation(model, a, b))) / abs(b - a)

    def integral(lo: float, hi: float) -> float:
        return quad(lambda q: -float(model.reduced_body_dynamics(q, 0.0, 0.0)[0]), lo, hi,
                    epsabs=0.0, epsrel=1e-12)[0]

    # D* is 2 pi-periodic: whole turns are one turn's integral times their number
    turn = 2.0 * np.pi
    lo, hi = min(a, b), max(a, b)
    turns = np.floor((hi - lo) / turn)
    inertia = turns * integral(0.0, turn) + integral(lo + turns * turn, hi) if turns else integral(lo, hi)
    return TemplateAnchor(abs(inertia) / (hi - lo), xi, model.eta)

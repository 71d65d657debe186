"""Holonomy of the planar body-appendage system and the closed-form body rotation.

The planar tail paper, sec. 2.3: the momentum constraint (1),
``M00(q) theta_dot + M01(q) q_dot = h0``, read as a Pfaffian form in ``(theta, q, t)``,
``omega = M00 dtheta + M01 dq - h0 dt``, is integrable iff ``omega ^ d omega = 0``. Since
``M01`` depends on ``q`` only, ``d omega = M00'(q) dq ^ dtheta`` and
``omega ^ d omega = -h0 M00'(q) dt ^ dq ^ dtheta``, with ``M00' = -2 mu r l sin q``. So the
constraint is nonholonomic exactly when ``h0 != 0`` and ``r l != 0`` (a tail off the CoM).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from reorient._validate import finite, in_interval, positive, real_array, typed_fields
from reorient.errors import InfeasibleError, InvalidParameterError, NotApplicableError
from reorient.models.planar import MAX_ANGLE, PlanarTwoBody, check_planar, unwrapped_half_angle_arctan

ArrayLike = np.ndarray | float


@dataclass(frozen=True)
class Holonomy:
    """Classification of the momentum constraint with its reason."""

    holonomic: bool
    reason: str

    def __post_init__(self) -> None:
        typed_fields(self)
        if not self.reason:
            raise InvalidParameterError("reason", self.reason, "a reason (not empty)")

    def __bool__(self) -> bool:
        return self.holonomic


def classify(model: PlanarTwoBody, h0: float = 0.0) -> Holonomy:
    """Holonomic or not, and why (the planar tail paper, sec. 2.3, conclusions list)."""
    check_planar("model", model)
    h0 = finite("h0", h0)
    if model.appendage_length == 0.0:
        return Holonomy(True, "reaction wheel (l = 0): the inertia matrix is constant, so the "
                              "constraint integrates for any h0")
    if model.hinge_offset == 0.0:
        return Holonomy(True, "appendage hinged at the body CoM (r = 0): the inertia matrix is "
                              "constant, so the constraint integrates for any h0 (eq. (8))")
    if h0 == 0.0:
        return Holonomy(True, "zero angular momentum: dtheta = A(q) dq is exact (eq. (7)); "
                              "each theta corresponds to one q")
    return Holonomy(False, "tail off the CoM (r, l != 0) with h0 != 0: time enters the "
                           "constraint and the whole (theta, q) space is reachable")


def is_holonomic(model: PlanarTwoBody, h0: float = 0.0) -> bool:
    """``True`` unless a tail (``l != 0``) hinged off the CoM (``r != 0``) carries ``h0 != 0``."""
    return classify(model, h0).holonomic


def body_rotation(model: PlanarTwoBody, q0: ArrayLike, q1: ArrayLike, h0: float = 0.0,
                  duration: float | None = None) -> np.ndarray:
    """Body rotation ``theta1 - theta0`` (rad) while the appendage sweeps ``q0 -> q1``.

    ``h0 = 0``: the planar tail paper, eq. (7),
    ``theta - theta0 = -(q - q0)/2 - (A/C) [F(q) - F(q0)]``, ``F(q) = arctan((B/C) tan(q/2))``,
    ``A = d11 - d00``, ``B = d00 + d11 - 2 mu r l``, ``C = sqrt((d00 + d11)^2 - (2 mu r l)^2)``;
    ``F`` is taken on its continuous branch, so sweeps beyond a half turn and wheels spinning
    many turns are exact (the printed arctan form jumps by ``pi A / C`` at each ``q = ±pi``).

    ``h0 != 0``: only where the inertia is constant (``r l = 0``), the planar tail paper, eq. (8) generalised
    to ``r != 0, l = 0``: ``(d00 + d11)(theta - theta0) + d11 (q - q0) = h0 * duration``.

    A motor rotor on the body (:meth:`~reorient.models.planar.PlanarTwoBody.with_rotor`) adds
    ``G J_r`` to ``M01``: ``d11`` reads ``m01 = d11 + G J_r`` in both forms (``A = 2 m01 -
    d00 - d11``), since the integrand is ``-M01/M00 = -1/2 - (m01 - (d00 + d11)/2) / M00``.
    Otherwise the constraint is nonholonomic and the rotation depends on the whole path:
    :class:`NotApplicableError`.
    """
    check_planar("model", model)
    h0 = finite("h0", h0)
    q0, q1 = real_array("q0", q0), real_array("q1", q1)
    for name, q in (("q0", q0), ("q1", q1)):
        if not np.all(np.isfinite(q)):
            raise InvalidParameterError(name, q, "finite")
    T = None if duration is None else positive("duration", duration)
    d00, d11, k, m01 = model.d00, model.d11, model.coupling, model.m01
    if h0 != 0.0:
        if k != 0.0:
            raise NotApplicableError(
                f"h0 = {h0:g} with a tail hinged off the CoM (r = {model.hinge_offset:g} m, "
                f"l = {model.appendage_length:g} m): the constraint is nonholonomic "
                "(the planar tail paper, sec. 2.3) and no closed form applies; integrate it instead")
        if T is None:
            raise NotApplicableError("h0 != 0: the body rotation depends on the sweep's "
                                     "duration; pass duration (s)")
        out = (h0 * T - m01 * (q1 - q0)) / (d00 + d11)
        if not np.all(np.isfinite(out)):
            raise InvalidParameterError("h0, duration", (h0, T),
                                        "moderate enough that the rotation is finite")
        return out
    A = 2.0 * m01 - d00 - d11  # d11 - d00 without a rotor
    B = d00 + d11 - 2.0 * k
    C = np.sqrt(B) * np.sqrt(d00 + d11 + 2.0 * k)  # sqrt((d00 + d11)^2 - (2 k)^2) without overflow
    F = unwrapped_half_angle_arctan
    out = -(q1 - q0) / 2.0 - A / C * (F(B / C, q1) - F(B / C, q0))
    if not np.all(np.isfinite(out)):
        raise InvalidParameterError("q1", q1, "within a finite sweep of q0 (the rotation overflows)")
    return out


#: widest appendage stroke searched for a body rotation (rad): one turn either way
MAX_STROKE = 2.0 * math.pi


def stroke_end(model: PlanarTwoBody, q0: float, rotation: float) -> float:
    """The tail angle ``q1`` nearest ``q0`` with ``body_rotation(model, q0, q1) = rotation``
    (eq. (7) at zero momentum; the body turns against the tail), within the model's stops.
    :class:`InfeasibleError` when no stroke within a turn (and the stops) gives it, with the
    best rotation reachable (:func:`reachable_rotation`)."""
    check_planar("model", model)
    q0, rotation = in_interval("q0", q0, -MAX_ANGLE, MAX_ANGLE), finite("rotation", rotation)

    def gap(q: float) -> float:
        return float(body_rotation(model, q0, q)) - rotation

    lo, hi = model.limits if model.limits is not None else (-math.inf, math.inf)
    for far in (q0 - math.copysign(MAX_STROKE, rotation), q0 + math.copysign(MAX_STROKE, rotation)):
        far = min(max(far, lo), hi)
        if far != q0 and gap(q0) * gap(far) < 0.0:
            return float(brentq(gap, q0, far, xtol=1e-14))
    best, q_best, span = reachable_rotation(model, q0, rotation)
    if model.limits is None:
        raise InfeasibleError(f"a body rotation of {math.degrees(rotation):.4g} deg needs more than a "
                              f"full tail turn (one turn gives {math.degrees(best):.4g} deg): use a "
                              "heavier or longer tail")
    raise InfeasibleError(
        f"a body rotation of {math.degrees(rotation):.4g} deg is impossible within the tail's stops "
        f"[{math.degrees(lo):.4g}, {math.degrees(hi):.4g}] deg: the best reachable from "
        f"q0 = {math.degrees(q0):.4g} deg is {math.degrees(best):.4g} deg (tail to "
        f"{math.degrees(q_best):.4g} deg), and a sweep from stop to stop gives {math.degrees(span):.4g} deg")


def reachable_rotation(model: PlanarTwoBody, q0: float, rotation: float
                       ) -> tuple[float, float, float]:
    """``(best, q_best, span)``: the largest body rotation in the sense of ``rotation`` that a
    rest-to-rest stroke from ``q0`` reaches within one turn and the model's stops (rad; eq. (7) at
    zero momentum), the tail angle that gives it, and the rotation of a full sweep from one
    stop to the other in that sense (``best`` without stops)."""
    check_planar("model", model)
    q0 = finite("q0", q0)
    if finite("rotation", rotation) == 0.0:
        raise InvalidParameterError("rotation", rotation, "nonzero")
    sign = math.copysign(1.0, rotation)
    lo, hi = model.limits if model.limits is not None else (q0 - MAX_STROKE, q0 + MAX_STROKE)
    lo, hi = max(lo, q0 - MAX_STROKE), min(hi, q0 + MAX_STROKE)
    grid = np.linspace(lo, hi, 2049)
    turn = sign * np.asarray(body_rotation(model, q0, grid))
    k = int(np.argmax(turn))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    res = minimize_scalar(lambda q: -sign * float(body_rotation(model, q0, q)), bounds=(a, b),
                          method="bounded", options={"xatol": 1e-12})
    q_best = float(res.x) if -res.fun >= turn[k] else float(grid[k])
    best = float(body_rotation(model, q0, q_best))
    ends = [float(body_rotation(model, lo, hi)), float(body_rotation(model, hi, lo))]
    span = max(ends, key=lambda v: sign * v) if model.limits is not None else best
    return best, q_best, span

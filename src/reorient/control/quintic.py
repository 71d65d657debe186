"""Quintic reference trajectories (the planar tail paper, eq. (13) and its Appendix).

``p(t) = a0 + a1 t + a2 t^2 + a3 t^3 + a4 t^4 + a5 t^5`` on ``0 <= t <= t_f`` meets
position, velocity and acceleration at both ends. The coefficients below are
derived from those six conditions (the Appendix prints ``theta0_dd`` where the
final acceleration belongs; see docs/errata.md, the planar tail paper, eq. (13)).
:func:`reorient._kernels.scalar.horner` evaluates a profile's polynomials inside compiled loops in
the order numpy's ``polyval`` does, so a compiled reference equals :meth:`Quintic.__call__` to the
bit (this module itself never loads numba).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reorient._validate import finite, positive
from reorient.errors import InvalidParameterError

#: durations (s) a quintic takes: ``T^5`` of eq. (13)'s coefficients stays a normal float
DURATION_RANGE = (1e-60, 1e60)


def _boundary(field: str, value: tuple[float, float, float]) -> tuple[float, float, float]:
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 3:
        raise InvalidParameterError(field, value, "(position, velocity, acceleration)")
    p, v, a = (finite(f"{field}[{i}]", c) for i, c in enumerate(value))
    return p, v, a


@dataclass(frozen=True)
class Quintic:
    """Quintic from ``x0`` at ``t = 0`` to ``xf`` at ``t = t_f``.

    Attributes
    ----------
    t_f
        Duration (s), > 0.
    x0, xf
        ``(position, velocity, acceleration)`` at the start and the end (rad, rad/s, rad/s^2).

    Calling the object returns ``(pos, vel, acc)`` for scalar or array ``t``. Before
    ``t = 0`` it returns ``x0`` and after ``t_f`` it holds ``xf`` (a rest-to-rest
    profile then stays at rest; with a nonzero ``xf`` velocity the held triple is a
    setpoint, not an integrable motion).
    """

    t_f: float
    x0: tuple[float, float, float]
    xf: tuple[float, float, float]

    def __post_init__(self) -> None:
        # the coefficients divide by T^5: a duration whose fifth power over- or underflows has none
        t_f = positive("t_f", self.t_f)
        lo, hi = DURATION_RANGE
        if not lo <= t_f <= hi:
            raise InvalidParameterError("t_f", t_f, f"in [{lo:g}, {hi:g}] s (eq. (13) divides by t_f^5)")
        object.__setattr__(self, "t_f", t_f)
        object.__setattr__(self, "x0", _boundary("x0", self.x0))
        object.__setattr__(self, "xf", _boundary("xf", self.xf))

    @property
    def coefficients(self) -> np.ndarray:
        """``[a0, ..., a5]`` of eq. (13) (corrected Appendix form).

        With ``d = pf - p0`` and ``T = t_f``::

            a0 = p0, a1 = v0, a2 = a0_acc / 2
            a3 = (20 d - (8 vf + 12 v0) T - (3 acc0 - accf) T^2) / (2 T^3)
            a4 = (-30 d + (14 vf + 16 v0) T + (3 acc0 - 2 accf) T^2) / (2 T^4)
            a5 = (12 d - 6 (vf + v0) T + (accf - acc0) T^2) / (2 T^5)
        """
        p0, v0, c0 = self.x0
        pf, vf, cf = self.xf
        T = self.t_f
        d = pf - p0
        return np.array([
            p0,
            v0,
            0.5 * c0,
            (20.0 * d - (8.0 * vf + 12.0 * v0) * T - (3.0 * c0 - cf) * T**2) / (2.0 * T**3),
            (-30.0 * d + (14.0 * vf + 16.0 * v0) * T + (3.0 * c0 - 2.0 * cf) * T**2)
            / (2.0 * T**4),
            (12.0 * d - 6.0 * (vf + v0) * T + (cf - c0) * T**2) / (2.0 * T**5),
        ])

    def __call__(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pos, vel, acc)`` at time(s) ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        a = self.coefficients
        s = np.clip(t, 0.0, self.t_f)
        pos = np.polynomial.polynomial.polyval(s, a)
        vel = np.polynomial.polynomial.polyval(s, a[1:] * np.arange(1, 6))
        acc = np.polynomial.polynomial.polyval(s, a[2:] * np.array([2.0, 6.0, 12.0, 20.0]))
        before, after = t < 0.0, t > self.t_f
        pos = np.where(before, self.x0[0], np.where(after, self.xf[0], pos))
        vel = np.where(before, self.x0[1], np.where(after, self.xf[1], vel))
        acc = np.where(before, self.x0[2], np.where(after, self.xf[2], acc))
        return pos, vel, acc

    @classmethod
    def rest_to_rest(cls, t_f: float, start: float, end: float) -> Quintic:
        """Rest-to-rest profile from ``start`` to ``end`` (rad) in ``t_f`` (s)."""
        return cls(t_f, (start, 0.0, 0.0), (end, 0.0, 0.0))

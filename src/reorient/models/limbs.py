"""An assemblage of N parallel limbs used as one inertial appendage (the motor template report, sec. V).

Geometry (the motor template report, eqs. (69)-(71)): the body axis ``e_rb = (cos theta_b, sin theta_b)``
carries the pivots at ``p_i = ell_i e_rb`` from the body CoM (``ell_i < 0`` behind it); every
limb points along ``e_rt = (cos theta_t, sin theta_t)`` or against it, its CoM at
``t_i = s_i l_i e_rt`` from its pivot (phase ``s_i = +1`` in phase, ``-1`` out of phase by pi,
as RHex's alternating tripods). A high-gain synchronising control gives all limbs the one
angle ``theta_t``.

Conventions (the same as the motor template report, sec. III): ``theta_b`` and ``theta_t`` are *absolute*
angles from the world axis ``E_1``; ``theta_r := theta_t - theta_b`` is the *relative* angle of
the limbs to the body axis. Rates passed to :meth:`LimbAssemblage.momentum` are the absolute
rates ``theta_b_dot`` and ``theta_t_dot``; :meth:`LimbAssemblage.body_rate` and
:meth:`LimbAssemblage.connection` use the relative rate ``theta_r_dot``.

General momentum (derived here, no assumption on the pivots). Every CoM sits at
``a_k e_rb + b_k e_rt`` from the system CoM, with (body ``k = 0``: ``ell_0 = l_0 = 0``)::

    a_k = ell_k - L / M,   b_k = s_k l_k - S / M,
    L = sum_i m_i ell_i,   S = sum_i m_i s_i l_i,   M = m_b + sum_i m_i,

and ``e_rb x e_sb = e_rt x e_st = 1``, ``e_rb x e_st = e_rt x e_sb = cos theta_r`` give
``r_k x r_k_dot = a_k^2 theta_b_dot + b_k^2 theta_t_dot + a_k b_k cos theta_r (theta_b_dot +
theta_t_dot)``. Summing ``I omega + m r x r_dot`` over the N + 1 bodies (eq. (78))::

    H = (I_b + J_b + K cos theta_r) theta_b_dot + (sum_i I_i + J_t + K cos theta_r) theta_t_dot,
    J_b = sum_k m_k a_k^2 = sum_i m_i ell_i^2 - L^2 / M,
    J_t = sum_k m_k b_k^2 = sum_i m_i l_i^2 - S^2 / M,
    K   = sum_k m_k a_k b_k = sum_i m_i s_i ell_i l_i - L S / M.

``K`` is exactly the left side of the motor template report's criterion (79),
``sum_i m_i ell_i (c + s_i l_i)``
with ``c = -S / M``, *whatever* ``L`` is; so (79) is the general condition for configuration
independence. The report's closed form (80) additionally needs ``L = 0`` (it drops ``-L^2/M``
from the ``theta_b_dot`` coefficient; see ``docs/errata.md``).

A single limb with ``ell_1 = -l_b``, ``s_1 = +1``, ``l_1 = l_t`` is the motor template report's tail:
``K = -m_r l_b l_t``, ``J_b = m_r l_b^2``, ``J_t = m_r l_t^2``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

from reorient._validate import finite, nonnegative, positive, real_array
from reorient.errors import InvalidParameterError, InvalidTypeError, NotApplicableError

ArrayLike = np.ndarray | float

#: relative tolerance of the equalities tested by the closed-form criteria ((79), (81))
CRITERION_RTOL = 1e-12
#: requested relative accuracy of the stroke quadrature (the integrand is smooth and periodic)
QUADRATURE_RTOL = 1e-13
#: absolute accuracy of the stroke quadrature (rad), for strokes whose rotation is near 0
QUADRATURE_ATOL = 1e-14


def _limb_array(field: str, value: object, check: Callable[[str, float], float],
                n: int | None) -> np.ndarray:
    """``value`` as a read-only 1-D float array, each entry passed through ``check``
    (real numbers only: :func:`~reorient._validate.real_array`)."""
    try:
        a = np.atleast_1d(real_array(field, value))
    except InvalidTypeError:
        raise InvalidTypeError(field, value, "a sequence of numbers") from None
    if a.ndim != 1 or a.size == 0:
        raise InvalidParameterError(field, value, "a non-empty 1-D sequence (one entry a limb)")
    if n is not None and a.size != n:
        raise InvalidParameterError(field, value, f"of length {n}, as pivot_positions")
    for i, v in enumerate(a):
        check(f"{field}[{i}]", float(v))
    a.setflags(write=False)
    return a


def _phase(field: str, value: float) -> float:
    if value not in (1.0, -1.0):
        raise InvalidParameterError(field, value, "+1 or -1")
    return value


def _is_zero(value: float, scale: float) -> bool:
    """``value == 0`` to :data:`CRITERION_RTOL` of the size of the terms that cancel in it."""
    return abs(value) <= CRITERION_RTOL * scale


@dataclass(frozen=True, eq=False)
class LimbAssemblage:
    """Body + N synchronised parallel limbs in the plane (the motor template report, sec. V).

    Attributes (SI; the five arrays have one entry per limb, equal lengths)
    -----------------------------------------------------------------------
    body_mass
        ``m_b`` (kg), > 0.
    body_inertia
        ``I_b`` about the body CoM (kg m²), > 0.
    pivot_positions
        ``ell_i`` along the body axis from the body CoM (m), any sign (< 0 behind the CoM).
    limb_lengths
        ``l_i``, pivot to limb CoM (m), >= 0.
    phases
        ``s_i`` in {+1, -1}.
    limb_masses
        ``m_i`` (kg), > 0.
    limb_inertias
        ``I_i`` about each limb's CoM (kg m²), >= 0.

    At least one limb must have a positive length or inertia (otherwise the limbs carry no
    angular momentum and cannot turn the body).
    """

    body_mass: float
    body_inertia: float
    pivot_positions: np.ndarray
    limb_lengths: np.ndarray
    phases: np.ndarray
    limb_masses: np.ndarray
    limb_inertias: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "body_mass", positive("body_mass", self.body_mass))
        object.__setattr__(self, "body_inertia", positive("body_inertia", self.body_inertia))
        ell = _limb_array("pivot_positions", self.pivot_positions, finite, None)
        n = ell.size
        arrays = {
            "pivot_positions": ell,
            "limb_lengths": _limb_array("limb_lengths", self.limb_lengths, nonnegative, n),
            "phases": _limb_array("phases", self.phases, _phase, n),
            "limb_masses": _limb_array("limb_masses", self.limb_masses, positive, n),
            "limb_inertias": _limb_array("limb_inertias", self.limb_inertias, nonnegative, n),
        }
        for name, a in arrays.items():
            object.__setattr__(self, name, a)
        if not (np.any(self.limb_lengths > 0.0) or np.any(self.limb_inertias > 0.0)):
            raise InvalidParameterError(
                "limb_lengths", self.limb_lengths,
                "> 0 for some limb when every limb inertia is 0 (the limbs would carry no "
                "angular momentum)")

    # -- derived constants --------------------------------------------------------------------
    @property
    def n_limbs(self) -> int:
        return int(self.pivot_positions.size)

    @property
    def total_mass(self) -> float:
        """``m_tot = m_b + sum_i m_i`` (kg), eq. (72)."""
        return self.body_mass + float(self.limb_masses.sum())

    @property
    def pivot_moment(self) -> float:
        """``L = sum_i m_i ell_i`` (kg m); ``L = 0`` is the report's symmetry assumption (76)."""
        return float(self.limb_masses @ self.pivot_positions)

    @property
    def limb_moment(self) -> float:
        """``S = sum_i m_i s_i l_i`` (kg m); ``c = -S / m_tot`` in eq. (76)."""
        return float(self.limb_masses @ (self.phases * self.limb_lengths))

    def _axis_offsets(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Masses and coordinates ``(a_k, b_k)`` on ``(e_rb, e_rt)`` of the N + 1 CoMs
        (body first) from the system CoM: generalised eqs. (75), (77)."""
        m = np.concatenate([[self.body_mass], self.limb_masses])
        a = np.concatenate([[0.0], self.pivot_positions]) - self.pivot_moment / self.total_mass
        b = (np.concatenate([[0.0], self.phases * self.limb_lengths])
             - self.limb_moment / self.total_mass)
        return m, a, b

    @property
    def body_axis_inertia(self) -> float:
        """``J_b = sum_k m_k a_k^2 = sum_i m_i ell_i^2 - L^2 / m_tot`` (kg m²)."""
        m, a, _ = self._axis_offsets()
        return float(m @ a**2)

    @property
    def limb_axis_inertia(self) -> float:
        """``J_t = sum_k m_k b_k^2 = sum_i m_i l_i^2 - S^2 / m_tot`` (kg m²)."""
        m, _, b = self._axis_offsets()
        return float(m @ b**2)

    @property
    def coupling(self) -> float:
        """``K = sum_k m_k a_k b_k = sum_i m_i ell_i (c + s_i l_i)`` (kg m²): left side of (79).

        Equal to ``sum_i m_i s_i ell_i l_i - L S / m_tot`` for any pivot moment ``L``.
        """
        m, a, b = self._axis_offsets()
        return float(m @ (a * b))

    # -- kinematics ---------------------------------------------------------------------------
    def _positions(self, theta_b: ArrayLike, theta_r: ArrayLike) -> np.ndarray:
        """CoMs of body and limbs from the system CoM, shape ``(..., N + 1, 2)`` (m)."""
        theta_b = np.asarray(theta_b, dtype=float)[..., None, None]
        theta_t = theta_b + np.asarray(theta_r, dtype=float)[..., None, None]
        e_rb = np.concatenate([np.cos(theta_b), np.sin(theta_b)], axis=-1)
        e_rt = np.concatenate([np.cos(theta_t), np.sin(theta_t)], axis=-1)
        _, a, b = self._axis_offsets()
        return a[:, None] * e_rb + b[:, None] * e_rt

    def body_position(self, theta_b: ArrayLike, theta_r: ArrayLike) -> np.ndarray:
        """Body CoM from the system CoM, shape ``(..., 2)`` (m), eq. (75):
        ``r_b = -(e_rb L + e_rt S) / m_tot`` (eq. (76) when ``L = 0``)."""
        return self._positions(theta_b, theta_r)[..., 0, :]

    def limb_positions(self, theta_b: ArrayLike, theta_r: ArrayLike) -> np.ndarray:
        """Limb CoMs from the system CoM, shape ``(..., N, 2)`` (m), eq. (71):
        ``r_i = r_b + ell_i e_rb + s_i l_i e_rt`` (eq. (77) when ``L = 0``)."""
        return self._positions(theta_b, theta_r)[..., 1:, :]

    # -- angular momentum ---------------------------------------------------------------------
    def momentum_coefficients(self, theta_r: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients ``(H_b, H_t)`` of ``H = H_b theta_b_dot + H_t theta_t_dot`` (kg m²).

        ``H_b = I_b + J_b + K cos theta_r``, ``H_t = sum_i I_i + J_t + K cos theta_r``: eq. (78)
        in general (module docstring). Their sum is the locked inertia of the assemblage.
        """
        k = self.coupling * np.cos(np.asarray(theta_r, dtype=float))
        return (self.body_inertia + self.body_axis_inertia + k,
                float(self.limb_inertias.sum()) + self.limb_axis_inertia + k)

    def momentum(self, theta_b_dot: ArrayLike, theta_t_dot: ArrayLike,
                 theta_r: ArrayLike) -> np.ndarray:
        """Angular momentum about the system CoM along ``E_3`` (kg m²/s), eq. (78) in general.

        ``theta_b_dot`` and ``theta_t_dot`` are absolute rates (rad/s); ``theta_r = theta_t -
        theta_b`` (rad). Broadcasts over its arguments.
        """
        h_b, h_t = self.momentum_coefficients(theta_r)
        return h_b * np.asarray(theta_b_dot) + h_t * np.asarray(theta_t_dot)

    def is_configuration_independent(self) -> bool:
        """Criterion (79), ``sum_i m_i ell_i (c + s_i l_i) = 0``, i.e. ``K = 0``.

        This is the exact condition for ``H`` not to depend on ``theta_r``, with or without
        ``sum_i m_i ell_i = 0`` (the report derives it under that assumption, but the left side
        of (79) equals ``K`` for any pivots). Tested to :data:`CRITERION_RTOL` of
        ``sum_i m_i |ell_i| l_i + |L S| / m_tot``.
        """
        scale = (float(self.limb_masses @ (np.abs(self.pivot_positions) * self.limb_lengths))
                 + abs(self.pivot_moment * self.limb_moment) / self.total_mass)
        return _is_zero(self.coupling, scale)

    def locked_inertias(self) -> tuple[float, float]:
        """Constant ``(H_b, H_t)`` of a configuration-independent assemblage, eq. (80) generalised.

        ``H_b = I_b + m_b (L/m_tot)^2 + sum_i m_i (ell_i - L/m_tot)^2 = I_b + sum_i m_i ell_i^2
        - L^2/m_tot``; ``H_t = m_b c^2 + sum_i (I_i + m_i (s_i l_i + c)^2)``, ``c = -S/m_tot``.
        With ``L = 0`` this is eq. (80) as printed. Raises :class:`NotApplicableError` unless
        (79) holds.
        """
        if not self.is_configuration_independent():
            raise NotApplicableError(
                f"locked_inertias: criterion (79) fails, sum m_i ell_i (c + s_i l_i) = "
                f"{self.coupling!r} != 0, so the momentum depends on theta_r")
        h_b, h_t = self.momentum_coefficients(np.pi / 2.0)
        return float(h_b), float(h_t)

    def uniform_locked_inertias(self) -> tuple[float, float]:
        """``(H_b, H_t)`` for identical limbs with symmetric pivots, eqs. (81)-(84).

        Needs equal ``m_i = m_t``, ``l_i = l_t``, ``I_i = I_t``, ``sum_i ell_i = 0`` and (79),
        which then reads ``sum_i s_i ell_i = 0``. With ``sigma = sum_i s_i``, eq. (81)
        simplifies to::

            H_b = I_b + m_t sum_i ell_i^2,
            H_t = N I_t + m_t l_t^2 (N - m_t sigma^2 / m_tot),

        which is eq. (82), ``N (I_t + m_t l_t^2)``, for ``sigma = 0`` (RHex's alternating
        tripods) and eq. (84), ``N I_t + m_rt l_t^2`` with ``m_rt = m_b N m_t / m_tot``, for
        ``sigma = N`` (all limbs in phase, XRL). Raises :class:`NotApplicableError` otherwise.
        """
        m, l, inertia, ell = (self.limb_masses, self.limb_lengths, self.limb_inertias,
                              self.pivot_positions)
        identical = all(np.allclose(x, x[0], rtol=CRITERION_RTOL, atol=0.0)
                        for x in (m, l, inertia))
        symmetric = _is_zero(float(ell.sum()), float(np.abs(ell).sum()))
        if not (identical and symmetric and self.is_configuration_independent()):
            raise NotApplicableError(
                "uniform_locked_inertias: eq. (81) needs identical limbs (mass, length, "
                "inertia), sum ell_i = 0 and criterion (79)")
        n, m_t, l_t, i_t = self.n_limbs, float(m[0]), float(l[0]), float(inertia[0])
        sigma = float(self.phases.sum())
        return (self.body_inertia + m_t * float(ell @ ell),
                n * i_t + m_t * l_t**2 * (n - m_t * sigma**2 / self.total_mass))

    # -- connection at zero (and nonzero) momentum --------------------------------------------
    def body_rate(self, theta_r: ArrayLike, theta_r_dot: ArrayLike,
                  momentum: ArrayLike = 0.0) -> np.ndarray:
        """Absolute body rate ``theta_b_dot`` (rad/s) from eq. (78) with ``theta_t_dot =
        theta_b_dot + theta_r_dot``: ``(H - H_t theta_r_dot) / (H_b + H_t)``."""
        h_b, h_t = self.momentum_coefficients(theta_r)
        return (np.asarray(momentum) - h_t * np.asarray(theta_r_dot)) / (h_b + h_t)

    def connection(self, theta_r: ArrayLike) -> np.ndarray:
        """``d theta_b / d theta_r`` at zero momentum: ``-H_t / (H_b + H_t)`` (from eq. (78)).

        Equals ``-xi (1 - eta cos theta_r) / (1 - 2 xi eta cos theta_r)``, the form of the
        tail connection ``A(theta_r)`` of the motor template report, sec. III-B, with :attr:`xi`
        and :attr:`eta`.
        """
        return self.body_rate(theta_r, 1.0)

    @property
    def appendage_mass(self) -> float:
        """Mass of all limbs together (kg)."""
        return float(self.limb_masses.sum())

    @property
    def anchor_inertia(self) -> float:
        """Template ``I_d`` (kg m²): the body coefficient ``H_b`` of the momentum at
        ``theta_r = pi/2`` (the motor template report, eqs. (78)-(84); exact when (79) holds)."""
        return float(self.momentum_coefficients(np.pi / 2.0)[0])

    @property
    def xi(self) -> float:
        """The motor template report's ``xi`` for the limbs:
        ``(sum I_i + J_t) / (I_b + J_b + sum I_i + J_t)``.

        The fraction of the limb stroke that becomes body rotation, ``-d theta_b/d theta_r`` at
        zero momentum, when (79) holds; in general its value at ``theta_r = pi/2``. In [0, 1).
        """
        h_b, h_t = self.momentum_coefficients(np.pi / 2.0)
        return float(h_t / (h_b + h_t))

    @property
    def eta(self) -> float:
        """The motor template report's ``eta`` for the limbs: ``-K / (sum I_i + J_t)`` (0 iff (79) holds).

        For one limb behind the CoM (``ell_1 = -l_b``, ``s_1 = +1``) it is the tail's
        ``m_r l_b l_t / (I_t + m_r l_t^2)``.
        """
        _, h_t = self.momentum_coefficients(np.pi / 2.0)
        return float(-self.coupling / h_t)

    def body_rotation(self, theta_r0: ArrayLike, theta_r1: ArrayLike) -> np.ndarray:
        """Body rotation (rad) over a limb stroke ``theta_r0 -> theta_r1`` at zero momentum.

        ``Delta theta_b = integral of connection(theta_r) d theta_r`` (the motor template report, eq. (54)):
        ``-xi (theta_r1 - theta_r0)`` in closed form when (79) holds; otherwise by adaptive
        quadrature over whole turns (one period, times their number) plus the remainder, so
        strokes of many turns stay accurate. Broadcasts over its arguments.
        """
        theta_r0, theta_r1 = real_array("theta_r0", theta_r0), real_array("theta_r1", theta_r1)
        for name, a in (("theta_r0", theta_r0), ("theta_r1", theta_r1)):
            if not np.all(np.isfinite(a)):
                raise InvalidParameterError(name, a, "finite")
        if not np.all(np.isfinite(theta_r1 - theta_r0)):
            raise InvalidParameterError("theta_r1", theta_r1, "within a finite stroke of theta_r0")
        if self.is_configuration_independent():
            return -self.xi * (theta_r1 - theta_r0)

        def integral(lo: float, hi: float) -> float:
            return quad(lambda th: float(self.connection(th)), lo, hi,
                        epsabs=QUADRATURE_ATOL, epsrel=QUADRATURE_RTOL, limit=200)[0]

        per_turn = integral(0.0, 2.0 * np.pi)

        def stroke(lo: float, hi: float) -> float:
            turns = np.floor((hi - lo) / (2.0 * np.pi))
            return turns * per_turn + integral(lo, hi - 2.0 * np.pi * turns)

        return np.vectorize(stroke, otypes=[float])(theta_r0, theta_r1)[()]

"""Planar body + one appendage (tail or reaction wheel), every geometry of the planar tail paper, Table 1.

Coordinates (the planar tail paper, sec. 2.1): ``theta`` is the absolute pitch of the body, ``q`` the
relative hinge angle of the appendage; state ``x = [theta, q, theta_dot, q_dot]``.
``tau`` is the torque the body exerts on the appendage (generalised force ``+tau`` on
``q``, zero on ``theta``).

Geometry used by :meth:`PlanarTwoBody.positions`: the body axis ``e(theta)`` points from
the body CoM to the hinge, at distance ``r``; the appendage CoM sits at ``l`` from the hinge
along ``e(theta + q)``. So ``q = 0`` is the appendage stretched straight out, away from the
body CoM, and the CoM-to-CoM distance is ``sqrt(r^2 + l^2 + 2 r l cos q)``.

Only the masses' combination ``mu = m0 m1 / (m0 + m1)`` enters the dynamics (the planar tail paper
prints ``m1 m2 / (m1 + m2)``; the bodies are numbered 0 and 1). With
``d00 = I0 + mu r^2``, ``d11 = I1 + mu l^2``, ``d10 = mu r l cos q``, ``s10 = mu r l sin q``
the Lagrangian is ``T = 1/2 [theta_dot, q_dot] M(q) [theta_dot, q_dot]^T`` with::

    M(q) = [[d00 + d11 + 2 d10, d11 + d10],
            [d11 + d10,         d11      ]]

and the equations of motion (the planar tail paper, eqs. (2)-(6))::

    M(q) [theta_dd, q_dd] + [-s10 (q_dot^2 + 2 q_dot theta_dot), s10 theta_dot^2] = [0, tau].

**A motor's rotor** (:meth:`PlanarTwoBody.with_rotor`): a rotor of spin inertia ``J_r`` carried
by the body and geared ``G:1`` to the joint spins at ``theta_dot + G q_dot``. Counting its
locked inertia in ``I0`` (the body as weighed with its motor), it adds
``J_r ((theta_dot + G q_dot)^2 - theta_dot^2) / 2`` to ``T``, so with ``rho = G J_r``::

    M(q) = [[S, m01 + d10], [m01 + d10, m11]],  S = d00 + d11 + 2 d10,
    m01 = d11 + rho,  m11 = d11 + G rho,

the bias is unchanged (the rotor terms are constant) and every kernel below reads
``(S, M01, m11)``; ``J_r = 0`` gives the matrix above exactly.

**Stops** (:attr:`PlanarTwoBody.limits`): past ``[lower, upper]`` the joint feels the
compliant stop law of :mod:`reorient.models.stops` (``stop_torque_one``, the 3-D robots'
law), with ``k = max(m omega_n^2, tau_h / delta)``, ``c = 2 zeta sqrt(k m)`` on the joint's
effective inertia ``m = D(0)`` of eq. (9) (the number MuJoCo scales a joint limit by) and the
torque the stop must hold within ``delta = STOP_DEFLECTION`` (``tau_h``,
:attr:`PlanarTwoBody.stop_holding_torque`: the motor's stall torque in a scenario), added to
``tau``.

The motor template report (Libby et al.) writes the same system in ``(theta_b, theta_t)`` (absolute tail
angle, eqs. (63)-(64)) and ``(theta_b, theta_r)`` (eq. (65)) with body/tail inertias
``I_b, I_t``, reduced mass ``m_r`` and pivot distances ``l_b`` (body CoM to pivot) and
``l_t`` (pivot to tail CoM). The mapping is::

    I_b = I0, I_t = I1, m_r = mu, l_b = r, l_t = l,
    theta_b = theta, theta_r = q + pi, theta_t = theta_b + theta_r,
    tau_report = -tau_paper  (the motor template report's tau acts +on the body, the planar
                              tail paper's +on the appendage).

The motor template report measures ``theta_r`` between the pivot-to-body-CoM and pivot-to-tail-CoM rays, so
``theta_r = 0`` folds the tail onto the body (hence ``-cos theta_r`` there, ``+cos q`` here).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from reorient._validate import finite, finite_array, label, nonnegative, positive, real
from reorient.errors import InvalidParameterError, InvalidTypeError, SingularityError, UnrealizableError

if TYPE_CHECKING:
    from reorient.motor import Motor

ArrayLike = np.ndarray | float

#: relative tolerance within which ``mu r l = d11`` counts as equality (``M01`` touches zero)
COUPLING_RTOL = 1e-12
#: largest appendage angle (rad) a stroke may reach: beyond it a turn (2 pi) is no longer
#: resolved to 1e-6 rad in double precision
MAX_ANGLE = 1e9
#: most angles :meth:`PlanarTwoBody.uncoupled_angles` lists (two per turn): a longer sweep is
#: refused rather than filling memory (callers that need the extremes use the periodicity)
MAX_UNCOUPLED_ANGLES = 100_000


def accelerations(S0: Any, m01: Any, m11: Any, d10: Any, s10: Any, wb: Any, wq: Any, tau: Any
                  ) -> tuple[Any, Any]:
    """``(theta_dd, q_dd)`` of ``M a + c = [0, tau]`` (the planar tail paper, eq. (2); module
    docstring) from ``S0 = d00 + d11``, ``m01``, ``m11``, ``d10 = mu r l cos q``,
    ``s10 = mu r l sin q`` and the rates: Cramer's rule on the 2x2 ``M``. Plain arithmetic, so
    numpy arrays, floats and CasADi symbols alike go through this one formula, and numba
    compiles it into the batch kernels (:mod:`reorient.sim.batch_kernels`)."""
    m00 = S0 + 2.0 * d10
    n = m01 + d10
    r0 = s10 * (wq * wq + 2.0 * wq * wb)  # right-hand side, first row
    r1 = tau - s10 * wb * wb
    det = m00 * m11 - n * n
    return (m11 * r0 - n * r1) / det, (m00 * r1 - n * r0) / det


def tail_terms(S: Any, n: Any, m11: Any, s10: Any, q_dot: Any) -> tuple[Any, Any]:
    """``(D, C)`` of the planar tail paper, eq. (9) (:meth:`PlanarTwoBody.reduced_tail_dynamics`)
    from ``S = M00``, ``n = M01``, ``m11``, ``s10 = mu r l sin q``: ``D = (S m11 - n^2) / S``,
    ``C = n (S - n) s10 q_dot / S^2``. Plain arithmetic (numpy, floats, compiled kernels)."""
    return (S * m11 - n * n) / S, n * (S - n) * s10 * q_dot / (S * S)


def body_terms(S: Any, n: Any, m11: Any, s10: Any, q_dot: Any, theta_dot: Any) -> tuple[Any, Any]:
    """``(D*, C*)`` of the planar tail paper, eq. (11) (:meth:`PlanarTwoBody.reduced_body_dynamics`):
    ``D* = n - m11 S / n``, ``C* = m11 s10 (q_dot^2 + 2 q_dot theta_dot) / n + s10 theta_dot^2``."""
    return (n - m11 * S / n,
            m11 * s10 * (q_dot * q_dot + 2.0 * q_dot * theta_dot) / n + s10 * theta_dot * theta_dot)


def check_limits(field: str, value: object) -> tuple[float, float]:
    """``(lower, upper)`` joint stops (rad): two finite real numbers, ``lower < upper``, else
    :class:`InvalidParameterError` naming ``field``."""
    label("field", field)
    try:
        shape = np.shape(value)
    except ValueError:  # ragged
        shape = None
    if isinstance(value, str | bytes) or shape != (2,):
        raise InvalidParameterError(field, value, "(lower, upper), two angles in rad")
    lo, hi = (real(f"{field}[{i}]", v) for i, v in enumerate(value))  # type: ignore[union-attr]
    if not (lo < hi and math.isfinite(lo) and math.isfinite(hi)):
        raise InvalidParameterError(field, value, "finite, lower < upper (None: no stops)")
    return lo, hi


def check_planar(field: str, value: object) -> PlanarTwoBody:
    """``value`` if it is a :class:`PlanarTwoBody`, else :class:`InvalidTypeError` naming ``field``."""
    label("field", field)
    if not isinstance(value, PlanarTwoBody):
        raise InvalidTypeError(field, value, f"a PlanarTwoBody, not {type(value).__name__}")
    return value


@dataclass(frozen=True)
class PlanarTwoBody:
    """Body + appendage in the plane (the planar tail paper, sec. 2; the motor template report, sec. III-IV).

    Attributes (SI)
    ---------------
    body_mass
        ``m0`` (kg), > 0.
    body_inertia
        ``I0`` about the body CoM (kg m²), > 0.
    appendage_mass
        ``m1`` (kg), > 0.
    appendage_inertia
        ``I1`` about the appendage CoM (kg m²), >= 0 (0 = point-mass tail).
    hinge_offset
        ``r``, body CoM to joint (m), >= 0.
    appendage_length
        ``l``, joint to appendage CoM (m), >= 0 (0 = reaction wheel).
    rotor_inertia
        ``J_r``, the spin inertia of a motor rotor carried by the body (kg m²), >= 0 (module
        docstring; its locked inertia is counted in ``body_inertia``).
    rotor_ratio
        ``G``, the rotor's turns per joint turn (the gear ratio), > 0.
    limits
        ``(lower, upper)`` joint stops on ``q`` (rad), or None (module docstring).
    stop_holding_torque
        ``tau_h`` (N m), >= 0: the torque the stops hold within 1 degree (module docstring);
        0 for the 50 Hz stop alone.
    """

    body_mass: float
    body_inertia: float
    appendage_mass: float
    appendage_inertia: float
    hinge_offset: float
    appendage_length: float
    rotor_inertia: float = 0.0
    rotor_ratio: float = 1.0
    limits: tuple[float, float] | None = None
    stop_holding_torque: float = 0.0

    state_names: ClassVar[tuple[str, ...]] = ("theta", "q", "theta_dot", "q_dot")
    input_names: ClassVar[tuple[str, ...]] = ("tau",)

    def __post_init__(self) -> None:
        # store the validated floats (a numpy scalar or a numeric string becomes a float)
        for name, check in (("body_mass", positive), ("body_inertia", positive),
                            ("appendage_mass", positive), ("appendage_inertia", nonnegative),
                            ("hinge_offset", nonnegative), ("appendage_length", nonnegative),
                            ("rotor_inertia", nonnegative), ("rotor_ratio", positive),
                            ("stop_holding_torque", nonnegative)):
            object.__setattr__(self, name, check(name, getattr(self, name)))
        if self.limits is not None:
            object.__setattr__(self, "limits", check_limits("limits", self.limits))
        if self.appendage_inertia == 0.0 and self.appendage_length == 0.0:
            raise InvalidParameterError(
                "appendage_inertia", self.appendage_inertia,
                "> 0 when appendage_length = 0 (a point mass on the hinge cannot be driven)")
        for name, value, culprit in (("d00", self.d00, "hinge_offset"), ("d11", self.d11, "appendage_length"),
                                     ("d00 + d11", self.d00 + self.d11, "body_inertia"),
                                     ("m11", self.m11, "rotor_inertia")):
            if not value < math.inf:
                raise InvalidParameterError(culprit, getattr(self, culprit),
                                            f"small enough that the inertia {name} is finite")

    # -- named constructors: the five cases of the planar tail paper, Table 1 ------------------------------
    @classmethod
    def point_mass_tail(cls, m0: float, I0: float, m1: float, r: float, l: float) -> PlanarTwoBody:
        """Tail hinged at ``r`` from the body CoM, ``I1 = 0`` (Table 1, eq. (3))."""
        return cls(m0, I0, m1, 0.0, r, l)

    @classmethod
    def tail_at_com(cls, m0: float, I0: float, m1: float, l: float) -> PlanarTwoBody:
        """Point-mass tail hinged at the body CoM, ``I1 = r = 0`` (Table 1, eq. (4))."""
        return cls(m0, I0, m1, 0.0, 0.0, l)

    @classmethod
    def offset_wheel(cls, m0: float, I0: float, m1: float, I1: float, r: float) -> PlanarTwoBody:
        """Reaction wheel hinged at ``r`` from the body CoM, ``l = 0`` (Table 1, eq. (5))."""
        return cls(m0, I0, m1, I1, r, 0.0)

    @classmethod
    def beanie(cls, m0: float, I0: float, m1: float, I1: float) -> PlanarTwoBody:
        """Reaction wheel at the body CoM, ``l = r = 0``: "Elroy's beanie" (Table 1, eq. (6))."""
        return cls(m0, I0, m1, I1, 0.0, 0.0)

    # -- derived constants --------------------------------------------------------------------
    @cached_property
    def total_mass(self) -> float:
        return self.body_mass + self.appendage_mass

    @cached_property
    def mu(self) -> float:
        """Effective (reduced) mass ``m0 m1 / (m0 + m1)`` (the planar tail paper, sec. 2.1; the
        motor template report, eq. (50)); as ``m_small / (1 + m_small / m_large)`` when the
        product overflows (a 1e308 kg tail on a 2 kg body: ``mu`` is 2 kg, not infinite)."""
        m0, m1 = self.body_mass, self.appendage_mass
        product = m0 * m1
        if product < math.inf:
            return product / self.total_mass
        small, large = min(m0, m1), max(m0, m1)
        return small / (1.0 + small / large)

    @cached_property
    def d00(self) -> float:
        """``I0 + mu r^2``: body inertia about the hinge-referred point (the planar tail paper, Appendix)."""
        return self.body_inertia + self.mu * self.hinge_offset * self.hinge_offset

    @cached_property
    def d11(self) -> float:
        """``I1 + mu l^2``: appendage inertia term (the planar tail paper, Appendix)."""
        return self.appendage_inertia + self.mu * self.appendage_length * self.appendage_length

    @cached_property
    def rotor_coupling(self) -> float:
        """``rho = G J_r`` (kg m²): the rotor's momentum per unit joint rate (module docstring)."""
        return self.rotor_ratio * self.rotor_inertia

    @cached_property
    def m01(self) -> float:
        """``d11 + G J_r``: the shape-independent part of ``M01`` (module docstring)."""
        return self.d11 + self.rotor_coupling

    @cached_property
    def m11(self) -> float:
        """``M11 = d11 + G^2 J_r`` (kg m²): the joint's inertia, rotor reflected (module docstring)."""
        return self.d11 + self.rotor_ratio * self.rotor_coupling

    def with_rotor(self, motor: Motor | None) -> PlanarTwoBody:
        """This system with ``motor``'s rotor on the body (``J_r``, ``G``; module docstring);
        itself for None or a rotorless motor."""
        if motor is None or motor.rotor_inertia == 0.0:
            return self if self.rotor_inertia == 0.0 else dataclasses.replace(self, rotor_inertia=0.0)
        return dataclasses.replace(self, rotor_inertia=motor.rotor_inertia, rotor_ratio=motor.gear_ratio)

    def with_limits(self, limits: tuple[float, float] | None, holding_torque: float = 0.0
                    ) -> PlanarTwoBody:
        """This system with joint stops ``limits`` (rad) or none, holding ``holding_torque``
        (N m) within 1 degree (module docstring)."""
        return dataclasses.replace(self, limits=limits, stop_holding_torque=holding_torque)

    @cached_property
    def stop(self) -> tuple[float, float, float, float] | None:
        """``(lower, upper, stiffness, damping)`` of the joint's stop law (module docstring), or
        None without :attr:`limits`."""
        if self.limits is None:
            return None
        from reorient.models.stops import STOP_DAMPING_RATIO, STOP_DEFLECTION, STOP_FREQUENCY

        m = float(self.reduced_tail_dynamics(0.0, 0.0)[0])  # D(0), eq. (9)
        k = max(m * STOP_FREQUENCY**2, self.stop_holding_torque / STOP_DEFLECTION)
        return (*self.limits, k, 2.0 * STOP_DAMPING_RATIO * math.sqrt(k * m))

    def stop_torque(self, q: float, q_dot: float) -> float:
        """The stop's torque on the joint at ``(q, q_dot)`` (0 inside the limits or without
        them), the law of :func:`reorient.models.stops.stop_torque_one`."""
        if self.limits is None or self.limits[0] <= q <= self.limits[1]:
            return 0.0
        from reorient._kernels.scalar import stop_torque_one

        return float(stop_torque_one(q, q_dot, *self.stop))  # type: ignore[misc]

    @cached_property
    def coupling(self) -> float:
        """``mu r l``: amplitude of the configuration-dependent inertia."""
        return self.mu * self.hinge_offset * self.appendage_length

    @property
    def anchor_inertia(self) -> float:
        """Template ``I_d = d00 = I0 + mu r^2`` (kg m²): the body-side inertia the joint torque
        accelerates where ``d10 = 0`` (the motor template report, sec. I, anchored by the planar
        tail paper, eq. (1)); with a rotor ``-D*`` there, ``(S m11 - m01^2) / m01`` (eq. (11))."""
        if self.rotor_inertia == 0.0:
            return self.d00
        S = self.d00 + self.d11
        return (S * self.m11 - self.m01 * self.m01) / self.m01

    @cached_property
    def xi(self) -> float:
        """The motor template report's
        ``xi_t = (I_t + m_r l_t^2) / (I_b + I_t + m_r (l_b^2 + l_t^2))`` in [0, 1); with a
        rotor, ``(d11 + G J_r) / (d00 + d11)`` (the connection where ``d10 = 0``)."""
        return self.m01 / (self.d00 + self.d11)

    @cached_property
    def eta(self) -> float:
        """The motor template report's ``eta = m_r l_b l_t / (I_t + m_r l_t^2)`` (0 for a wheel
        or a CoM hinge)."""
        return self.coupling / self.d11

    def dimensionless(self) -> DimensionlessTail:
        """The motor template report dimensionless pair ``(xi_t, eta)`` of this system (a
        rotorless one: a rotor adds parameters the pair does not have)."""
        if self.rotor_inertia != 0.0:
            raise InvalidParameterError("rotor_inertia", self.rotor_inertia,
                                        "0 for the dimensionless pair (xi_t, eta) of the motor "
                                        "template report, sec. III")
        return DimensionlessTail(self.xi, self.eta)

    # -- kinematics ---------------------------------------------------------------------------
    def positions(self, theta: ArrayLike, q: ArrayLike) -> dict[str, np.ndarray]:
        """Body CoM, hinge and appendage CoM relative to the system CoM, each ``(..., 2)`` (m)."""
        theta = np.asarray(theta, dtype=float)
        q = np.asarray(q, dtype=float)
        e_body = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        e_app = np.stack([np.cos(theta + q), np.sin(theta + q)], axis=-1)
        d = self.hinge_offset * e_body + self.appendage_length * e_app  # body CoM -> appendage CoM
        body = -self.appendage_mass / self.total_mass * d
        return {"body": body, "hinge": body + self.hinge_offset * e_body,
                "appendage": body + d}

    # -- dynamics kernels (the planar tail paper, Table 1) --------------------------------------------------
    def _inertia(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M00, M01, d10)`` at shape ``q``: ``d10 = mu r l cos q``, ``M01 = m01 + d10``,
        ``M00 = d00 + d11 + 2 d10`` (the planar tail paper, eq. (2); ``m01 = d11`` without a
        rotor); every kernel below reads them here."""
        d10 = self.coupling * np.cos(np.asarray(q, dtype=float))
        return self.d00 + self.d11 + 2.0 * d10, self.m01 + d10, d10

    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """``M(q)``, shape ``(..., 2, 2)``, coordinates ``(theta, q)`` (the planar tail paper, eq. (2))."""
        m00, m01, d10 = self._inertia(q)
        m11 = np.broadcast_to(self.m11, np.shape(d10))
        return np.stack([np.stack([m00, m01], -1), np.stack([m01, m11], -1)], -2)

    def bias(self, q: ArrayLike, theta_dot: ArrayLike, q_dot: ArrayLike) -> np.ndarray:
        """Velocity terms ``c`` with ``M a + c = [0, tau]``, shape ``(..., 2)`` (the planar tail
        paper, eq. (2))."""
        s10 = self.coupling * np.sin(np.asarray(q, dtype=float))
        return np.stack([-s10 * (q_dot**2 + 2.0 * q_dot * theta_dot), s10 * theta_dot**2], -1)

    def forward_dynamics(self, x: np.ndarray, tau: ArrayLike) -> np.ndarray:
        """``x_dot = f(x, tau)`` for ``x = [theta, q, theta_dot, q_dot]`` (batched over ``...``).

        Solves the planar tail paper, eq. (2) in closed form (:func:`accelerations`); with
        :attr:`limits` the stop's torque is added to ``tau`` (one state only: a batch with stops
        goes through the batch rollouts).
        """
        x = np.asarray(x, dtype=float)
        tau = np.asarray(tau, dtype=float)
        if tau.shape[-1:] == (1,) and tau.ndim == x.ndim:
            tau = tau[..., 0]
        single = x.ndim == 1  # one state: Python floats and math are ~10x faster than 0-d numpy
        if single:
            q, wb, wq = float(x[1]), float(x[2]), float(x[3])
            tau, cos, sin = float(tau), math.cos, math.sin
            if self.limits is not None:
                tau += self.stop_torque(q, wq)
        else:
            if self.limits is not None:
                raise InvalidParameterError("x", x.shape, "one state (a 1-D array) for a system with "
                                            "stops (batches: reorient.sim.batch)")
            q, wb, wq = x[..., 1], x[..., 2], x[..., 3]
            cos, sin = np.cos, np.sin
        acc_b, acc_q = accelerations(self.d00 + self.d11, self.m01, self.m11, self.coupling * cos(q),
                                     self.coupling * sin(q), wb, wq, tau)
        if single:
            return np.array((wb, wq, acc_b, acc_q))
        return np.stack([wb, wq, acc_b, acc_q], -1)

    def momentum(self, x: np.ndarray) -> np.ndarray:
        """Angular momentum about the system CoM (the planar tail paper, eq. (1)) (kg m²/s)."""
        x = np.asarray(x, dtype=float)
        m00, m01, _ = self._inertia(x[..., 1])
        return m00 * x[..., 2] + m01 * x[..., 3]

    def locked_inertia(self, q: ArrayLike) -> np.ndarray:
        """Inertia of the system locked at shape ``q``: ``d00 + d11 + 2 d10`` (kg m²)."""
        return self._inertia(q)[0]

    def connection(self, q: ArrayLike) -> np.ndarray:
        """``dtheta/dq`` at zero momentum: ``-(d11 + d10) / (d00 + d11 + 2 d10)`` (from eq. (1))."""
        m00, m01, _ = self._inertia(q)
        return -m01 / m00

    def body_rate(self, q: ArrayLike, q_dot: ArrayLike, h0: ArrayLike = 0.0) -> np.ndarray:
        """``theta_dot`` from eq. (1) solved for the body rate: ``(h0 - (d11 + d10) q_dot) / M00``."""
        m00, m01, _ = self._inertia(q)
        return (h0 - m01 * np.asarray(q_dot)) / m00

    def uncoupled_angles(self, q0: float, q1: float) -> np.ndarray:
        """Angles of the closed sweep ``q0 -> q1`` where ``M01(q) = d11 + mu r l cos q = 0``,
        ordered along the sweep.

        There the appendage's motion exerts no torque on the body (the connection vanishes and
        the planar tail paper, eq. (11) is singular). They exist only when ``mu r l >= d11`` (a tail hinged
        farther from the body CoM than its own radius of gyration): ``q = ±q* + 2 pi n``,
        ``cos q* = -d11 / (mu r l)``. Equality within ``1e-12`` (e.g. ``r = l``, ``I1 = 0``)
        counts, giving ``q* = pi``. A sweep with more than :data:`MAX_UNCOUPLED_ANGLES` of them
        raises :class:`InvalidParameterError` (naming ``q1``) instead of listing them.
        """
        a, b = finite("q0", q0), finite("q1", q1)
        k = self.coupling
        if k == 0.0 or k < self.m01 * (1.0 - COUPLING_RTOL):
            return np.empty(0)
        q_star = float(np.arccos(max(-self.m01 / k, -1.0)))
        lo, hi = min(a, b), max(a, b)
        two_pi = 2.0 * np.pi
        turns = [(base, math.ceil((lo - base) / two_pi - 1e-12), math.floor((hi - base) / two_pi + 1e-12))
                 for base in (q_star, -q_star)]
        count = sum(max(n1 - n0 + 1, 0) for _, n0, n1 in turns)
        if count > MAX_UNCOUPLED_ANGLES:
            raise InvalidParameterError(
                "q1", q1, f"a sweep from q0 = {q0!r} with at most {MAX_UNCOUPLED_ANGLES} angles where "
                f"M01 = 0 (this one has {count}, two per turn)")
        roots = {base + two_pi * n for base, n0, n1 in turns for n in range(n0, n1 + 1)}
        return np.array(sorted(roots, reverse=b < a))

    def first_uncoupled_angle(self, q0: float, q1: float) -> float | None:
        """The first angle of the sweep ``q0 -> q1`` where ``M01 = 0``
        (:meth:`uncoupled_angles`), or None. ``M01`` is ``2 pi``-periodic, so the first one lies
        within a turn of ``q0`` and only that turn is searched, however long the sweep."""
        a, b = finite("q0", q0), finite("q1", q1)
        turn = 2.0 * np.pi
        blind = self.uncoupled_angles(a, min(b, a + turn) if b >= a else max(b, a - turn))
        return float(blind[0]) if blind.size else None

    # -- reduced dynamics (the planar tail paper, sec. 3 and Appendix) --------------------------------------
    def reduced_tail_dynamics(self, q: ArrayLike, q_dot: ArrayLike, h0: ArrayLike = 0.0
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(D, C, G)`` of the planar tail paper, eq. (9):
        ``D(q) q_dd + C(q, q_dot) q_dot + G(q, h0^2) = tau``.

        Appendix (verified as printed): with ``S = d00 + d11 + 2 d10``,
        ``D = (d00 d11 - d10^2) / S``, ``C = (d00 + d10)(d11 + d10) s10 q_dot / S^2``,
        ``G = s10 h0^2 / S^2``. The terms linear in ``h0`` cancel exactly. In ``(S, M01, m11)``
        (rotor included, module docstring) ``D = (S m11 - M01^2) / S`` and
        ``C = M01 (S - M01) s10 q_dot / S^2``, the printed forms at ``J_r = 0``.
        """
        q = np.asarray(q, dtype=float)
        S, n, _ = self._inertia(q)
        s10 = self.coupling * np.sin(q)
        D, C = tail_terms(S, n, self.m11, s10, np.asarray(q_dot))
        G = s10 * np.asarray(h0) ** 2 / S**2
        return D, C, G

    def reduced_body_dynamics(self, q: ArrayLike, q_dot: ArrayLike, theta_dot: ArrayLike
                              ) -> tuple[np.ndarray, np.ndarray]:
        """``(D*, C*)`` of the planar tail paper, eq. (11):
        ``D*(q) theta_dd + C*(q, q_dot, theta_dot) = tau``.

        Appendix (verified as printed): ``D* = d11 + d10 - d11 S / (d11 + d10)``,
        ``C* = d11 s10 (q_dot^2 + 2 q_dot theta_dot) / (d11 + d10) + s10 theta_dot^2``; with a
        rotor ``d11`` reads ``m11`` and ``d11 + d10`` reads ``M01`` (module docstring).
        Raises :class:`SingularityError` where ``d11 + d10 = 0`` (the appendage's motion
        exerts no torque on the body, possible only when ``mu r l > d11``).
        """
        q = np.asarray(q, dtype=float)
        S, n, _ = self._inertia(q)
        s10 = self.coupling * np.sin(q)
        if np.any(np.abs(n) <= 1e-12 * (self.m01 + self.coupling)):
            raise SingularityError(f"D*(q) is singular at q = {q!r}: d11 + mu r l cos q = 0, "
                                   "the appendage cannot accelerate the body there")
        return body_terms(S, n, self.m11, s10, np.asarray(q_dot), np.asarray(theta_dot))

    # -- the motor template report's forms (eqs. (63)-(65)) ----------------------------------
    def to_seed002(self, x: np.ndarray, coords: str = "br") -> np.ndarray:
        """Map ``[theta, q, theta_dot, q_dot]`` to the motor template report's
        ``[theta_b, theta_r, ...]`` ("br")
        or ``[theta_b, theta_t, ...]`` ("bt"), with ``theta_r = q + pi``."""
        x = np.asarray(x, dtype=float)
        th, q, wb, wq = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
        if coords == "br":
            return np.stack([th, q + np.pi, wb, wq], -1)
        if coords == "bt":
            return np.stack([th, th + q + np.pi, wb, wb + wq], -1)
        raise InvalidParameterError("coords", coords, "'br' or 'bt'")

    def from_seed002(self, y: np.ndarray, coords: str = "br") -> np.ndarray:
        """Inverse of :meth:`to_seed002`."""
        y = np.asarray(y, dtype=float)
        if coords == "br":
            return np.stack([y[..., 0], y[..., 1] - np.pi, y[..., 2], y[..., 3]], -1)
        if coords == "bt":
            return np.stack([y[..., 0], y[..., 1] - y[..., 0] - np.pi, y[..., 2],
                             y[..., 3] - y[..., 2]], -1)
        raise InvalidParameterError("coords", coords, "'br' or 'bt'")

    def seed002_dynamics(self, y: np.ndarray, tau002: ArrayLike, coords: str = "bt") -> np.ndarray:
        """``y_dot`` from the motor template report's own equations, in its parameters and torque sign.

        ``coords="bt"``: eqs. (63)-(64), ``y = [theta_b, theta_t, rates]``,
        ``M = [[I_b + m_r l_b^2, -m_r l_b l_t cos theta_r], [., I_t + m_r l_t^2]]``,
        ``c = [m_r l_b l_t sin theta_r theta_t_dot^2, -m_r l_b l_t sin theta_r theta_b_dot^2]``,
        right-hand side ``[1, -1] tau``. ``coords="br"``: eq. (65), right-hand side ``[0, -1] tau``.
        """
        y = np.asarray(y, dtype=float)
        tau = np.asarray(tau002, dtype=float)
        Ib, It, mr = self.body_inertia, self.appendage_inertia, self.mu
        lb, lt = self.hinge_offset, self.appendage_length
        k = mr * lb * lt
        if coords == "bt":
            th_r = y[..., 1] - y[..., 0]
            wb, wt = y[..., 2], y[..., 3]
            m00 = np.broadcast_to(Ib + mr * lb**2, th_r.shape)
            m01 = -k * np.cos(th_r)
            m11 = np.broadcast_to(It + mr * lt**2, th_r.shape)
            r0 = tau - k * np.sin(th_r) * wt**2
            r1 = -tau + k * np.sin(th_r) * wb**2
        elif coords == "br":
            th_r = y[..., 1]
            wb, wr = y[..., 2], y[..., 3]
            m11 = np.broadcast_to(It + mr * lt**2, th_r.shape)
            m01 = m11 - k * np.cos(th_r)
            m00 = Ib + It + mr * (lt**2 + lb**2 - 2.0 * lb * lt * np.cos(th_r))
            r0 = -k * np.sin(th_r) * (2.0 * wb * wr + wr**2)
            r1 = -tau + k * np.sin(th_r) * wb**2
        else:
            raise InvalidParameterError("coords", coords, "'br' or 'bt'")
        det = m00 * m11 - m01**2
        a0 = (m11 * r0 - m01 * r1) / det
        a1 = (m00 * r1 - m01 * r0) / det
        return np.stack([y[..., 2], y[..., 3], a0, a1], -1)


@dataclass(frozen=True)
class DimensionlessTail:
    """The motor template report's dimensionless tail ``(xi_t, eta)`` (sec. III), realizability enforced.

    A pair is realizable by positive physical parameters iff ``0 < xi < 1``, ``eta >= 0`` and
    ``eta^2 < (1 - xi) / xi`` (eq. (52)); eq. (53), ``2 xi eta < 1``, then follows, since
    ``2 xi eta < 2 sqrt(xi (1 - xi)) <= 1``. (``eta = 0`` is the wheel / CoM-hinge limit.)
    """

    xi: float
    eta: float

    def __post_init__(self) -> None:
        xi = finite("xi", self.xi)
        eta = finite("eta", self.eta)
        object.__setattr__(self, "xi", xi)
        object.__setattr__(self, "eta", eta)
        if not 0.0 < xi < 1.0:
            raise UnrealizableError("xi", self.xi, "in (0, 1) (the motor template report, sec. III-A)")
        if eta < 0.0:
            raise UnrealizableError("eta", self.eta, ">= 0 (the motor template report, sec. III-A)")
        bound = np.sqrt((1.0 - xi) / xi)
        if eta >= bound:
            raise UnrealizableError("eta", self.eta,
                                    f"< sqrt((1 - xi)/xi) = {bound:.6g} for xi = {xi:g} "
                                    "(the motor template report, eq. (52))")

    def connection(self, theta_r: ArrayLike) -> np.ndarray:
        """``A(theta_r) = xi (1 - eta cos theta_r) / (1 - 2 xi eta cos theta_r)`` = -dtheta_b/dtheta_r."""
        c = np.cos(np.asarray(theta_r, dtype=float))
        return self.xi * (1.0 - self.eta * c) / (1.0 - 2.0 * self.xi * self.eta * c)

    def body_stroke(self, theta_r1: ArrayLike, theta_r2: ArrayLike) -> np.ndarray:
        """Body rotation over a tail sweep, the motor template report, eq. (57), branch-cut free.

        ``dtheta_b = -(theta_r2 - theta_r1)/2 + (1 - 2 xi)/sqrt(1 - (2 xi eta)^2) (R2 - R1)`` with
        ``R(th) = arctan(k tan(th/2))``, ``k = sqrt((1 + 2 xi eta)/(1 - 2 xi eta))``, taken on its
        continuous branch (:func:`unwrapped_half_angle_arctan`) so long sweeps are exact.
        """
        p = 2.0 * self.xi * self.eta
        k = np.sqrt((1.0 + p) / (1.0 - p))
        R = unwrapped_half_angle_arctan
        t1 = finite_array("theta_r1", theta_r1)
        t2 = finite_array("theta_r2", theta_r2)
        return -(t2 - t1) / 2.0 + (1.0 - 2.0 * self.xi) / np.sqrt(1.0 - p**2) * (R(k, t2) - R(k, t1))


def unwrapped_half_angle_arctan(k: ArrayLike, angle: ArrayLike) -> np.ndarray:
    """``arctan(k tan(angle/2))`` continued continuously through ``angle = ±pi, ±3pi, ...``.

    The printed closed forms (the planar tail paper, eq. (7); the motor template report,
    eq. (57)) jump by ``pi`` wherever
    ``tan(angle/2)`` passes a pole; adding ``n pi`` on the ``n``-th branch gives the
    increasing antiderivative, with ``F(angle + 2 pi) = F(angle) + pi``.
    """
    k = finite_array("k", k)
    u = finite_array("angle", angle) / 2.0
    n = np.floor((u + np.pi / 2.0) / np.pi)
    u_red = u - n * np.pi  # in [-pi/2, pi/2): cos >= 0, so atan2 equals arctan(k tan u)
    return np.arctan2(k * np.sin(u_red), np.cos(u_red)) + n * np.pi

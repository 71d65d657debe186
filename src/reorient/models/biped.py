"""Wheeled-foot biped in the sagittal plane (the wheeled biped appendix).

The wheeled biped appendix writes the joint-space dynamics of a three-link chain on a moving base as::

    tau = M(q, theta0) q_dd + C(q, q_d, theta0, theta0_d) + G(q, theta0) a

This module derives that model from the kinematics below (the tests re-derive it with a
sympy Lagrangian and with Pinocchio, and compare it entry by entry with the printed one;
see ``docs/errata.md``, the wheeled biped appendix).

Geometry and signs
------------------
Plane axes ``x`` forward, ``y`` up, angles positive counter-clockwise about ``z`` (out of
the page, the right-hand rule). The *base* is the wheel: its centre ``p0 = (x0, y0)`` is
joint 1 (the wheel axle) and ``theta0`` is its pitch. Link 1 is the shank, link 2 the
thigh, link 3 the torso; ``q = (theta1, theta2, theta3)`` are relative joint angles (wheel
motor, knee, hip) and link ``k`` has the absolute pitch
``phi_k = theta0 + theta1 + ... + theta_k`` (``theta1`` is the shank pitch relative to
the wheel). A link of pitch ``phi`` points along ``e(phi) = (-sin phi, cos phi)``, so
``phi = 0`` is upright and ``phi > 0`` leans backwards (nose-up for a robot facing ``+x``).
Nothing in the appendix's equation needs the base to be the wheel: any frame carried by joint 1
works (e.g. a non-rotating cart, ``theta0 = 0``, or a slope of pitch ``theta0``); reading it
as the wheel makes ``tau1`` the wheel-motor torque and lets flight use the wheel's spin.
CoM positions::

    r_1 = p0 + x1c e(phi_1)
    r_2 = p0 + l1  e(phi_1) + x2c e(phi_2)
    r_3 = p0 + l1  e(phi_1) + l2  e(phi_2) + l3 e(phi_3)

so ``l3`` is the **torso CoM distance** (hip to torso CoM): the appendix uses ``l_3`` for it
(and once ``x_3``); the torso's length beyond its CoM never enters the dynamics.

What ``a`` holds
----------------
``a = (x0_dd, y0_dd + g, theta0_dd)``: the base-point acceleration *minus gravity*
(gravity ``(0, -g)`` is an upward base acceleration ``g`` in the base's frame of free fall),
expressed in the inertial frame, and the base's angular acceleration. ``G a`` is then the
whole gravity + base-motion term; the matrix multiplying ``a`` is :meth:`base_coupling`.
Its columns are ``(-sum m d cos phi, -sum m d sin phi, M[:, 0])`` over the links outboard of
each joint: the printed ``g_ij`` is the entry for *component i of a* on *joint j*, i.e. the
printed ``G`` is the transpose of the matrix that multiplies ``a`` (the wheeled biped appendix erratum).

Floating base
-------------
With base coordinates ``(x0, y0, theta0)`` the same kinematics give the 6x6 mass matrix
and velocity-product vector of the free-floating robot (the wheel adds mass ``m0`` and
inertia ``I0`` at ``p0``); the appendix's ``M``, ``C`` and ``G`` are its joint rows
(:func:`floating_terms`). In flight the base forces vanish.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from reorient._validate import nonnegative, positive, real, real_array, typed_args, typed_fields
from reorient.constants import G_EARTH
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.models.contracts import StateLayout, condensed

#: which links each coordinate (theta0, theta1, theta2, theta3) rotates: S[k, i] = 1 if i <= k+1
_ROTATES = np.tril(np.ones((3, 4)), k=1)
#: base coordinates (x0, y0, theta0) then joints, the floating-base coordinate order
FLOATING_COORDINATES = ("x0", "y0", "theta0", "theta1", "theta2", "theta3")
#: the state of a floating-base biped plant (coordinates, then their rates) and its inputs
FLOATING_STATE = (*FLOATING_COORDINATES, *(f"{n}_dot" for n in FLOATING_COORDINATES))
JOINT_TORQUES = ("tau1", "tau2", "tau3")


@dataclass(frozen=True)
class BipedParams:
    """Links of the sagittal chain (the wheeled biped appendix symbols), SI units.

    Attributes
    ----------
    m1, m2, m3
        Shank, thigh and torso masses (kg), > 0.
    l1, l2
        Shank length (wheel axle to knee) and thigh length (knee to hip) (m), > 0.
    l3
        **Torso CoM distance**: hip (joint 3) to torso CoM (m), > 0.
    x1c, x2c
        Axle to shank CoM and knee to thigh CoM (m), >= 0.
    I1, I2, I3
        Link inertias about their own CoM, about the pitch axis (kg m²), > 0.
    """

    m1: float
    m2: float
    m3: float
    l1: float
    l2: float
    l3: float
    x1c: float
    x2c: float
    I1: float
    I2: float
    I3: float

    def __post_init__(self) -> None:
        typed_fields(self)
        for f in fields(self):
            check = nonnegative if f.name in ("x1c", "x2c") else positive
            object.__setattr__(self, f.name, check(f.name, getattr(self, f.name)))

    @classmethod
    def default(cls) -> BipedParams:
        """A 10 kg-class wheeled biped, both legs lumped into one sagittal leg.

        Magnitudes follow published robots of this class (ETH Zurich's Ascento is about
        10 kg with wheels of about 0.1 m radius): 0.2 m shank and thigh, a 7 kg torso whose
        CoM is 0.1 m above the hip. Inertias are uniform rods (``m L^2 / 12``) for the legs
        and a 0.3 m x 0.2 m uniform box for the torso.
        """
        m1, m2, m3, l1, l2 = 0.8, 1.2, 7.0, 0.2, 0.2
        return cls(m1=m1, m2=m2, m3=m3, l1=l1, l2=l2, l3=0.1, x1c=0.1, x2c=0.1,
                   I1=m1 * l1**2 / 12.0, I2=m2 * l2**2 / 12.0,
                   I3=m3 * (0.3**2 + 0.2**2) / 12.0)

    @property
    def levers(self) -> np.ndarray:
        """``Lambda[k, a]``: lever of link ``a``'s direction in CoM ``k``'s position (m)."""
        return np.array([[self.x1c, 0.0, 0.0],
                         [self.l1, self.x2c, 0.0],
                         [self.l1, self.l2, self.l3]])


@dataclass(frozen=True)
class WheelParams:
    """The base body (both wheels lumped), centred on joint 1.

    Attributes
    ----------
    mass
        ``m0`` (kg), > 0.
    inertia
        ``I0`` about the axle (kg m²), > 0.
    radius
        Rolling radius (m), > 0; used only when the base rolls (stance).
    """

    mass: float
    inertia: float
    radius: float

    def __post_init__(self) -> None:
        typed_fields(self)
        for name in ("mass", "inertia", "radius"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))

    @classmethod
    def default(cls) -> WheelParams:
        """Two 0.3 kg wheels of 0.1 m radius with rim-heavy inertia ``0.7 m r^2``."""
        m, r = 0.6, 0.1
        return cls(mass=m, inertia=0.7 * m * r**2, radius=r)


@typed_args
def absolute_angles(q: np.ndarray, theta0: np.ndarray | float) -> np.ndarray:
    """Link pitches ``phi_k = theta0 + theta1 + ... + theta_k`` (the wheeled biped appendix: ``c_0123`` etc.).

    ``q`` is (..., 3) and ``theta0`` broadcasts against its leading axes.
    """
    q = real_array("q", q)
    if q.ndim == 0 or q.shape[-1] != 3:
        raise InvalidParameterError("q", q.shape, "(..., 3) joint angles")
    t0 = real_array("theta0", theta0)
    if t0.ndim > q.ndim - 1 or np.broadcast_shapes(t0.shape, q.shape[:-1]) != q.shape[:-1]:
        raise InvalidParameterError("theta0", t0.shape, f"a number or an array that broadcasts "
                                    f"against q's leading axes {q.shape[:-1]}")
    return t0[..., None] + np.cumsum(q, axis=-1)


#: rate rows of the wheel and the links: d(pitch rate)/d(floating velocity), (4, 6)
_RATE_ROWS = np.zeros((4, 6))
_RATE_ROWS[0, 2] = 1.0
_RATE_ROWS[1:, 2:] = _ROTATES
_RATE_ROWS.setflags(write=False)


@dataclass(frozen=True)
class _Bodies:
    """Wheel + three links at one configuration (bodies 0..3)."""

    phi: np.ndarray           # (3,) link pitches
    sin: np.ndarray           # (3,)
    cos: np.ndarray           # (3,)
    mass: np.ndarray          # (4,)
    inertia: np.ndarray       # (4,)
    position: np.ndarray      # (4, 2) CoM minus p0
    jacobian: np.ndarray      # (4, 2, 6) d(CoM velocity)/d(floating velocity)


def _check_parts(p: object, wheel: object) -> None:
    """``p`` must be a :class:`BipedParams` and ``wheel`` a :class:`WheelParams` or None."""
    if not isinstance(p, BipedParams):
        raise InvalidTypeError("params", p, "a BipedParams")
    if wheel is not None and not isinstance(wheel, WheelParams):
        raise InvalidTypeError("wheel", wheel, "a WheelParams or None")


def _joints(field: str, value: object) -> np.ndarray:
    """The three joint angles (or rates) as a float array; a wrong type or shape raises, NaN
    passes (a kernel propagates it, as numpy does). A float array of shape (3,) is taken as is
    (the hot path of a simulation)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (3,):
        return value
    return real_array(field, value, (3,))


def _bodies(p: BipedParams, q: np.ndarray, theta0: float,
            wheel: WheelParams | None) -> _Bodies:
    """Raw kinematics of every body (the one place positions and Jacobians are formed).

    ``e(phi) = (-sin phi, cos phi)``, ``e'(phi) = (-cos phi, -sin phi)``;
    ``r_k - p0 = sum_a Lambda[k, a] e(phi_a)`` and
    ``d r_k / d psi_i = sum_a Lambda[k, a] e'(phi_a) S[a, i]`` with
    ``psi = (theta0, theta1, theta2, theta3)``.
    """
    _check_parts(p, wheel)
    phi = absolute_angles(_joints("q", q), real("theta0", theta0))
    sin, cos = np.sin(phi), np.cos(phi)
    lam = p.levers
    position = np.zeros((4, 2))
    position[1:, 0] = -lam @ sin
    position[1:, 1] = lam @ cos
    jacobian = np.zeros((4, 2, 6))
    jacobian[:, 0, 0] = jacobian[:, 1, 1] = 1.0
    jacobian[1:, 0, 2:] = -(lam * cos) @ _ROTATES
    jacobian[1:, 1, 2:] = -(lam * sin) @ _ROTATES
    m0, i0 = (wheel.mass, wheel.inertia) if wheel is not None else (0.0, 0.0)
    return _Bodies(phi, sin, cos, np.array([m0, p.m1, p.m2, p.m3]),
                   np.array([i0, p.I1, p.I2, p.I3]), position, jacobian)


@typed_args
def floating_terms(p: BipedParams, q: np.ndarray, q_dot: np.ndarray, theta0: float,
                   theta0_dot: float, wheel: WheelParams | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """6x6 mass matrix and velocity-product forces in ``(x0, y0, theta0, theta1..3)``.

    ``M = sum_k m_k J_k^T J_k + I_k w_k w_k^T``: its joint block is the appendix's ``M(q)``
    (the wheeled biped appendix, ``m_11 ... m_33``, with ``I_k`` where the print shows a lone ``l_k``; it does
    not depend on ``theta0``), its joint-by-base block the matrix multiplying ``a`` (the
    transpose of the printed ``G``).

    ``h = sum_k m_k J_k^T (J_k_dot v)`` with ``J_k_dot v = -sum_a Lambda[k, a] e(phi_a)
    phi_a_dot^2`` (no gravity: it is in ``a``). Its joint rows are the appendix's ``C`` (the 3x3
    matrix times ``[(theta0_d + theta1_d)^2, ...]``; printed ``c_12``, ``c_23``, ``c_31``
    are wrong, see docs/errata.md). ``wheel=None`` leaves out the base body, which only
    adds ``diag(m0, m0, I0)`` to the base block (its CoM is the base point).
    """
    b = _bodies(p, q, theta0, wheel)
    q_dot, theta0_dot = _joints("q_dot", q_dot), real("theta0_dot", theta0_dot)
    jac = b.jacobian.reshape(8, 6)
    mass = (jac.T @ (np.repeat(b.mass, 2)[:, None] * jac)
            + _RATE_ROWS.T @ (b.inertia[:, None] * _RATE_ROWS))
    phi_dot2 = absolute_angles(q_dot, theta0_dot) ** 2
    lam = p.levers
    # link CoM accelerations at zero joint and base acceleration, times the link masses
    forces = np.column_stack([lam @ (b.sin * phi_dot2), -lam @ (b.cos * phi_dot2)])
    bias = b.jacobian[1:].reshape(6, 6).T @ (b.mass[1:, None] * forces).reshape(6)
    return mass, bias


def floating_mass_matrix(p: BipedParams, q: np.ndarray, theta0: float,
                         wheel: WheelParams | None = None) -> np.ndarray:
    """The mass matrix of :func:`floating_terms` alone."""
    return floating_terms(p, q, np.zeros(3), theta0, 0.0, wheel)[0]


@typed_args
def centroidal_momentum_map(p: BipedParams, wheel: WheelParams, q: np.ndarray,
                            theta0: float) -> np.ndarray:
    """3x6 map from the floating velocity to ``(p_x, p_y, L_G)``.

    Linear momentum ``sum_k m_k v_k`` and angular momentum about the system CoM
    ``L_G = sum_k I_k phi_k_dot + m_k (r_k - r_G) x v_k`` (wheel included), from the raw
    kinematics of every body. The planar counterpart of Pinocchio's centroidal map
    (rows x, y linear and z angular); its angular row has zero ``x0``/``y0`` columns.
    """
    b = _bodies(p, q, theta0, wheel)
    linear = np.tensordot(b.mass, b.jacobian, axes=1)
    rel = b.position - b.mass @ b.position / b.mass.sum()
    # (r - r_G) x v = rel_x v_y - rel_y v_x
    angular = (b.inertia @ _RATE_ROWS + (b.mass * rel[:, 0]) @ b.jacobian[:, 1, :]
               - (b.mass * rel[:, 1]) @ b.jacobian[:, 0, :])
    return np.vstack([linear, angular])


@typed_args
def pitch_jacobian(p: BipedParams, wheel: WheelParams, q: np.ndarray, theta0: float) -> np.ndarray:
    """``J`` (3x3) of the link pitches ``phi_dot = J q_dot + L_G / A_theta0`` in flight, from the
    angular row of :func:`centroidal_momentum_map`: ``theta0_dot = (L_G - A_q q_dot) / A_theta0``
    and ``phi_k = theta0 + theta1 + ... + theta_k`` (:func:`absolute_angles`). Its last row is
    the torso's pitch rate per joint rate, ``1 - A_j / A_theta0``."""
    row = centroidal_momentum_map(p, wheel, q, theta0)[2]
    return np.tril(np.ones((3, 3))) - np.outer(np.ones(3), row[3:6] / row[2])


@typed_args
def center_of_mass(p: BipedParams, wheel: WheelParams, q: np.ndarray, theta0: float,
                   base: np.ndarray) -> np.ndarray:
    """System CoM (m) with the wheel centre at ``base``."""
    b = _bodies(p, q, theta0, wheel)
    return real_array("base", base, (2,)) + b.mass @ b.position / b.mass.sum()


@typed_args
def link_points(p: BipedParams, q: np.ndarray, theta0: float, base: np.ndarray,
                torso_length: float | None = None) -> np.ndarray:
    """Axle, knee, hip and torso-top positions (4, 2) for drawing; torso drawn ``2 l3`` long."""
    _check_parts(p, None)
    phi = absolute_angles(_joints("q", q), real("theta0", theta0))
    torso_length = None if torso_length is None else positive("torso_length", torso_length)
    base = real_array("base", base, (2,))
    e = np.column_stack([-np.sin(phi), np.cos(phi)])
    lengths = np.array([p.l1, p.l2, torso_length if torso_length is not None else 2 * p.l3])
    return base + np.vstack([np.zeros(2),
                                                      np.cumsum(lengths[:, None] * e, axis=0)])


def _vector(field: str, value: np.ndarray, n: int = 3) -> np.ndarray:
    arr = real_array(field, value)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(field, value, f"{n} finite numbers")
    return arr


@dataclass(frozen=True)
class WheeledBipedSagittal:
    """The wheeled biped appendix model ``tau = M q_dd + C + G a`` on a base with prescribed motion.

    ``q = (theta1, theta2, theta3)`` (wheel motor, knee, hip; relative), ``a`` as in the
    module docstring: ``(x0_dd, y0_dd + g, theta0_dd)``.
    """

    params: BipedParams

    def __post_init__(self) -> None:
        typed_fields(self)
        _check_parts(self.params, None)

    def mass_matrix(self, q: np.ndarray, theta0: float) -> np.ndarray:
        """``M(q)`` (3x3, kg m²), the wheeled biped appendix's ``m_ij`` (with ``I_k`` for the
        printed ``l_k``)."""
        return floating_mass_matrix(self.params, _vector("q", q), theta0)[3:, 3:]

    def bias(self, q: np.ndarray, q_dot: np.ndarray, theta0: float,
             theta0_dot: float) -> np.ndarray:
        """``C(q, q_dot, theta0, theta0_dot)`` (3,, N m); the wheeled biped appendix ``C`` with its entries
        ``c_12 = -m3 l1 l2 s2 - m2 l1 x2c s2 + m3 l3 l2 s3``, ``c_23 = -m3 l2 l3 s3`` and
        ``c_31 = m3 l3 l1 s23`` corrected."""
        return floating_terms(self.params, _vector("q", q), _vector("q_dot", q_dot),
                              theta0, theta0_dot)[1][3:]

    def base_coupling(self, q: np.ndarray, theta0: float) -> np.ndarray:
        """The 3x3 matrix multiplying ``a`` (N m per m/s^2 or rad/s^2): ``[joint, component]``.

        Entry ``[j, i]`` is the appendix's printed ``g_{i+1, j+1}`` (the print is transposed).
        """
        return floating_mass_matrix(self.params, _vector("q", q), theta0)[3:, :3]

    def joint_terms(self, q: np.ndarray, q_dot: np.ndarray, theta0: float,
                    theta0_dot: float, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M, C + G a)``: the mass matrix and everything else of the appendix's equation."""
        mm, h = floating_terms(self.params, _vector("q", q), _vector("q_dot", q_dot), theta0,
                               theta0_dot)
        return mm[3:, 3:], mm[3:, :3] @ _vector("a", a) + h[3:]

    def inverse_dynamics(self, q: np.ndarray, q_dot: np.ndarray, q_ddot: np.ndarray,
                         theta0: float, theta0_dot: float, a: np.ndarray) -> np.ndarray:
        """Joint torques ``tau = M q_dd + C + G a`` (N m), the wheeled biped appendix (main equation)."""
        mass, rest = self.joint_terms(q, q_dot, theta0, theta0_dot, a)
        return mass @ _vector("q_ddot", q_ddot) + rest

    def forward_dynamics(self, q: np.ndarray, q_dot: np.ndarray, tau: np.ndarray,
                         theta0: float, theta0_dot: float, a: np.ndarray) -> np.ndarray:
        """Joint accelerations ``q_dd = M^-1 (tau - C - G a)`` (rad/s^2)."""
        mass, rest = self.joint_terms(q, q_dot, theta0, theta0_dot, a)
        return np.linalg.solve(mass, _vector("tau", tau) - rest)


# ---------------------------------------------------------------------------------------
# prescribed base motion (stance)

BaseMotion = Callable[[float], tuple[float, float, np.ndarray]]
"""``t -> (theta0, theta0_dot, a)`` with ``a = (x0_dd, y0_dd + g, theta0_dd)``."""


def _cosine_ramp(t: float, duration: float, peak: float) -> tuple[float, float, float]:
    """Distance, speed and acceleration ``t`` into a ramp with acceleration
    ``peak (1 - cos(2 pi t / T)) / 2`` (zero jerk-free ends; speed gain ``peak T / 2``)."""
    w = 2.0 * np.pi / duration
    return (float(0.5 * peak * (t**2 / 2.0 + (np.cos(w * t) - 1.0) / w**2)),
            float(0.5 * peak * (t - np.sin(w * t) / w)),
            float(0.5 * peak * (1.0 - np.cos(w * t))))


@dataclass(frozen=True)
class RollingBase:
    """Wheel rolling without slip on level ground: speed up, cruise, brake to rest.

    Forward speed ``v(t)`` rises to ``speed`` with a smooth acceleration pulse of peak
    ``accel`` (``(1 - cos)/2`` shape, lasting ``2 speed / accel``), holds for ``cruise`` s,
    then falls to zero by a pulse of peak ``decel``. Smooth pulses keep the prescribed
    motion (and so the RK4 error) smooth. Rolling forward turns the wheel clockwise:
    ``theta0 = -x0 / r``, ``a = (v_dot, g, -v_dot / r)``.
    """

    radius: float
    speed: float = 1.5
    accel: float = 2.0
    decel: float = 3.0
    cruise: float = 0.5
    gravity: float = G_EARTH

    def __post_init__(self) -> None:
        typed_fields(self)
        for name in ("radius", "speed", "accel", "decel", "gravity"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "cruise", nonnegative("cruise", self.cruise))
        if not all(np.isfinite(self.phases)):
            raise InvalidParameterError("speed", self.speed, "small enough against accel and decel "
                                        "that the phases' end times are finite")

    @property
    def phases(self) -> tuple[float, float, float]:
        """End times of the speed-up, cruise and braking phases (s)."""
        t1 = 2.0 * self.speed / self.accel
        t2 = t1 + self.cruise
        return t1, t2, t2 + 2.0 * self.speed / self.decel

    @property
    def duration(self) -> float:
        """Time from start to rest (s)."""
        return self.phases[2]

    def kinematics(self, t: float) -> tuple[float, float, float]:
        """Forward position, speed and acceleration of the axle at ``t``."""
        t1, t2, t3 = self.phases
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t < t1:
            return _cosine_ramp(t, t1, self.accel)
        x1 = 0.5 * self.speed * t1
        if t < t2:
            return x1 + self.speed * (t - t1), self.speed, 0.0
        tb = min(t, t3) - t2
        dx, dv, acc = _cosine_ramp(tb, t3 - t2, self.decel)
        x = x1 + self.speed * self.cruise + self.speed * tb - dx
        return x, self.speed - dv, -acc if t < t3 else 0.0

    def __call__(self, t: float) -> tuple[float, float, np.ndarray]:
        x, v, acc = self.kinematics(t)
        r = self.radius
        return -x / r, -v / r, np.array([acc, self.gravity, -acc / r])


@dataclass(frozen=True)
class StanceModel:
    """The chain on a prescribed base: state ``[q, q_dot, t]``, input the three joint torques.

    The base motion ``base(t) -> (theta0, theta0_dot, a)`` (e.g. :class:`RollingBase`) is part
    of the plant; the clock ``t`` is a state (``t_dot = 1``) so ``forward_dynamics(x, u)``
    evaluates it at every integrator stage, and a controller sees the same time through
    ``x``. :meth:`momentum` is the chain's angular momentum about the axle,
    ``M[0] (q_dot + [theta0_dot, 0, 0])`` (``M`` does not depend on ``theta0``: turning the base
    turns the whole chain with ``theta1``); the driven base changes it.
    """

    #: the momentum about the axle changes under gravity and the base's motion (external
    #: torques), so runs are not held to conservation (:mod:`reorient.sim.engine`)
    momentum_conserved: ClassVar[bool] = False

    biped: WheeledBipedSagittal
    base: BaseMotion

    layout: ClassVar[StateLayout] = StateLayout(
        (("q", ("theta1", "theta2", "theta3")),
         ("v", ("theta1_dot", "theta2_dot", "theta3_dot")), ("clock", ("t",))))
    state_names: ClassVar[tuple[str, ...]] = layout.names
    input_names: ClassVar[tuple[str, ...]] = JOINT_TORQUES

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        q, q_dot, t = self.layout.split(np.asarray(x, dtype=float))
        theta0, theta0_dot, a = self.base(float(t[0]))
        q_ddot = self.biped.forward_dynamics(q, q_dot, np.asarray(u, dtype=float), theta0,
                                             theta0_dot, a)
        return np.concatenate([q_dot, q_ddot, [1.0]])

    def momentum(self, x: np.ndarray) -> float:
        """Angular momentum of the chain about the axle (kg m²/s), see the class docstring."""
        q, q_dot, t = self.layout.split(np.asarray(x, dtype=float))
        _, theta0_dot, _ = self.base(float(t[0]))
        return float(self.biped.mass_matrix(q, 0.0)[0] @ (q_dot + np.array([theta0_dot, 0.0, 0.0])))


@dataclass(frozen=True)
class FlightModel:
    """The free-floating robot (no base drive, gravity only): wheel, shank, thigh, torso.

    State ``[x0, y0, theta0, theta1, theta2, theta3]`` and their rates; input the three
    joint torques. Dynamics ``M6 [x0_dd, y0_dd + g, theta0_dd, q_dd] + h = [0, 0, 0, tau]``
    (:func:`floating_terms`); :meth:`momentum` is ``L_G`` from
    :func:`centroidal_momentum_map`, conserved in flight.
    """

    params: BipedParams
    wheel: WheelParams
    gravity: float = G_EARTH

    state_names: ClassVar[tuple[str, ...]] = FLOATING_STATE
    input_names: ClassVar[tuple[str, ...]] = JOINT_TORQUES

    def __post_init__(self) -> None:
        typed_fields(self)
        _check_parts(self.params, self.wheel)
        if self.wheel is None:
            raise InvalidTypeError("wheel", self.wheel, "a WheelParams")
        object.__setattr__(self, "gravity", nonnegative("gravity", self.gravity))

    def terms(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M6, h6)`` at state ``x``."""
        return floating_terms(self.params, x[3:6], x[9:], x[2], x[8], self.wheel)

    def reduced_dynamics(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint-space ``(M_r, h_r)`` with the base eliminated: ``tau = M_r q_dd + h_r``.

        The base ``(x0, y0, theta0)`` is free: :func:`~reorient.models.contracts.condense`.
        """
        mm, h = self.terms(x)
        M_red, h_red = condensed(mm, 3, h)
        assert h_red is not None
        return M_red, h_red

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        mm, h = self.terms(x)
        acc = np.linalg.solve(mm, np.concatenate([np.zeros(3), u]) - h)
        acc[1] -= self.gravity
        return np.concatenate([x[6:], acc])

    def momentum(self, x: np.ndarray) -> float:
        """Angular momentum about the system CoM (kg m²/s)."""
        return float(centroidal_momentum_map(self.params, self.wheel, x[3:6], x[2])[2] @ x[6:])

    def torso_pitch(self, x: np.ndarray) -> np.ndarray:
        """``phi_3 = theta0 + theta1 + theta2 + theta3`` for a state or a (n, 12) array."""
        x = np.asarray(x, dtype=float)
        return absolute_angles(x[..., 3:6], x[..., 2])[..., 2]


__all__ = [
    "FLOATING_COORDINATES",
    "FLOATING_STATE",
    "G_EARTH",
    "JOINT_TORQUES",
    "BaseMotion",
    "BipedParams",
    "FlightModel",
    "RollingBase",
    "StanceModel",
    "WheelParams",
    "WheeledBipedSagittal",
    "absolute_angles",
    "center_of_mass",
    "centroidal_momentum_map",
    "floating_mass_matrix",
    "floating_terms",
    "link_points",
]

"""3-D body + one-DOF tail + four reaction wheels: the reduced model ``theta_dot = J phi_dot``.

The hybrid robot appendix (Chu et al., appendix, sec. I). Geometry in the body frame ``{B}`` (origin at the
body's own CoM), read from the appendix's closed paths (eqs. 6-9):

* tail hinge ``P = [-l_B, 0, 0]`` (the appendix's ``pi_PB^B = [l_B, 0, 0]``), tail joint about body
  ``x``, tail CoM at ``P + Rot_x(phi_T) [0, 0, l_T]``;
* wheel shaft points ``S_i = -pi_{S_i B}^B = (±a/2, ±b/2, -d)`` and wheel CoMs
  ``W_i = S_i ± [0, c, 0]`` (outboard), i.e. ``W_1 = [a/2, b/2+c, -d]``,
  ``W_2 = [a/2, -b/2-c, -d]``, ``W_3 = [-a/2, b/2+c, -d]``, ``W_4 = [-a/2, -b/2-c, -d]``;
  each wheel spins about body ``y`` (``R_{W_i}^B = Rot_y(phi_i)``).

Every CoM is measured from the system CoM ``O`` (eq. 5): ``rho_k = p_k - p_c`` with
``p_c = sum m_k p_k / m_r`` and ``m_r = m_B + m_T + 4 m_W`` (eq. 10).

The kinetic energy is ``T = 1/2 xi^T M(phi) xi`` with ``xi = [omega^B, phi_dot]`` and the
locked inertia

    M = sum_k m_k Jv_k^T Jv_k + Jw_k^T I_k^B Jw_k,
    Jv_k = [-[rho_k x], d rho_k / d phi],   Jw_k = [I_3, S_k],

where ``S_k`` selects the joint that spins body ``k`` about its axis. Its blocks are
``A = M[:3, :3]``, ``B = M[:3, 3:]`` of eq. (11), ``H^B = A omega + B phi_dot``, and the
joint-joint block ``C = M[3:, 3:]`` (used for the motors' accelerations).

**How the wheels' own inertia enters A.** The seed's ``A`` (eq. 11) has ``I_B^B`` and the
point-mass terms only: its wheel term ``sum I_Wi^B omega_Wi^B`` is evaluated with
``omega_Wi = [0, phi_1_dot, 0]``, dropping the body rate that every wheel shares. Here the
wheel's angular velocity is ``omega^B + e_y phi_dot_i``, so each wheel adds
``Rot_y(phi_i) I_W Rot_y(phi_i)^T`` to ``A`` (``= I_W`` for an axisymmetric wheel,
``(I_W)_xx = (I_W)_zz``) and ``(I_W)_yy e_y`` to ``B``; ``body_inertia`` is the body alone.
The optional ``tail_inertia`` (about the tail CoM, tail frame) enters the same way with
``Rot_x(phi_T)`` and ``e_x``.

Errata of the printed matrices are in ``docs/errata.md`` (the hybrid robot appendix).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reorient._validate import (
    finite,
    inertia_matrix,
    instance,
    nonnegative,
    positive,
    real,
    real_array,
    typed_args,
    typed_fields,
)
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.models.contracts import BodyKinematics, ReducedModel
from reorient.motor import Motor
from reorient.rotations import rot_x, rot_y

#: number of reaction wheels (the hybrid robot appendix, Fig. 1)
N_WHEELS = 4
#: joint names of the robot's description (:func:`reorient.robot.builders.hybrid`) and of
#: :class:`HybridTailWheel` (independent wheels)
WHEEL_JOINTS = ("wheel_1", "wheel_2", "wheel_3", "wheel_4")
TAIL_JOINT = "tail"
#: sign of (x, y) of the wheel CoMs W_1..W_4 (the hybrid robot appendix, eq. 8:
#: pi_{S_i B}^B, pi_{S_i W_i}^{W_i})
_WHEEL_SIGNS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
_EX = np.array([1.0, 0.0, 0.0])
_EY = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True, eq=False)
class HybridParams:
    """Parameters of the hybrid tail + reaction-wheel robot (the hybrid robot appendix, Table I and Fig. 1).

    Attributes
    ----------
    body_mass
        ``m_B`` (kg), the body alone.
    body_inertia
        ``I_B^B`` (kg m²), 3x3 about the body CoM in body axes, the body alone (SPD).
    tail_mass
        ``m_T`` (kg), a point mass at distance ``l_T`` from the hinge by default.
    wheel_mass
        ``m_W`` (kg) of each of the four identical wheels.
    wheel_inertia
        ``I_W`` (kg m²): ``[(I_W)_xx, (I_W)_yy, (I_W)_zz]`` about the wheel CoM in wheel axes
        (a 3-vector or a diagonal 3x3); the spin axis is ``y``.
    l_B
        Hinge offset (m): the hinge ``P`` is at ``[-l_B, 0, 0]`` from the body CoM.
    l_T
        Tail length (m): hinge to tail CoM.
    a, b
        Wheel shaft spacing along body ``x`` and ``y`` (m): shafts at ``(±a/2, ±b/2, -d)``.
    c
        Outboard offset of each wheel from its shaft point along body ``y`` (m).
    d
        Depth of the wheel plane below the body CoM (m).
    tail_inertia
        Tail inertia about its CoM in tail axes (kg m²), PSD; zero for a point mass.
    tail_limits
        Mechanical stops of the tail joint ``(lower, upper)`` (rad).
    tail_motor, wheel_motor
        Tail motor and the motor of *each* wheel (output side, after the gearbox).
    """

    body_mass: float
    body_inertia: np.ndarray
    tail_mass: float
    wheel_mass: float
    wheel_inertia: np.ndarray
    l_B: float
    l_T: float
    a: float
    b: float
    c: float
    d: float
    tail_inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    tail_limits: tuple[float, float] = (-2.0 * np.pi / 3.0, 2.0 * np.pi / 3.0)
    tail_motor: Motor = field(default_factory=lambda: Motor.from_output(0.6, 25.0))
    wheel_motor: Motor = field(default_factory=lambda: Motor.from_output(0.1, 600.0))

    def __post_init__(self) -> None:
        typed_fields(self)
        # store the validated floats, never the raw objects
        for name, check in (("body_mass", positive), ("tail_mass", positive),
                            ("wheel_mass", positive), ("l_B", nonnegative), ("l_T", positive),
                            ("a", finite), ("b", finite), ("c", finite), ("d", finite)):
            object.__setattr__(self, name, check(name, getattr(self, name)))
        total = self.body_mass + self.tail_mass + N_WHEELS * self.wheel_mass
        if not math.isfinite(total):
            heaviest = max(("body_mass", "tail_mass", "wheel_mass"), key=lambda n: getattr(self, n))
            raise InvalidParameterError(heaviest, getattr(self, heaviest), "small enough that the "
                                        "total mass (body, tail and four wheels) is finite")
        for name in ("l_B", "l_T", "a", "b", "c", "d"):  # m L^2 enters the locked inertia
            value = getattr(self, name)
            if not math.isfinite(total * value * value):
                raise InvalidParameterError(name, value, f"small enough that (total mass) x {name}^2 "
                                            f"is finite (total mass {total:g} kg)")
        object.__setattr__(self, "body_inertia", inertia_matrix("body_inertia", self.body_inertia,
                                                                definite=True))
        w = real_array("wheel_inertia", self.wheel_inertia)
        if w.shape == (3, 3):
            if np.any(w != np.diag(np.diag(w))):
                raise InvalidParameterError("wheel_inertia", self.wheel_inertia, "diagonal")
            w = np.diag(w).copy()
        if w.shape != (3,):
            raise InvalidParameterError("wheel_inertia", self.wheel_inertia,
                                        "3 principal moments or a diagonal 3x3")
        for k, name in enumerate(("xx", "yy", "zz")):
            positive(f"wheel_inertia.{name}", w[k])
        inertia_matrix("wheel_inertia", np.diag(w))
        w.setflags(write=False)
        object.__setattr__(self, "wheel_inertia", w)
        object.__setattr__(self, "tail_inertia", inertia_matrix("tail_inertia", self.tail_inertia))
        limits = self.tail_limits
        if isinstance(limits, str | bytes) or not hasattr(limits, "__len__") or len(limits) != 2:
            raise InvalidParameterError("tail_limits", limits, "a pair (lower, upper)")
        lo, hi = (finite("tail_limits.lower", limits[0]), finite("tail_limits.upper", limits[1]))
        if not lo < 0.0 < hi:
            raise InvalidParameterError("tail_limits", self.tail_limits, "lower < 0 < upper")
        object.__setattr__(self, "tail_limits", (lo, hi))
        for name in ("tail_motor", "wheel_motor"):
            if not isinstance(getattr(self, name), Motor):
                raise InvalidParameterError(name, getattr(self, name), "a reorient.motor.Motor")

    @property
    def wheel_coordinate_motor(self) -> Motor:
        """The four wheel motors in parallel on the coupled wheel coordinate (one angle for
        all four): four times the stall torque and current-limited torque, the same speeds."""
        wm = self.wheel_motor
        return Motor.from_output(N_WHEELS * wm.output_stall_torque, wm.output_no_load_speed,
                                 wm.current_limit)

    @property
    def total_mass(self) -> float:
        """``m_r = m_B + m_T + 4 m_W`` (kg), the hybrid robot appendix, eq. (10)."""
        return self.body_mass + self.tail_mass + N_WHEELS * self.wheel_mass

    @classmethod
    def default(cls) -> HybridParams:
        """A palm-sized falling robot of the kind in the hybrid robot appendix (which gives no
        numbers).

        Magnitudes: a 1.2 kg body of 0.20 x 0.15 x 0.06 m (uniform box,
        ``I = m (w^2 + h^2) / 12``); a 0.15 kg tail at 0.25 m behind a hinge 0.10 m aft of the
        body CoM (tail-to-body mass ~0.1, length ~1.2 body lengths, as in the motor template report's tailed
        robots); four 80 g, 50 mm-radius wheels (thin disc: ``I_yy = m r^2/2``,
        ``I_xx = I_zz = m r^2/4``) under the body. Motors: a geared tail servo of 0.6 N m stall
        and 25 rad/s no-load (~4 W peak) and one 0.1 N m / 600 rad/s (~15 W) brushless
        motor per wheel, figures typical of hobby-grade actuators of that size.
        """
        m_B, (lx, ly, lz) = 1.2, (0.20, 0.15, 0.06)
        I_B = m_B / 12.0 * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])
        m_W, r_W = 0.08, 0.05
        I_W = np.array([m_W * r_W**2 / 4, m_W * r_W**2 / 2, m_W * r_W**2 / 4])
        return cls(body_mass=m_B, body_inertia=I_B, tail_mass=0.15, wheel_mass=m_W,
                   wheel_inertia=I_W, l_B=0.10, l_T=0.25, a=0.12, b=0.10, c=0.02, d=0.03)


@typed_args
def wheel_positions(p: HybridParams) -> np.ndarray:
    """CoMs ``W_i`` of the four wheels in the body frame (m), shape (4, 3) (the hybrid robot
    appendix, eq. 8)."""
    xy = _WHEEL_SIGNS * np.array([p.a / 2, p.b / 2 + p.c])
    return np.column_stack([xy, np.full(N_WHEELS, -p.d)])


@typed_args
def tail_position(p: HybridParams, phi_tail: float) -> tuple[np.ndarray, np.ndarray]:
    """Tail CoM ``P + Rot_x(phi_T) [0, 0, l_T]`` in the body frame and its derivative in phi_T.

    ``= [-l_B, -l_T sin phi_T, l_T cos phi_T]`` (the hybrid robot appendix, eqs. 6-7).
    """
    instance("p", p, HybridParams)
    return _tail_position(p, finite("phi_tail", phi_tail))


def _tail_position(p: HybridParams, phi_tail: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`tail_position` of a checked float (NaN propagates, as :func:`body_kinematics`
    documents)."""
    s, c = np.sin(phi_tail), np.cos(phi_tail)
    return (np.array([-p.l_B, -p.l_T * s, p.l_T * c]),
            np.array([0.0, -p.l_T * c, -p.l_T * s]))


@typed_args
def body_kinematics(p: HybridParams, phi_wheels: np.ndarray, phi_tail: float) -> BodyKinematics:
    """CoM positions from the system CoM and their joint derivatives (the hybrid robot appendix, eqs. 5-10),
    bodies ordered ``[body, wheel_1..4, tail]``, joints ``[phi_w1..w4, phi_T]``.

    ``rho_B = (m_T (pi_PB - pi_PT) + sum m_W (pi_SiB - pi_SiWi)) / m_r`` (eq. 10) and
    ``rho_k = rho_B + p_k`` for every other body. Angles may be NaN (propagated, as numpy
    does); a wrong type or shape raises.
    """
    if not isinstance(p, HybridParams):
        raise InvalidTypeError("p", p, "a HybridParams")
    phi_wheels = real_array("phi_wheels", phi_wheels, (N_WHEELS,))
    phi_tail = real("phi_tail", phi_tail)
    n = N_WHEELS + 1
    masses = np.concatenate([[p.body_mass], np.full(N_WHEELS, p.wheel_mass), [p.tail_mass]])
    pos = np.zeros((n + 1, 3))
    dpos = np.zeros((n + 1, 3, n))  # d p_k / d phi_j
    pos[1:1 + N_WHEELS] = wheel_positions(p)
    pos[-1], dpos[-1, :, -1] = _tail_position(p, phi_tail)
    inertias = np.zeros((n + 1, 3, 3))
    spin = np.zeros((n + 1, 3, n))
    inertias[0] = p.body_inertia
    Rw = rot_y(phi_wheels)
    inertias[1:1 + N_WHEELS] = Rw @ np.diag(p.wheel_inertia) @ np.swapaxes(Rw, -1, -2)
    for i in range(N_WHEELS):
        spin[1 + i, :, i] = _EY
    Rt = rot_x(phi_tail)
    inertias[-1] = Rt @ p.tail_inertia @ Rt.T
    spin[-1, :, -1] = _EX
    rho = pos - masses @ pos / masses.sum()
    drho = dpos - np.einsum("k,kij->ij", masses, dpos) / masses.sum()
    return BodyKinematics(masses, rho, drho, inertias, spin)


def locked_inertia(p: HybridParams, phi_wheels: np.ndarray, phi_tail: float) -> np.ndarray:
    """Locked inertia ``M`` (8x8) in ``xi = [omega^B, phi_dot_w1..w4, phi_dot_T]`` (module doc).

    ``M[:3, :3] = A`` and ``M[:3, 3:] = B`` of the hybrid robot appendix, eq. (11), with the
    wheel-inertia term
    the appendix drops (module docstring) and the corrected tail column of ``B`` (errata).
    """
    return body_kinematics(p, phi_wheels, phi_tail).locked_inertia()


class HybridTailWheel(ReducedModel):
    """Reduced model of the hybrid robot (the hybrid robot appendix, eqs. 11-13) on the
    :class:`~reorient.models.contracts.ReducedModel` contract (``J``, the body rate, ``M_red``).

    With ``independent_wheels=False`` (the appendix's case) the appendage coordinates are
    ``phi = [phi_1, phi_2] = [wheel angle, tail angle]`` and the four wheels turn together;
    with ``independent_wheels=True`` they are ``phi = [phi_w1, phi_w2, phi_w3, phi_w4, phi_T]``.
    The coupled model is the independent one restricted by ``phi_w = S phi``
    (:attr:`coupling`).
    """

    def __init__(self, params: HybridParams, independent_wheels: bool = False) -> None:
        if not isinstance(params, HybridParams):
            raise InvalidTypeError("params", params, "a HybridParams")
        if not isinstance(independent_wheels, bool | np.bool_):
            raise InvalidTypeError("independent_wheels", independent_wheels, "True or False")
        self.params = params
        self.independent_wheels = bool(independent_wheels)
        n = N_WHEELS + 1
        S = np.eye(n) if independent_wheels else np.zeros((n, 2))
        if not independent_wheels:
            S[:N_WHEELS, 0] = 1.0
            S[N_WHEELS, 1] = 1.0
        S.setflags(write=False)
        #: map from this model's ``phi`` to ``[phi_w1..w4, phi_T]``
        self.coupling = S
        self.appendage_names = ((*WHEEL_JOINTS, TAIL_JOINT) if independent_wheels
                                else ("wheel", TAIL_JOINT))

    @property
    def motors(self) -> tuple[Motor, ...]:
        """Wheel motor(s) and tail motor: the coupled coordinate has the four in parallel."""
        p = self.params
        wheels = (p.wheel_motor,) * N_WHEELS if self.independent_wheels else (p.wheel_coordinate_motor,)
        return (*wheels, p.tail_motor)

    @property
    def coordinate_limits(self) -> tuple[tuple[float, float], ...]:
        """The wheels turn freely; the tail has its stops :attr:`HybridParams.tail_limits`."""
        return (*((-np.inf, np.inf),) * (self.n_appendages - 1), self.params.tail_limits)

    @property
    def rate_limits(self) -> tuple[float, ...]:
        """The motors' output no-load speeds (rad/s)."""
        return tuple(m.output_no_load_speed for m in self.motors)

    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        """Locked inertia ``[[A, B], [B^T, C]]`` in ``[omega^B, phi_dot]`` (3 + n square)."""
        full = self.coupling @ self._check_phi(phi)
        M = locked_inertia(self.params, full[:N_WHEELS], full[N_WHEELS])
        T = np.zeros((3 + N_WHEELS + 1, 3 + self.n_appendages))
        T[:3, :3] = np.eye(3)
        T[3:, 3:] = self.coupling
        return T.T @ M @ T

"""The wheeled biped standing on flat ground: the wheel rolls without slipping.

The free-floating robot of :mod:`reorient.models.biped` has the coordinates
``v = (x0, y0, theta0, theta1, theta2, theta3)`` (axle position, wheel pitch, joints) and the
dynamics ``M6 (v_dd + g e_y0) + h6 = Q`` (:func:`~reorient.models.biped.floating_terms`,
gravity ``(0, -g)`` as in :class:`~reorient.models.biped.FlightModel`). On flat ground with
the axle at height ``y0 = r`` and the wheel rolling without slip (the contact point at rest),
two constraints hold::

    y0 = r,        x0_dot = -r theta0_dot           (rolling forward turns the wheel clockwise)

so ``v_dot = T s_dot`` with the independent coordinates ``s = (theta0, theta1, theta2,
theta3)`` (the wheel angle is a coordinate, the axle's forward motion tied to it) and the
constant ``T`` (6x4: ``T[0, 0] = -r``, the rows of ``theta0..3`` the identity, the ``y0`` row
zero). The ground's reaction ``(F, N)`` at the contact point ``(x0, y0 - r)`` is the generalised
force ``Q_c = (F, N, r F, 0, 0, 0)``, with ``T^T Q_c = 0``; projecting onto the allowed motions
(d'Alembert) gives the underactuated stance dynamics (the wheel-legged inverted pendulum with
the legs' joints)::

    M_s s_dd + h_s = S tau,    M_s = T^T M6 T,   h_s = T^T (h6 + g M6[:, 1]),   S = [0; I3]

and the reaction follows from the full equations, ``(F, N) = (M6 v_dd + h6 + g M6[:, 1])[:2]``
(:meth:`RollingStance.contact_force`). Gravity alone is the potential
``V = g sum_k m_k y_k = g (m y0 + sum_a c_a cos phi_a)`` with ``c_a = sum_k m_k Lambda[k, a]``
(:attr:`~reorient.models.biped.BipedParams.levers`), so its generalised force on ``s`` is
``dV/ds = -g R^T (c sin phi)`` and its stiffness ``d2V/ds2 = -g R^T diag(c cos phi) R`` with
``R = d phi / d s`` (each link pitch ``phi_k = theta0 + ... + theta_k``).

An *upright posture* (:func:`upright_posture`) puts the system CoM straight above the axle, so
gravity exerts no moment about the contact and only the joints carry it: an equilibrium of
the stance dynamics for every wheel angle. The linearisation there (:meth:`RollingStance.linearize`)
is ``s_dd = -M_s^-1 K ds + M_s^-1 S du`` (the velocity terms are quadratic and the mass matrix's
change multiplies the zero residual).

States use :class:`~reorient.models.biped.FlightModel`'s layout (all six floating
coordinates and rates, ``x0``, ``y0`` kept on the constraint), so stance, flight and the MuJoCo
robot share one layout and one controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from reorient._validate import finite, finite_array, positive, real, typed_args, typed_fields
from reorient.constants import G_EARTH
from reorient.errors import InvalidParameterError
from reorient.models.biped import (
    _ROTATES,
    FLOATING_COORDINATES,
    FLOATING_STATE,
    JOINT_TORQUES,
    BipedParams,
    WheelParams,
    absolute_angles,
    center_of_mass,
    floating_terms,
)

#: the stance coordinates: wheel angle and the three joints (a slice of the floating ones)
STANCE_COORDINATES = FLOATING_COORDINATES[2:]
#: the actuated coordinates in the stance ones: ``S = [0; I3]``
_ACTUATION = np.vstack([np.zeros((1, 3)), np.eye(3)])
_ACTUATION.setflags(write=False)


def rolling_map(radius: float) -> np.ndarray:
    """``T`` (6x4): floating velocity ``(x0_d, y0_d, theta0_d, q_d)`` from ``s_d`` on the ground
    (module docstring: ``x0_d = -r theta0_d``, ``y0_d = 0``)."""
    T = np.zeros((6, 4))
    T[0, 0] = -positive("radius", radius)
    T[2:, :] = np.eye(4)
    return T


@typed_args
def weights(p: BipedParams) -> np.ndarray:
    """``c_a = sum_k m_k Lambda[k, a]`` (kg m): the mass-weighted levers of each link's direction."""
    return np.array([p.m1, p.m2, p.m3]) @ p.levers


@typed_args
def upright_posture(p: BipedParams, knee: float, torso_pitch: float = 0.0) -> tuple[float, float, float]:
    """Absolute pitches ``(phi1, phi2, phi3)`` with the knee at ``knee`` (``phi2 - phi1``), the
    torso at ``torso_pitch`` and the system CoM straight above the axle.

    The CoM's horizontal offset from the axle is ``-sum_a c_a sin phi_a / m`` (the wheel's CoM
    is the axle), so ``A sin phi1 + B cos phi1 = -c3 sin phi3`` with ``A = c1 + c2 cos knee``,
    ``B = c2 sin knee``: ``phi1 = asin(C / rho) - atan2(B, A)``, ``rho = hypot(A, B)``.
    """
    knee = finite("knee", knee)
    torso_pitch = finite("torso_pitch", torso_pitch)
    c1, c2, c3 = weights(p)
    A, B, C = c1 + c2 * np.cos(knee), c2 * np.sin(knee), -c3 * np.sin(torso_pitch)
    rho = float(np.hypot(A, B))
    if abs(C) > rho:
        raise InvalidParameterError("torso_pitch", torso_pitch,
                                    f"a lean the legs can balance at knee {knee:g} rad")
    phi1 = float(np.arcsin(C / rho) - np.arctan2(B, A))
    return phi1, phi1 + knee, torso_pitch


@typed_args
def posture_joints(posture: tuple[float, float, float], theta0: float = 0.0) -> np.ndarray:
    """Relative joints ``(theta1, theta2, theta3)`` of the absolute pitches ``posture`` with the
    wheel at ``theta0``."""
    return np.diff(np.concatenate([[real("theta0", theta0)], finite_array("posture", posture, (3,))]))


@dataclass(frozen=True)
class Linearization:
    """``x_dot = A x + B u`` about an equilibrium ``(s*, 0, tau*)``, ``x = (s, s_dot)`` (8)."""

    A: np.ndarray
    B: np.ndarray
    s: np.ndarray          # (4,) equilibrium stance coordinates
    tau: np.ndarray        # (3,) holding torques (N m)


@dataclass(frozen=True)
class RollingStance:
    """The biped on flat ground, rolling without slip (module docstring).

    State and inputs as :class:`~reorient.models.biped.FlightModel`: ``[x0, y0, theta0,
    theta1..3]`` and their rates, the three joint torques. A state on the ground has
    ``y0 = r``, ``y0_dot = 0``, ``x0_dot = -r theta0_dot``; :meth:`forward_dynamics` keeps it
    there (``x0_dd = -r theta0_dd``, ``y0_dd = 0``).
    """

    #: the ground's reaction is an external force: momentum is not conserved
    momentum_conserved: ClassVar[bool] = False

    params: BipedParams
    wheel: WheelParams
    gravity: float = G_EARTH

    state_names: ClassVar[tuple[str, ...]] = FLOATING_STATE
    input_names: ClassVar[tuple[str, ...]] = JOINT_TORQUES

    def __post_init__(self) -> None:
        typed_fields(self)
        if not isinstance(self.params, BipedParams):
            raise InvalidParameterError("params", self.params, "a BipedParams")
        if not isinstance(self.wheel, WheelParams):
            raise InvalidParameterError("wheel", self.wheel, "a WheelParams")
        object.__setattr__(self, "gravity", positive("gravity", self.gravity))

    @property
    def rolling(self) -> np.ndarray:
        """``T`` of :func:`rolling_map` for this wheel."""
        return rolling_map(self.wheel.radius)

    def state(self, s: np.ndarray, s_dot: np.ndarray, x0: float = 0.0) -> np.ndarray:
        """The floating state of stance coordinates ``s`` and rates ``s_dot`` (4 each); the axle
        at forward position ``x0`` (m) when ``theta0 = 0`` (rolling: ``x0 - r theta0``)."""
        s = np.asarray(s, dtype=float)
        r = self.wheel.radius
        return np.concatenate([[x0 - r * s[0], r], s, self.rolling @ np.asarray(s_dot, float)])

    def terms(self, s: np.ndarray, s_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M_s, h_s)`` (4x4, 4): ``M_s s_dd + h_s = S tau`` (module docstring)."""
        mm, h = floating_terms(self.params, s[1:], s_dot[1:], s[0], s_dot[0], self.wheel)
        T = self.rolling
        return T.T @ mm @ T, T.T @ (h + self.gravity * mm[:, 1])

    def gravity_force(self, s: np.ndarray) -> np.ndarray:
        """``dV/ds = -g R^T (c sin phi)`` (N m), the gravity part of ``h_s``."""
        phi = absolute_angles(np.asarray(s[1:], float), s[0])
        return -self.gravity * _ROTATES.T @ (weights(self.params) * np.sin(phi))

    def stiffness(self, s: np.ndarray) -> np.ndarray:
        """``K = d2V/ds2 = -g R^T diag(c cos phi) R`` (N m/rad)."""
        phi = absolute_angles(np.asarray(s[1:], float), s[0])
        return -self.gravity * _ROTATES.T @ ((weights(self.params) * np.cos(phi))[:, None] * _ROTATES)

    def accelerations(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``s_dd = M_s^-1 (S tau - h_s)`` (4,)."""
        x = np.asarray(x, dtype=float)
        mass, bias = self.terms(x[2:6], x[8:12])
        return np.linalg.solve(mass, _ACTUATION @ np.asarray(u, dtype=float) - bias)

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return np.concatenate([x[6:], self.rolling @ self.accelerations(x, u)])

    def contact_force(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Ground reaction ``(F, N)`` (N) on the wheel: forward friction and normal force."""
        x = np.asarray(x, dtype=float)
        v_dd = self.rolling @ self.accelerations(x, u)
        mm, h = floating_terms(self.params, x[3:6], x[9:12], x[2], x[8], self.wheel)
        return (mm @ v_dd + h + self.gravity * mm[:, 1])[:2]

    def center_of_mass(self, x: np.ndarray) -> np.ndarray:
        """System CoM ``(x, y)`` (m)."""
        x = np.asarray(x, dtype=float)
        return center_of_mass(self.params, self.wheel, x[3:6], x[2], x[:2])

    def momentum(self, x: np.ndarray) -> float:
        """Angular momentum about the contact point (kg m²/s): the rolling coordinate's
        generalised momentum ``(M_s s_dot)[0]`` (``T[:, 0]`` is the rigid roll about the
        contact)."""
        x = np.asarray(x, dtype=float)
        return float((self.terms(x[2:6], x[8:12])[0] @ x[8:12])[0])

    def torso_pitch(self, x: np.ndarray) -> np.ndarray:
        """``phi_3`` of a state or a (n, 12) array."""
        x = np.asarray(x, dtype=float)
        return absolute_angles(x[..., 3:6], x[..., 2])[..., 2]

    def holding_torque(self, s: np.ndarray) -> np.ndarray:
        """Joint torques that hold ``s`` at rest (N m): the joint rows of ``dV/ds``; its wheel
        row is zero exactly at an upright posture."""
        return self.gravity_force(np.asarray(s, dtype=float))[1:]

    def linearize(self, posture: tuple[float, float, float], theta0: float = 0.0) -> Linearization:
        """``(A, B)`` about the upright ``posture`` at rest (module docstring):
        ``A = [[0, I], [-M_s^-1 K, 0]]``, ``B = [[0], [M_s^-1 S]]``."""
        s = np.concatenate([[theta0], posture_joints(posture, theta0)])
        residual = self.gravity_force(s)[0]
        if abs(residual) > 1e-9 * self.gravity * float(np.sum(np.abs(weights(self.params)))):
            raise InvalidParameterError("posture", posture, "an upright posture (CoM above the "
                                        "axle, upright_posture)")
        mass = self.terms(s, np.zeros(4))[0]
        minv = np.linalg.inv(mass)
        A = np.zeros((8, 8))
        A[:4, 4:] = np.eye(4)
        A[4:, :4] = -minv @ self.stiffness(s)
        B = np.vstack([np.zeros((4, 3)), minv @ _ACTUATION])
        return Linearization(A, B, s, self.holding_torque(s))


__all__ = ["STANCE_COORDINATES", "Linearization", "RollingStance", "posture_joints",
           "rolling_map", "upright_posture", "weights"]

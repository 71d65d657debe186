"""Feedback-linearising control of the planar body + appendage (the planar tail paper, sec. 3).

Both controllers live on the momentum level set ``h = h0`` of eq. (1), where the
two-degree-of-freedom system reduces to one equation:

* tail angle, eq. (9)-(10): ``D(q) q_dd + C(q, q_dot) q_dot + G(q, h0^2) = tau``, the body
  rate eliminated through (1); the law
  ``tau = D (q_dd_d + kv e_q_dot + kp e_q) + C q_dot + G`` gives ``e_q_dd + kv e_q_dot + kp e_q = 0``.
* body angle, eq. (11)-(12): ``D*(q) theta_dd + C*(q, q_dot, theta_dot) = tau``, the law
  ``tau = D* (theta_dd_d + kv e_th_dot + kp e_th) + C*``. As the seed's Appendix writes
  (11) "as a function of q, theta_dot, theta_dd", the tail rate is taken from (1),
  ``q_dot = (h0 - M00(q) theta_dot) / M01(q)``, so the law needs only ``theta, theta_dot, q``
  and the momentum ``h0`` (pass the run's own, ``model.momentum(x0)``).

Tracking with ``h0 != 0``. Left alone the body drifts at ``h0 / M00(q)``. The body-angle
law still makes ``theta`` follow the reference exactly, but then the appendage carries the
momentum: when the reference comes to rest the appendage keeps spinning at
``q_dot = h0 / M01(q)`` (``M01 = I1 + mu l^2 + mu r l cos q``), which a tail with joint stops
can only sustain until it reaches them. The tail-angle law, conversely, lets the body drift.

Both laws take one state ``(4,)`` or a batch ``(N, 4)`` (returning ``(N,)``), so
:func:`reorient.sim.batch.rollout_batch` can run them on many systems.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from reorient._validate import finite, nonnegative, typed_fields
from reorient.errors import InvalidTypeError

from ._planar import Q_DOT, THETA, THETA_DOT, Q

Reference = Callable[[float], tuple[Any, Any, Any]]


def _gains(kp: float, kv: float, h0: float) -> None:
    nonnegative("kp", kp)
    nonnegative("kv", kv)
    finite("h0", h0)


@dataclass(frozen=True)
class _TrackingLaw:
    """Shared fields of the feedback-linearising laws: the model, the reference
    ``trajectory(t) -> (position, velocity, acceleration)``, error-dynamics gains ``kp``
    (1/s^2) and ``kv`` (1/s), and the run's momentum ``h0`` (kg m^2/s)."""

    model: Any
    trajectory: Reference
    kp: float
    kv: float
    h0: float = 0.0

    def __post_init__(self) -> None:
        typed_fields(self)
        for name in ("reduced_tail_dynamics", "reduced_body_dynamics", "mass_matrix"):
            if not callable(getattr(self.model, name, None)):
                raise InvalidTypeError("model", self.model, "a planar model (PlanarTwoBody, "
                                       "DimensionlessTail) with its inverse dynamics")
        if not callable(self.trajectory):
            raise InvalidTypeError("trajectory", self.trajectory,
                                   "a callable trajectory(t) -> (position, velocity, acceleration)")
        _gains(self.kp, self.kv, self.h0)


@dataclass(frozen=True)
class TailAngleController(_TrackingLaw):
    """The planar tail paper eq. (10): track ``trajectory(t) -> (q_d, q_dot_d, q_dd_d)`` with the tail angle.

    ``model`` provides ``reduced_tail_dynamics(q, q_dot, h0) -> (D, C, G)`` (eq. (9)); ``kp``
    (1/s^2) and ``kv`` (1/s) are the error-dynamics gains; ``h0`` (kg m^2/s) the momentum.
    """

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        q, q_dot = x[..., Q], x[..., Q_DOT]
        q_d, qd_d, qdd_d = self.trajectory(t)
        D, C, G = self.model.reduced_tail_dynamics(q, q_dot, self.h0)
        v = qdd_d + self.kv * (qd_d - q_dot) + self.kp * (q_d - q)
        return np.atleast_1d(np.asarray(D * v + C * q_dot + G, dtype=float))


@dataclass(frozen=True)
class BodyAngleController(_TrackingLaw):
    """The planar tail paper eq. (12): track ``trajectory(t) -> (theta_d, theta_dot_d, theta_dd_d)``.

    ``model`` provides ``mass_matrix`` and ``reduced_body_dynamics(q, q_dot, theta_dot)
    -> (D*, C*)`` (eq. (11)), which raises :class:`~reorient.errors.SingularityError` where
    ``M01(q) = 0`` (the appendage cannot move the body). ``kp``, ``kv`` as for
    :class:`TailAngleController`; ``h0`` is the momentum of the run, used to recover
    ``q_dot`` from eq. (1).
    """

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        theta, q, theta_dot = x[..., THETA], x[..., Q], x[..., THETA_DOT]
        M = self.model.mass_matrix(q)
        with np.errstate(divide="ignore", invalid="ignore"):
            # eq. (1): M00 theta_dot + M01 q_dot = h0 (M01 = 0 is reported just below)
            q_dot = (self.h0 - M[..., 0, 0] * theta_dot) / M[..., 0, 1]
        D_star, C_star = self.model.reduced_body_dynamics(q, q_dot, theta_dot)
        th_d, thd_d, thdd_d = self.trajectory(t)
        v = thdd_d + self.kv * (thd_d - theta_dot) + self.kp * (th_d - theta)
        return np.atleast_1d(np.asarray(D_star * v + C_star, dtype=float))

"""A shape PD tracker for a floating robot: each joint driven to a target angle, in one file.

The controller of a robot that only has to hold or take a shape in flight (legs tucked for a
landing, a tail parked) without tracking an attitude: on each joint ``j`` of a floating state
``[quat, joints, omega, rates]``

    tau_j = clip(kp_j (q*_j - q_j) - kd_j q_dot_j, -tau_max_j, tau_max_j)

a joint-space PD on the joint's own angle and rate (torques between the joint's links: the
robot's angular momentum is conserved, the body turns as the shape changes). It is usable in
every loop: ``controller(t, x)`` for :func:`reorient.simulate` and the MuJoCo engines, and
:meth:`ShapePD.compiled_step` (:func:`shape_pd_step`, the same law compiled) for the compiled
loop of :mod:`reorient.sim.floating_loop` (``drive(CompiledFloating(plant), controller, ...)``).
It is the proof that a controller for both loops is one file: this one (plus its line in
:data:`reorient._numba.KERNEL_MODULES`, which keys the cache).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from reorient._numba import numba
from reorient._validate import finite, nonnegative, real
from reorient.errors import InvalidParameterError
from reorient.models.contracts import CompiledStep, StateLayout


def _per_joint(field: str, value: float | Sequence[float], n: int,
               check: Callable[[str, object], float] = finite) -> np.ndarray:
    values = np.broadcast_to(np.asarray(value, dtype=object), (n,)) if np.ndim(value) == 0 \
        else list(value)
    if len(values) != n:
        raise InvalidParameterError(field, value, f"one number or {n}, one per joint")
    return np.array([check(f"{field}[{i}]", v) for i, v in enumerate(values)], dtype=float)


def _limit(field: str, value: object) -> float:
    """A torque limit: > 0, infinite for none."""
    v = real(field, value)
    if not v > 0.0:
        raise InvalidParameterError(field, value, "> 0 (inf for no limit)")
    return v


class ShapePD:
    """Joint PD toward ``targets`` (rad, or m for a slide) on the floating ``layout``'s joints.

    Parameters
    ----------
    layout
        The plant's :class:`StateLayout` (``StateLayout.floating(joints)``).
    targets
        The target angle of each joint: a mapping joint name -> angle (unnamed joints keep
        their angle at 0) or one number per joint.
    kp, kd
        Gains (N m/rad, N m s/rad), >= 0 (0 and 0: the joint is left free): one number for
        all joints or one per joint.
    torque_limit
        ``tau_max`` (N m), > 0: one for all or one per joint; default none.
    """

    def __init__(self, layout: StateLayout, targets: Mapping[str, float] | Sequence[float],
                 kp: float | Sequence[float], kd: float | Sequence[float],
                 torque_limit: float | Sequence[float] = np.inf) -> None:
        if not isinstance(layout, StateLayout):
            raise InvalidParameterError("layout", layout, "a StateLayout (the plant's layout)")
        self.layout = layout
        self._joints, self._rates = layout.slice("joints"), layout.slice("rates")
        joints = layout.names[self._joints]
        n = len(joints)
        if isinstance(targets, Mapping):
            unknown = sorted(set(targets) - set(joints))
            if unknown:
                raise InvalidParameterError("targets", unknown, f"joints of the layout {joints}")
            targets = [targets.get(j, 0.0) for j in joints]
        self.targets = _per_joint("targets", targets, n)
        self.kp = _per_joint("kp", kp, n, nonnegative)
        self.kd = _per_joint("kd", kd, n, nonnegative)
        self.torque_limit = _per_joint("torque_limit", torque_limit, n, _limit)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """The joint torques (N m) at the state ``x`` (numpy: the Python loops)."""
        x = np.asarray(x, dtype=float)
        tau = self.kp * (self.targets - x[self._joints]) - self.kd * x[self._rates]
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def compiled_step(self) -> CompiledStep:
        """:func:`shape_pd_step` with this controller's gains, targets and limits."""
        return CompiledStep(__name__, "shape_pd_step",
                            (self.targets, self.kp, self.kd, self.torque_limit))


@numba.njit(cache=True)
def shape_pd_step(c: tuple, t: float, x: np.ndarray, starts: np.ndarray,  # type: ignore[type-arg]
                  u: np.ndarray) -> int:
    """:meth:`ShapePD.__call__` compiled (the controller-step contract of
    :class:`~reorient.models.contracts.CompiledStep`): the torques into ``u``, status 0."""
    targets, kp, kd, limit = c
    joints, rates = starts[1], starts[3]
    for j in range(u.shape[0]):
        tau = kp[j] * (targets[j] - x[joints + j]) - kd[j] * x[rates + j]
        u[j] = min(max(tau, -limit[j]), limit[j])
    return 0

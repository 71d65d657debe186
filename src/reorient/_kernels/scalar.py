"""Scalar kernels inlined into the compiled loops: polynomial evaluation, a motor's torque band,
the compliant stop law and the RK4 combination (numba).

Each is the compiled form of one formula whose numpy form is the public API:

* :func:`horner`: :meth:`reorient.control.quintic.Quintic.__call__`'s ``polyval``;
* :func:`torque_band`: :meth:`reorient.motor.Motor.torque_bounds` (the motor template report,
  eq. 36), re-exported by :mod:`reorient.control.motor_limits`;
* :func:`stop_torque_one`: :func:`reorient.models.stops.stop_torque` (which runs it), and
  :func:`stop_mode` / :func:`stop_branch`, its contact branches ("Steps cut at contact" in
  :mod:`reorient.models.stops`);
* :func:`floating_starts`: the offsets of :meth:`reorient.models.contracts.StateLayout.floating`;
* :func:`rk4_stage` and :func:`rk4_combine`: :func:`reorient.sim.integrators.rk4_step`, the one
  RK4 every compiled loop steps with (``tests/test_integrators_twins.py`` holds them to it bit
  for bit).
"""

from __future__ import annotations

import numpy as np

from reorient._numba import numba

#: an inlined helper: LLVM folds it into its caller (the planar lanes vectorise through it)
_inline = numba.njit(cache=True, forceinline=True, error_model="numpy")


@numba.njit(cache=True, inline="always")
def horner(p: np.ndarray, start: int, n: int, s: float) -> float:
    """``numpy.polynomial.polynomial.polyval(s, p[start:start + n])`` (Horner, same order)."""
    c = p[start + n - 1]
    for j in range(n - 2, -1, -1):
        c = p[start + j] + c * s
    return c


@_inline
def torque_band(stall: float, no_load: float, limit: float, speed: float) -> tuple[float, float]:
    """:meth:`Motor.torque_bounds` (output side) of one motor at output ``speed``, inside compiled
    code: ``(max(-limit, -stall (1 + w)), min(limit, stall (1 - w)))``, ``w = speed / no_load``
    (the motor template report, eq. 36). Inlined, branch-free: the planar batch kernel's lanes
    vectorise through it."""
    w = speed / no_load
    return max(-limit, -stall * (1.0 + w)), min(limit, stall * (1.0 - w))


@numba.njit(cache=True)
def stop_torque_one(q: float, q_dot: float, lower: float, upper: float, stiffness: float,
                    damping: float) -> float:
    """:func:`reorient.models.stops.stop_torque` of one joint (compiled); NaN propagates as
    through ``np.maximum``."""
    if q < lower:
        push = stiffness * (lower - q) - damping * q_dot
        return 0.0 if push <= 0.0 else push
    if q > upper:
        push = stiffness * (q - upper) + damping * q_dot
        return 0.0 if push <= 0.0 else -push
    return 0.0


@numba.njit(cache=True)
def stop_torques(q: np.ndarray, q_dot: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                 stiffness: np.ndarray, damping: np.ndarray, out: np.ndarray) -> None:
    """:func:`stop_torque_one` of every joint, into ``out``."""
    for i in range(q.shape[0]):
        out[i] = stop_torque_one(q[i], q_dot[i], lower[i], upper[i], stiffness[i], damping[i])


@_inline
def floating_starts(n: int) -> tuple[int, int, int, int, int]:
    """:meth:`reorient.models.contracts.StateLayout.starts` of ``StateLayout.floating`` with
    ``n`` joints, ``[0, 4, 4 + n, 7 + n, 7 + 2 n]`` (quaternion, joints, body rate, joint
    rates, size), for kernels called without a layout; ``tests/test_integrators_twins.py``
    holds it to the layout's."""
    return 0, 4, 4 + n, 7 + n, 7 + 2 * n


@_inline
def rk4_stage(x: float, h: float, k: float) -> float:
    """An RK4 stage point ``x + h k`` (``h`` the stage's fraction of the step:
    :func:`reorient.sim.integrators.rk4_step`'s ``h/2``, ``h/2``, ``h``)."""
    return x + h * k


@_inline
def rk4_combine(x: float, h: float, k1: float, k2: float, k3: float, k4: float) -> float:
    """The RK4 step ``x + h/6 (k1 + 2 k2 + 2 k3 + k4)`` of one state entry, operation for
    operation as :func:`reorient.sim.integrators.rk4_step`."""
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@numba.njit(cache=True)
def stop_mode(q: float, q_dot: float, lower: float, upper: float, stiffness: float,
              damping: float) -> int:
    """Which branch of :func:`stop_torque_one` acts: ``+1`` pushing down from the upper stop,
    ``-1`` pushing up from the lower one, ``0`` none (inside, or past a stop moving out faster
    than its spring pushes). The law is smooth on each branch; a fixed step that straddles a
    change of branch is first order (the damper's jump on contact), so the compiled fall cuts
    its steps there (:mod:`reorient.sim.floating_loop`)."""
    if q < lower:
        return -1 if stiffness * (lower - q) - damping * q_dot > 0.0 else 0
    if q > upper:
        return 1 if stiffness * (q - upper) + damping * q_dot > 0.0 else 0
    return 0


@numba.njit(cache=True)
def stop_branch(mode: int, q: float, q_dot: float, lower: float, upper: float,
                stiffness: float, damping: float) -> float:
    """The stop torque of branch ``mode`` (:func:`stop_mode`), continued smoothly past where
    the branch ends: ``stop_branch(stop_mode(...), ...)`` is :func:`stop_torque_one`."""
    if mode > 0:
        return -(stiffness * (q - upper) + damping * q_dot)
    if mode < 0:
        return stiffness * (lower - q) - damping * q_dot
    return 0.0


@numba.njit(cache=True)
def branch_torques(modes: np.ndarray, q: np.ndarray, q_dot: np.ndarray, lower: np.ndarray,
                    upper: np.ndarray, stiffness: np.ndarray, damping: np.ndarray,
                    out: np.ndarray) -> None:
    for i in range(q.shape[0]):
        out[i] = stop_branch(modes[i], q[i], q_dot[i], lower[i], upper[i], stiffness[i],
                             damping[i])


@numba.njit(cache=True)
def stop_modes(q: np.ndarray, q_dot: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                stiffness: np.ndarray, damping: np.ndarray, out: np.ndarray) -> None:
    for i in range(q.shape[0]):
        out[i] = stop_mode(q[i], q_dot[i], lower[i], upper[i], stiffness[i], damping[i])

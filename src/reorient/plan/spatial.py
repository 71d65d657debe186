"""Reorientation by shape change for any tree (:class:`~reorient.robot.spec.RobotSpec` or its
:class:`~reorient.models.multibody.ReducedMultibody`): minimum time (:func:`shape_change`) or
minimum copper losses in a fixed duration (:func:`shape_energy`), at zero or nonzero angular
momentum.

Kinematic (rate-level) planning: the body rate is fixed by the shape rates and the conserved
world-frame momentum ``h`` (the hybrid robot appendix, eq. 12,
:meth:`reorient.models.contracts.ReducedModel.body_rate`),
``omega^B = A(phi)^-1 (R^T h - B(phi) phi_dot)`` (``A, B`` the locked-inertia blocks,
:func:`reorient.plan.tree.locked_blocks`; ``R^T h`` from the quaternion, :func:`_body_momentum`),
and the attitude follows ``q_dot = q ⊗ [0, omega^B] / 2`` (:func:`reorient.rotations.quat_rate`).
State ``[q (4, [w, x, y, z]), phi (n), phi_dot (n)]`` (with ``h != 0`` also ``h (3)``, fixed
at ``h0`` at ``t = 0`` and constant by its dynamics ``h_dot = 0``, so one NLP serves every
momentum), input the shape accelerations
``phi_dd`` bounded by ``acceleration`` (rad/s^2); the shape stays in the groups'
:attr:`coordinate_limits`, its rates within :attr:`rate_limits`. The shape starts at rest at
``phi0`` and returns to rest (at ``phi0`` when ``closed``: a loop in shape space whose net
rotation at ``h = 0`` is its holonomy), the attitude from ``start`` to ``target``: a full
attitude, or with ``free_yaw`` only the direction of the body ``z`` axis (roll and pitch). With
``h != 0`` the body keeps turning at ``A^-1 R^T h`` after the shape stops: the goal is the
attitude at ``T``.

Each group's motor (at the group coordinate) is held to its torque-speed band with the
generalised force of the reduced dynamics (:func:`shape_torque` at ``h = 0``,
:func:`group_torque` for any ``h``); the energy is the motors' copper losses
``sum_g integral tau_g^2 w0_g / tau_sg dt`` (:func:`reorient.plan.planar.copper_loss`).

A point meeting every limit within :data:`FEASIBILITY_TOL` and the end conditions within
:data:`GOAL_TOL` is a feasible plan whatever IPOPT's status (its :class:`SolverStats` keeps
the status). A goal the NLP cannot meet (unreachable within the stops, or not within
``max_duration``) is re-solved as the closest approach: the same limits, the attitude error as
the cost (:func:`_reach_cost`), from the failed solve's point and, unless that already moved
the body towards the goal, from the initial guess (the start is a stationary point of the
error when the goal is opposite); the plan returned is the best point found (those two and
the failed solve's own, when within the limits), flagged infeasible, its :attr:`Plan.reason`
giving its angle from the goal beside the start's and :attr:`Plan.binding` the limits active
there (its :class:`SolverStats` the status of the first solve, the iterations and time of
all). A
feasible plan's attitude is re-integrated between the points (:func:`_reintegrate`) and the
plan flagged infeasible when that ends more than :data:`ATTITUDE_TOL` from its final point.
"""

from __future__ import annotations

import functools
import hashlib
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from reorient._validate import positive
from reorient.errors import InvalidParameterError
from reorient.models.contracts import StateLayout, nearest_admissible
from reorient.plan.collocation import OCP, Transcription, interpolate, simpson
from reorient.plan.planar import copper_loss
from reorient.plan.result import Plan, SolverStats, shape_layout
from reorient.plan.tree import locked_blocks
from reorient.rotations import _quat_rate_terms, matrix_to_quat, quat_to_matrix, rotation_log
from reorient.sim.integrators import rk4_form

#: default number of collocation intervals of a spatial plan
NODES = 80
#: largest constraint violation a feasible spatial plan may show
FEASIBILITY_TOL = 1e-6
#: above this many groups the NLP is built in casadi.MX (the tree is not expanded per point)
MX_GROUPS = 4
#: weight of the attitude error against the duration (s) in the closest-approach NLP
REACH_WEIGHT = 1e4
#: relative distance to a limit within which it counts as binding
ACTIVE_TOL = 1e-4
#: re-integration steps per collocation interval of the attitude check (:func:`_reintegrate`)
STEPS = 8
#: largest angle (rad) between the planned final attitude and its re-integration
ATTITUDE_TOL = 2e-3
#: largest angle (rad) from the goal, and largest violation of the end conditions (the shape's
#: rest), with which a point that meets every other constraint within :data:`FEASIBILITY_TOL`
#: is a plan that reaches the goal, whatever IPOPT's status (with free yaw the end rows vanish
#: at the opposite pole too: the angle tells the two apart)
GOAL_TOL = 1e-4
#: the goal parameters' fixed head, ``p = [q_target (4), e1 (3), e2 (3), phi0 (n)]``
#: (:func:`_attitude_rows`; ``phi0`` follows from ``GOAL.size`` on)
#: the quaternion's place in every plan state, whatever the group count (:func:`shape_layout`)
QUAT = shape_layout(0).slice("quat")
GOAL = StateLayout((("target", ("target_w", "target_x", "target_y", "target_z")),
                    ("e1", ("e1_x", "e1_y", "e1_z")), ("e2", ("e2_x", "e2_y", "e2_z"))))


@dataclass(frozen=True, eq=False)
class ShapeSpace:
    """What the spatial planner reads of a reduced model: its tree, its groups' limits and
    rates (the fields of :class:`~reorient.models.multibody.ReducedMultibody`).

    Equal and hashed by ``key``, a digest of the content (the tree's arrays, the limits, the
    rates and the motors): two spaces of the same robot, however built, share every cached
    function and NLP (:func:`shape_torque`, :func:`_transcription`)."""

    blocks: ca.Function
    lower: np.ndarray
    upper: np.ndarray
    rates: np.ndarray
    motors: tuple
    key: str = ""

    @property
    def n(self) -> int:
        return len(self.lower)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ShapeSpace) and other.key == self.key

    def __hash__(self) -> int:
        return hash(self.key)

    @classmethod
    def of(cls, model: object) -> ShapeSpace:
        reduced = model.reduced() if hasattr(model, "reduced") else model
        if not hasattr(reduced, "tree"):
            raise InvalidParameterError("model", model, "a RobotSpec or a ReducedMultibody")
        lims = np.asarray(reduced.coordinate_limits, dtype=float)
        rates = np.asarray(reduced.rate_limits, dtype=float)
        motors = tuple(reduced.motors)
        key = _digest(reduced.tree, lims, rates, motors)
        blocks = _blocks(key, reduced.tree)
        return cls(blocks, lims[:, 0], lims[:, 1], rates, motors, key)


def _digest(tree: object, lims: np.ndarray, rates: np.ndarray, motors: tuple) -> str:
    """SHA-1 of everything the NLP reads of a reduced model: the tree's arrays (bytes, dtype
    and shape of each field), the coordinate limits, the rate limits and the motors (their
    ``repr``: frozen dataclasses of floats)."""
    h = hashlib.sha1()
    for a in (*tree, lims, rates):
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    h.update(repr(motors).encode())
    return h.hexdigest()


_BLOCKS: dict[str, ca.Function] = {}


def _blocks(key: str, tree: object) -> ca.Function:
    """:func:`reorient.plan.tree.locked_blocks` of the tree, once per content ``key``."""
    if key not in _BLOCKS:
        if len(_BLOCKS) >= 16:
            _BLOCKS.pop(next(iter(_BLOCKS)))
        _BLOCKS[key] = locked_blocks(tree)
    return _BLOCKS[key]


@functools.lru_cache(maxsize=16)
def shape_torque(space: ShapeSpace) -> ca.Function:
    """Generalised forces on the groups, ``(phi, phi_dot, phi_dd) -> tau``, at zero momentum.

    With ``h = 0`` the body rate is ``-A^-1 B phi_dot`` and the kinetic energy
    ``T = phi_dot^T M~(phi) phi_dot / 2``, ``M~ = C - B^T A^-1 B`` (the locked inertia with
    the body's motion eliminated); the shape obeys the Euler-Lagrange equations of this reduced
    Lagrangian (Routh reduction at zero momentum, where the gyroscopic and amended-potential
    terms vanish): ``tau = M~ phi_dd + (d(M~ phi_dot)/d phi) phi_dot - (1/2) d(phi_dot^T M~
    phi_dot)/d phi``, differentiated by CasADi.
    """
    n = len(space.lower)
    phi, rate, acc = (ca.SX.sym(k, n) for k in ("phi", "rate", "acc"))
    A, B, C = space.blocks(phi)
    Mt = C - B.T @ ca.solve(A, B)
    momentum = Mt @ rate
    tau = Mt @ acc + ca.jacobian(momentum, phi) @ rate - 0.5 * ca.gradient(ca.dot(rate, momentum), phi)
    return ca.Function("shape_torque", [phi, rate, acc], [tau])


def _body_momentum(q: object, h: object) -> ca.SX:
    """``R(q)^T h``: the world vector ``h`` in body axes, rotated by the conjugate of the
    quaternion ``q = [w, u]``, ``h + 2 (w (u' x h) + u' x (u' x h)) / |q|^2`` with ``u' = -u``
    (normalised, so that the collocation cannot gain by letting ``|q|`` drift)."""
    w, u = q[0], -q[1:4]
    t = ca.cross(u, h)
    return h + 2.0 * (w * t + ca.cross(u, t)) / ca.sumsqr(q)


@functools.lru_cache(maxsize=16)
def group_torque(space: ShapeSpace) -> ca.Function:
    """Generalised forces on the groups at any momentum, ``(q, phi, phi_dot, h, phi_dd) -> tau``.

    With the body rate ``omega = A^-1 (R^T h - B phi_dot)`` (module docstring), the Lagrangian
    is the kinetic energy ``l = xi^T M(phi) xi / 2``, ``xi = [omega, phi_dot]``, ``M`` the locked
    inertia. The shape coordinates are ordinary coordinates beside the body's quasi-velocity
    ``omega`` (Hamel's equations: the structure constants of SO(3) enter the body's equation
    only, which is the conservation of ``h``), so the group forces are Lagrange's
    ``tau = d/dt (dl/dphi_dot) - dl/dphi`` with ``dl/dphi_dot = B^T omega + C phi_dot`` and
    ``dl/dphi = xi^T (dM/dphi) xi / 2``; the time derivative is the chain rule through
    ``q_dot, phi_dot, phi_dd`` (``omega`` depends on ``q`` through ``R^T h``), differentiated
    by CasADi. At ``h = 0`` it is :func:`shape_torque` (the tests hold the two together, and
    this one to the Pinocchio plant's forward dynamics).
    """
    n = space.n
    q, h = ca.SX.sym("q", 4), ca.SX.sym("h", 3)
    phi, rate, acc = (ca.SX.sym(k, n) for k in ("phi", "rate", "acc"))
    A, B, C = space.blocks(phi)
    omega = ca.solve(A, _body_momentum(q, h) - B @ rate)
    shape_momentum = B.T @ omega + C @ rate
    q_dot = ca.vertcat(*_quat_rate_terms([q[0], q[1], q[2], q[3]], [omega[0], omega[1], omega[2]]))
    d_dt = (ca.jacobian(shape_momentum, q) @ q_dot + ca.jacobian(shape_momentum, phi) @ rate
            + ca.jacobian(shape_momentum, rate) @ acc)
    xi = ca.SX.sym("xi", 3 + n)
    M = ca.vertcat(ca.horzcat(A, B), ca.horzcat(B.T, C))
    dl = ca.substitute(ca.gradient(0.5 * ca.dot(xi, M @ xi), phi), xi, ca.vertcat(omega, rate))
    return ca.Function("group_torque", [q, phi, rate, h, acc], [d_dt - dl])


def _split(x: object, n: int, momentum: bool) -> tuple:
    """``(q, phi, phi_dot, h)`` of a state (:func:`~reorient.plan.result.shape_layout`; ``h``
    zero without momentum)."""
    L = shape_layout(n, momentum)
    return (x[L.slice("quat")], x[L.slice("shape")], x[L.slice("rates")],
            x[L.slice("momentum")] if momentum else ca.DM.zeros(3))


def _torque(space: ShapeSpace, x: object, u: object, momentum: bool) -> object:
    """The groups' forces at state ``x``, input ``u``: :func:`shape_torque` at ``h = 0``,
    :func:`group_torque` with momentum."""
    q, phi, rate, h = _split(x, space.n, momentum)
    if not momentum:
        return shape_torque(space)(phi, rate, u)
    return group_torque(space)(q, phi, rate, h, u)


def _dynamics(space: ShapeSpace, momentum: bool) -> ca.Function:
    """``x_dot`` of the module docstring."""
    n = space.n
    x = ca.SX.sym("x", shape_layout(n, momentum).size)
    u = ca.SX.sym("u", n)
    q, phi, rate, h = _split(x, n, momentum)
    A, B, _ = space.blocks(phi)
    omega = ca.solve(A, _body_momentum(q, h) - B @ rate) if momentum else -ca.solve(A, B @ rate)
    q_dot = ca.vertcat(*_quat_rate_terms([q[0], q[1], q[2], q[3]], [omega[0], omega[1], omega[2]]))
    rows = [q_dot, rate, u] + ([ca.DM.zeros(3)] if momentum else [])
    return ca.Function("shape", [x, u], [ca.vertcat(*rows)])


def _path(space: ShapeSpace, acceleration: float, motors: bool, momentum: bool
          ) -> tuple[ca.Function, tuple, tuple, tuple]:
    """Path rows: ``phi_dd / a_max`` in ``[-1, 1]`` for every group, then for every group with
    a motor (when ``motors``) its torque-speed band at the group coordinate, ``|tau / tau_s| <= beta`` and
    ``|tau / tau_s + phi_dot / w0| <= 1`` (:func:`reorient.plan.planar.motor_band`'s rows).
    Returns the function, the bounds and each row's name (the binding constraints' names)."""
    n = space.n
    x = ca.SX.sym("x", shape_layout(n, momentum).size)
    u = ca.SX.sym("u", n)
    rows, lo, hi = [u / acceleration], [-1.0] * n, [1.0] * n
    names = [f"acceleration bound of group {g}" for g in range(n)]
    if motors and any(m is not None for m in space.motors):
        tau = _torque(space, x, u, momentum)
        rate = x[shape_layout(n, momentum).slice("rates")]
        for g, motor in enumerate(space.motors):
            if motor is None:
                continue
            ts, w0 = motor.output_stall_torque, motor.output_no_load_speed
            rows += [tau[g] / ts, tau[g] / ts + rate[g] / w0]
            lo += [-motor.current_limit, -1.0]
            hi += [motor.current_limit, 1.0]
            names += [f"current limit of group {g}", f"torque-speed line of group {g}"]
    return ca.Function("path", [x, u], [ca.vertcat(*rows)]), tuple(lo), tuple(hi), tuple(names)


def _attitude_rows(x: ca.SX, p: ca.SX, free_yaw: bool) -> ca.SX:
    """The vector part of ``conj(q_target) ⊗ q`` (full attitude) or the body ``z`` axis
    ``R(q) e_z`` dotted with ``e1, e2`` (free yaw: ``e1, e2`` span the plane normal to the
    target ``z``); zero at the goal. Parameters ``p = [q_target (4), e1 (3), e2 (3), ...]``."""
    if free_yaw:
        z = _body_z(x)
        return ca.vertcat(ca.dot(p[GOAL.slice("e1")], z), ca.dot(p[GOAL.slice("e2")], z))
    target = p[GOAL.slice("target")]
    q = x[QUAT]
    w, tw, tv = q[0], target[0], target[1:4]
    v = q[1:4]  # conj(t) ⊗ q, vector part: tw v - w tv - tv x v
    return tw * v - w * tv - ca.cross(tv, v)


def _final(n: int, free_yaw: bool, closed: bool, momentum: bool, attitude: bool = True
           ) -> ca.Function:
    """End conditions, parameters ``p = [q_target (4), e1 (3), e2 (3), phi0 (n)]``: the attitude
    rows (:func:`_attitude_rows`, unless not ``attitude``), then ``phi = phi0`` (``closed``) and
    ``phi_dot = 0``. With ``free_yaw`` the rows vanish at both poles, ``z = +-z_t``: the plan
    is held to the target's by the angle check of :func:`_plan` (:data:`GOAL_TOL`)."""
    L = shape_layout(n, momentum)
    x = ca.SX.sym("x", L.size)
    p = ca.SX.sym("p", GOAL.size + n)
    att = [_attitude_rows(x, p, free_yaw)] if attitude else []
    shape = [x[L.slice("shape")] - p[GOAL.size:]] if closed else []
    return ca.Function("final", [x, p], [ca.vertcat(*att, *shape, x[L.slice("rates")])])


def _body_z(x: ca.SX) -> ca.SX:
    """``|q|^2 R(q) e_z`` of the quaternion ``q = x[QUAT]`` (homogeneous, so the end conditions
    hold for the normalised attitude whatever ``|q|``)."""
    q = x[QUAT]
    w, a, b, c = q[0], q[1], q[2], q[3]
    return ca.vertcat(2 * (a * c + w * b), 2 * (b * c - w * a), w * w - a * a - b * b + c * c)


def _reach_cost(nx: int, n: int, free_yaw: bool) -> ca.Function:
    """The closest approach's terminal cost ``(x, p) -> REACH_WEIGHT e``, ``e`` 0 at the goal
    and increasing with the angle from it: ``1 - z_t . z`` (free yaw, ``z_t = e1 x e2``: one
    minus the cosine of the tilt) or ``|vec(conj(q_target) ⊗ q)|^2 = sin^2(angle / 2)`` (for a
    unit ``q``)."""
    x = ca.SX.sym("x", nx)
    p = ca.SX.sym("p", GOAL.size + n)
    if free_yaw:
        e = 1.0 - ca.dot(ca.cross(p[GOAL.slice("e1")], p[GOAL.slice("e2")]), _body_z(x)) / ca.sumsqr(x[QUAT])
    else:
        e = ca.sumsqr(_attitude_rows(x, p, free_yaw))
    return ca.Function("reach", [x, p], [REACH_WEIGHT * e])


def _copper(space: ShapeSpace, momentum: bool) -> ca.Function:
    """Running cost ``(x, u) -> sum_g tau_g^2 w0_g / tau_sg`` (:func:`copper_loss`)."""
    n = space.n
    x = ca.SX.sym("x", shape_layout(n, momentum).size)
    u = ca.SX.sym("u", n)
    tau = _torque(space, x, u, momentum)
    loss = sum((copper_loss(m, tau[g]) for g, m in enumerate(space.motors)), ca.SX(0))
    return ca.Function("copper", [x, u], [loss])


@functools.lru_cache(maxsize=16)
def _transcription(space: ShapeSpace, free_yaw: bool, closed: bool, acceleration: float,
                   nodes: int, motors: bool, kind: str = "minimum_time", momentum: bool = False
                   ) -> tuple[Transcription, ca.Function, float, tuple]:
    """The NLP of one shape space, goal kind and objective (``"minimum_time"``,
    ``"minimum_energy"`` or ``"reach"``: the closest approach, ``T + REACH_WEIGHT e`` with the
    attitude error of :func:`_reach_cost` and no attitude end condition), its dynamics,
    its build time (s) and its path rows' names; cached."""
    start = time.perf_counter()
    n = space.n
    nx = shape_layout(n, momentum).size
    f = _dynamics(space, momentum)
    path, lo, hi, names = _path(space, acceleration, motors, momentum)
    cost = _copper(space, momentum) if kind == "minimum_energy" else None
    terminal = _reach_cost(nx, n, free_yaw) if kind == "reach" else None
    final = _final(n, free_yaw, closed, momentum, kind != "reach")
    ocp = OCP(f, path, lo, hi, final, cost, GOAL.size + n, nodes, terminal)
    tr = Transcription(ocp, ca.MX if n > MX_GROUPS else ca.SX)
    return tr, f, time.perf_counter() - start, names


def _guess(space: ShapeSpace, f: ca.Function, phi0: np.ndarray, amplitude: np.ndarray,
           cycles: int, duration: float, nodes: int, R_0: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """A closed loop of ``cycles`` ellipses of the first two groups about ``phi0`` (the
    falling cat's cone), its attitude integrated by RK4 on the points (zero momentum)."""
    n = space.n
    s = np.linspace(0.0, 1.0, 2 * nodes + 1)
    envelope = np.sin(np.pi * s) ** 2  # starts and ends at rest
    ang = 2 * np.pi * cycles * s
    phi = np.tile(phi0, (len(s), 1))
    basis = np.stack([np.cos(ang) - 1.0, np.sin(ang)], -1)
    for k in range(min(2, n)):
        phi[:, k] += amplitude[k] * envelope * basis[:, k]
    rate = np.gradient(phi, s * duration, axis=0)
    acc = np.gradient(rate, s * duration, axis=0)
    L = shape_layout(n)
    quat = L.slice("quat")
    x = np.zeros((len(s), L.size))
    x[:, L.slice("shape")], x[:, L.slice("rates")] = phi, rate
    x[0, quat] = matrix_to_quat(R_0)
    dt = duration / (2 * nodes)
    for k in range(len(s) - 1):  # RK4 with the input held
        u = acc[k]
        q = rk4_form(lambda u, y: np.asarray(f(y, u)).ravel(), (u, u, u), x[k], dt)[quat]
        x[k + 1, quat] = q / np.linalg.norm(q)
    return x, acc


def _space(model: object) -> ShapeSpace:
    """:meth:`ShapeSpace.of`, cached on the model when it hashes (a ``RobotSpec``: by
    content); the space itself is keyed by content either way."""
    try:
        return _space_cached(model)
    except TypeError:  # an unhashable model
        return ShapeSpace.of(model)


@functools.lru_cache(maxsize=16)
def _space_cached(model: object) -> ShapeSpace:
    return ShapeSpace.of(model)


@functools.lru_cache(maxsize=16)
def _torque_function(space: ShapeSpace, momentum: bool) -> ca.Function:
    """``(x, u) -> tau`` at every point of a plan (:func:`_torque`), built once per space."""
    xs, us = ca.SX.sym("x", 4 + 2 * space.n + 3 * momentum), ca.SX.sym("u", space.n)
    return ca.Function("tau", [xs, us], [_torque(space, xs, us, momentum)])


def _momentum(h0: object) -> np.ndarray | None:
    """``h0`` (3,) finite, or None for zero momentum."""
    if h0 is None:
        return None
    h = np.asarray(h0, dtype=float)
    if h.shape != (3,) or not np.all(np.isfinite(h)):
        raise InvalidParameterError("h0", h0, "a finite world-frame momentum (3,) in kg m^2/s")
    return h if np.any(h != 0.0) else None


def _binding(tr: Transcription, names: tuple, space: ShapeSpace, sol: object, t_max: float,
             fixed: bool) -> tuple[str, ...]:
    """The limits active at the solution ``sol`` (within :data:`ACTIVE_TOL`, relative): the
    duration bound, the joint stops, the rate limits and the path rows (:func:`_path`)."""
    n, tol = space.n, ACTIVE_TOL
    out = []
    if fixed:
        out.append(f"fixed duration {sol.duration:.6g} s")
    elif np.isfinite(t_max) and sol.duration >= t_max * (1 - tol):
        out.append(f"max_duration {t_max:.6g} s")
    L = shape_layout(n)
    phi, rate = sol.x[:, L.slice("shape")], sol.x[:, L.slice("rates")]
    for g in range(n):
        lo, hi = space.lower[g], space.upper[g]
        span = tol * max(hi - lo if np.isfinite(hi - lo) else 1.0, 1.0)
        if np.isfinite(lo) and phi[:, g].min() <= lo + span:
            out.append(f"lower joint stop of group {g}")
        if np.isfinite(hi) and phi[:, g].max() >= hi - span:
            out.append(f"upper joint stop of group {g}")
        if np.abs(rate[:, g]).max() >= space.rates[g] * (1 - tol):
            out.append(f"rate limit of group {g}")
    rows = np.asarray(tr.ocp.path.map(len(sol.t))(sol.x.T, sol.u.T)).T
    lo, hi = np.asarray(tr.ocp.path_lo), np.asarray(tr.ocp.path_hi)
    active = np.any((rows <= lo + tol * np.abs(lo)) | (rows >= hi - tol * np.abs(hi)), axis=0)
    return (*out, *(name for name, a in zip(names, active, strict=True) if a))


def _angle_from_goal(q: np.ndarray, R_t: np.ndarray, free_yaw: bool) -> float:
    """Angle (rad) of the attitude ``q`` from the goal: the tilt of the body ``z`` from the
    target's (free yaw) or the rotation angle of ``R_t^T R(q)``."""
    R = quat_to_matrix(q)
    if free_yaw:
        return float(np.arccos(np.clip(R[:, 2] @ R_t[:, 2], -1.0, 1.0)))
    return float(np.linalg.norm(rotation_log(R_t.T @ R)))


def _reintegrate(f: ca.Function, sol: object, steps: int = STEPS) -> np.ndarray:
    """The attitude at ``T`` re-integrated by RK4 at ``h / steps`` along the plan's interpolated
    shape (cubic Hermite ``phi, phi_dot``, :func:`reorient.plan.collocation.interpolate`): the
    collocation holds the kinematics at its points only, and a fast shape wiggle between them
    could otherwise turn the body on paper (a one-group shape, whose attitude is a function of
    ``phi``, "reaching" any angle). The RK4 sweep is one CasADi call (:func:`_rk4_sweep`)."""
    N = (len(sol.t) - 1) // 2
    s = np.linspace(0.0, sol.duration, 2 * N * steps + 1)
    xs, us = interpolate(sol.t, sol.x, sol.u, sol.x_dot, s)
    dt = s[2] - s[0]
    q = _rk4_sweep(f, N * steps)(sol.x[0, QUAT], xs[0:-1:2].T, xs[1::2].T, xs[2::2].T,
                                 us[0:-1:2].T, us[1::2].T, us[2::2].T, dt)
    q = np.asarray(q[:, -1]).ravel()
    return q / np.linalg.norm(q)


@functools.lru_cache(maxsize=32)
def _rk4_sweep(f: ca.Function, count: int) -> ca.Function:
    """``count`` RK4 steps of the attitude ``q' = f(x, u)[QUAT]`` (the rest of ``x`` the given
    interpolated shape at the step's start, middle and end), accumulated: ``(q0, xa, xm, xb,
    ua, um, ub, dt) -> q`` after each step (columns)."""
    nx, nu = f.size1_in(0), f.size1_in(1)
    q = ca.SX.sym("q", 4)
    xa, xm, xb = (ca.SX.sym(k, nx) for k in ("xa", "xm", "xb"))
    ua, um, ub = (ca.SX.sym(k, nu) for k in ("ua", "um", "ub"))
    dt = ca.SX.sym("dt")

    def rate(point: tuple, qq: ca.SX) -> ca.SX:
        x, u = point
        return f(ca.vertcat(qq, x[QUAT.stop:]), u)[QUAT]

    step = ca.Function("rk4", [q, xa, xm, xb, ua, um, ub, dt],
                       [rk4_form(rate, ((xa, ua), (xm, um), (xb, ub)), q, dt)])
    return step.mapaccum("rk4_sweep", count)


def _check_space(model: object, nodes: object) -> ShapeSpace:
    if isinstance(nodes, bool) or not isinstance(nodes, int) or nodes < 4:
        raise InvalidParameterError("nodes", nodes, "an integer >= 4")
    space = _space(model)
    if space.n < 1:
        raise InvalidParameterError("model", model, "a model with at least one appendage group")
    if not np.all(np.isfinite(space.rates)) or np.any(space.rates <= 0):
        raise InvalidParameterError("rate_limits", tuple(space.rates), "finite and > 0 for every group")
    if np.any(space.lower >= space.upper):
        raise InvalidParameterError("coordinate_limits", tuple(zip(space.lower, space.upper, strict=True)),
                                    "lower < upper for every group")
    return space


def _plan(kind: str, model: object, target: np.ndarray, start: np.ndarray | None,
          phi0: np.ndarray | None, free_yaw: bool, closed: bool, acceleration: float, cycles: int,
          amplitude: float, nodes: int, duration_bounds: tuple[float, float], motors: bool,
          h0: object, warm_start: Plan | None) -> Plan:
    """:func:`shape_change` (``kind = "minimum_time"``) or :func:`shape_energy`."""
    space = _check_space(model, nodes)
    n = space.n
    R_0 = np.eye(3) if start is None else _rotation("start", start)
    a_max = positive("acceleration", acceleration)
    R_t = _rotation("target", target)
    p0 = nearest_admissible(space.lower, space.upper) if phi0 is None else np.asarray(phi0, float)
    if p0.shape != (n,) or np.any(p0 < space.lower) or np.any(p0 > space.upper):
        raise InvalidParameterError("phi0", phi0, f"shape ({n},) within the coordinate limits")
    h = _momentum(h0)
    momentum = h is not None
    if kind == "minimum_energy" and (not motors or any(m is None for m in space.motors)):
        raise InvalidParameterError("motors", space.motors, "a motor on every group (the copper "
                                    "losses are the objective; motors=True)")
    hits = _transcription.cache_info().hits
    tr, f, build, _ = _transcription(space, free_yaw, closed, a_max, nodes, motors, kind, momentum)
    if _transcription.cache_info().hits > hits:  # a reused NLP costs no build time
        build = 0.0
    fixed = duration_bounds[0] == duration_bounds[1]
    multipliers = None
    if warm_start is not None and warm_start.nodes == nodes and warm_start.z.size == tr.n_z:
        z0 = warm_start.z
        same = warm_start.multipliers is not None and warm_start.multipliers[1].size == tr.n_g
        if same and warm_start.kind == kind and (not fixed or warm_start.duration == duration_bounds[0]):
            multipliers = warm_start.multipliers
        elif fixed:  # stretch the previous plan in time onto the fixed duration
            T, x, u = tr.unpack(warm_start.z)
            k = T / duration_bounds[0]
            x[:, shape_layout(n).slice("rates")] *= k
            z0 = tr.pack(duration_bounds[0], x, u * k * k)
    elif momentum:  # continuation: the zero-momentum plan, carrying h0
        base = _plan(kind, model, target, start, p0, free_yaw, closed, acceleration, cycles, amplitude,
                     nodes, duration_bounds, motors, None, None)
        build += base.stats.build_time
        z0 = tr.pack(base.duration, np.column_stack([base.x, np.tile(h, (len(base.t), 1))]), base.u)
    else:
        room = np.minimum(p0 - space.lower, space.upper - p0)
        amp = np.minimum(amplitude, 0.5 * np.maximum(room, 0.0)) * 0.999
        loop = 2 * math.pi * cycles * float(np.max(amp[:2]))
        T0 = (duration_bounds[0] if fixed else
              2.0 * loop / float(np.min(space.rates[:2])) + 2.0 * math.sqrt(loop / a_max))
        xg, ug = _guess(space, f, p0, amp, cycles, T0, nodes, R_0)
        z0 = tr.pack(T0, xg, ug)
    qt = matrix_to_quat(R_t)
    z_t = R_t[:, 2]
    e1 = np.cross(z_t, [1.0, 0, 0] if abs(z_t[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(z_t, e1)
    params = np.concatenate([qt, e1, e2, p0])
    big = np.full(4, 1.5)
    free = [] if h is None else [np.full(3, np.inf)]  # h is fixed at t = 0, its defects carry it
    x_lo = np.concatenate([-big, space.lower, -space.rates, *(-b for b in free)])
    x_hi = np.concatenate([big, space.upper, space.rates, *free])
    x0 = np.concatenate([matrix_to_quat(R_0), p0, np.zeros(n), *([] if h is None else [h])])
    sol = tr.solve(z0, params, duration_bounds, x_lo, x_hi, x0, multipliers)
    # a point within every limit and the goal's tolerance reaches the goal, converged or not
    within = sol.path_violation <= FEASIBILITY_TOL
    feasible = (within and sol.final_violation <= GOAL_TOL
                and _angle_from_goal(sol.x[-1, QUAT], R_t, free_yaw) <= GOAL_TOL)
    reason, binding = "", ()
    iterations, solve_time, status = sol.iterations, sol.solve_time, sol.status
    if not feasible:
        # the closest approach under the same limits: the best attitude found, from the failed
        # solve's point and from the initial guess (which moves: the start itself is a
        # stationary point of the attitude error when the goal is opposite), and what binds there
        hits = _transcription.cache_info().hits
        rt, _, rbuild, rnames = _transcription(space, free_yaw, closed, a_max, nodes, motors, "reach",
                                               momentum)
        build += 0.0 if _transcription.cache_info().hits > hits else rbuild
        start_angle = _angle_from_goal(x0[QUAT], R_t, free_yaw)
        candidates = []
        for guess in (rt.pack(sol.duration, sol.x, sol.u), z0):
            best = rt.solve(guess, params, duration_bounds, x_lo, x_hi, x0)
            iterations, solve_time = iterations + best.iterations, solve_time + best.solve_time
            if best.path_violation <= FEASIBILITY_TOL:
                candidates.append((_angle_from_goal(best.x[-1, QUAT], R_t, free_yaw), best))
            if candidates and min(c[0] for c in candidates) < start_angle - ACTIVE_TOL:
                break  # it moved the body towards the goal: no second try
        if within:  # the failed solve's own point may be nearer
            candidates.append((_angle_from_goal(sol.x[-1, QUAT], R_t, free_yaw), sol))
        if candidates:
            angle, best = min(candidates, key=lambda c: c[0])
            binding = _binding(rt, rnames, space, best, duration_bounds[1], fixed)
            if angle >= start_angle - ACTIVE_TOL:
                what = "no shape change found within the limits brings the body nearer than its start"
            else:
                what = "the best attitude reached within the limits"
            reason = (f"goal not reached (IPOPT: {sol.status}): {what}, {math.degrees(angle):.4g} "
                      f"deg from the goal (the start: {math.degrees(start_angle):.4g} deg); binding: "
                      f"{', '.join(binding) or 'none (a local optimum of the attitude error)'}")
            sol = best
        else:
            reason = f"IPOPT: {sol.status}; the closest-approach solves failed too"
    else:
        drift = _angle_from_goal(_reintegrate(f, sol), quat_to_matrix(sol.x[-1, QUAT]), False)
        if drift > ATTITUDE_TOL:
            feasible = False
            reason = (f"discretisation: the attitude re-integrated between the points ends "
                      f"{math.degrees(drift):.3g} deg from the plan's (more nodes)")
    names_x = shape_layout(n, momentum).names
    energy = 0.0
    if any(m is not None for m in space.motors):
        tau = np.asarray(_torque_function(space, momentum).map(len(sol.t))(sol.x.T, sol.u.T)).T
        loss = sum(copper_loss(m, tau[:, g]) for g, m in enumerate(space.motors) if m is not None)
        energy = simpson(sol.t, loss)
    return Plan(kind, sol.t, sol.x, sol.u, sol.x_dot, sol.duration, energy, R_t, feasible,
                reason, SolverStats(iterations, solve_time, build + sol.build_time, status, sol.violation),
                names_x, tuple(f"phi_dd_{k}" for k in range(n)), sol.z, (sol.lam_x, sol.lam_g),
                binding)


def shape_change(model: object, target: np.ndarray, *, start: np.ndarray | None = None,
                 phi0: np.ndarray | None = None, free_yaw: bool = False, closed: bool = True,
                 acceleration: float = 200.0, cycles: int = 1, amplitude: float = 0.8,
                 nodes: int = NODES, max_duration: float | None = None, motors: bool = True,
                 h0: np.ndarray | None = None, warm_start: Plan | None = None) -> Plan:
    """Minimum-time reorientation by shape change (module docstring).

    ``target`` and ``start`` (default identity) rotation matrices (3, 3) of the body in the
    world; ``free_yaw`` asks only for the target's body ``z`` direction (roll and pitch).
    ``phi0`` the shape at rest at the start (default: each group's admissible value nearest
    0); ``closed`` the shape returns to ``phi0`` (a loop; else the final shape is free, at
    rest). ``acceleration`` (rad/s^2) bounds every ``|phi_dd|``; the groups' motors (their
    torque-speed bands through :func:`shape_torque` / :func:`group_torque`), coordinate limits
    and rate limits hold at every point (``motors=False`` drops the bands: a kinematic plan
    within the rate and acceleration bounds, much cheaper for many groups). ``h0`` the
    conserved world-frame angular momentum (kg m^2/s, (3,); None or zero: the zero-momentum
    NLP). ``cycles`` and ``amplitude`` (rad, clipped to the ranges) shape the warm-start loop
    when there is no ``warm_start`` (a previous plan of the same structure: its solution and
    multipliers). Returns a :class:`Plan` (states ``q_w, q_x, q_y, q_z, phi_*, phi_dot_*``
    and with momentum ``h_x, h_y, h_z``, inputs ``phi_dd_*``; ``energy`` the motors' copper
    losses ``sum_g integral tau_g^2 w0_g / tau_sg dt``). A goal not met within the limits or
    ``max_duration`` (s) gives a plan flagged infeasible: the closest approach, with the best
    attitude in :attr:`Plan.reason` and the active limits in :attr:`Plan.binding`.
    """
    t_max = np.inf if max_duration is None else positive("max_duration", max_duration)
    return _plan("minimum_time", model, target, start, phi0, free_yaw, closed, acceleration, cycles,
                 amplitude, nodes, (1e-3, t_max), motors, h0, warm_start)


def shape_energy(model: object, target: np.ndarray, duration: float, *,
                 start: np.ndarray | None = None, phi0: np.ndarray | None = None,
                 free_yaw: bool = False, closed: bool = True, acceleration: float = 200.0,
                 cycles: int = 1, amplitude: float = 0.8, nodes: int = NODES,
                 h0: np.ndarray | None = None, warm_start: Plan | None = None) -> Plan:
    """The reorientation of :func:`shape_change` in exactly ``duration`` (s) with the least
    copper losses ``sum_g integral tau_g^2 w0_g / tau_sg dt`` (J; every group needs a motor,
    :func:`reorient.plan.planar.copper_loss`), within the same bands, stops, rate and
    acceleration limits. ``warm_start`` may be a plan of another duration (the minimum-time
    one, say): it is stretched in time onto ``duration``. A ``duration`` shorter than the
    minimum time gives a plan flagged infeasible (the closest approach in ``duration``)."""
    T = positive("duration", duration)
    return _plan("minimum_energy", model, target, start, phi0, free_yaw, closed, acceleration, cycles,
                 amplitude, nodes, (T, T), True, h0, warm_start)


def _rotation(field: str, value: object) -> np.ndarray:
    R = np.asarray(value, dtype=float)
    if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise InvalidParameterError(field, value, "a rotation matrix (3, 3)")
    return R


def shape_cycles(plan: Plan) -> float:
    """Number of turns the shape makes about its start: the winding of ``phi(t) - phi(0)``
    projected on the plane of its two principal directions (SVD of the samples), i.e. the
    unwrapped polar angle there over ``2 pi``."""
    n = len(plan.input_names)
    shape = shape_layout(n).slice("shape")
    d = plan.x[:, shape] - plan.x[0, shape]
    _, _, vt = np.linalg.svd(d, full_matrices=False)
    a = d @ vt[0]
    b = d @ vt[1] if n > 1 else np.zeros_like(a)
    z = a + 1j * b
    keep = np.abs(z) > 1e-6 * max(np.abs(z).max(), 1e-12)
    return float(abs(np.unwrap(np.angle(z[keep]))[-1] - np.unwrap(np.angle(z[keep]))[0]) / (2 * np.pi))

"""Minimum-time reorientation by shape change at zero angular momentum, for any tree
(:class:`~reorient.robot.spec.RobotSpec` or its :class:`~reorient.models.multibody.ReducedMultibody`).

Kinematic (rate-level) planning: at zero momentum the body rate is fixed by the shape rates,
``omega^B = -A(phi)^-1 B(phi) phi_dot`` (:meth:`reorient.models.contracts.ReducedModel.body_rate`
with ``h = 0``; ``A, B`` the locked-inertia blocks, :func:`reorient.plan.tree.locked_blocks`),
and the attitude follows ``q_dot = q ⊗ [0, omega^B] / 2`` (:func:`reorient.rotations.quat_rate`).
State ``[q (4, [w, x, y, z]), phi (n), phi_dot (n)]``, input the shape accelerations
``phi_dd`` bounded by ``acceleration`` (rad/s^2); the shape stays in the groups'
:attr:`coordinate_limits`, its rates within :attr:`rate_limits`. The shape starts at rest at
``phi0`` and returns to rest at ``phi0`` (a closed loop in shape space: the net rotation is the
holonomy of the loop), the attitude from identity to ``target``: a full attitude, or with
``free_yaw`` only the direction of the body ``z`` axis (roll and pitch).

Each group's motor (at the group coordinate) is held to its torque-speed band with the
generalised force of the reduced zero-momentum dynamics (:func:`shape_torque`). Not modelled
here: nonzero momentum (the reduced dynamics then gain gyroscopic terms).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from reorient._validate import positive
from reorient.errors import InvalidParameterError
from reorient.plan.collocation import OCP, Transcription, simpson
from reorient.plan.planar import copper_loss
from reorient.plan.result import Plan, SolverStats
from reorient.plan.tree import locked_blocks
from reorient.rotations import matrix_to_quat, quat_rate

#: default number of collocation intervals of a spatial plan
NODES = 80
#: largest constraint violation a feasible spatial plan may show
FEASIBILITY_TOL = 1e-6
#: above this many groups the NLP is built in casadi.MX (the tree is not expanded per point)
MX_GROUPS = 4


@dataclass(frozen=True, eq=False)
class ShapeSpace:
    """What the spatial planner reads of a reduced model: its tree, its groups' limits and
    rates (the fields of :class:`~reorient.models.multibody.ReducedMultibody`)."""

    blocks: ca.Function
    lower: np.ndarray
    upper: np.ndarray
    rates: np.ndarray
    motors: tuple

    @property
    def n(self) -> int:
        return len(self.lower)

    @classmethod
    def of(cls, model: object) -> ShapeSpace:
        reduced = model.reduced() if hasattr(model, "reduced") else model
        if not hasattr(reduced, "tree"):
            raise InvalidParameterError("model", model, "a RobotSpec or a ReducedMultibody")
        lims = np.asarray(reduced.coordinate_limits, dtype=float)
        return cls(locked_blocks(reduced.tree), lims[:, 0], lims[:, 1],
                   np.asarray(reduced.rate_limits, dtype=float), tuple(reduced.motors))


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


def _dynamics(space: ShapeSpace) -> ca.Function:
    """``x_dot`` of the module docstring."""
    n = space.n
    x = ca.SX.sym("x", 4 + 2 * n)
    u = ca.SX.sym("u", n)
    q, phi, rate = x[:4], x[4:4 + n], x[4 + n:]
    A, B, _ = space.blocks(phi)
    omega = -ca.solve(A, B @ rate)
    q_dot = ca.vertcat(*quat_rate([q[0], q[1], q[2], q[3]], [omega[0], omega[1], omega[2]]))
    return ca.Function("shape", [x, u], [ca.vertcat(q_dot, rate, u)])


def _path(space: ShapeSpace, acceleration: float, motors: bool) -> tuple[ca.Function, tuple, tuple]:
    """Path rows: ``phi_dd / a_max`` in ``[-1, 1]`` for every group, then for every group with
    a motor (when ``motors``) its torque-speed band at the group coordinate, ``|tau / tau_s| <= beta`` and
    ``|tau / tau_s + phi_dot / w0| <= 1`` (:func:`reorient.plan.planar.motor_band`'s rows)."""
    n = space.n
    x = ca.SX.sym("x", 4 + 2 * n)
    u = ca.SX.sym("u", n)
    rows, lo, hi = [u / acceleration], [-1.0] * n, [1.0] * n
    if motors and any(m is not None for m in space.motors):
        tau = shape_torque(space)(x[4:4 + n], x[4 + n:], u)
        for g, motor in enumerate(space.motors):
            if motor is None:
                continue
            ts, w0 = motor.output_stall_torque, motor.output_no_load_speed
            rows += [tau[g] / ts, tau[g] / ts + x[4 + n + g] / w0]
            lo += [-motor.current_limit, -1.0]
            hi += [motor.current_limit, 1.0]
    return ca.Function("path", [x, u], [ca.vertcat(*rows)]), tuple(lo), tuple(hi)


def _final(n: int, free_yaw: bool, closed: bool) -> ca.Function:
    """End conditions, parameters ``p = [q_target (4), e1 (3), e2 (3), phi0 (n)]``: the vector
    part of ``conj(q_target) ⊗ q`` (full attitude) or the body ``z`` axis ``R(q) e_z``
    orthogonal to ``e1, e2`` (free yaw: ``e1, e2`` span the plane normal to the target
    ``z``), then ``phi = phi0`` (``closed``) and ``phi_dot = 0``."""
    x = ca.SX.sym("x", 4 + 2 * n)
    p = ca.SX.sym("p", 10 + n)
    w, a, b, c = x[0], x[1], x[2], x[3]
    tw, tv = p[0], p[1:4]
    if free_yaw:
        z = ca.vertcat(2 * (a * c + w * b), 2 * (b * c - w * a), 1 - 2 * (a * a + b * b))
        att = ca.vertcat(ca.dot(p[4:7], z), ca.dot(p[7:10], z))
    else:  # conj(t) ⊗ q, vector part: tw v - w tv - tv x v
        v = ca.vertcat(a, b, c)
        att = tw * v - w * tv - ca.cross(tv, v)
    shape = [x[4:4 + n] - p[10:]] if closed else []
    return ca.Function("final", [x, p], [ca.vertcat(att, *shape, x[4 + n:])])


def _guess(space: ShapeSpace, f: ca.Function, phi0: np.ndarray, amplitude: np.ndarray,
           cycles: int, duration: float, nodes: int, R_0: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """A closed loop of ``cycles`` ellipses of the first two groups about ``phi0`` (the
    falling cat's cone), its attitude integrated by RK4 on the points."""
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
    x = np.zeros((len(s), 4 + 2 * n))
    x[:, 4:4 + n], x[:, 4 + n:] = phi, rate
    x[0, :4] = matrix_to_quat(R_0)
    dt = duration / (2 * nodes)
    for k in range(len(s) - 1):  # RK4 with the input held
        xk = x[k]
        k1 = np.asarray(f(xk, acc[k])).ravel()
        k2 = np.asarray(f(xk + dt / 2 * k1, acc[k])).ravel()
        k3 = np.asarray(f(xk + dt / 2 * k2, acc[k])).ravel()
        k4 = np.asarray(f(xk + dt * k3, acc[k])).ravel()
        q = xk[:4] + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)[:4]
        x[k + 1, :4] = q / np.linalg.norm(q)
    return x, acc


@functools.lru_cache(maxsize=16)
def _transcription(space: ShapeSpace, free_yaw: bool, closed: bool, acceleration: float,
                   nodes: int, motors: bool) -> tuple[Transcription, ca.Function, float]:
    """The NLP of one shape space and goal kind, its dynamics and its build time (s), cached."""
    start = time.perf_counter()
    f = _dynamics(space)
    path, lo, hi = _path(space, acceleration, motors)
    ocp = OCP(f, path, lo, hi, _final(space.n, free_yaw, closed), None, 10 + space.n, nodes)
    tr = Transcription(ocp, ca.MX if space.n > MX_GROUPS else ca.SX)
    return tr, f, time.perf_counter() - start


@functools.lru_cache(maxsize=16)
def _space(model: object) -> ShapeSpace:
    return ShapeSpace.of(model)


def shape_change(model: object, target: np.ndarray, *, start: np.ndarray | None = None,
                 phi0: np.ndarray | None = None, free_yaw: bool = False, closed: bool = True,
                 acceleration: float = 200.0, cycles: int = 1, amplitude: float = 0.8,
                 nodes: int = NODES, max_duration: float | None = None, motors: bool = True,
                 warm_start: Plan | None = None) -> Plan:
    """Minimum-time zero-momentum reorientation by shape change (module docstring).

    ``target`` and ``start`` (default identity) rotation matrices (3, 3) of the body in the
    world; ``free_yaw`` asks only for the target's body ``z`` direction (roll and pitch).
    ``phi0`` the shape at rest at the start (default: each group's admissible value nearest
    0); ``closed`` the shape returns to ``phi0`` (a loop; else the final shape is free, at
    rest). ``acceleration`` (rad/s^2) bounds every ``|phi_dd|``; the groups' motors (their
    torque-speed bands through :func:`shape_torque`), coordinate limits and rate limits hold
    at every point (``motors=False`` drops the bands: a kinematic plan within the rate and
    acceleration bounds, much cheaper for many groups). ``cycles`` and ``amplitude`` (rad,
    clipped to the ranges) shape the warm-start loop when there is no ``warm_start``. Returns
    a :class:`Plan` (states ``q_w, q_x, q_y, q_z, phi_*, phi_dot_*``, inputs ``phi_dd_*``;
    ``energy`` the motors' copper losses ``sum_g integral tau_g^2 w0_g / tau_sg dt``).
    """
    space = _space(model)
    n = space.n
    if n < 1:
        raise InvalidParameterError("model", model, "a model with at least one appendage group")
    if not np.all(np.isfinite(space.rates)):
        raise InvalidParameterError("rate_limits", tuple(space.rates), "finite for every group")
    R_0 = np.eye(3) if start is None else _rotation("start", start)
    a_max = positive("acceleration", acceleration)
    R_t = _rotation("target", target)
    p0 = np.clip(np.zeros(n), space.lower, space.upper) if phi0 is None else np.asarray(phi0, float)
    if p0.shape != (n,) or np.any(p0 < space.lower) or np.any(p0 > space.upper):
        raise InvalidParameterError("phi0", phi0, f"shape ({n},) within the coordinate limits")
    hits = _transcription.cache_info().hits
    tr, f, build = _transcription(space, free_yaw, closed, a_max, nodes, motors)
    if _transcription.cache_info().hits > hits:  # a reused NLP costs no build time
        build = 0.0
    multipliers = None
    if warm_start is not None and warm_start.nodes == nodes:
        z0, multipliers = warm_start.z, warm_start.multipliers
    else:
        room = np.minimum(p0 - space.lower, space.upper - p0)
        amp = np.minimum(amplitude, 0.5 * np.maximum(room, 0.0)) * 0.999
        loop = 2 * math.pi * cycles * float(np.max(amp[:2]))
        T0 = 2.0 * loop / float(np.min(space.rates[:2])) + 2.0 * math.sqrt(loop / a_max)
        xg, ug = _guess(space, f, p0, amp, cycles, T0, nodes, R_0)
        z0 = tr.pack(T0, xg, ug)
    qt = matrix_to_quat(R_t)
    z_t = R_t[:, 2]
    e1 = np.cross(z_t, [1.0, 0, 0] if abs(z_t[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(z_t, e1)
    params = np.concatenate([qt, e1, e2, p0])
    big = np.full(4, 1.5)
    x_lo = np.concatenate([-big, space.lower, -space.rates])
    x_hi = np.concatenate([big, space.upper, space.rates])
    x0 = np.concatenate([matrix_to_quat(R_0), p0, np.zeros(n)])
    t_max = np.inf if max_duration is None else positive("max_duration", max_duration)
    sol = tr.solve(z0, params, (1e-3, t_max), x_lo, x_hi, x0, multipliers)
    feasible = sol.converged and sol.violation <= FEASIBILITY_TOL
    reason = "" if feasible else (f"IPOPT: {sol.status}" if not sol.converged
                                  else f"constraint violation {sol.violation:.3g}")
    names = ("q_w", "q_x", "q_y", "q_z", *(f"phi_{k}" for k in range(n)),
             *(f"phi_dot_{k}" for k in range(n)))
    energy = 0.0
    if any(m is not None for m in space.motors):
        tau = np.asarray(shape_torque(space).map(len(sol.t))(sol.x[:, 4:4 + n].T, sol.x[:, 4 + n:].T,
                                                             sol.u.T)).T
        loss = sum(copper_loss(m, tau[:, g]) for g, m in enumerate(space.motors) if m is not None)
        energy = simpson(sol.t, loss)
    return Plan("minimum_time", sol.t, sol.x, sol.u, sol.x_dot, sol.duration, energy, R_t, feasible,
                reason, SolverStats(sol.iterations, sol.solve_time, build + sol.build_time, sol.status,
                            sol.violation),
                names, tuple(f"phi_dd_{k}" for k in range(n)), sol.z, (sol.lam_x, sol.lam_g))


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
    d = plan.x[:, 4:4 + n] - plan.x[0, 4:4 + n]
    _, _, vt = np.linalg.svd(d, full_matrices=False)
    a = d @ vt[0]
    b = d @ vt[1] if n > 1 else np.zeros_like(a)
    z = a + 1j * b
    keep = np.abs(z) > 1e-6 * max(np.abs(z).max(), 1e-12)
    return float(abs(np.unwrap(np.angle(z[keep]))[-1] - np.unwrap(np.angle(z[keep]))[0]) / (2 * np.pi))

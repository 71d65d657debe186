"""A kinematic reorientation planner fast enough to re-plan in flight: the shape a cubic
B-spline, the attitude its image through the conserved momentum, solved by IPOPT in a few tens
of milliseconds for a 12-group robot.

At a known world-frame momentum ``h`` the body rate is affine in the shape rates (the hybrid
robot appendix, eq. 12, :meth:`reorient.models.contracts.ReducedModel.body_rate`),
``omega^B = A(phi)^-1 (R^T h - B(phi) phi_dot)`` with ``A, B`` the locked-inertia blocks
(:func:`reorient.plan.tree.locked_blocks`), and the attitude follows
``q_dot = q ⊗ [0, omega^B] / 2`` (:func:`reorient.rotations.quat_rate`). No torque enters: the
plan is kinematic, its feasibility for the motors left to the tracker (the QP clips), with a
cheap rate and acceleration bound derived from the motors in their place
(:func:`motor_bounds`).

**Shape.** ``phi(t) = sum_k c_k N_k(t / T)``, a clamped uniform cubic B-spline of ``K``
control points ``c_k`` (``controls``) on ``s = t / T in [0, 1]``. Its derivatives are
B-splines whose control points are differences of the ``c_k`` (de Boor): by the convex hull
property the shape stays within the stops when every ``c_k`` does, its rate within
``|phi_dot| <= r`` when every ``|d_k| <= r T`` (``d = D c``, :func:`_difference`, ``d phi / d
s`` control points) and its acceleration within ``a`` when every ``|e_k| <= a T^2``
(``e = E d``) -- linear rows, and (with ``T`` free) a quadratic one. The shape starts at the
measured ``phi_0, phi_dot_0`` (``c_0 = phi_0``, ``3 (K - 3) (c_1 - c_0) = T phi_dot_0``: the
clamped spline's end derivative) and ends at rest (``c_{K-1} = c_{K-2}``), its final value free.

**Attitude.** ``d q / d s = T q ⊗ [0, omega^B] / 2 = q ⊗ [0, A^-1 (T R^T h - B d phi / d s)] /
2``: at zero momentum independent of ``T`` (the rotation is a function of the path in shape
space, its holonomy, not of the speed along it), so a minimum time is the slowest bound's
scaling of a path. RK4 with ``M`` steps in ``s`` (``steps``) on the spline, ``A^-1`` and
``A^-1 B d phi / d s`` evaluated once per RK4 point (``2M + 1`` evaluations of the tree per
call); the final attitude is checked by re-integrating at :data:`REFINE` times the steps, and a
plan whose two ends differ by more than :data:`ATTITUDE_TOL` is not feasible.

**Goal and objective.** The body ``z`` axis level (``free_yaw``: ``z . e1 = z . e2 = 0`` with
``e1, e2`` spanning the plane normal to the target's ``z``) or a full attitude (the vector part
of ``conj(q_t) ⊗ q``), and one NLP for three objectives set by parameters: a fixed duration
``T`` with the least ``integral |d^2 phi / d s^2|^2 ds`` (the smooth plan a tracker follows
best, :func:`landing_plan`), the least ``T`` (:func:`minimum_time`), or the closest approach in
``T`` (the attitude error as the cost, the end rows free) when the goal is out of reach. The
NLP is built once per robot content (:class:`~reorient.plan.spatial.ShapeSpace` key), control
count, step count, goal kind and momentum, and reused by every call (a re-plan warm-started
from the previous plan's remaining part, its multipliers too).
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.interpolate import BSpline

from reorient._validate import flag, integer, nonnegative, positive, real_array
from reorient.errors import InvalidParameterError, SolverError, quoted
from reorient.models.contracts import StateLayout
from reorient.plan.result import SolverStats
from reorient.plan.spatial import ShapeSpace, _body_momentum, _body_z, _check_space
from reorient.results import Result
from reorient.rotations import _quat_rate_terms, matrix_to_quat, quat_to_matrix, rotation_log
from reorient.sim.integrators import rk4_form

#: default number of B-spline control points of a kinematic plan
CONTROLS = 8
#: default number of RK4 steps of the attitude in the NLP
STEPS = 16
#: the final attitude is re-integrated with this many times the NLP's steps (the truth check)
REFINE = 8
#: largest angle (rad) between the NLP's final attitude and its re-integration
ATTITUDE_TOL = 2e-3
#: largest angle (rad) from the goal of a plan that reaches it (the end rows' tolerance)
GOAL_TOL = 1e-3
#: largest violation of the bounds and the linear rows a feasible plan may show
FEASIBILITY_TOL = 1e-6
#: the fractions of each group's rate limit :func:`motor_bounds` chooses among
FRACTIONS = np.linspace(0.1, 0.9, 17)
#: fraction of the acceleration the motor's spare torque gives that a plan may use
ACCELERATION_FRACTION = 0.7
#: bound on the acceleration of a group without a motor (rad/s^2)
FREE_ACCELERATION = 1e3
#: IPOPT options: quiet, limited-memory Hessian (no second derivatives of the tree)
IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
         "ipopt.max_iter": 500, "ipopt.tol": 1e-8, "ipopt.acceptable_tol": 1e-6,
         "ipopt.acceptable_iter": 5, "ipopt.hessian_approximation": "limited-memory",
         "ipopt.mu_strategy": "adaptive"}
#: added for a warm re-plan from a previous solution and its multipliers
WARM = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-5,
        "ipopt.warm_start_bound_push": 1e-8, "ipopt.warm_start_mult_bound_push": 1e-8,
        "ipopt.warm_start_slack_bound_push": 1e-8}
#: from this angle (rad) from the goal on a cold plan starts from a small shape loop, not the
#: held shape (a stationary point at the opposite pole)
POLE = math.radians(170.0)
#: Newton steps and end-row tolerance of a warm re-plan by projection (:func:`_project`)
PROJECTION_STEPS, PROJECTION_TOL = 4, 1e-6
#: the three objectives of the one NLP (module docstring)
KINDS = ("fixed_time", "minimum_time", "closest")


def _knots(K: int) -> np.ndarray:
    """The clamped uniform cubic knot vector of ``K >= 4`` control points on ``[0, 1]``."""
    inner = np.linspace(0.0, 1.0, K - 2)
    return np.concatenate([[0.0] * 3, inner, [1.0] * 3])


def _difference(t: np.ndarray, degree: int) -> np.ndarray:
    """``D`` with ``d = D c`` the control points of the derivative of the degree-``degree``
    spline of knots ``t`` (de Boor: ``d_i = p (c_{i+1} - c_i) / (t_{i+p+1} - t_{i+1})``)."""
    K = len(t) - degree - 1
    D = np.zeros((K - 1, K))
    for i in range(K - 1):
        w = degree / (t[i + degree + 1] - t[i + 1])
        D[i, i], D[i, i + 1] = -w, w
    return D


@functools.lru_cache(maxsize=16)
def _bases(K: int, M: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(D, E, P, dP, S)``: the first and second difference matrices (``d = D c``, ``e = E d``),
    the basis and its ``s``-derivative at the ``2M + 1`` RK4 points (rows) and the smoothness
    Gram matrix ``S = integral N''^T N'' ds`` (two-point Gauss-Legendre per span: exact, the
    integrand is a quadratic)."""
    t = _knots(K)
    D = _difference(t, 3)
    E = _difference(t[1:-1], 2)
    s = np.linspace(0.0, 1.0, 2 * M + 1)
    spline = BSpline(t, np.eye(K), 3)
    P, dP = spline(s), spline.derivative()(s)
    dd = spline.derivative(2)
    S = np.zeros((K, K))
    inner = np.unique(t)
    g = np.array([-1.0, 1.0]) / math.sqrt(3.0)
    for a, b in itertools.pairwise(inner):
        for x in 0.5 * (a + b) + 0.5 * (b - a) * g:
            row = dd(x)
            S += 0.5 * (b - a) * np.outer(row, row)
    return D, E, P, dP, S


@dataclass(frozen=True)
class _NLP:
    """One built kinematic NLP (:func:`_nlp`) and what reading its solutions needs."""

    solver: ca.Function
    warm: ca.Function
    goal: ca.Function
    n: int
    K: int
    M: int
    n_g: int
    rows: dict
    attitude: ca.Function
    build_time: float


@functools.lru_cache(maxsize=64)
def _params(n: int) -> StateLayout:
    """The NLP's parameters ``p`` of ``n`` groups, by block: ``q0`` (4), ``h`` (3),
    ``phi_dot0`` (n), ``weights`` (time, smoothness, reach), ``e1``, ``e2`` (3 each),
    ``target`` (the target quaternion, 4), ``rate``, ``acc`` (the bounds, n each)."""
    groups = tuple(range(n))
    return StateLayout((("q0", ("q0_w", "q0_x", "q0_y", "q0_z")), ("h", ("h_x", "h_y", "h_z")),
                        ("phi_dot0", tuple(f"phi_dot0_{k}" for k in groups)),
                        ("weights", ("w_time", "w_smooth", "w_reach")),
                        ("e1", ("e1_x", "e1_y", "e1_z")), ("e2", ("e2_x", "e2_y", "e2_z")),
                        ("target", ("target_w", "target_x", "target_y", "target_z")),
                        ("rate", tuple(f"rate_{k}" for k in groups)),
                        ("acc", tuple(f"acc_{k}" for k in groups))))


def _attitude_function(space: ShapeSpace, K: int, M: int, momentum: bool) -> ca.Function:
    """``(C (n, K), T, q0, h) -> Q (4, M + 1)``: the attitude at ``s = 0, 1/M, ..., 1`` by RK4
    in ``s`` on the spline (module docstring), ``A^-1`` and ``A^-1 B d phi / d s`` once per
    point."""
    n = space.n
    _, _, P, dP, _ = _bases(K, M)
    phi, dphi = ca.SX.sym("phi", n), ca.SX.sym("dphi", n)
    A, B, _ = space.blocks(phi)
    Ainv = ca.inv(A)
    point = ca.Function("point", [phi, dphi], [ca.vec(Ainv), Ainv @ (B @ dphi)])
    q, hb = ca.SX.sym("q", 4), ca.SX.sym("hT", 3)
    ia, im, ib = (ca.SX.sym(k, 9) for k in ("ia", "im", "ib"))
    va, vm, vb = (ca.SX.sym(k, 3) for k in ("va", "vm", "vb"))
    ds = ca.SX.sym("ds")

    def rate(point: tuple, qq: ca.SX) -> ca.SX:
        inv, v = point  # A^-1 and A^-1 B d phi / d s at the stage's point
        w = (ca.reshape(inv, 3, 3) @ _body_momentum(qq, hb) - v) if momentum else -v
        return ca.vertcat(*_quat_rate_terms([qq[0], qq[1], qq[2], qq[3]], [w[0], w[1], w[2]]))

    step = ca.Function("rk4", [q, ia, va, im, vm, ib, vb, hb, ds],
                       [rk4_form(rate, ((ia, va), (im, vm), (ib, vb)), q, ds)])
    sweep = step.mapaccum("sweep", M)
    C, T = ca.MX.sym("C", n, K), ca.MX.sym("T")
    q0, h = ca.MX.sym("q0", 4), ca.MX.sym("h", 3)
    inv, v = point.map(2 * M + 1)(C @ ca.DM(P.T), C @ ca.DM(dP.T))
    Q = sweep(q0, inv[:, 0:-1:2], v[:, 0:-1:2], inv[:, 1::2], v[:, 1::2], inv[:, 2::2],
              v[:, 2::2], ca.repmat(T * h, 1, M), 1.0 / M)
    return ca.Function("attitude", [C, T, q0, h], [ca.horzcat(q0, Q)])


def _final_attitude(attitude: ca.Function, n: int, K: int) -> ca.Function:
    """The final attitude of ``attitude`` as a function differentiated in reverse mode
    (``ad_weight`` 1): its Jacobian has four rows and ``n K + 1`` columns, and the forward
    mode CasADi would otherwise pick for the NLP's many linear rows costs a tree sweep per
    column (measured on Go2: 63 ms against 2 ms per Jacobian)."""
    C, T = ca.MX.sym("C", n, K), ca.MX.sym("T")
    q0, h = ca.MX.sym("q0", 4), ca.MX.sym("h", 3)
    return ca.Function("final_attitude", [C, T, q0, h], [attitude(C, T, q0, h)[:, -1]],
                       {"ad_weight": 1.0, "ad_weight_sp": 1.0})


@functools.lru_cache(maxsize=16)
def _nlp(space: ShapeSpace, K: int, M: int, free_yaw: bool, momentum: bool) -> _NLP:
    """The kinematic NLP of one robot content, control count, step count, goal kind and
    momentum (module docstring); parameters ``p`` (:func:`_params`), decision vector
    ``z = [T, vec(C)]`` (``C`` (n, K): column ``k`` the control point ``c_k``)."""
    start = time.perf_counter()
    n = space.n
    D, E, _, _, S = _bases(K, M)
    z = ca.MX.sym("z", 1 + n * K)
    P = _params(n)
    p = ca.MX.sym("p", P.size)
    T, C = z[0], ca.reshape(z[1:], n, K)
    q0, h, phi_dot0 = p[P.slice("q0")], p[P.slice("h")], p[P.slice("phi_dot0")]
    w_time, w_smooth, w_reach = (p[P.index(w)] for w in ("w_time", "w_smooth", "w_reach"))
    e1, e2, qt = p[P.slice("e1")], p[P.slice("e2")], p[P.slice("target")]
    rate, acc = p[P.slice("rate")], p[P.slice("acc")]
    attitude = _attitude_function(space, K, M, momentum)
    qf = _final_attitude(attitude, n, K)(C, T, q0, h)
    dC = C @ ca.DM(D.T)            # d phi / d s control points (n, K - 1)
    eC = dC @ ca.DM(E.T)           # d^2 phi / d s^2 control points (n, K - 2)
    rT = ca.repmat(rate * T, 1, K - 1)
    aT = ca.repmat(acc * T * T, 1, K - 2)
    zb = _body_z(qf)
    if free_yaw:
        ends = ca.vertcat(ca.dot(e1, zb), ca.dot(e2, zb)) / ca.sumsqr(qf)
        miss = 1.0 - ca.dot(ca.cross(e1, e2), zb) / ca.sumsqr(qf)
    else:
        w, v = qf[0], qf[1:4]
        ends = (qt[0] * v - w * qt[1:4] - ca.cross(qt[1:4], v)) / ca.norm_2(qf)
        miss = ca.sumsqr(ends)
    rows = {}
    g, k = [], 0
    for name, expr in (("start_rate", 3 * (K - 3) * (C[:, 1] - C[:, 0]) - T * phi_dot0),
                       ("rest", C[:, K - 1] - C[:, K - 2]),
                       ("rate_hi", ca.vec(dC - rT)), ("rate_lo", ca.vec(dC + rT)),
                       ("acc_hi", ca.vec(eC - aT)), ("acc_lo", ca.vec(eC + aT)),
                       ("goal", ends)):
        size = expr.numel()
        rows[name] = slice(k, k + size)
        g.append(expr)
        k += size
    smooth = ca.sum1(ca.sum2((C @ ca.DM(S)) * C))
    J = w_time * T + w_smooth * smooth + w_reach * miss
    nlp = {"x": z, "f": J, "g": ca.vertcat(*g), "p": p}
    solver = ca.nlpsol("kinematic", "ipopt", nlp, IPOPT)
    warm = ca.nlpsol("kinematic_warm", "ipopt", nlp, {**IPOPT, **WARM})
    goal = ca.Function("goal", [z, p], [ends, ca.jacobian(ends, z)])
    return _NLP(solver, warm, goal, n, K, M, k, rows, attitude, time.perf_counter() - start)


def motor_bounds(model: object, phi: np.ndarray | None = None,
                 rate_fraction: float | None = None,
                 acceleration_fraction: float = ACCELERATION_FRACTION
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The rate (rad/s) and acceleration (rad/s^2) bounds of a kinematic plan of ``model``'s
    groups, from their motors. At a rate bound ``r`` the torque the motor's line leaves is
    ``tau_s (1 - r / w_0)`` (clipped to the current limit) and the acceleration bound
    ``a(r) = acceleration_fraction tau / M~_gg``, ``M~ = C - B^T A^-1 B`` the reduced inertia
    at ``phi`` (default the rest shape nearest 0). ``rate_fraction`` of the group's rate limit
    gives ``r``; by default each group takes the ``r`` that makes a rest-to-rest stroke of its
    range (at most a turn) quickest, ``d / r + r / a(r)`` least over
    :data:`FRACTIONS` of its rate limit (a light leg runs near its no-load speed, a wheel
    spends its torque accelerating). A group without a motor: its rate limit and
    :data:`FREE_ACCELERATION`."""
    reduced = model.reduced() if hasattr(model, "reduced") else model
    if not hasattr(reduced, "joint_inertia"):
        raise InvalidParameterError("model", model, "a RobotSpec or a ReducedModel")
    if rate_fraction is not None:
        r = positive("rate_fraction", rate_fraction)
        if r > 1.0:
            raise InvalidParameterError("rate_fraction", rate_fraction, "in (0, 1]")
    f = positive("acceleration_fraction", acceleration_fraction)
    if f > 1.0:
        raise InvalidParameterError("acceleration_fraction", acceleration_fraction, "in (0, 1]")
    limit = np.asarray(reduced.rate_limits, dtype=float)
    p = reduced.rest_shape if phi is None else real_array("phi", phi, (reduced.n_appendages,))
    Mt = np.diag(reduced.joint_inertia(p))
    lims = np.asarray(reduced.coordinate_limits, dtype=float).reshape(-1, 2)
    stroke = np.minimum(np.where(np.isfinite(lims[:, 1] - lims[:, 0]), lims[:, 1] - lims[:, 0],
                                 2 * math.pi), 2 * math.pi)
    rates, acc = limit * (1.0 if rate_fraction is None else rate_fraction), np.full(len(limit),
                                                                                  FREE_ACCELERATION)
    for g, m in enumerate(reduced.motors):
        if m is None:
            continue
        cap = min(limit[g], m.output_no_load_speed)
        options = cap * (FRACTIONS if rate_fraction is None else np.array([rate_fraction]))
        tau = np.clip(m.output_stall_torque * (1.0 - options / m.output_no_load_speed), 0.0,
                      m.torque_limit)
        a = np.maximum(f * tau / Mt[g], 1e-9)
        k = int(np.argmin(stroke[g] / options + options / a))
        rates[g], acc[g] = options[k], a[k]
    return rates, acc


@dataclass(frozen=True)
class KinematicPlan(Result):
    """A kinematic plan (module docstring).

    ``kind`` one of :data:`KINDS`; ``duration`` ``T`` (s); ``coefficients`` the spline's
    control points ``(K, n)``; ``t``, ``q`` the re-integrated attitude (quaternions ``[w, x,
    y, z]``) at :data:`REFINE` ``M + 1`` uniform times; ``h`` the world momentum the plan
    assumed (kg m^2/s); ``feasible`` whether it reaches the goal within :data:`GOAL_TOL` inside
    every bound (else ``reason`` says why and the plan is the closest approach); ``error`` the
    final angle from the goal (rad, the re-integrated attitude); ``minimum_time`` the least
    duration the planner found for the goal (s; None when not asked, ``inf`` when no duration
    reaches it); ``z``, ``multipliers`` the NLP's solution (a warm start)."""

    kind: str
    duration: float
    coefficients: np.ndarray
    t: np.ndarray
    q: np.ndarray
    h: np.ndarray
    target: np.ndarray
    free_yaw: bool
    feasible: bool
    reason: str
    error: float
    stats: SolverStats
    z: np.ndarray = field(repr=False)
    multipliers: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    minimum_time: float | None = None

    @property
    def controls(self) -> int:
        return int(self.coefficients.shape[0])

    def shape(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(phi, phi_dot, phi_dd)`` at times ``t`` (s; rows), held at rest after ``T`` and
        at the start before 0."""
        s = np.clip(np.atleast_1d(np.asarray(t, dtype=float)) / self.duration, 0.0, 1.0)
        spline = BSpline(_knots(self.controls), self.coefficients, 3)
        moving = (np.atleast_1d(np.asarray(t, dtype=float)) < self.duration)[:, None]
        T = self.duration
        return (spline(s), spline.derivative()(s) / T * moving,
                spline.derivative(2)(s) / T**2 * moving)

    def attitude(self, t: float) -> np.ndarray:
        """The planned body attitude (rotation matrix) at ``t`` (s): the re-integrated
        quaternions interpolated linearly and normalised; after ``T`` the final one (at zero
        momentum the body then stays; with ``h != 0`` it would keep turning, which the tracker
        corrects)."""
        u = min(max(float(t), 0.0), self.duration) / self.duration * (len(self.t) - 1)
        k = min(int(u), len(self.t) - 2)
        a = u - k
        q0, q1 = self.q[k], self.q[k + 1]
        q = (1 - a) * q0 + a * (q1 if q0 @ q1 >= 0 else -q1)
        return quat_to_matrix(q / np.linalg.norm(q))

    def to_pandas(self) -> Any:
        import pandas as pd

        phi, rate, _ = self.shape(self.t)
        cols = {"t": self.t, **{k: self.q[:, i] for i, k in enumerate(("q_w", "q_x", "q_y", "q_z"))}}
        cols.update({f"phi_{g}": phi[:, g] for g in range(phi.shape[1])})
        cols.update({f"phi_dot_{g}": rate[:, g] for g in range(phi.shape[1])})
        return pd.DataFrame(cols)

    def plot(self) -> Any:
        raise NotImplementedError("a kinematic plan has no figure yet; plot to_pandas()")

    def summary(self) -> str:
        head = "feasible" if self.feasible else f"INFEASIBLE ({self.reason})"
        tmin = "" if self.minimum_time is None else f", minimum time {self.minimum_time:.4g} s"
        return (f"kinematic {self.kind.replace('_', ' ')} plan, {head}: duration "
                f"{self.duration:.6g} s, {math.degrees(self.error):.3g} deg from the goal{tmin}; "
                f"IPOPT {self.stats.status} in {self.stats.iterations} iterations, "
                f"{self.stats.solve_time * 1e3:.1f} ms (+{self.stats.build_time * 1e3:.0f} ms build)")


def _angle(q: np.ndarray, R_t: np.ndarray, free_yaw: bool) -> float:
    R = quat_to_matrix(q / np.linalg.norm(q))
    if free_yaw:
        return float(np.arccos(np.clip(R[:, 2] @ R_t[:, 2], -1.0, 1.0)))
    return float(np.linalg.norm(rotation_log(R_t.T @ R)))


def _refined(space: ShapeSpace, K: int, M: int, momentum: bool) -> ca.Function:
    return _refined_cached(space, K, REFINE * M, momentum)


@functools.lru_cache(maxsize=16)
def _refined_cached(space: ShapeSpace, K: int, M: int, momentum: bool) -> ca.Function:
    return _attitude_function(space, K, M, momentum)


def _check(model: object, start: object, target: object, phi0: object, phi_dot0: object,
           h0: object, controls: object, steps: object, free_yaw: object
           ) -> tuple[ShapeSpace, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None,
                      int, int, bool]:
    K = integer("controls", controls)
    if K < 5:
        raise InvalidParameterError("controls", controls, "an integer >= 5")
    M = integer("steps", steps)
    if M < 2:
        raise InvalidParameterError("steps", steps, "an integer >= 2")
    space = _check_space(model, 4)
    n = space.n
    R0 = _rotation("start", start)
    Rt = _rotation("target", target)
    lo, hi = space.lower, space.upper
    p0 = real_array("phi0", phi0, (n,))
    if not np.all(np.isfinite(p0)) or np.any(p0 < lo - 1e-9) or np.any(p0 > hi + 1e-9):
        raise InvalidParameterError("phi0", phi0, f"{n} finite values within the coordinate limits")
    v0 = np.zeros(n) if phi_dot0 is None else real_array("phi_dot0", phi_dot0, (n,))
    if not np.all(np.isfinite(v0)):
        raise InvalidParameterError("phi_dot0", phi_dot0, f"{n} finite rates (rad/s)")
    h = None
    if h0 is not None:
        h = real_array("h0", h0, (3,))
        if not np.all(np.isfinite(h)):
            raise InvalidParameterError("h0", h0, "a finite world-frame momentum (3,) in kg m^2/s")
        h = h if np.any(h != 0.0) else None
    return (space, R0, Rt, np.clip(p0, lo, hi), v0, h, K, M, flag("free_yaw", free_yaw))


def _rotation(name: str, value: object) -> np.ndarray:
    R = real_array(name, value, (3, 3))
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise InvalidParameterError(name, value, "a rotation matrix (3, 3)")
    return R


def _guess(K: int, n: int, phi0: np.ndarray, phi_dot0: np.ndarray, T: float,
           warm_start: KinematicPlan | None, elapsed: float) -> np.ndarray:
    """Control points of the initial guess: the previous plan's remaining part from
    ``elapsed`` (s) on, refitted on the new duration ``T`` (least squares on the Greville
    abscissae, then the start conditions imposed), or the shape held at ``phi0``."""
    C = np.tile(phi0, (K, 1))
    if warm_start is not None and warm_start.coefficients.shape == (K, n):
        t = _knots(K)
        greville = (t[1:K + 1] + t[2:K + 2] + t[3:K + 3]) / 3.0
        old, _, _ = warm_start.shape(elapsed + greville * T)
        spline = BSpline(t, np.eye(K), 3)
        C = np.linalg.solve(spline(greville), old)
    C[0] = phi0
    C[1] = phi0 + T * phi_dot0 / (3 * (K - 3))
    C[-1] = C[-2]
    return C


def _project(nlp: _NLP, space: ShapeSpace, z0: np.ndarray, params: np.ndarray, phi0: np.ndarray,
             phi_dot0: np.ndarray, rates: np.ndarray, acc: np.ndarray, inset: float
             ) -> tuple[np.ndarray, int] | None:
    """A warm re-plan by Newton projection onto the goal: the guess ``z0`` (the previous plan's
    remaining part, its duration fixed) with the start conditions imposed, corrected by the
    least-norm change of the free control points ``c_2 .. c_{K-2}`` (``c_{K-1} = c_{K-2}``)
    that zeroes the linearised end rows, up to :data:`PROJECTION_STEPS` times. Returns
    ``(z, steps)`` when the end rows vanish within :data:`PROJECTION_TOL` and every bound and
    linear row of the NLP holds (:data:`FEASIBILITY_TOL`), else None (IPOPT then solves)."""
    n, K = nlp.n, nlp.K
    T = float(z0[0])
    C = z0[1:].reshape(K, n).copy()
    C[0], C[1] = phi0, phi0 + T * phi_dot0 / (3 * (K - 3))
    C[-1] = C[-2]
    free = np.zeros((1 + n * K, n * (K - 3)))   # d z / d y, y = vec(c_2 .. c_{K-2})
    for j in range(K - 3):
        for g in range(n):
            free[1 + (j + 2) * n + g, j * n + g] = 1.0
            if j == K - 4:
                free[1 + (K - 1) * n + g, j * n + g] = 1.0
    span = np.where(np.isfinite(space.upper - space.lower), space.upper - space.lower, np.inf)
    dd = np.minimum(inset, 0.25 * span)
    box_lo, box_hi = np.minimum(space.lower + dd, phi0), np.maximum(space.upper - dd, phi0)

    def boxed(z: np.ndarray) -> np.ndarray:  # the free points into the stops (a projection)
        C = z[1:].reshape(K, n)
        C[2:] = np.clip(C[2:], box_lo, box_hi)
        C[-1] = C[-2]
        return z

    z = boxed(np.concatenate([[T], C.ravel()]))
    lo_y = np.repeat(box_lo[None], K - 3, 0).ravel()
    hi_y = np.repeat(box_hi[None], K - 3, 0).ravel()
    for step in range(PROJECTION_STEPS + 1):
        e, J = (np.asarray(v) for v in nlp.goal(z, params))
        if np.max(np.abs(e)) <= PROJECTION_TOL:
            break
        if step == PROJECTION_STEPS:
            return None
        y = z[1 + 2 * n:1 + (K - 1) * n]
        moving = free[:, (y > lo_y + 1e-12) & (y < hi_y - 1e-12)]  # those on a stop stay there
        Jy = J @ moving
        z = boxed(z - moving @ (Jy.T @ np.linalg.solve(Jy @ Jy.T, e.ravel())))
    C = z[1:].reshape(K, n)
    D, E, _, _, _ = _bases(K, nlp.M)
    d = D @ C
    inner = C[2:]
    tol = FEASIBILITY_TOL
    ok = (np.all(np.abs(d) <= rates * T + tol) and np.all(np.abs(E @ d) <= acc * T * T + tol)
          and np.all(C[1] >= space.lower - tol) and np.all(C[1] <= space.upper + tol)
          and np.all(inner >= box_lo - tol) and np.all(inner <= box_hi + tol))
    return (z, step) if ok else None


def _solve(nlp: _NLP, space: ShapeSpace, kind: str, T_bounds: tuple[float, float], z0: np.ndarray,
           params: np.ndarray, phi0: np.ndarray, multipliers: tuple | None, reach: bool,
           inset: float) -> tuple[dict, dict]:
    n, K = nlp.n, nlp.K
    span = np.where(np.isfinite(space.upper - space.lower), space.upper - space.lower, np.inf)
    d = np.minimum(inset, 0.25 * span)  # control points c_2.. kept ``inset`` inside the stops
    inner_lo = np.minimum(space.lower + d, phi0)
    inner_hi = np.maximum(space.upper - d, phi0)
    lo = np.concatenate([[T_bounds[0]], space.lower, space.lower, np.tile(inner_lo, K - 2)])
    hi = np.concatenate([[T_bounds[1]], space.upper, space.upper, np.tile(inner_hi, K - 2)])
    lo[1:1 + n] = hi[1:1 + n] = phi0
    glo, ghi = np.zeros(nlp.n_g), np.zeros(nlp.n_g)
    for name in ("rate_hi", "acc_hi"):
        glo[nlp.rows[name]] = -np.inf
    for name in ("rate_lo", "acc_lo"):
        ghi[nlp.rows[name]] = np.inf
    if reach:
        glo[nlp.rows["goal"]], ghi[nlp.rows["goal"]] = -np.inf, np.inf
    z0 = np.clip(z0, lo, hi)
    solver, warm = nlp.solver, {}
    if multipliers is not None and multipliers[0].size == z0.size and multipliers[1].size == nlp.n_g:
        solver, warm = nlp.warm, {"lam_x0": multipliers[0], "lam_g0": multipliers[1]}
    begin = time.perf_counter()
    try:
        out = solver(x0=z0, p=params, lbx=lo, ubx=hi, lbg=glo, ubg=ghi, **warm)
    except RuntimeError as exc:
        raise SolverError(f"the kinematic plan (start {quoted(phi0.tolist())}) failed in IPOPT: "
                          f"{' '.join(str(exc).split())[:300]}") from None
    stats = solver.stats()
    z = np.asarray(out["x"]).ravel()
    g = np.asarray(out["g"]).ravel()
    over = np.maximum(np.maximum(glo - g, 0.0), np.maximum(g - ghi, 0.0))
    goal = nlp.rows["goal"]
    rest = np.concatenate([over[:goal.start], np.maximum(lo - z, 0.0), np.maximum(z - hi, 0.0)])
    return out, {"z": z, "iterations": int(stats["iter_count"]), "status": str(stats["return_status"]),
                 "time": time.perf_counter() - begin,
                 "path": float(np.max(rest, initial=0.0)),
                 "lam": (np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel())}


def _plan(model: object, kind: str, start: object, target: object, phi0: object, phi_dot0: object,
          h0: object, duration: float | None, max_duration: float, free_yaw: object, controls: object,
          steps: object, rates: object, accelerations: object, warm_start: KinematicPlan | None,
          elapsed: float, inset: float = 0.0) -> KinematicPlan:
    space, R0, Rt, p0, v0, h, K, M, fy = _check(model, start, target, phi0, phi_dot0, h0,
                                                controls, steps, free_yaw)
    n = space.n
    if rates is None or accelerations is None:
        r_def, a_def = motor_bounds(model, p0)
    r = r_def if rates is None else real_array("rates", rates, (n,))
    a = a_def if accelerations is None else real_array("accelerations", accelerations, (n,))
    for name, arr in (("rates", r), ("accelerations", a)):
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise InvalidParameterError(name, arr.tolist(), f"{n} finite values > 0")
    if warm_start is not None and not isinstance(warm_start, KinematicPlan):
        raise InvalidParameterError("warm_start", warm_start, "a KinematicPlan or None")
    momentum = h is not None
    cached = _nlp.cache_info().hits
    nlp = _nlp(space, K, M, fy, momentum)
    build = 0.0 if _nlp.cache_info().hits > cached else nlp.build_time
    qt = matrix_to_quat(Rt)
    z_t = Rt[:, 2]
    e1 = np.cross(z_t, [1.0, 0, 0] if abs(z_t[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(z_t, e1)
    q0 = matrix_to_quat(R0)
    hv = np.zeros(3) if h is None else h

    def params(weights: tuple[float, float, float]) -> np.ndarray:
        return np.concatenate([q0, hv, v0, weights, e1, e2, qt, r, a])

    if kind == "fixed_time":
        T_bounds, T0, weights = (duration, duration), duration, (0.0, 1.0, 0.0)
    else:
        T0 = warm_start.duration if warm_start is not None else min(max_duration, 0.5)
        T_bounds, weights = (1e-3, max_duration), (1.0, 0.0, 0.0)
    C0 = _guess(K, n, p0, v0, T0, warm_start, elapsed)
    if warm_start is None and _angle(q0, Rt, fy) > POLE:
        # near the opposite pole the held shape is a stationary point of the end rows and of
        # the attitude error: start from a small loop of every group instead (phases apart)
        span = np.minimum(np.where(np.isfinite(space.upper - space.lower),
                                   space.upper - space.lower, 1.0), 1.0)
        k = np.arange(K)[:, None] / (K - 1)
        loop = 0.1 * span * np.sin(2 * np.pi * k + np.arange(n)[None, :]) * np.sin(np.pi * k)
        C0[2:-1] = np.clip(C0[2:-1] + loop[2:-1], space.lower, space.upper)
        C0[-1] = C0[-2]
    z0 = np.concatenate([[T0], C0.ravel()])
    same = warm_start is not None and warm_start.z.size == z0.size
    mult = warm_start.multipliers if same and warm_start.kind == kind else None
    sol: dict | None = None
    # the previous plan was a closest approach: the goal stays out of reach as the time left
    # shrinks, so the re-plan is the closest approach again, warm-started
    hopeless = same and kind == "fixed_time" and not warm_start.feasible
    if hopeless:
        sol = {"z": z0, "iterations": 0, "time": 0.0, "path": math.inf, "lam": None,
               "status": "not tried (the previous plan was the closest approach)"}
    elif same and kind == "fixed_time":
        begin = time.perf_counter()
        projected = _project(nlp, space, z0, params(weights), p0, v0, r, a, inset)
        if projected is not None:
            sol = {"z": projected[0], "iterations": projected[1], "time": time.perf_counter() - begin,
                   "status": "Newton_Projection", "path": 0.0, "lam": warm_start.multipliers}
    if sol is None:
        _, sol = _solve(nlp, space, kind, T_bounds, z0, params(weights), p0, mult, False, inset)
    iterations, status = sol["iterations"], sol["status"]
    solve_time = sol["time"]
    refine = _refined(space, K, M, momentum)

    def judge(z: np.ndarray) -> tuple[float, float, np.ndarray]:
        T, C = float(z[0]), z[1:].reshape(K, n)
        Q = np.asarray(refine(C.T, T, q0, hv)).T
        coarse = np.asarray(nlp.attitude(C.T, T, q0, hv))[:, -1]
        drift = _angle(coarse, quat_to_matrix(Q[-1] / np.linalg.norm(Q[-1])), False)
        return _angle(Q[-1], Rt, fy), drift, Q

    error, drift, Q = judge(sol["z"])
    feasible = sol["path"] <= FEASIBILITY_TOL and error <= GOAL_TOL and drift <= ATTITUDE_TOL
    reason = ""
    z, lam, violation = sol["z"], sol["lam"], sol["path"]
    if not feasible:
        if drift > ATTITUDE_TOL and sol["path"] <= FEASIBILITY_TOL and error <= GOAL_TOL:
            reason = (f"discretisation: the attitude re-integrated ends {math.degrees(drift):.3g} deg "
                      "from the plan's (more steps)")
        else:
            # the closest approach in the same duration: the attitude error as the cost
            T_fix = float(sol["z"][0]) if kind != "fixed_time" else duration
            start_angle = _angle(q0, Rt, fy)
            best = None
            for guess in (z0,) if hopeless else (sol["z"], z0):
                _, rs = _solve(nlp, space, "closest", (T_fix, T_fix) if kind == "fixed_time"
                               else (1e-3, max_duration), guess, params((0.0, 1e-6, 1.0)), p0,
                               warm_start.multipliers if hopeless else None, True, inset)
                iterations += rs["iterations"]
                solve_time += rs["time"]
                if not math.isfinite(violation):  # the goal solve was not tried
                    z, lam, violation = rs["z"], rs["lam"], rs["path"]
                if rs["path"] <= FEASIBILITY_TOL:
                    e, d, Qr = judge(rs["z"])
                    if best is None or e < best[0]:
                        best = (e, d, Qr, rs)
                if best is not None and best[0] < start_angle - 1e-4:
                    break
            if best is not None:
                error, drift, Q, rs = best
                z, lam, violation = rs["z"], rs["lam"], rs["path"]
            reason = (f"goal not reached within the limits in {z[0]:.4g} s (IPOPT: {status}): the "
                      f"closest approach ends {math.degrees(error):.4g} deg from it (the start: "
                      f"{math.degrees(start_angle):.4g} deg)")
    t = np.linspace(0.0, float(z[0]), Q.shape[0])
    return KinematicPlan(kind, float(z[0]), z[1:].reshape(K, n).copy(), t, Q, hv.copy(), Rt, fy,
                         bool(feasible), reason, float(error),
                         SolverStats(iterations, solve_time, build, status, float(violation)),
                         z, lam)


def landing_plan(model: object, duration: float, *, start: np.ndarray, target: np.ndarray | None = None,
                 phi0: np.ndarray | None = None, phi_dot0: np.ndarray | None = None,
                 h0: np.ndarray | None = None, free_yaw: bool = True, controls: int = CONTROLS,
                 steps: int = STEPS, rates: np.ndarray | None = None,
                 accelerations: np.ndarray | None = None, warm_start: KinematicPlan | None = None,
                 elapsed: float = 0.0, stop_inset: float = 0.0) -> KinematicPlan:
    """The smoothest kinematic shape trajectory (least ``integral |d^2 phi / d s^2|^2``) that
    turns the body from ``start`` to ``target`` (rotation matrices; default level, identity)
    in exactly ``duration`` (s) from the shape ``phi0`` (default the rest shape nearest 0)
    moving at ``phi_dot0`` (rad/s, default rest), at the world momentum ``h0`` (kg m^2/s),
    within the stops, the ``rates`` (rad/s) and ``accelerations`` (rad/s^2) per group (default
    :func:`motor_bounds`); ``free_yaw`` asks only for the body ``z`` (level, any heading).
    ``controls`` the B-spline's control points, ``steps`` the attitude's RK4 steps (module
    docstring). ``warm_start`` a previous plan of the same structure, started ``elapsed`` (s)
    before this one: its remaining part and multipliers start the solve. ``stop_inset`` (rad
    or m, >= 0) keeps the plan that far inside the stops after its start (room for a tracker's
    overshoot; at most a quarter of a range). A goal out of reach
    in ``duration`` gives the closest approach flagged infeasible (:attr:`KinematicPlan.reason`)."""
    T = positive("duration", duration)
    phi0 = _default_phi(model, phi0)
    return _plan(model, "fixed_time", start, np.eye(3) if target is None else target, phi0,
                 phi_dot0, h0, T, T, free_yaw, controls, steps, rates, accelerations, warm_start,
                 nonnegative("elapsed", elapsed), nonnegative("stop_inset", stop_inset))


def minimum_time(model: object, *, start: np.ndarray, target: np.ndarray | None = None,
                 phi0: np.ndarray | None = None, phi_dot0: np.ndarray | None = None,
                 h0: np.ndarray | None = None, free_yaw: bool = True, controls: int = CONTROLS,
                 steps: int = STEPS, rates: np.ndarray | None = None,
                 accelerations: np.ndarray | None = None, max_duration: float = 10.0,
                 warm_start: KinematicPlan | None = None, stop_inset: float = 0.0) -> KinematicPlan:
    """The least duration (s, at most ``max_duration``) of a kinematic plan of the goal of
    :func:`landing_plan` (same arguments); :attr:`KinematicPlan.minimum_time` is it, or
    ``inf`` when no plan within ``max_duration`` reaches the goal (the plan is then the closest
    approach)."""
    t_max = positive("max_duration", max_duration)
    phi0 = _default_phi(model, phi0)
    plan = _plan(model, "minimum_time", start, np.eye(3) if target is None else target, phi0,
                 phi_dot0, h0, None, t_max, free_yaw, controls, steps, rates, accelerations,
                 warm_start, 0.0, nonnegative("stop_inset", stop_inset))
    import dataclasses

    return dataclasses.replace(plan, minimum_time=plan.duration if plan.feasible else math.inf)


def _default_phi(model: object, phi0: object) -> object:
    if phi0 is not None:
        return phi0
    reduced = model.reduced() if hasattr(model, "reduced") else model
    if not hasattr(reduced, "rest_shape"):
        raise InvalidParameterError("model", model, "a RobotSpec or a ReducedMultibody")
    return reduced.rest_shape

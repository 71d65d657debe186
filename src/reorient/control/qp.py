"""QP reorientation controller for the hybrid tail + wheel robot, and its joint rate servo.

Seed 000 names a QP controller but gives only the model; this is the design.

**Decision variable.** The next appendage rates ``u = phi_dot_cmd = [wheel, tail]`` (rad/s),
held for one control period ``T`` (``horizon``) and tracked by :class:`RateServo`.

**Cost.** The body's Euler rates are affine in ``u`` (seed 000, eqs. 12-13, with momentum):
``theta_dot = J u + c``, ``J = -(A Q)^-1 B``, ``c = (A Q)^-1 h^B``, ``h^B = R^T h^O``.
With ``theta_dot_ref = theta_dot_d + K (theta_d - theta)`` (:func:`reference_rate`), minimise

    1/2 || W^(1/2) (J u + c - theta_dot_ref) ||^2 + 1/2 lambda || u - u_prev ||^2
    = 1/2 u^T H u + f^T u + const,   H = J^T W J + lambda I,
    f = J^T W (c - theta_dot_ref) - lambda u_prev,

with ``W = diag(w_yaw, w_pitch, w_roll)``: two inputs cannot track three axes, so a small
yaw weight puts roll and pitch first.

**Constraints** (all linear in ``u``):

* rate limits ``|u_i| <= u_max_i`` (the motors' no-load speeds by default);
* tail stops, looking one step ahead: ``lo <= phi_T + T u_T <= hi``, and a braking bound
  ``|u_T| <= sqrt(2 alpha_b d)`` with ``d`` the distance to the stop being approached and
  ``alpha_b`` a fraction of the deceleration the tail motor can give;
* torque limits: the joint torques that reach ``u`` in one period, ``M_red (u - phi_dot) / T``,
  must lie in the motors' torque-speed band at the current speed (:class:`~reorient.motor.Motor`),
  where ``M_red = C - B^T A^-1 B`` is the joint inertia with the body free.

**Solver.** A strictly convex QP in two variables with eight half-planes has its optimum at
the unconstrained minimiser, on one constraint line, or at a vertex of two; the first candidate
that satisfies the KKT conditions (feasible, multipliers >= 0) is the optimum. This exact
active-set enumeration runs in plain Python floats, and the model's matrices are evaluated
from a table fitted once, exactly, to the model's own kernel (:class:`_FastMassMatrix`).
Empty feasible sets raise :class:`~reorient.errors.InfeasibleError`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from reorient._validate import finite, nonnegative, positive
from reorient.errors import InfeasibleError, InvalidParameterError, NotApplicableError
from reorient.models.hybrid import HybridTailWheel
from reorient.motor import Motor
from reorient.rotations import EULER_SINGULAR_COS, euler_rate_map

#: default weights on (yaw, pitch, roll) rate errors: roll and pitch first
DEFAULT_WEIGHTS = (0.02, 1.0, 1.0)
#: default regularisation toward the previous command (weight relative to W)
DEFAULT_REGULARIZATION = 1e-7
#: default control period / look-ahead (s)
DEFAULT_HORIZON = 2e-3
#: fraction of the tail motor's torque limit assumed available for braking before a stop
BRAKING_FRACTION = 0.5
#: feasibility / multiplier tolerance of the enumeration (relative to unit-normal rows)
KKT_TOL = 1e-11
#: number of configurations used to fit (and then verify) the mass-matrix table
_FIT_POINTS = 16


def _torque_band(stall: float, no_load: float, limit: float, speed: float
                 ) -> tuple[float, float]:
    """Scalar twin of :meth:`Motor.torque_bounds` (output side) for the hot loop."""
    w = speed / no_load
    return max(-limit, -stall * (1.0 + w)), min(limit, stall * (1.0 - w))


def reference_rate(theta: np.ndarray, theta_d: np.ndarray, theta_dot_d: np.ndarray,
                   gain: np.ndarray | float) -> np.ndarray:
    """``theta_dot_ref = theta_dot_d + K (theta_d - theta)`` (ZYX angles, rad and rad/s)."""
    return (np.asarray(theta_dot_d, dtype=float)
            + np.asarray(gain, dtype=float) * (np.asarray(theta_d, dtype=float) - theta))


class _FastMassMatrix:
    """The 15 distinct entries of the coupled model's locked inertia ``[[A, B], [B^T, C]]``
    as ``coef @ basis(phi)``, fitted to :meth:`HybridTailWheel.mass_matrix` and verified.

    Every entry is a quadratic form in ``(1, sin phi_T, cos phi_T)`` plus, for wheels with
    ``(I_W)_xx != (I_W)_zz``, terms in ``(cos 2 phi_w, sin 2 phi_w)`` (``Rot_y I_W Rot_y^T``),
    so a least-squares fit on that basis is exact. The fitted table is turned into one
    straight-line Python function without the terms that are zero (the fit's round-off,
    below ``1e-14`` of the largest coefficient), and that function is checked against the
    model's kernel at fresh configurations to ``1e-12``.
    """

    BASIS = ("1.0", "s", "c", "ss", "sc", "c2w", "s2w")

    def __init__(self, model: HybridTailWheel) -> None:
        rng = np.random.default_rng(0)
        pts = rng.uniform(-np.pi, np.pi, (2 * _FIT_POINTS, 2))
        iu = np.triu_indices(5)
        entries = np.array([model.mass_matrix(p)[iu] for p in pts])
        basis = np.array([self._basis(*p) for p in pts])
        fit = slice(0, _FIT_POINTS)
        coef = np.linalg.lstsq(basis[fit], entries[fit], rcond=None)[0].T
        cut = 1e-14 * np.abs(coef).max()
        exprs = []
        for row in coef:
            parts = [f"{float(k)!r} * {b}" for k, b in zip(row, self.BASIS, strict=True)
                     if abs(k) > cut]
            exprs.append(" + ".join(parts) or "0.0")
        source = ("def entries(s, c, c2w, s2w):\n    ss, sc = s * s, s * c\n"
                  f"    return ({', '.join(exprs)},)\n")
        namespace: dict[str, object] = {}
        exec(compile(source, "<reorient.control.qp mass-matrix table>", "exec"), namespace)
        self._entries = namespace["entries"]
        got = np.array([self.entries(*p) for p in pts[_FIT_POINTS:]])
        err = np.abs(got - entries[_FIT_POINTS:]).max()
        if err > 1e-12 * np.abs(entries).max():
            raise NotApplicableError(f"mass matrix is not in the fitted basis (error {err:.3g})")

    @staticmethod
    def _basis(phi_w: float, phi_t: float) -> list[float]:
        s, c = math.sin(phi_t), math.cos(phi_t)
        return [1.0, s, c, s * s, s * c, math.cos(2 * phi_w), math.sin(2 * phi_w)]

    def entries(self, phi_w: float, phi_t: float) -> tuple[float, ...]:
        """``(A00 A01 A02 Bw0 Bt0 A11 A12 Bw1 Bt1 A22 Bw2 Bt2 Cww Cwt Ctt)``."""
        return self._entries(math.sin(phi_t), math.cos(phi_t), math.cos(2.0 * phi_w),
                             math.sin(2.0 * phi_w))


def solve_qp2(h11: float, h12: float, h22: float, f1: float, f2: float,
              rows: Sequence[tuple[float, float, float, float]]) -> tuple[float, float]:
    """Exact minimiser of ``1/2 u^T H u + f^T u`` s.t. ``lo <= n1 u1 + n2 u2 <= hi``.

    ``rows`` holds four two-sided constraints ``(n1, n2, lo, hi)`` with unit normals; ``H``
    must be positive definite. The optimum is the unconstrained minimiser ``u0``, the
    minimiser on one bound, or a vertex of two bounds, and a candidate that is feasible with
    nonnegative multipliers (KKT) is the unique optimum, so candidates may be tried in any
    order: ``u0``; vertices of two rows that ``u0`` violates (the usual case when both motors
    saturate); one violated bound; a violated bound with either bound of another row. Only a
    bound that ``u0`` violates can be active alone with a positive multiplier, and every
    optimal active set contains such a bound (otherwise ``u0`` would be optimal), which prunes
    the enumeration; no candidate passing means the constraints have no common point.
    """
    (a1, a2, alo, ahi), (b1, b2, blo, bhi), (c1, c2, clo, chi), (d1, d2, dlo, dhi) = rows

    def inside(v1: float, v2: float) -> bool:
        t = KKT_TOL * (1.0 + abs(v1) + abs(v2))
        return (alo - t <= a1 * v1 + a2 * v2 <= ahi + t and blo - t <= b1 * v1 + b2 * v2 <= bhi + t
                and clo - t <= c1 * v1 + c2 * v2 <= chi + t
                and dlo - t <= d1 * v1 + d2 * v2 <= dhi + t)

    def corner(p1: float, p2: float, pb: float, q1: float, q2: float, qb: float
               ) -> tuple[float, float] | None:
        """Vertex of ``p.u = pb``, ``q.u = qb`` if it satisfies the KKT conditions."""
        d = p1 * q2 - p2 * q1
        if -1e-12 < d < 1e-12:
            return None
        v1, v2 = (pb * q2 - p2 * qb) / d, (p1 * qb - pb * q1) / d
        # multipliers: [p q] lam = -(H v + f), both >= 0
        r1, r2 = -(h11 * v1 + h12 * v2 + f1), -(h12 * v1 + h22 * v2 + f2)
        lt = -KKT_TOL * (1.0 + abs(r1) + abs(r2))
        if (r1 * q2 - q1 * r2) / d >= lt and (p1 * r2 - r1 * p2) / d >= lt and inside(v1, v2):
            return v1, v2
        return None

    det = h11 * h22 - h12 * h12
    g11, g12, g22 = h22 / det, -h12 / det, h11 / det  # H^-1
    u1, u2 = -(g11 * f1 + g12 * f2), -(g12 * f1 + g22 * f2)
    if inside(u1, u2):
        return u1, u2
    tol = KKT_TOL * (1.0 + abs(u1) + abs(u2))
    # violated bounds as signed rows: sigma n.u <= sigma bound
    violated = []
    for k, (n1, n2, lo, hi) in enumerate(rows):
        x = n1 * u1 + n2 * u2
        if x > hi + tol:
            violated.append((k, 0, n1, n2, hi))
        elif x < lo - tol:
            violated.append((k, 1, -n1, -n2, -lo))
    sides = ([((n1, n2, hi), (-n1, -n2, -lo)) for n1, n2, lo, hi in rows]
             if len(violated) > 1 else [])
    # any candidate that passes the KKT test is the optimum, so the order is free. First the
    # corners of two rows that u0 violates, with either bound of each (violated bounds first):
    # where both motors saturate, the optimum is a corner of the torque parallelogram
    for i, (j, sj, *pj) in enumerate(violated):
        for k, sk, *pk in violated[i + 1:]:
            far_j, far_k = sides[j][1 - sj], sides[k][1 - sk]
            for p, q in ((pj, pk), (pj, far_k), (far_j, pk), (far_j, far_k)):
                v = corner(*p, *q)
                if v is not None:
                    return v
    for _, _, n1, n2, b in violated:  # lambda = (n.u0 - b) / (n^T H^-1 n) > 0 by construction
        hn1, hn2 = g11 * n1 + g12 * n2, g12 * n1 + g22 * n2
        lam = (n1 * u1 + n2 * u2 - b) / (n1 * hn1 + n2 * hn2)
        v1, v2 = u1 - lam * hn1, u2 - lam * hn2
        if inside(v1, v2):
            return v1, v2
    taken = {k for k, *_ in violated}
    sides = sides or [((n1, n2, hi), (-n1, -n2, -lo)) for n1, n2, lo, hi in rows]
    for _, _, *pj in violated:
        # partners: either bound of every row u0 satisfies
        for k, pair in enumerate(sides):
            if k not in taken:
                for q in pair:
                    v = corner(*pj, *q)
                    if v is not None:
                        return v
    raise InfeasibleError("QP constraints have no common point: " + "; ".join(
        f"{lo:.6g} <= {n1:+.4g} u1 {n2:+.4g} u2 <= {hi:.6g}" for n1, n2, lo, hi in rows))


@dataclass(frozen=True)
class QPMatrices:
    """One step's QP in standard form: ``min 1/2 u^T H u + f^T u`` s.t. ``G u <= g``."""

    H: np.ndarray
    f: np.ndarray
    G: np.ndarray
    g: np.ndarray


class ReorientationQP:
    """The QP step of the reorientation controller (module docstring).

    Parameters
    ----------
    model
        :class:`HybridTailWheel` with coupled wheels, ``phi = [wheel, tail]``.
    weights
        ``(w_yaw, w_pitch, w_roll)`` >= 0 on the Euler-rate tracking error.
    regularization
        ``lambda`` > 0, pull toward the previous command (also makes ``H`` definite).
    horizon
        Control period ``T`` (s): the look-ahead of the tail stops and the torque limits.
    rate_limits
        ``(wheel, tail)`` maximum rates (rad/s); the motors' output no-load speeds by default.
    actuated
        ``(wheel, tail)``; a joint that is not actuated is held at zero rate (tail-only and
        wheels-only variants of the same robot).
    """

    def __init__(self, model: HybridTailWheel, weights: Sequence[float] = DEFAULT_WEIGHTS,
                 regularization: float = DEFAULT_REGULARIZATION,
                 horizon: float = DEFAULT_HORIZON,
                 rate_limits: Sequence[float] | None = None,
                 actuated: tuple[bool, bool] = (True, True)) -> None:
        if not isinstance(model, HybridTailWheel) or model.n_appendages != 2:
            raise InvalidParameterError("model", model, "a HybridTailWheel with coupled wheels")
        self.model = model
        p = model.params
        if len(weights) != 3:
            raise InvalidParameterError("weights", weights, "three weights (yaw, pitch, roll)")
        self.weights = tuple(nonnegative(f"weights[{i}]", w) for i, w in enumerate(weights))
        self.regularization = positive("regularization", regularization)
        self.horizon = positive("horizon", horizon)
        wm, tm = p.wheel_motor, p.tail_motor
        limits = ((wm.output_no_load_speed, tm.output_no_load_speed) if rate_limits is None
                  else tuple(positive(f"rate_limits[{i}]", r) for i, r in enumerate(rate_limits)))
        self.rate_limits = (limits[0] if actuated[0] else 0.0, limits[1] if actuated[1] else 0.0)
        self.actuated = (bool(actuated[0]), bool(actuated[1]))
        self.tail_limits = p.tail_limits
        # motor bands of the two coordinates: the wheel coordinate's torque is 4 wheel motors
        self._motors: tuple[tuple[float, float, float], tuple[float, float, float]] = (
            self._band(wm, 4.0), self._band(tm, 1.0))
        self._fast = _FastMassMatrix(model)
        (sw, nw, lw), (st, nt, lt) = self._motors
        self._constants = (*self.weights, self.regularization, self.horizon, *self.rate_limits,
                           *self.tail_limits, sw, nw, lw, st, nt, lt)

    @staticmethod
    def _band(m: Motor, count: float) -> tuple[float, float, float]:
        return (count * m.output_stall_torque, m.output_no_load_speed, count * m.torque_limit)

    # -- the model terms of one step ----------------------------------------------------
    def _terms(self, theta: Sequence[float], phi: Sequence[float], h_body: Sequence[float]
               ) -> tuple[float, ...]:
        """``J[:, 0]``, ``J[:, 1]``, drift ``c`` and ``M_red`` (upper triangle), 12 floats."""
        (a00, a01, a02, bw0, bt0, a11, a12, bw1, bt1, a22, bw2, bt2,
         cww, cwt, ctt) = self._fast.entries(phi[0], phi[1])
        # adjugate of the symmetric A
        i00, i01, i02 = a11 * a22 - a12 * a12, a02 * a12 - a01 * a22, a01 * a12 - a02 * a11
        i11, i12, i22 = a00 * a22 - a02 * a02, a01 * a02 - a00 * a12, a00 * a11 - a01 * a01
        inv = 1.0 / (a00 * i00 + a01 * i01 + a02 * i02)
        # omega per unit rate: -A^-1 B columns; and A^-1 h
        ww0 = -(i00 * bw0 + i01 * bw1 + i02 * bw2) * inv
        ww1 = -(i01 * bw0 + i11 * bw1 + i12 * bw2) * inv
        ww2 = -(i02 * bw0 + i12 * bw1 + i22 * bw2) * inv
        wt0 = -(i00 * bt0 + i01 * bt1 + i02 * bt2) * inv
        wt1 = -(i01 * bt0 + i11 * bt1 + i12 * bt2) * inv
        wt2 = -(i02 * bt0 + i12 * bt1 + i22 * bt2) * inv
        h0, h1, h2 = h_body
        wh0 = (i00 * h0 + i01 * h1 + i02 * h2) * inv
        wh1 = (i01 * h0 + i11 * h1 + i12 * h2) * inv
        wh2 = (i02 * h0 + i12 * h1 + i22 * h2) * inv
        # Q^-1 (inverse of seed 000 eq. 13's Q): t1 = (s3 wy + c3 wz)/c2, t2 = c3 wy - s3 wz,
        # t3 = wx + s2 t1
        s2, c2 = math.sin(theta[1]), math.cos(theta[1])
        if abs(c2) < EULER_SINGULAR_COS:
            euler_rate_map(theta)  # raises SingularityError naming the pitch angle
        s3, c3 = math.sin(theta[2]), math.cos(theta[2])
        ic2 = 1.0 / c2
        jw0 = (s3 * ww1 + c3 * ww2) * ic2
        jt0 = (s3 * wt1 + c3 * wt2) * ic2
        c0 = (s3 * wh1 + c3 * wh2) * ic2
        return (jw0, c3 * ww1 - s3 * ww2, ww0 + s2 * jw0,
                jt0, c3 * wt1 - s3 * wt2, wt0 + s2 * jt0,
                c0, c3 * wh1 - s3 * wh2, wh0 + s2 * c0,
                # M_red = C - B^T A^-1 B
                cww + bw0 * ww0 + bw1 * ww1 + bw2 * ww2,
                cwt + bw0 * wt0 + bw1 * wt1 + bw2 * wt2,
                ctt + bt0 * wt0 + bt1 * wt1 + bt2 * wt2)

    def jacobian(self, theta: Sequence[float], phi: Sequence[float],
                 h_body: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """``(J, c)`` of ``theta_dot = J phi_dot + c`` from the fast path (for checks)."""
        t = self._terms(_floats(theta), _floats(phi), _floats(h_body))
        return np.array(t[:6]).reshape(2, 3).T, np.array(t[6:9])

    def _assemble(self, theta: Sequence[float], phi: Sequence[float],
                  phi_dot: Sequence[float], ref: Sequence[float], h_body: Sequence[float],
                  u_prev: Sequence[float], relax_torque: bool = False
                  ) -> tuple[float, float, float, float, float,
                                                    tuple[tuple[float, float, float, float], ...]]:
        (jw0, jw1, jw2, jt0, jt1, jt2, c0, c1, c2,
         mww, mwt, mtt) = self._terms(theta, phi, h_body)
        (wy, wp, wr, lam, T, rw, rt, lo, hi, sw, nw, lw, st, nt, lt) = self._constants
        d0, d1, d2 = c0 - ref[0], c1 - ref[1], c2 - ref[2]
        e0, e1, e2 = wy * jw0, wp * jw1, wr * jw2  # W J[:, 0]
        k0, k1, k2 = wy * jt0, wp * jt1, wr * jt2  # W J[:, 1]
        h11 = e0 * jw0 + e1 * jw1 + e2 * jw2 + lam
        h12 = e0 * jt0 + e1 * jt1 + e2 * jt2
        h22 = k0 * jt0 + k1 * jt1 + k2 * jt2 + lam
        f1 = e0 * d0 + e1 * d1 + e2 * d2 - lam * u_prev[0]
        f2 = k0 * d0 + k1 * d1 + k2 * d2 - lam * u_prev[1]
        # boxes: rate limits, tail stops one step ahead, braking before the stop
        pt = phi[1]
        if not lo <= pt <= hi:
            raise InfeasibleError(f"tail angle {pt:.6g} rad is beyond its stops [{lo:.6g}, "
                                  f"{hi:.6g}] rad")
        brake = 2.0 * BRAKING_FRACTION * lt / mtt
        ut_hi = min(rt, (hi - pt) / T, math.sqrt(brake * (hi - pt)))
        ut_lo = max(-rt, (lo - pt) / T, -math.sqrt(brake * (pt - lo)))
        # torque band: tau = M_red (u - phi_dot) / T within the motors' band at phi_dot
        qw, qt = phi_dot
        tw_lo, tw_hi = _torque_band(sw, nw, lw, qw)
        tt_lo, tt_hi = _torque_band(st, nt, lt, qt)
        nw_ = math.hypot(mww, mwt)
        nt_ = math.hypot(mwt, mtt)
        gw1, gw2, gt1, gt2 = mww / nw_, mwt / nw_, mwt / nt_, mtt / nt_
        bw = gw1 * qw + gw2 * qt
        bt = gt1 * qw + gt2 * qt
        sw_, st_ = T / nw_, T / nt_
        if relax_torque:
            tw_lo = tt_lo = -math.inf
            tw_hi = tt_hi = math.inf
        rows = ((1.0, 0.0, -rw, rw), (0.0, 1.0, ut_lo, ut_hi),
                (gw1, gw2, bw + tw_lo * sw_, bw + tw_hi * sw_),
                (gt1, gt2, bt + tt_lo * st_, bt + tt_hi * st_))
        return h11, h12, h22, f1, f2, rows

    def solve(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
              theta_dot_ref: Sequence[float], h_body: Sequence[float] = (0.0, 0.0, 0.0),
              u_prev: Sequence[float] = (0.0, 0.0), relax_torque: bool = False
              ) -> tuple[float, float]:
        """Commanded rates ``(wheel, tail)`` (rad/s) for one control step.

        ``theta`` ZYX angles, ``phi``/``phi_dot`` appendage angles and rates, ``theta_dot_ref``
        the desired Euler rates, ``h_body = R^T h^O`` the momentum in body axes, ``u_prev`` the
        previous command. Raises :class:`InfeasibleError` if the limits leave no command
        (e.g. the tail beyond its stop) and :class:`SingularityError` at pitch ±pi/2.
        ``relax_torque`` drops the torque rows (the servo then saturates): the fallback of a
        closed loop when the tail moves too fast to brake within its torque.
        """
        # numpy arrays to Python floats, inline (this is the hot path)
        if type(theta) is np.ndarray:
            theta = theta.tolist()
        if type(h_body) is np.ndarray:
            h_body = h_body.tolist()
        if type(theta_dot_ref) is np.ndarray:
            theta_dot_ref = theta_dot_ref.tolist()
        if type(phi) is np.ndarray or type(phi_dot) is np.ndarray:
            phi, phi_dot = _floats(phi), _floats(phi_dot)
        return solve_qp2(*self._assemble(theta, phi, phi_dot, theta_dot_ref, h_body,
                                         _floats(u_prev), relax_torque))

    def matrices(self, theta: Sequence[float], phi: Sequence[float], phi_dot: Sequence[float],
                 theta_dot_ref: Sequence[float], h_body: Sequence[float] = (0.0, 0.0, 0.0),
                 u_prev: Sequence[float] = (0.0, 0.0)) -> QPMatrices:
        """The same step's QP as arrays, for general solvers (tests, benchmark)."""
        h11, h12, h22, f1, f2, rows = self._assemble(
            _floats(theta), _floats(phi), _floats(phi_dot), _floats(theta_dot_ref),
            _floats(h_body), _floats(u_prev))
        R = np.array(rows)
        G = np.vstack([R[:, :2], -R[:, :2]])
        return QPMatrices(np.array([[h11, h12], [h12, h22]]), np.array([f1, f2]), G,
                          np.concatenate([R[:, 3], -R[:, 2]]))


def _floats(x: Sequence[float] | np.ndarray) -> Sequence[float]:
    """Plain Python floats (much faster than numpy scalars in the scalar hot loop)."""
    return x.tolist() if isinstance(x, np.ndarray) else x


@dataclass(frozen=True)
class RateServo:
    """Joint rate servo: ``tau = saturate(k (phi_dot_cmd - phi_dot), phi_dot)`` per joint.

    ``gains`` (N m s/rad) are typically the joint inertia over the servo time constant; the
    output is clipped to each motor's torque-speed band (:meth:`Motor.saturate`).
    """

    gains: tuple[float, ...]
    motors: tuple[Motor, ...]

    def __post_init__(self) -> None:
        if len(self.gains) != len(self.motors):
            raise InvalidParameterError("gains", self.gains, f"{len(self.motors)} gains")
        for i, k in enumerate(self.gains):
            finite(f"gains[{i}]", k)
            nonnegative(f"gains[{i}]", k)

    def torques(self, rate_cmd: np.ndarray, rate: np.ndarray) -> np.ndarray:
        """Saturated motor torques (N m) for commanded and measured joint rates (rad/s)."""
        rate = np.asarray(rate, dtype=float)
        tau = np.asarray(self.gains) * (np.asarray(rate_cmd, dtype=float) - rate)
        return np.array([m.saturate(t, w) for m, t, w in zip(self.motors, tau, rate,
                                                              strict=True)], dtype=float)

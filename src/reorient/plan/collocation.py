"""Hermite-Simpson direct collocation with CasADi and IPOPT (exact derivatives).

An optimal control problem ``x' = f(x, u)`` on ``0 <= t <= T`` is transcribed on ``N``
uniform intervals of length ``h = T / N`` (Betts, *Practical Methods for Optimal Control*,
2nd ed., sec. 4.6.4, the separated Hermite-Simpson form): the unknowns are the node states and
inputs ``x_k, u_k`` (``k = 0..N``), the midpoint states and inputs ``x_m, u_m`` and, for a free
final time, ``T`` itself; the defects are::

    x_m     = (x_k + x_{k+1}) / 2 + h (f_k - f_{k+1}) / 8            (cubic Hermite midpoint)
    x_{k+1} = x_k + h (f_k + 4 f_m + f_{k+1}) / 6                      (Simpson quadrature)

Path constraints ``lo <= c(x, u) <= hi`` hold at every node and midpoint; a running cost ``L``
is integrated by the same Simpson rule, ``J = sum h (L_k + 4 L_m + L_{k+1}) / 6`` (``J = T``
without one), plus an optional terminal cost ``Phi(x_N, p)``. Between the
points the state is the cubic Hermite interpolant through ``(x_k, f_k), (x_{k+1}, f_{k+1})``
(which passes through ``x_m``) and the input the quadratic through ``u_k, u_m, u_{k+1}``
(:func:`interpolate`). Every derivative IPOPT sees (gradient, Jacobian, Hessian of the
Lagrangian) is CasADi's algorithmic differentiation of the SX graph: no finite differences.

The problem is built once per structure (:class:`Transcription`) with the boundary values,
bounds and a duration as *parameters*, so a re-plan from a nearby state reuses the solver and
starts from the previous solution.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from reorient._validate import finite_array
from reorient.errors import InvalidParameterError, SolverError, quoted

#: IPOPT options of every plan: quiet, exact Hessian, MUMPS; the NLP's functions with common
#: subexpressions eliminated (halves the evaluation time of a tree's kinematics)
IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                 "oracle_options": {"cse": True},
                 "ipopt.max_iter": 3000, "ipopt.tol": 1e-10, "ipopt.acceptable_tol": 1e-7,
                 "ipopt.mu_strategy": "adaptive"}
#: IPOPT options added for a warm re-plan from a previous solution and its multipliers
WARM_OPTIONS = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
                "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                "ipopt.warm_start_slack_bound_push": 1e-9}
#: IPOPT return statuses that count as converged
CONVERGED = frozenset({"Solve_Succeeded", "Solved_To_Acceptable_Level"})


@dataclass(frozen=True)
class OCP:
    """The structure of an optimal control problem (everything but the numbers).

    Attributes
    ----------
    f
        ``casadi.Function`` ``(x[nx], u[nu]) -> x_dot[nx]``.
    path
        ``casadi.Function`` ``(x, u) -> c[nc]``, constrained to ``[path_lo, path_hi]``.
    final
        ``casadi.Function`` ``(x_N, p) -> e[ne]``, constrained to zero (``p`` the parameters).
    running_cost
        ``casadi.Function`` ``(x, u) -> L`` or None; the objective is ``T`` when None.
    n_params
        Length of the parameter vector ``p`` the final constraint reads.
    nodes
        Number of intervals ``N``.
    terminal_cost
        ``casadi.Function`` ``(x_N, p) -> Phi`` added to the objective, or None.
    """

    f: ca.Function
    path: ca.Function
    path_lo: tuple[float, ...]
    path_hi: tuple[float, ...]
    final: ca.Function
    running_cost: ca.Function | None
    n_params: int
    nodes: int
    terminal_cost: ca.Function | None = None


@dataclass(frozen=True)
class Solution:
    """One IPOPT solve of a :class:`Transcription`.

    ``t``, ``x``, ``u``, ``x_dot`` hold the ``2N + 1`` points node, midpoint, node, ...;
    ``duration`` is ``T`` (s), ``objective`` the optimal cost, ``iterations`` and
    ``solve_time`` (wall s) IPOPT's, ``status`` its return status, ``converged`` whether that is
    one of :data:`CONVERGED`, ``violation`` the largest constraint violation at the solution
    (in the constraints' own units), ``z`` the decision vector and ``lam_x``, ``lam_g`` the
    bound and constraint multipliers (a warm start), ``build_time`` (s) what building the
    warm solver cost in this call (0 when it existed); ``final_violation`` the largest
    violation of the end conditions alone and ``path_violation`` that of everything else (the
    defects, the path rows and the bounds), so that a caller may hold the goal to its own
    tolerance.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    x_dot: np.ndarray
    duration: float
    objective: float
    iterations: int
    solve_time: float
    status: str
    converged: bool
    violation: float
    z: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    build_time: float = 0.0
    final_violation: float = 0.0
    path_violation: float = 0.0


class Transcription:
    """The Hermite-Simpson NLP of an :class:`OCP`, built once and solved many times.

    Decision vector ``z = [T, X (N+1, nx), U (N+1, nu), Xm (N, nx), Um (N, nu)]`` (row-major
    blocks). A fixed duration is the bound ``T_lo = T_hi``.
    """

    def __init__(self, ocp: OCP, symbolic: type = ca.SX) -> None:
        """``symbolic`` ``casadi.SX`` (default: the whole NLP one expression graph, fastest for
        small models) or ``casadi.MX`` (the dynamics stay one mapped function call per point,
        so a large tree is not expanded ``2N + 1`` times)."""
        self.ocp = ocp
        nx, nu, N = ocp.f.size1_in(0), ocp.f.size1_in(1), ocp.nodes
        self.nx, self.nu, self.N = nx, nu, N
        sizes = np.cumsum([0, 1, nx * (N + 1), nu * (N + 1), nx * N, nu * N])
        z = symbolic.sym("z", int(sizes[-1]))
        T = z[0]
        X, U, Xm, Um = (ca.reshape(z[int(sizes[k]):int(sizes[k + 1])], cols, rows).T
                        for k, (rows, cols) in enumerate(((nx, N + 1), (nu, N + 1), (nx, N), (nu, N)),
                                                         start=1))
        p = symbolic.sym("p", ocp.n_params)
        h = T / N
        F = ocp.f.map(N + 1)(X, U)
        Fm = ocp.f.map(N)(Xm, Um)
        mid = Xm - (0.5 * (X[:, :-1] + X[:, 1:]) + h / 8.0 * (F[:, :-1] - F[:, 1:]))
        quadrature = X[:, 1:] - X[:, :-1] - h / 6.0 * (F[:, :-1] + 4.0 * Fm + F[:, 1:])
        nc = ocp.path.size1_out(0)
        C = ocp.path.map(N + 1)(X, U)
        Cm = ocp.path.map(N)(Xm, Um)
        g = [ca.vec(mid), ca.vec(quadrature), ca.vec(C), ca.vec(Cm), ocp.final(X[:, -1], p)]
        self._n_eq = 2 * nx * N
        self._n_path = nc * (2 * N + 1)
        self._n_final = ocp.final.size1_out(0)
        if ocp.running_cost is None:
            J = T
        else:
            L = ocp.running_cost.map(N + 1)(X, U)
            Lm = ocp.running_cost.map(N)(Xm, Um)
            J = h / 6.0 * ca.sum2(L[:, :-1] + 4.0 * Lm + L[:, 1:])
        if ocp.terminal_cost is not None:
            J = J + ocp.terminal_cost(X[:, -1], p)
        self._nlp = {"x": z, "f": J, "g": ca.vertcat(*g), "p": p}
        self.solver = ca.nlpsol("plan", "ipopt", self._nlp, IPOPT_OPTIONS)
        self._warm: ca.Function | None = None
        self.n_z = z.numel()
        self.n_g = self._n_eq + self._n_path + self._n_final
        self.path_lo = np.tile(np.asarray(ocp.path_lo, dtype=float), 2 * N + 1)
        self.path_hi = np.tile(np.asarray(ocp.path_hi, dtype=float), 2 * N + 1)

    # -- packing ---------------------------------------------------------------------------
    def pack(self, duration: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``z`` from a duration and ``2N + 1`` point samples of ``x`` and ``u`` (node,
        midpoint, node, ...)."""
        x = np.asarray(x, dtype=float).reshape(2 * self.N + 1, self.nx)
        u = np.asarray(u, dtype=float).reshape(2 * self.N + 1, self.nu)
        # vec(X.T) of an (nx, N+1) matrix is X.T column-major = the (N+1, nx) samples row by row,
        # each block is therefore the samples' columns stacked: ravel in Fortran order
        return np.concatenate([[duration], x[0::2].ravel(order="F"), u[0::2].ravel(order="F"),
                               x[1::2].ravel(order="F"), u[1::2].ravel(order="F")])

    def unpack(self, z: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Inverse of :meth:`pack`: ``(T, x (2N+1, nx), u (2N+1, nu))``."""
        nx, nu, N = self.nx, self.nu, self.N
        sizes = np.cumsum([1, nx * (N + 1), nu * (N + 1), nx * N, nu * N])
        T = float(z[0])
        X = z[sizes[0]:sizes[1]].reshape(N + 1, nx, order="F")
        U = z[sizes[1]:sizes[2]].reshape(N + 1, nu, order="F")
        Xm = z[sizes[2]:sizes[3]].reshape(N, nx, order="F")
        Um = z[sizes[3]:sizes[4]].reshape(N, nu, order="F")
        x = np.empty((2 * N + 1, nx))
        u = np.empty((2 * N + 1, nu))
        x[0::2], x[1::2], u[0::2], u[1::2] = X, Xm, U, Um
        return T, x, u

    # -- solving ---------------------------------------------------------------------------
    def warm_solver(self) -> ca.Function:
        """The solver with :data:`WARM_OPTIONS`, built on first use (its build is paid once per
        structure, by the first warm re-plan)."""
        if self._warm is None:
            self._warm = ca.nlpsol("plan_warm", "ipopt", self._nlp, {**IPOPT_OPTIONS, **WARM_OPTIONS})
        return self._warm

    def solve(self, z0: np.ndarray, params: np.ndarray, duration_bounds: tuple[float, float],
              x_lo: np.ndarray, x_hi: np.ndarray, x0: np.ndarray,
              multipliers: tuple[np.ndarray, np.ndarray] | None = None) -> Solution:
        """Solve from the guess ``z0``: state bounds ``x_lo, x_hi`` (``nx`` each, may be
        infinite) on every point, ``x0`` fixed at ``t = 0``, ``T`` within ``duration_bounds``;
        with the ``multipliers`` ``(lam_x, lam_g)`` of a previous solution, IPOPT's warm start
        (:meth:`warm_solver`)."""
        nx, nu, N = self.nx, self.nu, self.N
        lo = np.concatenate([[duration_bounds[0]], np.repeat(x_lo, N + 1), np.full(nu * (N + 1), -np.inf),
                             np.repeat(x_lo, N), np.full(nu * N, -np.inf)])
        hi = np.concatenate([[duration_bounds[1]], np.repeat(x_hi, N + 1), np.full(nu * (N + 1), np.inf),
                             np.repeat(x_hi, N), np.full(nu * N, np.inf)])
        first = 1 + np.arange(nx) * (N + 1)  # x_0 of each state column
        lo[first] = x0
        hi[first] = x0
        glo = np.concatenate([np.zeros(self._n_eq), self.path_lo, np.zeros(self._n_final)])
        ghi = np.concatenate([np.zeros(self._n_eq), self.path_hi, np.zeros(self._n_final)])
        z0 = np.clip(z0, lo, hi)
        solver, warm, build = self.solver, {}, 0.0
        if multipliers is not None:
            if self._warm is None:
                start = time.perf_counter()
                self.warm_solver()
                build = time.perf_counter() - start
            solver = self.warm_solver()
            warm = {"lam_x0": multipliers[0], "lam_g0": multipliers[1]}
        start = time.perf_counter()
        try:
            out = solver(x0=z0, p=params, lbx=lo, ubx=hi, lbg=glo, ubg=ghi, **warm)
        except RuntimeError as exc:  # CasADi's own error, e.g. a non-finite bound or guess
            raise SolverError(f"the collocation problem (parameters {quoted(params.tolist())}, "
                              f"start {quoted(np.asarray(x0).tolist())}) failed in IPOPT: "
                              f"{' '.join(str(exc).split())[:300]}") from None
        elapsed = time.perf_counter() - start
        stats = solver.stats()
        z = np.asarray(out["x"]).ravel()
        g = np.asarray(out["g"]).ravel()
        over = np.maximum(np.maximum(glo - g, 0.0), np.maximum(g - ghi, 0.0))
        final = float(np.max(over[len(g) - self._n_final:], initial=0.0))
        rest = float(max(np.max(over[:len(g) - self._n_final], initial=0.0),
                         np.max(np.maximum(lo - z, 0.0), initial=0.0),
                         np.max(np.maximum(z - hi, 0.0), initial=0.0)))
        violation = max(final, rest)
        T, x, u = self.unpack(z)
        x_dot = np.asarray(self.ocp.f.map(2 * N + 1)(x.T, u.T)).T
        t = np.linspace(0.0, T, 2 * N + 1)
        status = str(stats["return_status"])
        return Solution(t, x, u, x_dot, T, float(out["f"]), int(stats["iter_count"]), elapsed,
                        status, status in CONVERGED, violation, z,
                        np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel(), build,
                        final, rest)


def simpson(t: np.ndarray, y: np.ndarray) -> float:
    """Simpson's rule on the ``2N + 1`` points (the transcription's own quadrature of a running
    cost), ``sum h (y_k + 4 y_m + y_{k+1}) / 6``; ``t`` evenly spaced, ``y`` one value at each."""
    t = finite_array("t", t, (None,))
    if len(t) < 3 or len(t) % 2 == 0:
        raise InvalidParameterError("t", t.shape, "2N + 1 >= 3 points")
    y = finite_array("y", y, (len(t),))
    h = t[2] - t[0]
    return float(h / 6.0 * np.sum(y[0:-1:2] + 4.0 * y[1::2] + y[2::2]))


def interpolate(t: np.ndarray, x: np.ndarray, u: np.ndarray, x_dot: np.ndarray, s: np.ndarray,
                control: str = "linear") -> tuple[np.ndarray, np.ndarray]:
    """The interpolants at times ``s`` (s): the cubic Hermite state through the nodes and their
    ``f`` (module docstring) and the input either ``"quadratic"`` through node, midpoint, node
    (the Hermite-Simpson input) or ``"linear"`` between consecutive points (node, midpoint,
    node, ...). The linear one is what a plan is executed with: every point lies in the
    torque-speed band, which is convex in (torque, speed), so the chord between two points
    stays in it up to the curvature of the speed, while the quadratic overshoots next to a
    bang-bang switch. ``t, x, u, x_dot`` are the ``2N + 1`` points of a :class:`Solution`;
    ``s`` is clipped to ``[0, T]``."""
    if control not in ("linear", "quadratic"):
        raise InvalidParameterError("control", control, "'linear' or 'quadratic'")
    N = (len(t) - 1) // 2
    T = t[-1]
    h = T / N
    s = np.clip(np.asarray(s, dtype=float), 0.0, T)
    k = np.minimum((s / h).astype(int), N - 1)
    tau = (s - k * h) / h
    x0, x1 = x[2 * k], x[2 * k + 2]
    f0, f1 = x_dot[2 * k], x_dot[2 * k + 2]
    tt = tau[:, None]
    # cubic Hermite basis on [0, 1] (h scales the derivative terms)
    h00 = 2 * tt**3 - 3 * tt**2 + 1
    h10 = tt**3 - 2 * tt**2 + tt
    h01 = -2 * tt**3 + 3 * tt**2
    h11 = tt**3 - tt**2
    xs = h00 * x0 + h10 * h * f0 + h01 * x1 + h11 * h * f1
    if control == "linear":
        return xs, np.column_stack([np.interp(s, t, u[:, j]) for j in range(u.shape[1])])
    # quadratic Lagrange basis at tau = 0, 1/2, 1
    l0 = 2 * (tt - 0.5) * (tt - 1)
    lm = -4 * tt * (tt - 1)
    l1 = 2 * tt * (tt - 0.5)
    us = l0 * u[2 * k] + lm * u[2 * k + 1] + l1 * u[2 * k + 2]
    return xs, us

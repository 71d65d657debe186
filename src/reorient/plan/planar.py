"""Minimum-time and minimum-energy manoeuvres of a planar body + appendage
(:class:`~reorient.models.planar.PlanarTwoBody`, every geometry of the planar tail paper).

The body turns by ``target`` (rad) from rest to rest: it starts at ``theta = 0`` with the
appendage at rest at ``q0`` and ends at ``theta(T) = target`` with the appendage at rest
(final shape free, or within ``q_limits``). With angular momentum ``h0`` the body cannot be
at rest; "rest" then means the joint at rest, the body turning at ``h0 / M00(q)`` (the planar
tail paper, eq. (1)), at the start and at ``T``.

Dynamics: the planar tail paper, eq. (2), ``M(q) [theta_dd, q_dd] + c = [0, tau]`` solved
in closed form by the one formula :meth:`PlanarTwoBody.forward_dynamics` uses
(:func:`~reorient.models.planar.accelerations`, on CasADi symbols so IPOPT gets exact
derivatives), a motor's rotor included.

Motor (:class:`reorient.motor.Motor`, at the joint, gearbox included): the torque-speed band
``max(-beta tau_s, -tau_s (1 + w / w0)) <= tau <= min(beta tau_s, tau_s (1 - w / w0))`` of
:meth:`Motor.torque_bounds` at the joint speed ``w = q_dot``, written as the two linear
two-sided rows ``|tau / tau_s| <= beta`` and ``|tau / tau_s + w / w0| <= 1``.

Energy (:func:`minimum_energy`): the motor's copper losses. A DC motor with resistance ``R``
and torque constant ``k`` has ``tau_s = k V / R`` and ``w0 = V / k`` at the shaft
(:meth:`Motor.from_datasheet`), so ``R i^2 = R (tau_m / k)^2 = tau_m^2 w0 / tau_s``; through a
gearbox ``G`` of efficiency ``eta_g`` (``tau = eta_g G tau_m``) the same expression holds with
the *output* stall torque and no-load speed: ``P_cu = tau^2 w0_out / (eta_g tau_s_out)`` (W).
Minimum copper losses is therefore minimum squared torque, weighted by the motor constant
``w0 / tau_s``.
"""

from __future__ import annotations

import functools
import math
import time

import casadi as ca
import numpy as np

from reorient._validate import finite, finite_array, instance, integer, positive, typed_args
from reorient.analysis.holonomy import body_rotation
from reorient.control.quintic import Quintic
from reorient.errors import InfeasibleError, InvalidParameterError, InvalidTypeError
from reorient.models.planar import PlanarTwoBody, accelerations
from reorient.motor import Motor
from reorient.plan.collocation import OCP, Solution, Transcription, simpson
from reorient.plan.result import Plan, SolverStats

#: default number of collocation intervals
NODES = 60
#: most collocation intervals a planar plan takes (an NLP of ~10^4 variables solves in seconds;
#: a bigger one is refused up front, naming ``nodes``)
MAX_NODES = 2000
#: largest constraint violation (state units, torque / stall torque) a feasible plan may show
FEASIBILITY_TOL = 1e-6
#: samples of the stroke on which reachability under joint stops is checked (zero momentum)
REACH_SAMPLES = 2001
#: half-width (rad) of the stroke searched for the warm start when the joint has no stops
FREE_STROKE = 4.0 * math.pi
#: the quintic warm start is stretched by this factor over its torque- and speed-limited length
GUESS_MARGIN = 1.3
#: shortest duration the planner may return (s)
MIN_DURATION = 1e-6


@typed_args
def planar_dynamics(model: PlanarTwoBody) -> ca.Function:
    """``x_dot = f(x, tau)`` of the planar tail paper, eq. (2), as a ``casadi.Function``: the
    model's own :func:`~reorient.models.planar.accelerations` on CasADi symbols (a motor's rotor
    included, :meth:`~reorient.models.planar.PlanarTwoBody.with_rotor`)."""
    x = ca.SX.sym("x", 4)
    tau = ca.SX.sym("tau", 1)
    q, wb, wq = x[1], x[2], x[3]
    acc_b, acc_q = accelerations(model.d00 + model.d11, model.m01, model.m11,
                                 model.coupling * ca.cos(q), model.coupling * ca.sin(q), wb, wq, tau)
    return ca.Function("planar", [x, tau], [ca.vertcat(wb, wq, acc_b, acc_q)])


@typed_args
def motor_band(motor: Motor, speed_index: int, nx: int) -> tuple[ca.Function, tuple, tuple]:
    """The torque-speed band of ``motor`` at state ``x[speed_index]`` as path rows
    ``[tau / tau_s, tau / tau_s + w / w0]`` in ``[-beta, beta] x [-1, 1]`` (module docstring)."""
    instance("motor", motor, Motor)
    if integer("nx", nx) < 1:
        raise InvalidParameterError("nx", nx, "an integer >= 1")
    if not 0 <= integer("speed_index", speed_index) < nx:
        raise InvalidParameterError("speed_index", speed_index, f"a state index in [0, {nx})")
    x = ca.SX.sym("x", nx)
    tau = ca.SX.sym("tau", 1)
    ts, w0 = motor.output_stall_torque, motor.output_no_load_speed
    rows = ca.vertcat(tau / ts, tau / ts + x[speed_index] / w0)
    b = motor.current_limit
    return ca.Function("band", [x, tau], [rows]), (-b, -1.0), (b, 1.0)


@typed_args
def copper_loss(motor: Motor, tau: object) -> object:
    """``P_cu = R i^2 = tau^2 w0 / (eta_g tau_s)`` (W) at the output (module docstring;
    ``i = tau / (eta_g G k)``, :meth:`reorient.motor.Motor.electrical`), for numbers, arrays or
    CasADi expressions ``tau`` (N m)."""
    instance("motor", motor, Motor)
    if isinstance(tau, ca.SX | ca.MX | ca.DM):  # a symbol of the transcription
        return tau**2 * motor.copper_coefficient
    loss = finite_array("tau", tau) ** 2 * motor.copper_coefficient
    if not np.all(np.isfinite(loss)):
        raise InvalidParameterError("tau", tau, "small enough that the copper loss is finite")
    return float(loss) if loss.ndim == 0 else loss


def _copper_cost(motor: Motor) -> ca.Function:
    """:func:`copper_loss` as the running cost ``(x, tau) -> P_cu``."""
    x = ca.SX.sym("x", 4)
    tau = ca.SX.sym("tau", 1)
    return ca.Function("copper", [x, tau], [copper_loss(motor, tau)])


def _final(model: PlanarTwoBody) -> ca.Function:
    """Rest-to-rest end: ``theta - target``, ``q_dot`` and ``M00(q) theta_dot - h0`` (the planar
    tail paper, eq. (1) with the joint at rest), parameters ``p = [target, h0]``."""
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 2)
    m00 = model.d00 + model.d11 + 2.0 * model.coupling * ca.cos(x[1])
    return ca.Function("final", [x, p], [ca.vertcat(x[0] - p[0], x[3], m00 * x[2] - p[1])])


@functools.lru_cache(maxsize=32)
def _transcription(model: PlanarTwoBody, motor: Motor, nodes: int, kind: str
                   ) -> tuple[Transcription, float]:
    """The NLP of one (model, motor, nodes, objective) and its build time (s), cached."""
    start = time.perf_counter()
    band, lo, hi = motor_band(motor, 3, 4)
    cost = _copper_cost(motor) if kind == "minimum_energy" else None
    ocp = OCP(planar_dynamics(model), band, lo, hi, _final(model), cost, 2, nodes)
    return Transcription(ocp), time.perf_counter() - start


def _limits(q0: float, q_limits: tuple[float, float] | None) -> tuple[float, float]:
    if q_limits is None:
        return -np.inf, np.inf
    try:
        lo, hi = (finite(f"q_limits[{i}]", v) for i, v in enumerate(q_limits))
    except (TypeError, ValueError):
        raise InvalidParameterError("q_limits", q_limits, "a pair (lower, upper) of angles in rad") from None
    if not lo < hi:
        raise InvalidParameterError("q_limits", q_limits, "lower < upper")
    if not lo <= q0 <= hi:
        raise InvalidParameterError("q0", q0, f"within q_limits [{lo:g}, {hi:g}] rad")
    return lo, hi


def _stroke_end(model: PlanarTwoBody, target: float, q0: float, lo: float, hi: float,
                h0: float) -> float:
    """Final shape of the warm start: the end ``q1`` of the zero-momentum stroke from ``q0``
    whose body rotation (the planar tail paper, eq. (7), :func:`body_rotation`) is ``target``,
    the nearest one to ``q0``. Under joint stops at ``h0 = 0`` a target outside the rotations
    the stroke can give raises :class:`InfeasibleError` naming the best reachable attitude and
    the stop that binds (the shape space is one-dimensional, so the rotation depends on the
    stroke's end only)."""
    if model.coupling == 0.0:  # constant connection: the stroke is linear in the rotation
        q1 = q0 + target / float(model.connection(q0))
        if lo <= q1 <= hi or h0 != 0.0:
            return float(np.clip(q1, lo, hi))
    a = max(lo, q0 - FREE_STROKE)
    b = min(hi, q0 + FREE_STROKE)
    q = np.linspace(a, b, REACH_SAMPLES)
    rot = np.asarray(body_rotation(model, q0, q))
    if h0 == 0.0 and np.isfinite(lo) and np.isfinite(hi) and not rot.min() <= target <= rot.max():
        k = int(np.argmin(np.abs(rot - target)))
        stop = "lower" if abs(q[k] - lo) <= abs(q[k] - hi) else "upper"
        raise InfeasibleError(
            f"target {target:.6g} rad is unreachable at zero momentum within q_limits "
            f"[{lo:.6g}, {hi:.6g}] rad: the best attitude reached is {rot[k]:.6g} rad, with the "
            f"appendage at its {stop} stop q = {q[k]:.6g} rad (binding constraint: joint stop)")
    err = np.abs(rot - target)
    near = np.flatnonzero(err <= err.min() + 1e-9 * (1.0 + abs(target)))
    return float(q[near[np.argmin(np.abs(q[near] - q0))]])


@typed_args
def quintic_guess(model: PlanarTwoBody, motor: Motor, target: float, q0: float, q1: float,
                  h0: float, nodes: int) -> tuple[float, np.ndarray, np.ndarray]:
    """Warm start from a quintic stroke ``q0 -> q1`` (:class:`Quintic`, the planar tail paper,
    eq. (13)): the body angle from eq. (7) (:func:`body_rotation`), the torque from the reduced
    tail dynamics eq. (9) (:meth:`PlanarTwoBody.reduced_tail_dynamics`), the duration the one at
    which the stroke's peak torque is ``beta tau_s`` or its peak speed ``w0 / 2``, whichever is
    longer, times :data:`GUESS_MARGIN`. Returns ``(T, x, u)`` on the ``2 nodes + 1`` points."""
    instance("model", model, PlanarTwoBody)
    instance("motor", motor, Motor)
    target, q0, q1, h0 = (finite(k, v) for k, v in (("target", target), ("q0", q0), ("q1", q1),
                                                     ("h0", h0)))
    if not 1 <= integer("nodes", nodes) <= MAX_NODES:
        raise InvalidParameterError("nodes", nodes, f"an integer in [1, {MAX_NODES}] (MAX_NODES)")
    s = np.linspace(0.0, 1.0, 2 * nodes + 1)
    q, qd, qdd = Quintic.rest_to_rest(1.0, q0, q1)(s)
    D, C, _ = model.reduced_tail_dynamics(q, qd)
    peak = float(np.max(np.abs(D * qdd + C * qd)))
    T = GUESS_MARGIN * max(math.sqrt(peak / motor.torque_limit) if peak > 0 else 0.0,
                           2.0 * float(np.max(np.abs(qd))) / motor.output_no_load_speed, 1e-3)
    t = s * T
    qd, qdd = qd / T, qdd / T**2
    D, C, G = model.reduced_tail_dynamics(q, qd, h0)
    theta = np.asarray(body_rotation(model, q0, q)) + h0 * t / model.locked_inertia(q)
    if abs(target) > 0 and abs(theta[-1]) > 0:
        theta = theta * target / theta[-1]
    x = np.column_stack([theta, q, model.body_rate(q, qd, h0), qd])
    return T, x, (D * qdd + C * qd + G)[:, None]


def _check(model: object, motor: object, target: float, q0: float, h0: float, nodes: int) -> tuple:
    if not isinstance(model, PlanarTwoBody):
        raise InvalidTypeError("model", model, "a PlanarTwoBody (use reorient.plan.spatial for 3-D)")
    if not isinstance(motor, Motor):
        raise InvalidTypeError("motors", motor, "a reorient.Motor")
    if isinstance(nodes, bool) or not isinstance(nodes, int) or not 4 <= nodes <= MAX_NODES:
        raise InvalidParameterError("nodes", nodes, f"an integer in [4, {MAX_NODES}] (MAX_NODES)")
    return finite("target", target), finite("q0", q0), finite("h0", h0)


def _plan(kind: str, model: PlanarTwoBody, motor: Motor, target: float, q0: float,
          q_limits: tuple[float, float] | None, h0: float, nodes: int,
          duration_bounds: tuple[float, float], rate_limit: float | None,
          warm_start: Plan | None) -> Plan:
    if warm_start is not None:
        instance("warm_start", warm_start, Plan)
    lo, hi = _limits(q0, q_limits)
    w_max = np.inf if rate_limit is None else positive("rate_limit", rate_limit)
    hits = _transcription.cache_info().hits
    tr, build = _transcription(model, motor, nodes, kind)
    if _transcription.cache_info().hits > hits:  # a reused NLP costs no build time
        build = 0.0
    multipliers = None
    if warm_start is not None and warm_start.nodes == nodes:
        z0, multipliers = warm_start.z, warm_start.multipliers
    else:
        q1 = _stroke_end(model, target, q0, lo, hi, h0)
        if warm_start is not None:  # re-sample a plan of another resolution
            T = warm_start.duration
            x, u = warm_start.sample(np.linspace(0.0, T, 2 * nodes + 1))
        else:
            T, x, u = quintic_guess(model, motor, target, q0, q1, h0, nodes)
        if duration_bounds[0] == duration_bounds[1]:
            T = duration_bounds[0]
        z0 = tr.pack(T, x, u)
    x0 = np.array([0.0, q0, float(model.body_rate(q0, 0.0, h0)), 0.0])
    x_lo = np.array([-np.inf, lo, -np.inf, -w_max])
    x_hi = np.array([np.inf, hi, np.inf, w_max])
    sol: Solution = tr.solve(z0, np.array([target, h0]), duration_bounds, x_lo, x_hi, x0,
                               multipliers)
    feasible = sol.converged and sol.violation <= FEASIBILITY_TOL
    reason = ""
    if not sol.converged:
        reason = f"IPOPT: {sol.status}"
        if duration_bounds[1] < np.inf:
            reason += f" (duration bound {duration_bounds[1]:.6g} s may be too short)"
    elif not feasible:
        reason = f"constraint violation {sol.violation:.3g} > {FEASIBILITY_TOL:g}"
    energy = simpson(sol.t, copper_loss(motor, sol.u[:, 0]))
    stats = SolverStats(sol.iterations, sol.solve_time, build + sol.build_time,
                        sol.status, sol.violation)
    return Plan(kind, sol.t, sol.x, sol.u, sol.x_dot, sol.duration, energy, target, feasible,
                reason, stats, PlanarTwoBody.state_names, PlanarTwoBody.input_names, sol.z,
                (sol.lam_x, sol.lam_g))


def minimum_time(model: PlanarTwoBody, target: float, motors: Motor, *, q0: float = 0.0,
                 q_limits: tuple[float, float] | None = None, h0: float = 0.0,
                 nodes: int = NODES, max_duration: float | None = None,
                 rate_limit: float | None = None, warm_start: Plan | None = None) -> Plan:
    """The fastest rest-to-rest body rotation by ``target`` (rad) a planar model can make
    with ``motors`` at its joint (module docstring; Hermite-Simpson collocation,
    :mod:`reorient.plan.collocation`, free final time).

    ``q0`` (rad) the appendage's start, ``q_limits`` its stops ``(lower, upper)`` (rad; the
    final shape is free within them), ``h0`` the angular momentum (kg m²/s), ``nodes`` the
    collocation intervals, ``max_duration`` (s) a bound on ``T``, ``rate_limit`` (rad/s) a
    bound on ``|q_dot|``, ``warm_start`` a previous :class:`Plan` to start from (else a quintic
    stroke, :func:`quintic_guess`). Returns a :class:`Plan`; check :attr:`Plan.feasible`.
    Raises :class:`InfeasibleError` for a target the stops cannot reach at zero momentum.
    """
    target, q0, h0 = _check(model, motors, target, q0, h0, nodes)
    t_max = np.inf if max_duration is None else positive("max_duration", max_duration)
    return _plan("minimum_time", model, motors, target, q0, q_limits, h0, nodes,
                 (MIN_DURATION, t_max), rate_limit, warm_start)


def minimum_energy(model: PlanarTwoBody, target: float, motors: Motor, duration: float, *,
                   q0: float = 0.0, q_limits: tuple[float, float] | None = None, h0: float = 0.0,
                   nodes: int = NODES, rate_limit: float | None = None,
                   warm_start: Plan | None = None) -> Plan:
    """The rest-to-rest body rotation by ``target`` (rad) in exactly ``duration`` (s) that
    dissipates the least copper loss ``integral tau^2 w0 / tau_s dt`` in the motor (module
    docstring), within the same motor band, stops and rate limit as :func:`minimum_time`.
    A ``duration`` shorter than the minimum time gives a plan flagged infeasible."""
    target, q0, h0 = _check(model, motors, target, q0, h0, nodes)
    T = positive("duration", duration)
    return _plan("minimum_energy", model, motors, target, q0, q_limits, h0, nodes, (T, T),
                 rate_limit, warm_start)


__all__ = ["FEASIBILITY_TOL", "NODES", "copper_loss", "minimum_energy",
           "minimum_time", "motor_band", "planar_dynamics", "quintic_guess"]

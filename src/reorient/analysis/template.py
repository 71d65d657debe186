"""The motor-driven inertial-reorientation template (the motor template report, sec. I-II).

The template is a body of effective inertia ``I_d`` turned by an appendage whose relative
speed is ``theta_b_dot / xi`` (``xi`` is the magnitude of the connection), driven by a DC
motor of peak power ``P`` and no-load speed ``omega_m`` (both at the appendage joint, i.e.
after the gearbox). The optimal manoeuvre to a rest-to-rest body stroke ``theta_bf`` is
bang-bang: full motor effort along the torque-speed line, then full braking at the
(current-limited) stall torque::

    I_d theta_b_dd = beta tau_s                        for t < t_l         (current limit)
                   = tau_s (1 - theta_b_dot / (xi omega_m))   for t_l <= t < t_s
                   = -beta tau_s                        for t >= t_s,   tau_s = 4 P / omega_m

(the motor template report, eqs. (1) [paper eq. 8] and (16); ``beta = 1`` removes the first phase).

Rescaling (the motor template report, eqs. (1)-(3)): ``t~ = gamma t``, ``theta~ = theta / theta_bf``,
``omega~ = xi omega_m / (gamma theta_bf)``, ``gamma = (4 P xi / (I_d theta_bf^2))^(1/3)``,
after which the dynamics depend on ``omega~`` and ``beta`` only (eqs. (4), (16)) and a unit
body stroke means ``theta~_h = 1``. The kernels below are written in these coordinates; the
dimensional functions reduce to them with ``theta_bf = 1 rad``, which makes the rescaling
(12)/(14) an identity on angles.

Derived constants (optimal gearing, unit stroke, the task ``theta_bf`` in ``t_f``):
``omega_m* = k_s theta_bf / (xi t_f)`` with ``k_s = omega~* t~_h*`` and
``P* = k_p I_d theta_bf^2 / (xi t_f^3)`` with ``k_p = t~_h*^3 / 4`` (both from (1)-(2) with
``gamma = t~_h* / t_f``).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from reorient._validate import (
    bounded_fields,
    in_interval,
    nonzero_array,
    positive_array,
    real,
    real_array,
    typed_fields,
)
from reorient.errors import InvalidParameterError

ArrayLike = np.ndarray | float

#: iterations of the safeguarded Newton solve for the critical switching time
NEWTON_ITERATIONS = 60
#: search interval of the optimal-gearing minimisation, in log(omega~)
LOG_OMEGA_BOUNDS = (-6.0, 3.0)
#: block length of the vectorised halting evaluation (fits the temporaries in cache)
CHUNK = 8192
#: coarse grid that brackets the optimum before the bounded Brent refinement
LOG_OMEGA_GRID = 181
#: smallest current limit: below it the optimal ``omega~*`` (~ 0.8 beta^(1/3)) leaves
#: :data:`LOG_OMEGA_BOUNDS` and ``k_p ~ 1.7 / beta`` overflows long before ``beta`` reaches 0
BETA_MIN = 1e-6


# -- input checks for array arguments ----------------------------------------------------------
def check_beta(beta: float) -> float:
    """The current limit ``beta`` (fraction of stall torque) must lie in (0, 1] (the motor
    template report, eq. (16)), and not below :data:`BETA_MIN`, where the optimal gearing is
    no longer bracketed."""
    return in_interval("beta", beta, BETA_MIN, 1.0)


def nonnegative_array(field: str, value: object) -> np.ndarray:
    """``value`` as a real float array (:func:`~reorient._validate.real_array`), all finite
    and >= 0 (a time)."""
    a = real_array(field, value)
    if a.size and not (a.min() >= 0.0 and a.max() < np.inf):  # NaN fails both comparisons
        raise InvalidParameterError(field, value, "finite and >= 0")
    return a


def finite_result(value: np.ndarray, **inputs: object) -> np.ndarray:
    """``value`` if every entry is finite; else the ``inputs`` are too extreme for the closed
    form (it overflows or underflows to 0/0): :class:`InvalidParameterError` naming them."""
    if not np.all(np.isfinite(value)):
        raise InvalidParameterError(", ".join(inputs), tuple(inputs.values()),
                                    "moderate enough that the result stays finite (it overflows)")
    return value


def positive_result(value: np.ndarray, **inputs: object) -> np.ndarray:
    """``value`` if every entry is > 0; else the ``inputs`` are too extreme (a ratio that
    underflows to 0): :class:`InvalidParameterError` naming them."""
    if not np.all(np.asarray(value) > 0.0):
        raise InvalidParameterError(", ".join(inputs), tuple(inputs.values()),
                                    "moderate enough that the result stays > 0 (it underflows)")
    return value


# -- dimensionless flows (the motor template report, eqs. (4)-(11), (16)-(31)) ----------------
def limit_time(omega_m: ArrayLike, beta: float = 1.0) -> np.ndarray:
    """``t~_l = (1 - beta) omega~^2 / beta``: end of the current-limited phase (eq. (19))."""
    beta = check_beta(beta)
    w = positive_array("omega_m", omega_m)
    return finite_result((1.0 - beta) / beta * w * w, omega_m=omega_m, beta=beta)


def acceleration_flow(omega_m: ArrayLike, t: ArrayLike, beta: float = 1.0
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Body angle and rate ``(theta~, theta~')`` at time ``t~`` of full acceleration from rest.

    ``t~ < t~_l``: ``theta~' = beta t~ / omega~``, ``theta~ = beta t~^2 / (2 omega~)`` (eq. (17)).
    ``t~ >= t~_l``: ``theta~' = omega~ (1 - beta E)``,
    ``theta~ = (1 - beta)^2 omega~^3 / (2 beta) + omega~ s - beta omega~^3 (1 - E)``,
    ``s = t~ - t~_l``, ``E = exp(-s / omega~^2)`` (eqs. (20)-(23); ``beta = 1``: eqs. (5)-(6)).
    """
    beta = check_beta(beta)
    w = positive_array("omega_m", omega_m)
    t = nonnegative_array("t", t)
    w2 = w * w
    tl = limit_time(w, beta)
    s = np.maximum(t - tl, 0.0)
    E = np.exp(-s / w2)
    rate = np.where(t < tl, beta * t / w, w * (1.0 - beta * E))
    angle = np.where(t < tl, 0.5 * beta * t * t / w,
                     0.5 * (1.0 - beta) ** 2 / beta * w2 * w + w * s - beta * w2 * w * (1.0 - E))
    finite_result(angle + rate, omega_m=omega_m, t=t, beta=beta)
    return angle, rate


def halting_dimensionless(omega_m: ArrayLike, t_switch: ArrayLike, beta: float = 1.0
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Halting time and halting angle ``(t~_h, theta~_h)`` of the time-switched manoeuvre.

    Braking at ``-beta / omega~`` lasts ``t~_r = omega~ theta~'_s / beta`` (eqs. (9), (26)) and
    adds ``omega~ theta~'_s^2 / (2 beta)`` to the angle (eq. (30)). Written out:

    * ``t~_s <= t~_l`` (symmetric, eq. (32)): ``t~_h = 2 t~_s``, ``theta~_h = beta t~_s^2 / omega~``;
    * otherwise ``t~_h = t~_s + omega~^2 (1 - beta E) / beta`` (eqs. (11), (28)) and
      ``theta~_h = omega~ t~_s + (beta - 1) omega~^3 E - (beta omega~^3 / 2)(1 - E^2)`` with
      ``E = exp(-(t~_s - t~_l) / omega~^2)`` (eqs. (10), (31)). The scan of (31) prints
      ``+ (beta omega~^3/2)(1 - E^2)``; the minus sign is what (30) gives and what (10) is at
      ``beta = 1`` (docs/errata.md).
    """
    beta = check_beta(beta)
    w = positive_array("omega_m", omega_m)
    ts = nonnegative_array("t_switch", t_switch)
    w2 = w * w
    limited = beta < 1.0
    tl = limit_time(w, beta) if limited else 0.0
    s = np.maximum(ts - tl, 0.0) if limited else ts
    E = np.exp(-s / w2)
    t_h = ts + w2 * (1.0 / beta - E)
    th_h = w * ts + w2 * w * ((beta - 1.0) * E - 0.5 * beta * (1.0 - E * E))
    if limited:
        sym = ts <= tl
        t_h = np.where(sym, 2.0 * ts, t_h)
        th_h = np.where(sym, beta * ts * ts / w, th_h)
    finite_result(t_h + th_h, omega_m=omega_m, t_switch=t_switch, beta=beta)
    return t_h, th_h


def symmetric_threshold(beta: float) -> float:
    """Smallest ``omega~`` whose unit-stroke manoeuvre never leaves the current limit (eq. (32)).

    ``omega~ >= (beta / (1 - beta)^2)^(1/3)``; infinite for ``beta = 1``.
    """
    beta = check_beta(beta)
    return np.inf if beta == 1.0 else float((beta / (1.0 - beta) ** 2) ** (1.0 / 3.0))


def critical_switch_time(omega_m: ArrayLike, beta: float = 1.0, stroke: ArrayLike = 1.0
                         ) -> np.ndarray:
    """Switching time ``t~_c`` at which the manoeuvre halts at ``theta~_h = stroke`` (eq. (33) ff.).

    Symmetric case (``stroke <= theta~_h(t~_l) = (1 - beta)^2 omega~^3 / beta``):
    ``t~_c = sqrt(stroke omega~ / beta)``. Otherwise the root of (31) on
    ``[t~_l, (stroke + omega~^3 (1 - beta/2)) / omega~]`` by a Newton iteration safeguarded by
    bisection, with ``d theta~_h / d t~_s = omega~ (1 - beta E)(1 + E)``. Vectorised.
    """
    beta = check_beta(beta)
    w = positive_array("omega_m", omega_m)
    target = positive_array("stroke", stroke)
    w, target = np.broadcast_arrays(w, target)
    w2 = w * w
    tl = limit_time(w, beta)
    sym = target <= (1.0 - beta) ** 2 / beta * w2 * w
    lo = tl.copy()
    hi = np.maximum((target + w2 * w * (1.0 - 0.5 * beta)) / w, tl)
    t = 0.5 * (lo + hi)
    for _ in range(NEWTON_ITERATIONS):
        f = halting_dimensionless(w, t, beta)[1] - target
        lo = np.where(f < 0.0, t, lo)
        hi = np.where(f >= 0.0, t, hi)
        E = np.exp(-(t - tl) / w2)
        step = t - f / (w * (1.0 - beta * E) * (1.0 + E))
        inside = (step > lo) & (step < hi)
        t = np.where(inside, step, 0.5 * (lo + hi))
    return finite_result(np.where(sym, np.sqrt(target * w / beta), t), omega_m=omega_m, beta=beta,
                         stroke=stroke)


def switch_state(omega_m: ArrayLike, beta: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Body angle and rate ``(theta~_s, theta~'_s)`` at the critical switch of a unit stroke.

    ``theta~_s`` is the guard of the event-based switch (eq. (33)), from (6) or (23).
    """
    return acceleration_flow(omega_m, critical_switch_time(omega_m, beta), beta)


def gain_ratio_dimensionless(omega_m: ArrayLike, beta: float = 1.0) -> np.ndarray:
    """``K~_d / K~_p = (1 - theta~_s) / theta~'_s``: PD gains whose zero-torque line passes
    through the critical switch (eq. (37); for ``beta < 1`` the switch state comes from
    (22)-(23), the scan's "(24)-(25)" being the braking flows)."""
    th, rate = switch_state(omega_m, beta)
    return (1.0 - th) / rate


# -- optimal gearing ---------------------------------------------------------------------------
@dataclass(frozen=True)
class OptimalGearing:
    """Optimally geared unit-stroke manoeuvre of the template (the motor template report, sec. I-A, II).

    All fields dimensionless (rescaled as in eqs. (1)-(2)).

    Attributes
    ----------
    beta
        Current limit (fraction of stall torque), in (0, 1].
    omega_m
        Optimal no-load speed ``omega~*``.
    t_switch
        Critical switching time ``t~_c*``.
    t_halt
        Minimal halting time ``t~_h*``.
    t_limit
        End of the current-limited phase ``t~_l`` (0 for ``beta = 1``).
    theta_switch
        Body angle at the switch ``theta~_s`` (guard of eq. (33)).
    rate_switch
        Body rate at the switch ``theta~'_s``.
    kd_over_kp
        PD gain ratio ``K~_d / K~_p`` reproducing the switch (eq. (37)).
    """

    beta: float
    omega_m: float
    t_switch: float
    t_halt: float
    t_limit: float
    theta_switch: float
    rate_switch: float
    kd_over_kp: float

    def __post_init__(self) -> None:
        typed_fields(self)  # numbers, never strings or bools
        check_beta(self.beta)
        bounded_fields(self, positive=("omega_m", "t_halt"), nonnegative=("t_switch", "t_limit"),
                        finite=("theta_switch", "rate_switch", "kd_over_kp"))

    @property
    def k_s(self) -> float:
        """No-load speed constant ``omega~* t~_h*``: ``omega_m* = k_s theta_bf / (xi t_f)``."""
        return self.omega_m * self.t_halt

    @property
    def k_p(self) -> float:
        """Power constant ``t~_h*^3 / 4``: ``P* = k_p I_d theta_bf^2 / (xi t_f^3)``."""
        return self.t_halt**3 / 4.0

    @property
    def switch_fraction(self) -> float:
        """``t~_c / t~_h`` (the motor template report, Fig. 1, top)."""
        return self.t_switch / self.t_halt


def _unit_halting_time(log_omega: float, beta: float) -> float:
    w = np.exp(log_omega)
    return float(halting_dimensionless(w, critical_switch_time(w, beta), beta)[0])


@functools.lru_cache(maxsize=256)
def _optimal_gearing(beta: float) -> OptimalGearing:
    grid = np.linspace(*LOG_OMEGA_BOUNDS, LOG_OMEGA_GRID)
    w = np.exp(grid)
    t_h = halting_dimensionless(w, critical_switch_time(w, beta), beta)[0]
    k = int(np.clip(np.argmin(t_h), 1, len(grid) - 2))
    res = minimize_scalar(_unit_halting_time, bounds=(grid[k - 1], grid[k + 1]), args=(beta,),
                          method="bounded", options={"xatol": 1e-11})
    w_opt = float(np.exp(res.x))
    th_s, rate_s = (float(v) for v in switch_state(w_opt, beta))
    return OptimalGearing(beta, w_opt, float(critical_switch_time(w_opt, beta)), float(res.fun),
                          float(limit_time(w_opt, beta)), th_s, rate_s,
                          float(gain_ratio_dimensionless(w_opt, beta)))


def optimal_gearing(beta: float = 1.0) -> OptimalGearing:
    """The no-load speed minimising the halting time of a unit body stroke (the motor template
    report, sec. I-A).

    Minimises ``t~_h(omega~) = g~_h(omega~, t~_c(omega~), beta)`` over ``omega~ > 0`` (the
    scan writes ``g~_theta`` where the halting time ``g~_h`` is meant): a grid over
    ``log omega~`` brackets the minimum, bounded Brent refines it.
    """
    return _optimal_gearing(check_beta(beta))


# -- dimensional forms (the motor template report, eqs. (12)-(15)) ----------------------------
def rescaling_rate(body_inertia: ArrayLike, power: ArrayLike, xi: ArrayLike = 1.0,
                   angle: ArrayLike = 1.0) -> np.ndarray:
    """``gamma = (4 P xi / (I_d theta_bf^2))^(1/3)`` (1/s), the motor template report, eq. (2)."""
    I = positive_array("body_inertia", body_inertia)
    P = positive_array("power", power)
    x = positive_array("xi", xi)
    th = nonzero_array("angle", angle)
    return finite_result(np.cbrt(4.0 * P * x / (I * th * th)), body_inertia=body_inertia,
                         power=power, xi=xi, angle=angle)


def halting(body_inertia: ArrayLike, power: ArrayLike, no_load_speed: ArrayLike,
            t_switch: ArrayLike, xi: ArrayLike = 1.0, beta: float = 1.0
            ) -> tuple[np.ndarray, np.ndarray]:
    """Halting time (s) and body angle (rad) of the time-switched manoeuvre, broadcast.

    ``t_h = g~_h(omega~, gamma t_s) / gamma``, ``theta_h = g~_theta(omega~, gamma t_s)`` with
    ``gamma = (4 P xi / I_d)^(1/3)``, ``omega~ = xi omega_m / gamma`` (eqs. (12), (14) at
    ``theta_bf = 1 rad``). At ``beta = 1`` this is eqs. (13) and (15):
    ``t_h = t_s + I_d xi omega_m^2 (1 - exp(-4 P t_s / (I_d xi omega_m^2))) / (4P)``,
    ``theta_h = xi omega_m t_s - I_d xi^2 omega_m^3 (1 - exp(-8 P t_s/(I_d xi omega_m^2)))/(8P)``
    (the scan prints ``I_b`` for ``I_d`` there).

    ``body_inertia`` ``I_d`` (kg m²), ``power`` ``P`` (W), ``no_load_speed`` ``omega_m`` of the
    appendage joint (rad/s), ``t_switch`` (s, >= 0), ``xi`` (connection magnitude).
    """
    beta = check_beta(beta)
    I = positive_array("body_inertia", body_inertia)
    P = positive_array("power", power)
    w_m = positive_array("no_load_speed", no_load_speed)
    x = positive_array("xi", xi)
    ts = nonnegative_array("t_switch", t_switch)
    args = [a.ravel() for a in np.broadcast_arrays(I, P, w_m, ts, x)]
    shape = np.broadcast_shapes(I.shape, P.shape, w_m.shape, ts.shape, x.shape)
    t_h, th_h = np.empty(args[0].size), np.empty(args[0].size)
    # blocks that stay in cache: the temporaries of large arrays cost more than the arithmetic
    for k in range(0, t_h.size, CHUNK):
        Ik, Pk, wk, tk, xk = (a[k:k + CHUNK] for a in args)
        gamma = np.cbrt(4.0 * Pk * xk / Ik)
        tt, th_h[k:k + CHUNK] = halting_dimensionless(xk * wk / gamma, gamma * tk, beta)
        t_h[k:k + CHUNK] = tt / gamma
    finite_result(t_h + th_h, body_inertia=body_inertia, power=power, no_load_speed=no_load_speed,
                  t_switch=t_switch, xi=xi)
    return t_h.reshape(shape), th_h.reshape(shape)


def halting_time(body_inertia: ArrayLike, power: ArrayLike, no_load_speed: ArrayLike,
                 t_switch: ArrayLike, xi: ArrayLike = 1.0, beta: float = 1.0) -> np.ndarray:
    """Halting time (s), the motor template report, eqs. (12)-(13) / (27)-(28); see :func:`halting`."""
    return halting(body_inertia, power, no_load_speed, t_switch, xi, beta)[0]


def halting_angle(body_inertia: ArrayLike, power: ArrayLike, no_load_speed: ArrayLike,
                  t_switch: ArrayLike, xi: ArrayLike = 1.0, beta: float = 1.0) -> np.ndarray:
    """Halting body angle (rad), the motor template report, eqs. (14)-(15) / (30)-(31); see
    :func:`halting`."""
    return halting(body_inertia, power, no_load_speed, t_switch, xi, beta)[1]


def _task(body_inertia: ArrayLike, angle: ArrayLike, duration: ArrayLike, xi: ArrayLike
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return (positive_array("body_inertia", body_inertia), nonzero_array("angle", angle),
            positive_array("duration", duration), positive_array("xi", xi))


def _vectorised_gearing(beta: ArrayLike, attribute: str) -> np.ndarray:
    """An :class:`OptimalGearing` attribute for each entry of ``beta`` (one solve per value)."""
    b = real_array("beta", beta)
    values, index = np.unique(b, return_inverse=True)
    table = np.array([getattr(optimal_gearing(float(v)), attribute) for v in values])
    return table[index].reshape(b.shape)


def required_power(body_inertia: ArrayLike, angle: ArrayLike, duration: ArrayLike,
                   xi: ArrayLike = 1.0, beta: ArrayLike = 1.0) -> np.ndarray:
    """Peak motor power (W) to turn ``I_d`` by ``angle`` (rad) in ``duration`` (s), optimally geared.

    ``P* = k_p(beta) I_d theta_bf^2 / (xi t_f^3)`` (the motor template report, sec. I-A, eq. (2) with
    ``gamma = t~_h* / t_f``). All arguments broadcast; ``beta`` in (0, 1].
    """
    I, th, tf, x = _task(body_inertia, angle, duration, xi)
    return finite_result(_vectorised_gearing(beta, "k_p") * I * th * th / (x * tf**3),
                         body_inertia=body_inertia, angle=angle, duration=duration, xi=xi)


def optimal_no_load_speed(angle: ArrayLike, duration: ArrayLike, xi: ArrayLike = 1.0,
                          beta: ArrayLike = 1.0) -> np.ndarray:
    """No-load speed (rad/s, at the appendage joint) of the optimally geared motor:
    ``omega_m* = k_s(beta) |theta_bf| / (xi t_f)`` (eq. (1) with ``gamma = t~_h* / t_f``)."""
    _, th, tf, x = _task(1.0, angle, duration, xi)
    return finite_result(_vectorised_gearing(beta, "k_s") * np.abs(th) / (x * tf), angle=angle,
                         duration=duration, xi=xi)


def minimum_time(body_inertia: ArrayLike, angle: ArrayLike, power: ArrayLike,
                 xi: ArrayLike = 1.0, beta: ArrayLike = 1.0) -> np.ndarray:
    """Shortest time (s) a motor of peak ``power`` (W), optimally geared, turns ``I_d`` by
    ``angle``: the inverse of :func:`required_power`, ``t_f = (k_p I_d theta^2 / (xi P))^(1/3)``."""
    return finite_result(_vectorised_gearing(beta, "t_halt") / rescaling_rate(body_inertia, power, xi, angle),
                         body_inertia=body_inertia, angle=angle, power=power, xi=xi)


def switched_halting_time(body_inertia: ArrayLike, angle: ArrayLike, power: ArrayLike,
                          no_load_speed: ArrayLike, xi: ArrayLike = 1.0, beta: float = 1.0
                          ) -> np.ndarray:
    """Halting time (s) of the critically switched rest-to-rest turn by ``angle`` (rad) of a
    motor of peak ``power`` (W) and joint no-load speed ``no_load_speed`` (rad/s), any gearing,
    broadcast over every argument: ``t_h = t~_h(omega~, t~_c(omega~)) / gamma`` with
    ``omega~ = xi omega_m / (gamma |theta_bf|)`` (eqs. (1)-(2), (27)-(28), (33)); the
    ``t_halt`` of :func:`plan`, for a whole sweep of gear ratios at once."""
    beta = check_beta(beta)
    gamma = rescaling_rate(body_inertia, power, xi, angle)
    w = positive_array("xi", xi) * positive_array("no_load_speed", no_load_speed) / \
        (gamma * np.abs(nonzero_array("angle", angle)))
    given = dict(body_inertia=body_inertia, angle=angle, power=power, no_load_speed=no_load_speed,
                 xi=xi)
    w = positive_result(finite_result(w, **given), **given)
    t_h = halting_dimensionless(w, critical_switch_time(w, beta), beta)[0] / gamma
    return finite_result(t_h, **given)


@dataclass(frozen=True)
class TemplatePlan:
    """The switched manoeuvre of a given motor on a given template, in SI units.

    Attributes
    ----------
    gamma
        Rescaling rate (1/s), eq. (2).
    omega_m
        Dimensionless no-load speed ``omega~`` of this motor, eq. (1).
    t_switch, t_halt
        Critical switching time and halting time (s).
    theta_switch
        Body angle at the switch (rad): the event guard of eq. (33).
    kd_over_kp
        PD gain ratio ``K_d / K_p = (K~_d / K~_p) / gamma`` (s), eq. (38).
    beta
        Current limit of the motor.
    """

    gamma: float
    omega_m: float
    t_switch: float
    t_halt: float
    theta_switch: float
    kd_over_kp: float
    beta: float

    def __post_init__(self) -> None:
        typed_fields(self)  # numbers, never strings or bools
        check_beta(self.beta)
        bounded_fields(self, positive=("gamma", "omega_m", "t_halt"), nonnegative=("t_switch",),
                        finite=("theta_switch", "kd_over_kp"))


def plan(body_inertia: float, angle: float, power: float, no_load_speed: float,
         xi: float = 1.0, beta: float = 1.0) -> TemplatePlan:
    """Switching time/angle, halting time and PD gain ratio for a rest-to-rest turn by ``angle``.

    Any gearing (not only the optimal one): ``omega~ = xi omega_m / (gamma |theta_bf|)``, the
    critical switch ``t~_c(omega~, beta)``, ``theta_s = theta_bf theta~_s`` (eq. (33)),
    ``K_d / K_p = (K~_d / K~_p) / gamma`` (eqs. (37)-(38)). ``angle`` may be negative.
    """
    beta = check_beta(beta)
    for name, value in (("body_inertia", body_inertia), ("angle", angle), ("power", power),
                        ("no_load_speed", no_load_speed), ("xi", xi)):
        real(name, value)  # scalars only: the plan is one manoeuvre
    gamma = float(rescaling_rate(body_inertia, power, xi, angle))
    given = dict(no_load_speed=no_load_speed, xi=xi, angle=angle)
    w = float(positive_result(finite_result(
        xi * positive_array("no_load_speed", no_load_speed) / (gamma * abs(angle)), **given), **given))
    t_c = float(critical_switch_time(w, beta))
    t_h = float(halting_dimensionless(w, t_c, beta)[0])
    th_s = float(switch_state(w, beta)[0])
    out = TemplatePlan(gamma, w, t_c / gamma, t_h / gamma, float(angle) * th_s,
                       float(gain_ratio_dimensionless(w, beta)) / gamma, beta)
    finite_result(np.array(dataclasses.astuple(out)), body_inertia=body_inertia, angle=angle,
                  power=power, no_load_speed=no_load_speed, xi=xi)
    return out

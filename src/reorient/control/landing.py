"""Plan-and-track landing controller: a kinematic plan that levels the body by touchdown,
tracked through the per-step QP, re-planned in flight from the measured state.

At release (``t = 0``) and then every ``replan_period`` the controller reads the measured state
-- attitude ``R``, group coordinates and rates ``phi, phi_dot``
(:class:`~reorient.control.qp.GroupServo`), and the world momentum
``h = R (A omega + B phi_dot)`` (the hybrid robot appendix, eqs. 2 and 11,
:meth:`~reorient.models.contracts.ReducedModel.momentum_world`) -- and plans the smoothest shape
trajectory that lands the body level (free yaw) at ``landing_time``
(:func:`reorient.plan.kinematic.landing_plan`, warm-started from the previous plan's remaining
part). Between plans it tracks the plan at every control sample with the QP of
:class:`~reorient.control.attitude.QPController` in body-rate mode:

    omega_ref = K log(R^T R_d) + R^T R_d omega_d,    omega_d = A^-1 (R_d^T h - B phi_dot_p)

(``R_d``, ``phi_p``, ``phi_dot_p`` the plan's at the sample; :meth:`ReducedModel.body_rate`),
with the plan's shape rates (at the middle of the coming period) as the QP's regularisation
target: of the rates that give ``omega_ref`` the QP picks the one nearest the plan's, within
the rate limits, the stops and the motors' bands (its torque rows), so the plan is the
feedforward and the QP the attitude feedback and the motors' guard. After ``landing_time``
the plan's final attitude is held.

A release the planner cannot land by ``landing_time`` is flown all the same on the closest
approach; the controller's :attr:`PlanController.report` then says so, with the planner's
minimum time from the release and the drop height whose flight would have sufficed
(``g t^2 / 2`` with ``t = T_min t_f / t_landing``: the landing plan takes the same part of
every flight).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from reorient._validate import flag, integer, nonnegative, positive, real, typed_fields, whole_multiple
from reorient.constants import G_EARTH
from reorient.control.attitude import _BODY_MODE, CLIP_TOL, COUNTERS, control_step
from reorient.control.qp import BODY, STATUS_OK, GroupServo, ReorientationQP
from reorient.errors import InvalidParameterError
from reorient.models.contracts import ReducedModel, StateLayout
from reorient.plan.kinematic import KinematicPlan, landing_plan, minimum_time, motor_bounds
from reorient.rotation_kernels import matrix_to_euler
from reorient.rotations import quat_to_matrix, rotation_log

#: rates of a group the configuration does not use (rad/s): held, as the QP holds them
HELD_RATE = 1e-6
#: no re-plan with less than this much of the plan left (s): the last stretch is tracked
MIN_HORIZON = 0.05
#: how far inside the stops the landing plans stay (rad or m): room for the servo's overshoot
STOP_INSET = 0.01
#: how far inside the stops the tracking QP keeps the groups (rad or m; half the plan's inset)
QP_STOP_INSET = 0.005


@dataclass(frozen=True)
class LandingReport:
    """What the plan-and-track controller found: ``reachable`` whether the release plan lands
    level by the landing time; ``minimum_time`` (s) the planner's least duration from the
    release and ``sufficient_height`` (m) the drop whose flight would leave it (both None when
    reachable; ``inf`` when no duration does); ``replans`` the number of plans made,
    ``planning_time`` (s) their wall time, ``release_error`` (rad) the release plan's final
    angle from level."""

    reachable: bool
    minimum_time: float | None
    sufficient_height: float | None
    replans: int
    planning_time: float
    release_error: float

    def __post_init__(self) -> None:
        typed_fields(self)
        flag("reachable", self.reachable)
        if integer("replans", self.replans) < 0:
            raise InvalidParameterError("replans", self.replans, ">= 0")
        nonnegative("planning_time", self.planning_time)
        nonnegative("release_error", self.release_error)
        for name in ("minimum_time", "sufficient_height"):
            v = getattr(self, name)
            if v is not None and not (real(name, v) > 0.0):  # inf: no duration reaches the goal
                raise InvalidParameterError(name, v, "> 0 (inf when no duration lands it) or None")

    def line(self) -> str:
        if self.reachable:
            return (f"plan: reachable, {self.replans} plans in {self.planning_time * 1e3:.0f} ms")
        return (f"plan: UNREACHABLE in the flight time: the planner's minimum time "
                f"{self.minimum_time:.4g} s, a drop of {self.sufficient_height:.4g} m would suffice "
                f"(release plan {math.degrees(self.release_error):.3g} deg from level)")


class PlanController:
    """Sampled plan-and-track controller on a floating plant (module docstring); call as
    ``controller(t, x) -> joint torques``. ``landing_time`` (s) when the plan is to be done,
    ``flight_time`` (s, >= ``landing_time``) the touchdown, ``replan_period`` (s, a whole
    multiple of the QP's horizon, the control period) between plans, ``gain`` ``K`` (1/s) of
    the attitude feedback, ``actuated`` the groups the configuration moves."""

    def __init__(self, layout: StateLayout, qp: ReorientationQP, servo: GroupServo,
                 model: ReducedModel, landing_time: float, flight_time: float,
                 replan_period: float, gain: float, actuated: tuple[bool, ...] | None = None,
                 controls: int | None = None, steps: int | None = None) -> None:
        if len(servo.joints) != qp.n:
            raise InvalidParameterError("servo", len(servo.joints), f"{qp.n} groups, one per "
                                        "QP coordinate")
        self.layout, self.qp, self.servo, self.model = layout, qp, servo, model
        self.landing_time = positive("landing_time", landing_time)
        self.flight_time = positive("flight_time", flight_time)
        if self.flight_time < self.landing_time:
            raise InvalidParameterError("landing_time", landing_time,
                                        f"<= the flight time {flight_time:g} s")
        self.replan_period = check_replan_period(replan_period, qp.horizon)
        self.gain = positive("gain", gain)
        self.kwargs = {k: v for k, v in (("controls", controls), ("steps", steps)) if v is not None}
        self.actuated = np.ones(qp.n, bool) if actuated is None else np.asarray(actuated, bool)
        rates, acc = motor_bounds(model)
        self.rates = np.where(self.actuated, rates, HELD_RATE)
        self.accelerations = acc
        self.clip = CLIP_TOL * max((m.torque_limit for m in servo.motors if m is not None),
                                   default=np.inf)
        self._requested, self._applied = np.empty(servo.n_joints), np.empty(servo.n_joints)
        self._qp_out = np.empty(2 * qp.n)
        self._reset()

    def _reset(self) -> None:
        self.u_prev = np.zeros(self.qp.n)
        self.counts = np.zeros(len(COUNTERS), np.int64)
        self.plan: KinematicPlan | None = None
        self.t_plan = 0.0
        self.replans = 0
        self.planning_time = 0.0
        self.report: LandingReport | None = None

    @property
    def counters(self) -> dict[str, int]:
        return dict(zip(COUNTERS, (int(c) for c in self.counts), strict=True))

    def _replan(self, t: float, R: np.ndarray, phi: np.ndarray, phi_dot: np.ndarray,
                omega: np.ndarray) -> None:
        lo, hi = np.asarray(self.model.coordinate_limits, dtype=float).T
        span = hi - lo
        inner = np.where(np.isfinite(span), 1e-6 * span, 0.0)
        phi0 = np.clip(phi, lo + inner, hi - inner)
        rate0 = np.clip(phi_dot, -(1 - 1e-6) * self.rates, (1 - 1e-6) * self.rates)
        h = self.model.momentum_world(R, phi, omega, phi_dot)
        start = time.perf_counter()
        plan = landing_plan(self.model, self.landing_time - t, start=R, phi0=phi0, phi_dot0=rate0,
                            h0=h, rates=self.rates, accelerations=self.accelerations,
                            warm_start=self.plan, elapsed=t - self.t_plan if self.plan else 0.0,
                            stop_inset=STOP_INSET, **self.kwargs)
        if self.report is None:  # the release plan: is the landing reachable?
            tmin, height = None, None
            if not plan.feasible:
                fastest = minimum_time(self.model, start=R, phi0=phi0, phi_dot0=rate0, h0=h,
                                       rates=self.rates, accelerations=self.accelerations,
                                       max_duration=10.0 * self.flight_time,
                                       stop_inset=STOP_INSET, **self.kwargs)
                tmin = float(fastest.minimum_time)
                # the landing takes the same part of any flight: t_f = T_min t_f / t_landing
                flight = tmin * self.flight_time / self.landing_time
                height = 0.5 * G_EARTH * flight**2 if math.isfinite(tmin) else math.inf
            self.report = LandingReport(plan.feasible, tmin, height, 0, 0.0, plan.error)
        self.planning_time += time.perf_counter() - start
        self.replans += 1
        self.report = LandingReport(self.report.reachable, self.report.minimum_time,
                                    self.report.sufficient_height, self.replans,
                                    self.planning_time, self.report.release_error)
        self.plan, self.t_plan = plan, t

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        if t == 0.0:
            self._reset()
        quat, joints, omega, rates = self.layout.split(np.asarray(x, dtype=float))
        R = quat_to_matrix(quat)
        phi, phi_dot = self.servo.coordinates(joints, rates)
        due = self.plan is None or (t - self.t_plan >= self.replan_period - 1e-9
                                    and self.landing_time - t >= MIN_HORIZON)
        if due:
            self._replan(t, R, phi, phi_dot, omega)
        plan = self.plan
        tau = t - self.t_plan
        h = plan.h
        if tau < plan.duration:
            phi_p, rate_p, _ = plan.shape(tau)
            R_d = plan.attitude(tau)
            omega_d = self.model.body_rate(R_d, phi_p[0], rate_p[0], h)
            _, ahead, _ = plan.shape(tau + 0.5 * self.qp.horizon)
            self.u_prev[:] = ahead[0]
        else:
            R_d = plan.attitude(plan.duration)
            omega_d = np.zeros(3)
            self.u_prev[:] = 0.0
        R_err = R.T @ R_d
        ref = self.gain * rotation_log(R_err) + R_err @ omega_d
        theta = np.array(matrix_to_euler(R))
        self.counts[_BODY_MODE] += 1
        h_body = R.T @ self.model.momentum_world(R, phi, omega, phi_dot)
        qp = self.qp
        status = control_step(qp.mass_matrix(phi), qp._consts, qp._groups, BODY, theta,
                              np.asarray(ref, dtype=float), h_body, phi, phi_dot,
                              np.ascontiguousarray(rates), self.servo.rows, self.servo.motor_rows,
                              self.clip, self.u_prev, self.counts, self._requested, self._applied,
                              self._qp_out, qp._work, qp._iwork)
        if status != STATUS_OK:
            raise qp.error(status, theta, phi, phi_dot, ref, h_body, self.u_prev, mode=BODY)
        return self._applied.copy()


def check_replan_period(replan_period: object, control_period: float) -> float:
    """``replan_period`` (s) if it is > 0 and a whole multiple of ``control_period`` (s), else
    :class:`InvalidParameterError` naming ``replan_period``."""
    return whole_multiple("replan_period", replan_period, control_period,
                          f"the control period {control_period:g} s")


__all__ = ["LandingReport", "PlanController", "check_replan_period"]

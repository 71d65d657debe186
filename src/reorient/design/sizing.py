"""Sizing a tail and its motor from a task (the planar tail paper, sec. 4; the motor template
report, sec. I-A).

Criteria of the planar tail paper, sec. 4: (a) the largest body rotation at zero momentum with the tail
stroke bounded, ``q in [q_min, q_max]`` (:func:`min_tail_mass` inverts it for the mass);
(b) the largest initial body rate the tail can reject in a time window
(:func:`max_rejectable_rate` with the body held still by an ideal actuator,
:func:`max_rejectable_rate_with_motor` through a motor). :func:`design` combines (a) with
the optimally geared motor of the template (the motor template report) and checks the result on the
nonlinear model.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from reorient._validate import bounded_fields, finite, in_interval, nonnegative, positive, real, typed_fields
from reorient.analysis.anchors import stroke_anchor
from reorient.analysis.holonomy import body_rotation
from reorient.analysis.template import (
    check_beta,
    finite_result,
    optimal_gearing,
    optimal_no_load_speed,
    plan,
    positive_result,
    required_power,
)
from reorient.analysis.template_sim import bang_bang
from reorient.control.motor_limits import motor_peaks
from reorient.control.switched import body_at_rest
from reorient.errors import InfeasibleError, InvalidParameterError, InvalidTypeError
from reorient.models.planar import MAX_ANGLE, PlanarTwoBody, check_planar
from reorient.motor import Motor, check_motor
from reorient.results import Result
from reorient.sim.batch import rollout_batch
from reorient.sim.core import Status, joint_limit, simulate

if TYPE_CHECKING:
    import pandas as pd

    from reorient.trajectory import Controller, Trajectory

ArrayLike = np.ndarray | float

#: default factor on the minimum tail mass: slack so the tail stops short of its stop
MASS_MARGIN = 1.1
#: rate-nulling gain of :func:`max_rejectable_rate_with_motor`, in units of 1/window
RATE_GAIN = 1000.0
#: RK4 steps per window in :func:`max_rejectable_rate_with_motor`
REJECT_STEPS = 2000
#: trial rates per refinement grid in :func:`max_rejectable_rate_with_motor`
REJECT_GRID = 33
#: residual body rate (fraction of the initial one) that counts as rejected
REJECT_TOL = 1e-3
#: log-spaced trial masses (fractions of ``mass_max``) that bracket the minimum tail mass
MASS_GRID = np.geomspace(1e-6, 1.0, 121)
#: shortfall of the simulated rotation (and overrun of its halting time) a design tolerates, as
#: a fraction of the task (:meth:`DesignReport.shortfalls`, ``reorient design --tolerance``)
TASK_TOLERANCE = 0.02
#: :attr:`DesignReport.verification` of a design not simulated, and of one that passed
NOT_SIMULATED, PASSED = "not simulated", "passed"
#: factor by which the lower mass bracket shrinks while even it turns the body too far
MASS_SHRINK = 1e-3


#: :class:`PlanarTwoBody` fields by the :func:`tail_model` argument they come from
TAIL_ARGUMENTS = {"body_mass": "body_mass", "body_inertia": "body_inertia", "appendage_mass": "mass",
                  "appendage_inertia": "radius_of_gyration", "hinge_offset": "hinge_offset",
                  "appendage_length": "length"}


def tail_model(mass: float, body_mass: float, body_inertia: float, length: float,
               hinge_offset: float = 0.0, radius_of_gyration: float = 0.0) -> PlanarTwoBody:
    """Body + tail of ``mass`` (kg) with CoM at ``length`` from the hinge and inertia
    ``mass * radius_of_gyration^2`` about its CoM, hinged ``hinge_offset`` from the body CoM.
    Errors name these arguments (not the :class:`PlanarTwoBody` fields)."""
    m = positive("mass", mass)
    k = nonnegative("radius_of_gyration", radius_of_gyration)
    geometry = (positive("body_mass", body_mass), positive("body_inertia", body_inertia),
                nonnegative("length", length), nonnegative("hinge_offset", hinge_offset))
    if geometry[2] == 0.0 and k == 0.0:
        raise InvalidParameterError("radius_of_gyration", radius_of_gyration,
                                    "> 0 when length = 0 (a point mass on the hinge cannot be driven)")
    I1 = m * k * k
    if not math.isfinite(I1):
        raise InvalidParameterError("radius_of_gyration", radius_of_gyration,
                                    f"small enough that mass * radius_of_gyration^2 is finite (mass = {m:g})")
    try:
        return PlanarTwoBody(geometry[0], geometry[1], m, I1, geometry[3], geometry[2])
    except InvalidParameterError as exc:  # a model field's bound, said of the argument it came from
        field = exc.field.split(".")[0].split("[")[0]
        raise InvalidParameterError(TAIL_ARGUMENTS.get(field, exc.field), exc.value, exc.bound) from None


def _check_stroke(q_min: float, q_max: float) -> tuple[float, float]:
    lo = in_interval("q_min", q_min, -MAX_ANGLE, MAX_ANGLE)
    hi = in_interval("q_max", q_max, -MAX_ANGLE, MAX_ANGLE)
    if not lo < hi:
        raise InvalidParameterError("q_max", q_max, f"> q_min = {q_min}")
    return lo, hi


def stroke_rotation(model: PlanarTwoBody, q_min: float, q_max: float) -> float:
    """Largest body rotation magnitude (rad) any sweep inside ``[q_min, q_max]`` gives at zero
    momentum: ``max Phi - min Phi`` over the endpoints and the zeros of the connection, with
    ``Phi(q) = body_rotation(model, q_min, q)`` (the planar tail paper, eq. (7)).

    The connection is ``2 pi``-periodic, so ``Phi(q + 2 pi) = Phi(q) + Phi(2 pi)``: along each
    family of zeros ``q* + 2 pi n`` the value is linear in ``n`` and its extremes are the first
    and the last zero, which lie within a turn of the ends. Only those are evaluated, so a
    stroke of many turns costs as little as one."""
    check_planar("model", model)
    lo, hi = _check_stroke(q_min, q_max)
    two_pi = 2.0 * np.pi
    # the connection -M01/M00 changes sign only where M01 = 0
    ends = (*model.uncoupled_angles(lo, min(hi, lo + two_pi)),
            *model.uncoupled_angles(max(lo, hi - two_pi), hi))
    phi = body_rotation(model, lo, np.array([lo, hi, *ends]))
    return float(np.max(phi) - np.min(phi))


def _min_tail_mass(rotation: float, body_mass: float, body_inertia: float, length: float,
                   hinge_offset: float, q_min: float, q_max: float, radius_of_gyration: float,
                   mass_max: float | None) -> float:
    need = abs(finite("rotation", rotation))
    if need == 0.0:
        raise InvalidParameterError("rotation", rotation, "nonzero")
    m_body = positive("body_mass", body_mass)
    m_max = m_body if mass_max is None else positive("mass_max", mass_max)
    tail_model(m_max, body_mass, body_inertia, length, hinge_offset, radius_of_gyration)  # names
    _check_stroke(q_min, q_max)

    def reach(m: float) -> float:
        model = tail_model(m, body_mass, body_inertia, length, hinge_offset, radius_of_gyration)
        try:
            return stroke_rotation(model, q_min, q_max)
        except InvalidParameterError as exc:  # the stroke's closed form overflows for this body
            raise InvalidParameterError(
                "body_mass, body_inertia, length, hinge_offset",
                (body_mass, body_inertia, length, hinge_offset),
                f"moderate enough that the body rotation of a stroke stays finite ({exc.field}: "
                f"{exc.bound})") from None

    masses = MASS_GRID * m_max
    reached = np.array([reach(m) for m in masses])
    enough = np.flatnonzero(reached >= need)
    if enough.size == 0:
        best = float(reached.max())
        raise InfeasibleError(
            f"no tail up to mass_max = {m_max:g} kg turns the body by {need:.6g} rad "
            f"({np.degrees(need):.4g} deg) with q in [{q_min:g}, {q_max:g}]: the best "
            f"achievable rotation is {best:.6g} rad ({np.degrees(best):.4g} deg) at "
            f"{masses[int(reached.argmax())]:.6g} kg")
    i = int(enough[0])
    if i > 0:
        lo, hi = masses[i - 1], masses[i]
    else:  # even the lightest trial turns the body far enough: shrink the bracket until not
        hi = lo = masses[0]
        while reach(lo) >= need:
            hi, lo = lo, lo * MASS_SHRINK
            if lo < m_max * np.finfo(float).eps ** 2:
                cap = "body_mass" if mass_max is None else "mass_max"
                raise InvalidParameterError(
                    f"rotation, {cap}, body_inertia", (rotation, m_max, body_inertia),
                    f"a rotation of at least {reach(lo):.3g} rad, which a tail of {lo:.3g} kg (1e-32 "
                    f"of the mass cap {cap} = {m_max:g} kg) already turns the body")
    return float(brentq(lambda m: reach(m) - need, lo, hi, xtol=min(1e-15, lo * 1e-13), rtol=1e-13))


def min_tail_mass(rotation: ArrayLike, body_mass: ArrayLike, body_inertia: ArrayLike,
                  length: ArrayLike, hinge_offset: ArrayLike = 0.0,
                  q_min: ArrayLike = -np.pi / 2, q_max: ArrayLike = np.pi / 2,
                  radius_of_gyration: ArrayLike = 0.0, mass_max: float | None = None
                  ) -> np.ndarray:
    """Smallest tail mass (kg) that turns the body by ``rotation`` at zero momentum (the planar
    tail paper, sec. 4).

    Parameters (all broadcast)
    --------------------------
    rotation
        Required body rotation (rad); its sign only picks the sweep direction.
    body_mass, body_inertia
        ``m0`` (kg) and ``I0`` about the body CoM (kg m²).
    length
        ``l``, hinge to tail CoM (m).
    hinge_offset
        ``r``, body CoM to hinge (m).
    q_min, q_max
        Mechanical stroke of the tail (rad), the planar tail paper convention (``q = 0`` straight out).
    radius_of_gyration
        Tail inertia about its CoM is ``m1 k^2`` (m); 0 for a point mass.
    mass_max
        Heaviest tail considered (kg); default the body mass.

    The rotation a tail of mass ``m1`` reaches is :func:`stroke_rotation` (the closed form of
    eq. (7), :func:`reorient.analysis.holonomy.body_rotation`); the smallest ``m1`` reaching the
    requirement is bracketed on a log grid and refined with Brent's method. Raises
    :class:`InfeasibleError` (with the best achievable rotation) when no mass up to
    ``mass_max`` suffices.
    """
    return np.vectorize(_min_tail_mass, otypes=[float], excluded={"mass_max"})(
        rotation, body_mass, body_inertia, length, hinge_offset, q_min, q_max,
        radius_of_gyration, mass_max=mass_max)


def max_rejectable_rate(model: PlanarTwoBody, window: float, q_min: float = -np.pi / 2,
                        q_max: float = np.pi / 2) -> float:
    """Largest initial body rate (rad/s) the tail can hold off for ``window`` seconds (the planar tail paper
    sec. 4, criterion (b)).

    The body spins at ``omega_0`` with the tail locked at ``q_min``, so ``h0 = M00(q_min)
    omega_0``; an ideal actuator moves all of it into the tail at once and then keeps the body
    still (``theta_dot = 0``), so by eq. (1) ``M01(q) q_dot = h0`` and sweeping to ``q_max``
    takes ``T = integral_{q_min}^{q_max} M01 dq / h0``. Requiring ``T >= window``::

        omega_0,max = integral M01(q) dq / (M00(q_min) window),

    which for ``r = 0`` (eq. (8)) is ``xi (q_max - q_min) / window``: the criterion with the
    body attitude held fixed. If the body may turn while it is braked, a finite motor can do
    better (see :func:`max_rejectable_rate_with_motor`). Needs ``M01 > 0`` on the stroke
    (otherwise the tail cannot hold the body there): :class:`InfeasibleError`.
    """
    check_planar("model", model)
    T = positive("window", window)
    lo, hi = _check_stroke(q_min, q_max)
    if model.first_uncoupled_angle(lo, hi) is not None:
        raise InfeasibleError(f"the tail's coupling inertia M01(q) changes sign in "
                              f"[{q_min:g}, {q_max:g}]: it cannot hold the body still there")
    # integral of M01 = d11 + mu r l cos q (the planar tail paper, eq. (2)) in closed form
    swept = model.d11 * (hi - lo) + model.coupling * (np.sin(hi) - np.sin(lo))
    rate = swept / (float(model.locked_inertia(lo)) * T)
    if not np.isfinite(rate):
        raise InvalidParameterError("window", window, f"large enough that the rate {rate} is finite")
    return float(rate)


def max_rejectable_rate_with_motor(model: PlanarTwoBody, motor: Motor, window: float,
                                   q_min: float = -np.pi / 2, q_max: float = np.pi / 2
                                   ) -> float:
    """Largest initial body rate (rad/s) a tail driven by ``motor`` rejects within ``window`` (s).

    The body spins at ``omega_0`` with the tail at rest at ``q_min`` (``h0 = M00(q_min)
    omega_0``). A rate-nulling law asks ``theta_dd = -lambda theta_dot``
    (``lambda = RATE_GAIN / window``) through the reduced body dynamics
    ``tau = D*(q) theta_dd + C*`` (the planar tail paper, eq. (11)), clipped to the motor's band at the joint
    speed: full braking first, then the tail carries the momentum with the body still. The
    rate counts as rejected when the tail stays inside ``[q_min, q_max]`` over the window and
    ``|theta_dot(window)| <= REJECT_TOL omega_0``.

    Unlike :func:`max_rejectable_rate` the body turns while it is braked, which spares tail
    stroke, so a slow motor can be limited by the braking time rather than the stroke. Found
    on batched RK4 rollouts (:func:`reorient.sim.batch.rollout_batch`): a grid of trial rates
    brackets the largest rejected one (growing until one fails), and nested grids refine it
    to ``(1/(REJECT_GRID - 1))^3`` of the first bracket.
    """
    check_planar("model", model)
    check_motor("motor", motor)
    T = positive("window", window)
    lo_q, hi_q = _check_stroke(q_min, q_max)
    lam = RATE_GAIN / T

    def control(t: float, X: np.ndarray) -> np.ndarray:
        D, C = model.reduced_body_dynamics(X[:, 1], X[:, 3], X[:, 2])
        return motor.saturate(D * (-lam * X[:, 2]) + C, X[:, 3])

    def rejected(rates: np.ndarray) -> np.ndarray:
        X0 = np.zeros((len(rates), 4))
        X0[:, 1], X0[:, 2] = lo_q, rates
        x = rollout_batch(model, control, X0, T, T / REJECT_STEPS).x
        inside = (x[:, :, 1].min(axis=0) >= lo_q - 1e-12) & (x[:, :, 1].max(axis=0) <= hi_q)
        return inside & (np.abs(x[-1, :, 2]) <= REJECT_TOL * rates)

    a, b = 0.0, max_rejectable_rate(model, T, lo_q, hi_q)
    while rejected(np.array([b]))[0]:
        a, b = b, 2.0 * b
    for _ in range(3):
        rates = np.linspace(a, b, REJECT_GRID)[1:]
        ok = rejected(rates)
        n = len(ok) if ok.all() else int(np.argmin(ok))  # trials below the first failure pass
        a, b = (rates[n - 1] if n else a), rates[min(n, len(ok) - 1)]
    return float(a)


@dataclass(frozen=True)
class DesignReport(Result):
    """A tail and motor sized for the task ``rotation`` in ``duration``.

    Attributes (SI)
    ---------------
    rotation, duration
        The task (rad, s).
    beta
        Current limit of the motor amplifier (fraction of stall torque).
    model
        The chosen body + tail (:class:`PlanarTwoBody`).
    min_tail_mass
        Smallest tail mass meeting the stroke limits (kg); ``model.appendage_mass`` is this
        times the mass margin, never above the mass cap.
    q_start, q_end
        Tail angle at the start and end of the manoeuvre at zero momentum (rad, eq. (7)).
    q_min, q_max
        The tail's mechanical stroke (rad).
    xi, effective_inertia
        Template anchor of the tail averaged over that sweep (``I_d`` in kg m²).
    motor
        The motor the design asks for, optimally geared (the motor template report, sec. I-A):
        behind a gearbox of reduction :attr:`gear_ratio` when the motor's shaft no-load speed
        was given, else described at the joint (gear ratio 1). The one place the gear ratio,
        the rated power and the joint-side stall torque and no-load speed live
        (:attr:`rated_power`, :attr:`gear_ratio`, :attr:`stall_torque`, :attr:`no_load_speed`).
    peak_torque
        Largest torque the manoeuvre uses, ``beta`` times stall (N m).
    peak_speed
        Largest joint speed the template predicts, at the switch (rad/s).
    switch_time, switch_angle, kd_over_kp
        Template switching time (s), body angle at the switch (rad, eq. (33)) and PD ratio (s).
    predicted_time
        Template halting time (s): equals ``duration`` by construction.
    simulated_time, simulated_rotation, simulated_stroke
        Nonlinear model driven by the switched controller through the motor: halting time (s),
        body rotation (rad) and tail sweep (rad); NaN unless ``verify``.
    peak_power
        Largest mechanical power ``|tau q_dot|`` the simulated manoeuvre draws at the joint
        (W, :func:`reorient.control.motor_peaks`); NaN unless ``verify``. It exceeds
        :attr:`rated_power` when the motor brakes the tail at speed (torque against motion).
    verification
        How the check on the nonlinear model went, first in :meth:`summary`: ``"not
        simulated"``, ``"passed"`` (the body halted), or what went wrong (the tail reached its
        stop, the body did not halt, the run's momentum drift is over its tolerance). A run
        that failed outright raises :class:`~reorient.errors.SimulationFailedError` instead.
    """

    rotation: float
    duration: float
    beta: float
    model: PlanarTwoBody
    min_tail_mass: float
    q_start: float
    q_end: float
    q_min: float
    q_max: float
    xi: float
    effective_inertia: float
    motor: Motor
    peak_torque: float
    peak_speed: float
    switch_time: float
    switch_angle: float
    kd_over_kp: float
    predicted_time: float
    simulated_time: float
    simulated_rotation: float
    simulated_stroke: float
    peak_power: float
    verification: str = NOT_SIMULATED

    def __post_init__(self) -> None:
        typed_fields(self)
        # the simulated figures are NaN unless verified; the sizing's own numbers never are
        bounded_fields(self, positive=("duration", "effective_inertia"),
                       nonnegative=("min_tail_mass", "peak_torque", "peak_speed", "switch_time",
                                    "predicted_time"),
                       finite=("rotation", "beta", "q_start", "q_end", "q_min", "q_max", "xi",
                               "switch_angle", "kd_over_kp"))
        if not self.verification:
            raise InvalidParameterError("verification", self.verification, "how the check went (not empty)")

    @property
    def verified(self) -> bool:
        """True when the design was simulated and the body halted as planned."""
        return self.verification == PASSED

    @property
    def direction(self) -> float:
        """Sign of the body rotation (+1 or -1)."""
        return 1.0 if self.rotation > 0.0 else -1.0

    def controller(self) -> Controller:
        """The controller the design is for: full effort of :attr:`motor`, then full braking,
        switched at :attr:`switch_time` (:func:`~reorient.analysis.template_sim.bang_bang`)."""
        return bang_bang(self.motor, t_switch=self.switch_time, direction=self.direction)

    def maneuver(self, dt: float | None = None) -> Trajectory:
        """The designed manoeuvre on the nonlinear tail: from rest with the tail at
        :attr:`q_start`, driven by :meth:`controller`, adaptive integration (samples every
        ``dt``, default ``duration / 200``) until the body halts or the tail reaches a stop."""
        return simulate(self.model, self.controller(), [0.0, self.q_start, 0.0, 0.0],
                        3.0 * self.duration, dt=self.duration / 200.0 if dt is None else dt,
                        integrator="adaptive",
                        events=(body_at_rest(self.direction), joint_limit(1, self.q_min, self.q_max)))

    @property
    def rated_power(self) -> float:
        """The motor's rating, its peak mechanical power ``tau_s omega_0 / 4`` (W)."""
        return self.motor.rated_power

    @property
    def gear_ratio(self) -> float:
        """Reduction of the motor's gearbox (motor turns per tail turn); 1 for a joint-side
        motor (no shaft speed given to :func:`design`)."""
        return self.motor.gear_ratio

    @property
    def no_load_speed(self) -> float:
        """Joint-side no-load speed ``omega_m`` (rad/s)."""
        return self.motor.output_no_load_speed

    @property
    def stall_torque(self) -> float:
        """Joint-side stall torque ``4 P / omega_m`` (N m)."""
        return self.motor.output_stall_torque

    def to_pandas(self) -> pd.DataFrame:
        """One row per quantity: ``quantity``, ``value``, ``unit``."""
        import pandas as pd

        m = self.model
        rows = [("rotation", self.rotation, "rad"), ("duration", self.duration, "s"),
                ("beta", self.beta, "-"), ("body_mass", m.body_mass, "kg"),
                ("body_inertia", m.body_inertia, "kg m²"),
                ("tail_mass", m.appendage_mass, "kg"), ("min_tail_mass", self.min_tail_mass, "kg"),
                ("tail_inertia", m.appendage_inertia, "kg m²"),
                ("tail_length", m.appendage_length, "m"), ("hinge_offset", m.hinge_offset, "m"),
                ("q_start", self.q_start, "rad"), ("q_end", self.q_end, "rad"),
                ("xi", self.xi, "-"),
                ("effective_inertia", self.effective_inertia, "kg m²"),
                ("rated_power", self.rated_power, "W"),
                ("no_load_speed", self.no_load_speed, "rad/s"),
                ("stall_torque", self.stall_torque, "N m"),
                ("gear_ratio", self.gear_ratio, "-"),
                ("peak_torque", self.peak_torque, "N m"),
                ("peak_speed", self.peak_speed, "rad/s"),
                ("switch_time", self.switch_time, "s"), ("switch_angle", self.switch_angle, "rad"),
                ("kd_over_kp", self.kd_over_kp, "s"),
                ("predicted_time", self.predicted_time, "s"),
                ("simulated_time", self.simulated_time, "s"),
                ("simulated_rotation", self.simulated_rotation, "rad"),
                ("simulated_stroke", self.simulated_stroke, "rad"),
                ("peak_power", self.peak_power, "W")]
        return pd.DataFrame(rows, columns=["quantity", "value", "unit"])

    def shortfalls(self, tolerance: float = TASK_TOLERANCE) -> list[str]:
        """Why the simulated manoeuvre falls short of its task, one line each (empty when it
        meets it): its :attr:`verification` if not passed, a body rotation more than
        ``tolerance`` (a fraction of the task) short of it, a halting time more than
        ``tolerance`` past the duration."""
        tolerance = nonnegative("tolerance", tolerance)
        if not self.verified:
            return [f"not verified: {self.verification}"]
        flags = []
        task, reached = abs(self.rotation), self.direction * self.simulated_rotation
        if reached < (1.0 - tolerance) * task:
            flags.append(f"the simulation turns the body {math.degrees(reached):.4g} deg of the "
                         f"{math.degrees(task):.4g} deg task ({100 * (1 - reached / task):.3g} % "
                         f"short, tolerance {100 * tolerance:g} %)")
        if self.simulated_time > (1.0 + tolerance) * self.duration:
            flags.append(f"the body halts at {self.simulated_time:.4g} s, "
                         f"{100 * (self.simulated_time / self.duration - 1):.3g} % past the "
                         f"{self.duration:g} s allowed (tolerance {100 * tolerance:g} %)")
        return flags

    def summary(self, tolerance: float = TASK_TOLERANCE) -> str:
        """One paragraph; a design verified but short of its task by more than ``tolerance``
        (:meth:`shortfalls`) says so first."""
        short = self.shortfalls(tolerance) if self.verified else []
        # the reader sees a shortfall first
        return "\n".join([*(f"FLAGGED: {s}" for s in short), self._summary()])

    def _summary(self) -> str:
        check = ("not simulated" if np.isnan(self.simulated_time) else
                 f"simulated: {np.degrees(self.simulated_rotation):.3g} deg at "
                 f"{self.simulated_time:.3g} s, drawing up to {self.peak_power:.3g} W")
        gear = "" if self.gear_ratio == 1.0 else f" through a {self.gear_ratio:.3g}:1 gearbox"
        head = {NOT_SIMULATED: "design (not verified on the nonlinear model): ",
                PASSED: "design verified: "}.get(self.verification,
                                                 f"DESIGN NOT VERIFIED ({self.verification}): ")
        return (f"{head}turn {np.degrees(self.rotation):.3g} deg in {self.duration:g} s: tail "
                f"{self.model.appendage_mass:.3g} kg (minimum {self.min_tail_mass:.3g} kg), motor "
                f"rated {self.rated_power:.3g} W{gear}, {self.no_load_speed:.3g} rad/s no-load, "
                f"{self.stall_torque:.3g} N m stall at the joint; {check}")


def design(rotation: float, duration: float, body_mass: float, body_inertia: float,
           length: float, hinge_offset: float = 0.0, q_min: float = -np.pi / 2,
           q_max: float = np.pi / 2, beta: float = 1.0, radius_of_gyration: float = 0.0,
           mass_margin: float = MASS_MARGIN, motor_no_load_speed: float | None = None,
           verify: bool = True, mass_max: float | None = None) -> DesignReport:
    """Size a tail and its motor to turn the body by ``rotation`` (rad) in ``duration`` (s).

    1. Tail mass: :func:`min_tail_mass` for the stroke ``[q_min, q_max]``, times
       ``mass_margin >= 1``; the cap ``mass_max`` (kg, default the body mass) holds for the
       tail with its margin: :class:`InfeasibleError` says so when the margin crosses it.
    2. The tail sweeps from the stroke end ``q_start`` to the ``q_end`` where eq. (7) gives
       the rotation; template anchor averaged over that sweep
       (:func:`~reorient.analysis.anchors.stroke_anchor`); motor from the optimal gearing
       (:func:`~reorient.analysis.template.required_power`,
       :func:`~reorient.analysis.template.optimal_no_load_speed`) at current limit ``beta``.
    3. Gearbox: reduction ``motor_no_load_speed / omega_m*`` if the motor's shaft no-load
       speed (rad/s) is given (:attr:`DesignReport.motor` is then the shaft-side motor behind
       it), else a joint-side motor.
    4. ``verify``: simulate the nonlinear tail (the planar tail paper, eq. (2)) from the stroke
       end, driven by the time-switched controller through the motor, with the stroke as
       terminal events (:meth:`DesignReport.maneuver`).

    Geometry arguments as in :func:`min_tail_mass`.
    """
    th = finite("rotation", rotation)
    tf = positive("duration", duration)
    beta = check_beta(beta)
    margin = in_interval("mass_margin", mass_margin, 1.0, np.inf, closed_hi=False)
    q_lo, q_hi = _check_stroke(q_min, q_max)
    cap = positive("body_mass", body_mass) if mass_max is None else positive("mass_max", mass_max)
    w_shaft = None if motor_no_load_speed is None else positive("motor_no_load_speed",
                                                                 motor_no_load_speed)
    if not isinstance(verify, bool | np.bool_):
        raise InvalidTypeError("verify", verify, "True or False")
    for name, value in (("body_inertia", body_inertia), ("length", length),
                        ("hinge_offset", hinge_offset), ("radius_of_gyration", radius_of_gyration)):
        real(name, value)  # one design: scalars (min_tail_mass would broadcast an array)
    m_min = float(min_tail_mass(th, body_mass, body_inertia, length, hinge_offset, q_lo, q_hi,
                                radius_of_gyration, mass_max=cap))
    if m_min * margin > cap:
        raise InfeasibleError(
            f"the lightest tail for the task is {m_min:.4g} kg; with mass_margin = {margin:g} it "
            f"is {m_min * margin:.4g} kg, above mass_max = {cap:g} kg: lower mass_margin to at "
            f"most {cap / m_min:.4g}, raise mass_max, or lengthen the tail")
    model = tail_model(m_min * margin, body_mass, body_inertia, length, hinge_offset,
                       radius_of_gyration)
    # the body turns against the tail (negative connection): +rotation sweeps q downward
    q_start, q_far = (q_hi, q_lo) if th > 0.0 else (q_lo, q_hi)
    blind = model.first_uncoupled_angle(q_start, q_far)
    reach = float(body_rotation(model, q_start, q_far if blind is None else blind)) - th
    if blind is not None and reach * th < 0.0:
        raise InfeasibleError(
            f"the tail's stroke from {q_start:.10g} rad passes q = {blind:.10g} rad, "
            "where M01(q) = 0 and it cannot move the body (the planar tail paper, eq. (11) is "
            "singular), before the body has turned by the rotation; narrow [q_min, q_max] or "
            "shorten the tail's hinge offset")
    if reach * th < 0.0:
        raise InfeasibleError(f"one sweep of the stroke from {q_start:.4g} to {q_far:.4g} rad turns "
                              f"the body by {reach + th:.6g} rad, short of {th:.6g} rad")
    q_end = float(brentq(lambda q: float(body_rotation(model, q_start, q)) - th, q_start,
                         q_far if blind is None else blind, xtol=1e-14))
    anc = stroke_anchor(model, q_start, q_end)
    xi, I_d = anc.xi, anc.effective_inertia
    given = {"rotation": rotation, "duration": duration}
    P = float(positive_result(finite_result(required_power(I_d, th, tf, xi, beta), **given), **given))
    w_m = float(optimal_no_load_speed(th, tf, xi, beta))
    p = plan(I_d, th, P, w_m, xi, beta)
    g = optimal_gearing(beta)
    peak_speed = g.rate_switch * p.gamma * abs(th) / xi
    motor = Motor.from_power(P, w_m, beta)
    if w_shaft is not None:
        if not math.isfinite(4.0 * P / w_shaft):
            raise InvalidParameterError("motor_no_load_speed", w_shaft, f"large enough that the "
                                        f"stall torque 4 P / motor_no_load_speed is finite (P = {P:.4g} W)")
        motor = Motor(4.0 * P / w_shaft, w_shaft, w_shaft / w_m, beta)
    nan = float("nan")
    report = DesignReport(th, tf, beta, model, m_min, q_start, q_end, q_lo, q_hi, xi, I_d, motor,
                          motor.torque_limit, peak_speed, p.t_switch, p.theta_switch,
                          p.kd_over_kp, p.t_halt, nan, nan, nan, nan)
    if not verify:
        return report
    traj = report.maneuver().check(
        "design: the check of the sized tail on the nonlinear model (design(..., verify=False) "
        "gives the sizing without it)")
    return dataclasses.replace(report, simulated_time=float(traj.t[-1]),
                               simulated_rotation=float(traj.final_state[0]),
                               simulated_stroke=float(traj.final_state[1] - q_start),
                               peak_power=motor_peaks(traj).peak_power,
                               verification=_verification(traj, report.direction))


def _verification(traj: Trajectory, direction: float) -> str:
    """:attr:`DesignReport.verification` of the run ``traj`` of :meth:`DesignReport.maneuver`."""
    if traj.status is Status.INACCURATE:
        return f"inaccurate run: {traj.message}"
    halt = body_at_rest(direction).name
    last = traj.events[-1].name if traj.events else None
    if traj.status is Status.EVENT and last == halt:
        return PASSED
    if traj.status is Status.EVENT:
        return f"{last} reached at t = {traj.t[-1]:.4g} s before the body halted"
    return f"the body did not halt within {traj.t[-1]:.4g} s"

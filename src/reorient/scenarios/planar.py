"""A planar body rotation in a given time by any planar body + appendage (scenario ``planar``).

The task of the planar tail paper (sec. 4): turn the body by ``rotation`` in ``duration`` from
rest at zero angular momentum. At ``h0 = 0`` the body angle is a function of the shape
(the planar tail paper, eq. (7)), so the task is a tail stroke ``q0 -> q1`` with
``body_rotation(model, q0, q1) = rotation`` (solved by Brent's method on eq. (7)). Controllers:

* ``"quintic"``: the feedback-linearising tail law (eq. (10), :class:`TailAngleController`)
  tracking a rest-to-rest quintic stroke, clipped to the motor's band when a motor is given
  (:class:`MotorLimited`);
* ``"plan"``: the minimum-copper-loss plan of :func:`reorient.plan.planar.minimum_energy` in
  exactly ``duration``, executed by :class:`~reorient.plan.track.PlanarTracker` (feedforward
  plus a joint PD of gains ``D(q0) kp`` and ``D(q0) kv``, eq. (9)'s inertia);
* ``"bang-bang"``: the motor template report's time-optimal law through the motor, full effort
  then full braking, switched when the body angle reaches the template's ``theta_s``
  (eq. (33), :class:`~reorient.control.switched.EventSwitchedBangBang`) for the template anchored
  on the stroke (:func:`template_plan`). It halts the body when the template says
  (``t_h <= duration``, else :class:`InfeasibleError`) and then rests; the body misses the
  target by the template's error on the nonlinear tail
  (:func:`reorient.scenarios.template_tail.nonlinear_tail_comparison`).

The plant is ``model`` with the motor's rotor on the body
(:meth:`~reorient.models.planar.PlanarTwoBody.with_rotor`: the rotor's momentum and reflected
inertia) and the model's joint stops (:attr:`~reorient.models.planar.PlanarTwoBody.limits`).
The stroke is sought within the stops: a rotation they make impossible is an
:class:`InfeasibleError` that gives the best rotation reachable from ``q0`` and over the whole
range between the stops (:func:`reachable_rotation`).

``validate=True`` runs the same controller in MuJoCo (:func:`reorient.sim.mujoco.planar_rollout`)
and reports the largest body-angle difference. :func:`planar_scenario` is the scenario
(runner + options) the scenario files use; it is not in the registry of :mod:`.registry`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import (
    bounded_fields,
    finite,
    in_interval,
    instance,
    nonnegative,
    positive,
    typed_fields,
)
from reorient.analysis.anchors import stroke_anchor
from reorient.analysis.holonomy import reachable_rotation, stroke_end
from reorient.analysis.template import TemplatePlan, plan
from reorient.analysis.template_sim import bang_bang
from reorient.control import MotorLimited, MotorUse, Quintic, TailAngleController, motor_peaks, motor_use
from reorient.errors import InfeasibleError, InvalidParameterError
from reorient.models.planar import MAX_ANGLE, PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.results import PrimaryError, Result
from reorient.scenarios.registry import register, step_count
from reorient.sim.core import Controller, Trajectory, simulate
from reorient.verdict import ROTATION_TOLERANCE, Verdict, planar_verdict

if TYPE_CHECKING:
    import pandas as pd

    from reorient.scenarios.registry import Scenario

#: the controllers a planar maneuver can use (module docstring)
CONTROLLERS = ("quintic", "plan", "bang-bang")


@dataclass(frozen=True)
class PlanarOptions:
    """A planar maneuver: ``model`` (default the planar tail paper's quadruped), its joint
    ``motor`` (None: ideal torque source; required by ``"plan"``), the body ``rotation`` (rad)
    in ``duration`` (s) from the tail angle ``q0`` (rad), the ``controller`` (one of
    :data:`CONTROLLERS`) with error-dynamics gains ``kp`` (1/s^2) and ``kv`` (1/s), simulated
    ``settle`` s past ``duration`` with RK4 steps ``dt`` (s); ``validate`` adds the MuJoCo run.
    ``tolerance`` (rad, > 0) is the body-angle error the task accepts at the end
    (:func:`reorient.verdict.planar_verdict`; default 1 deg)."""

    model: PlanarTwoBody = field(default_factory=machairas_quadruped)
    motor: Motor | None = None
    rotation: float = math.radians(10.0)
    duration: float = 0.3
    q0: float = 0.0
    controller: str = "quintic"
    kp: float = 400.0
    kv: float = 40.0
    settle: float = 0.05
    dt: float = 5e-4
    validate: bool = False
    tolerance: float = ROTATION_TOLERANCE

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        if not isinstance(self.model, PlanarTwoBody):
            raise InvalidParameterError("model", self.model, "a PlanarTwoBody")
        if self.motor is not None and not isinstance(self.motor, Motor):
            raise InvalidParameterError("motor", self.motor, "a reorient.Motor or None")
        if finite("rotation", self.rotation) == 0.0:
            raise InvalidParameterError("rotation", self.rotation, "nonzero")
        positive("duration", self.duration)
        finite("q0", self.q0)
        lim = self.model.limits
        if lim is not None and not lim[0] <= self.q0 <= lim[1]:
            raise InvalidParameterError("q0", self.q0, f"within the tail's stops [{lim[0]:.6g}, "
                                        f"{lim[1]:.6g}] rad (limits)")
        if self.controller not in CONTROLLERS:
            raise InvalidParameterError("controller", self.controller, f"one of {CONTROLLERS}")
        if self.controller in ("plan", "bang-bang") and self.motor is None:
            raise InvalidParameterError("motor", None, f"a Motor for controller {self.controller!r}")
        positive("kp", self.kp)
        positive("kv", self.kv)
        nonnegative("settle", self.settle)
        positive("dt", self.dt)
        if self.dt > self.duration:
            raise InvalidParameterError("dt", self.dt, f"<= duration = {self.duration:g} s")
        positive("tolerance", self.tolerance)


@dataclass(frozen=True)
class PlanarManeuver(Result):
    """A planar maneuver's run: the stroke planned, the trajectory, how close the body came and
    whether that did the task (:attr:`verdict`)."""

    options: PlanarOptions
    q_end: float
    """Tail angle the stroke was planned to end at (rad, eq. (7)); :attr:`q_reached` is where
    the run's tail ended."""
    trajectory: Trajectory
    final_error: float
    """``theta(end) - rotation`` (rad)."""
    peak_torque: float
    peak_speed: float
    peak_power: float
    """Largest mechanical power ``|tau q_dot|`` at the joint (W)."""
    mujoco_difference: float | None = None
    """Largest ``|theta - theta_MuJoCo|`` over the run (rad), if run."""

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("peak_torque", "peak_speed", "peak_power"),
                       finite=("q_end", "final_error"))
        if self.mujoco_difference is not None:
            bounded_fields(self, nonnegative=("mujoco_difference",))

    @property
    def q_reached(self) -> float:
        """The tail angle at the end of the run (rad): the stroke reached."""
        return float(self.trajectory.state("q")[-1])

    @property
    def verdict(self) -> Verdict:
        """Whether the body turned by the rotation within the tolerance and came to rest
        (:func:`reorient.verdict.planar_verdict`; the joint's stops, when the model has them)."""
        o = self.options
        return planar_verdict(self.trajectory, o.rotation, o.duration, o.tolerance, o.motor,
                              o.model.limits)

    @property
    def motor_use(self) -> MotorUse | None:
        """What the run asked of its motor, the electrical side and the energy included
        (:func:`reorient.control.motor_use`); None with an ideal torque source."""
        motor = self.options.motor
        return None if motor is None else motor_use(self.trajectory, motor)

    def motor_runs(self) -> dict[str, tuple[Trajectory, Motor, str, str, str]]:
        """The motor-driven joints for the report's ``motor_use`` figure: name -> (trajectory,
        motor, torque input, speed state, angle state)."""
        motor = self.options.motor
        return {} if motor is None else {"tail": (self.trajectory, motor, "tau", "q_dot", "q")}

    def primary_error(self) -> PrimaryError:
        """:attr:`final_error`, the body angle's at the end."""
        return PrimaryError("final body-angle error", (self.final_error,), "rad", ("body",),
                            attitude=True)

    def results_table(self) -> pd.DataFrame:
        """One row: :meth:`figures`."""
        import pandas as pd

        return pd.DataFrame([self.figures()])

    def mujoco_differences(self) -> dict[str, float]:
        """The MuJoCo replay's largest body-angle difference (rad), when replayed."""
        return {} if self.mujoco_difference is None else {"run": float(self.mujoco_difference)}

    def figures(self) -> dict[str, float]:
        """The run's figures (SI; names known to the report's units): the stroke planned and
        reached, the final error, the peaks and, with a motor, its energy and current."""
        out = {"q_end": self.q_end, "q_reached": self.q_reached, "final_error": self.final_error,
               "peak_torque": self.peak_torque, "peak_speed": self.peak_speed,
               "peak_mechanical_power": self.peak_power}
        use = self.motor_use
        if use is not None:
            out.update(use.figures())
        if self.mujoco_difference is not None:
            out["mujoco_difference"] = self.mujoco_difference
        return out

    def to_pandas(self) -> pd.DataFrame:
        """The trajectory's samples (``theta``, ``q``, rates, ``tau``) and, with a motor,
        ``mechanical_power`` (W) and, when its voltage is known, ``current`` (A),
        ``terminal_voltage``, ``back_emf`` (V), ``electrical_power`` and ``copper_loss`` (W)
        (:meth:`MotorUse.columns`)."""
        df = self.trajectory.to_pandas()
        use = self.motor_use
        if use is not None:
            for name, values in use.columns().items():
                df[name] = values
        return df

    def plot(self) -> Any:
        return self.trajectory.plot(["theta", "q"])

    def summary(self) -> str:
        """The verdict first (:attr:`verdict`), then what the run did: the body rotation and
        tail stroke reached (and the stroke planned), the peaks."""
        o = self.options
        turned = float(self.trajectory.state("theta")[-1])
        text = (f"planar {o.controller}: body turned {math.degrees(turned):.4g} deg of "
                f"{math.degrees(o.rotation):.4g} in {o.duration:g} s (+{o.settle:g} s settle) by a "
                f"tail stroke {math.degrees(o.q0):.4g} -> {math.degrees(self.q_reached):.4g} deg "
                f"reached ({math.degrees(self.q_end):.4g} deg planned); final error "
                f"{math.degrees(self.final_error):+.3g} deg; peak torque {self.peak_torque:.3g} N m, "
                f"speed {self.peak_speed:.3g} rad/s, mechanical power {self.peak_power:.3g} W")
        use = self.motor_use
        if use is not None:
            text += f"; {use.summary()}"
        if self.mujoco_difference is not None:
            text += f"; MuJoCo differs by {math.degrees(self.mujoco_difference):.3g} deg"
        return f"{self.verdict.line()}\n{text}"


def template_plan(model: PlanarTwoBody, motor: Motor, q0: float, q_end: float,
                  rotation: float) -> TemplatePlan:
    """The motor template report's switched manoeuvre (sec. I, eqs. (16), (33)) of ``motor`` on
    the template of the stroke ``q0 -> q_end`` (:func:`~reorient.analysis.anchors.stroke_anchor`:
    ``I_d``, ``xi``), for the body ``rotation`` (rad): the motor's rated power, its joint-side
    no-load speed and its current limit (:func:`reorient.analysis.template.plan`)."""
    instance("model", model, PlanarTwoBody)
    instance("motor", motor, Motor)
    q0 = in_interval("q0", q0, -MAX_ANGLE, MAX_ANGLE)
    q_end = in_interval("q_end", q_end, -MAX_ANGLE, MAX_ANGLE)
    rotation = finite("rotation", rotation)
    if q_end == q0:
        raise InvalidParameterError("q_end", q_end, f"!= q0 = {q0:g} (a stroke)")
    a = stroke_anchor(model.with_rotor(motor), q0, q_end)
    try:
        return plan(a.effective_inertia, rotation, motor.output_rated_power,
                    motor.output_no_load_speed, a.xi, motor.current_limit)
    except InvalidParameterError as exc:  # plan's angle is this rotation
        field = ", ".join("rotation" if f == "angle" else f for f in str(exc.field).split(", "))
        raise InvalidParameterError(field, exc.value, exc.bound) from None


def _controller(o: PlanarOptions, q_end: float) -> Controller:
    if o.controller == "bang-bang":
        p = template_plan(o.model, o.motor, o.q0, q_end, o.rotation)  # type: ignore[arg-type]
        if p.t_halt > o.duration:
            raise InfeasibleError(f"the motor's bang-bang turns the body {math.degrees(o.rotation):.4g} "
                                  f"deg in {p.t_halt:.4g} s by the template, over the duration of "
                                  f"{o.duration:g} s: a stronger motor, a longer duration, or "
                                  "another controller")
        return bang_bang(o.motor, theta_switch=p.theta_switch,  # type: ignore[arg-type]
                         direction=math.copysign(1.0, o.rotation))
    if o.controller == "plan":
        from reorient.plan.planar import minimum_energy
        from reorient.plan.track import PlanarTracker

        plan = minimum_energy(o.model, o.rotation, o.motor, o.duration, q0=o.q0,  # type: ignore[arg-type]
                              q_limits=o.model.limits)
        if not plan.feasible:
            raise InfeasibleError(f"no plan turns the body {math.degrees(o.rotation):.4g} deg in "
                                  f"{o.duration:g} s within the motor's band: {plan.summary()}")
        D, _, _ = o.model.reduced_tail_dynamics(o.q0, 0.0, 0.0)  # eq. (9) inertia at the start
        return PlanarTracker(plan, o.motor, float(D) * o.kp, float(D) * o.kv)  # type: ignore[arg-type]
    law = TailAngleController(o.model, Quintic.rest_to_rest(o.duration, o.q0, q_end), kp=o.kp, kv=o.kv)
    return law if o.motor is None else MotorLimited(law, o.motor)


def planar_steps(o: PlanarOptions) -> int:
    """Integrator steps of the maneuver: ``duration + settle`` at ``dt``."""
    longer = "settle" if o.settle > o.duration else "duration"
    return step_count(longer, getattr(o, longer), o.duration + o.settle, o.dt)


#: the planar scenario's file keys (:data:`~reorient.scenarios.registry.Schema`)
PLANAR_KEYS = {
    "task": {"rotation_deg": ("rotation", "deg"), "duration": ("duration", "float"),
             "q0_deg": ("q0", "deg"), "tolerance_deg": ("tolerance", "deg")},
    "controller": {"kp": ("kp", "float"), "kv": ("kv", "float")},
    "simulation": {"dt": ("dt", "float"), "settle": ("settle", "float")},
}


@register("planar", PlanarOptions, "a planar body + appendage turns its body by a given angle in "
          "a given time (the planar tail paper, sec. 4)", steps=planar_steps, schema=PLANAR_KEYS,
          controllers=CONTROLLERS, angles=("rotation", "q0"), robots=("planar",))
def run_planar(o: PlanarOptions) -> PlanarManeuver:
    """Simulate the maneuver ``o`` describes (module docstring)."""
    instance("o", o, PlanarOptions)
    model = o.model.with_rotor(o.motor)
    if model.limits is not None and o.motor is not None:  # the stops hold the motor's stall torque
        model = model.with_limits(model.limits, o.motor.output_stall_torque)
    o = dataclasses.replace(o, model=model)
    q_end = stroke_end(o.model, o.q0, o.rotation)
    ctrl = _controller(o, q_end)
    x0 = np.array([0.0, o.q0, 0.0, 0.0])
    t_final = o.duration + o.settle
    # the controller sampled and held every step, as MuJoCo applies it (the same schedule)
    traj = simulate(o.model, ctrl, x0, t_final, dt=o.dt, control_period=o.dt).check("planar maneuver")
    peaks = motor_peaks(traj)
    diff = None
    if o.validate:
        from reorient.sim.loop import drive
        from reorient.sim.mujoco import planar_engine

        # the replay checked as the run is: a MuJoCo run that failed is an error, not a number
        mj = drive(planar_engine(o.model, o.dt), _controller(o, q_end), x0, t_final,
                   o.dt).check("MuJoCo replay of the planar maneuver")
        diff = float(np.max(np.abs(mj.x[:, 0] - traj.x[:, 0])))
    return PlanarManeuver(o, q_end, traj, float(traj.x[-1, 0] - o.rotation), peaks.peak_torque,
                          peaks.peak_speed, peaks.peak_power, diff)


def planar_scenario() -> Scenario[PlanarOptions]:
    """The registered ``planar`` scenario (:func:`reorient.scenarios.registry.scenario`)."""
    from reorient.scenarios.registry import scenario

    return scenario("planar")


__all__ = ["CONTROLLERS", "PlanarManeuver", "PlanarOptions", "planar_scenario", "reachable_rotation",
           "run_planar", "stroke_end", "template_plan"]

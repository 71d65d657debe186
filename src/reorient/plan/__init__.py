"""Trajectory optimisation of reorientation manoeuvres: minimum time and minimum energy
(copper losses) under the motor torque-speed bands, joint stops and rate limits, by
Hermite-Simpson direct collocation with CasADi and IPOPT (:mod:`reorient.plan.collocation`).

* :func:`minimum_time`, :func:`minimum_energy`: a planar body + appendage
  (:class:`~reorient.models.planar.PlanarTwoBody`), :mod:`reorient.plan.planar`.
* :func:`resimulate`: the plan re-run on a fine grid through the motor, and its constraints
  checked between the collocation points (:mod:`reorient.plan.check`).
* :func:`shape_change`, :func:`shape_energy`: any tree (:class:`~reorient.robot.spec.RobotSpec`)
  turned by its appendages at zero or nonzero angular momentum (``h0``), minimum time or
  minimum copper losses in a given duration, under its motors' bands, joint ranges and rate
  limits; an unreachable goal gives the closest approach flagged infeasible with the binding
  limits (:mod:`reorient.plan.spatial`).
* :mod:`reorient.plan.kinematic`: the kinematic landing planner fast enough to re-plan in
  flight (a B-spline shape, the attitude through the conserved momentum, limited-memory
  IPOPT), which the plan-and-track fall controller uses
  (:class:`reorient.control.landing.PlanController`).
* :class:`PlanarTracker`, :class:`PlanReference`: a plan executed with a joint PD through the
  motor, or as the attitude reference of the n-group QP controller.
"""

from reorient.plan.check import PlanCheck, resimulate
from reorient.plan.planar import minimum_energy, minimum_time
from reorient.plan.result import Plan, SolverStats
from reorient.plan.spatial import shape_change, shape_cycles, shape_energy
from reorient.plan.track import PlanarTracker, PlanReference

__all__ = ["Plan", "PlanCheck", "PlanReference", "PlanarTracker", "SolverStats", "minimum_energy",
           "minimum_time", "resimulate", "shape_change", "shape_cycles", "shape_energy"]

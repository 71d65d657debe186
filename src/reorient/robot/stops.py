"""Which joints of a robot description get compliant stops, and the torque each stop holds:
the description read here (:mod:`reorient.robot` builds models), so the stops' physics
(:mod:`reorient.models.stops`) never reads a :class:`~reorient.robot.spec.RobotSpec`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

from reorient.models.stops import STOP_DAMPING_RATIO, STOP_FREQUENCY, JointStops
from reorient.robot.parts import check_spec

if TYPE_CHECKING:
    from reorient.robot.spec import RobotSpec


def spec_limits(spec: RobotSpec) -> dict[str, tuple[float, float]]:
    """``{joint: (lower, upper)}`` of the plant's joints of ``spec`` with finite limits (its
    revolute and prismatic joints, and those whose mimic followers have limits:
    :meth:`~reorient.robot.spec.RobotSpec.plant_limits`), in
    :attr:`~reorient.robot.spec.RobotSpec.plant_joints` order: the joints that get stops in
    the plant and in the MJCF."""
    check_spec(spec)
    return {name: (lo, hi) for name, (lo, hi) in spec.plant_limits().items()
            if math.isfinite(lo) and math.isfinite(hi)}


def joint_torques(spec: RobotSpec) -> dict[str, float]:
    """``{joint: largest drive torque}`` (N m or N) of each of the plant's joints of ``spec``
    (:attr:`~reorient.robot.spec.RobotSpec.plant_groups`): its group's motor's stall torque at
    the output (:attr:`~reorient.motor.Motor.output_stall_torque`, the gearbox's included)
    through the servo's split ``tau_k = r_k tau / sum r^2`` (the least-norm joint torques
    giving the coordinate ``tau``), ``|r_k| tau_s / sum r^2``; without a motor, the joint's URDF
    effort when known; neither: absent."""
    check_spec(spec)
    out = {}
    for g in spec.plant_groups:
        norm = math.fsum(r * r for r in g.ratios)
        for name, r in zip(g.joints, g.ratios, strict=True):
            if g.motor is not None:
                out[name] = abs(r) * g.motor.output_stall_torque / norm
            elif math.isfinite(spec.joint(name).effort):
                out[name] = spec.joint(name).effort
    return out


def joint_stops(spec: RobotSpec, stiffness: float | Mapping[str, float] | None = None,
                damping_ratio: float = STOP_DAMPING_RATIO,
                frequency: float = STOP_FREQUENCY) -> JointStops:
    """``spec.plant()`` with stops at the limits of its revolute and prismatic driven
    joints (:func:`spec_limits`), holding its motors (:func:`joint_torques`)."""
    check_spec(spec)
    return JointStops(spec.plant(), spec_limits(spec), stiffness, damping_ratio, frequency,
                      joint_torques(spec))


__all__ = ["joint_stops", "joint_torques", "spec_limits"]

"""Pinocchio models of a robot description: the model, the reduced attitude model, the plant.

:func:`pinocchio_model` reads :meth:`RobotSpec.to_urdf` (links named apart from the joints,
:func:`reorient.robot.urdf.pinocchio_link_names`) with a free-flyer root
(``pinocchio.JointModelFreeFlyer``), locks the held joints at their values
(``pinocchio.buildReducedModel``) and turns gravity off, so its joints are the driven joints
in the description's order. :func:`reduced` is
:class:`~reorient.models.multibody.ReducedMultibody` on that model over the appendage groups:
joint ``k`` of a group at ``q_k = ratio_k phi + offset_k``, so ``B = A_G[3:6, joints] S`` with
``S[k] = ratio_k`` (the hybrid robot appendix, eq. 11), with each group's motor, the range of its
coordinate within its joints' limits and its speed within their velocity limits and its motor's
no-load speed. :func:`plant` is
:class:`~reorient.models.multibody.FloatingBaseDynamics` on the same model.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from reorient.models.multibody import FloatingBaseDynamics, ReducedMultibody
from reorient.robot import urdf
from reorient.robot.parts import AppendageGroup, Joint, check_spec

if TYPE_CHECKING:
    from reorient.robot.spec import RobotSpec


def _velocity_index(model: pin.Model, joint: str) -> int:
    return int(model.joints[model.getJointId(joint)].idx_v)


def pinocchio_model(spec: RobotSpec) -> pin.Model:
    """Free-flyer model of ``spec`` with its held joints locked at their values, no gravity."""
    check_spec(spec)
    full = pin.buildModelFromXML(urdf.write_urdf(spec, pinocchio=True), pin.JointModelFreeFlyer())
    step = np.zeros(full.nv)
    for name, value in spec.held.items():  # type: ignore[union-attr]
        step[_velocity_index(full, name)] = value
    # integrating from the neutral configuration writes each joint's value in its own
    # coordinates (an angle, or (cos, sin) for a continuous joint)
    q = pin.integrate(full, pin.neutral(full), step)
    model = pin.buildReducedModel(full, [full.getJointId(n) for n in spec.held], q)
    model.gravity = pin.Motion.Zero()
    return model


def reduced(spec: RobotSpec) -> ReducedMultibody:
    """The reduced attitude model over ``spec``'s appendage groups (names, ratios, offsets)."""
    check_spec(spec)
    groups = spec.appendages
    joints = {j.name: j for j in spec.joints}
    return ReducedMultibody(pinocchio_model(spec), [g.joints for g in groups],
                            ratios=[g.ratios for g in groups], offsets=[g.offsets for g in groups],
                            names=[g.name for g in groups], motors=[g.motor for g in groups],
                            coordinate_limits=[g.coordinate_range(joints) for g in groups],
                            rate_limits=[_rate_limit(g, joints) for g in groups])


def _rate_limit(group: AppendageGroup, joints: Mapping[str, Joint]) -> float:
    """Largest ``|phi_dot|`` of a group: within its joints' velocity limits and its motor's
    no-load speed (the motor gives no torque beyond it; the only bound when the joints'
    velocities are URDF placeholders)."""
    speed = group.coordinate_speed(joints)
    return speed if group.motor is None else min(speed, group.motor.no_load_speed)


def plant(spec: RobotSpec) -> FloatingBaseDynamics:
    """Forward dynamics of ``spec`` about its CoM (Pinocchio), one DOF per driven joint that
    mimics none (:attr:`RobotSpec.plant_joints`), its followers held on it."""
    check_spec(spec)
    return FloatingBaseDynamics(pinocchio_model(spec), spec.followers)

"""One robot description (:class:`RobotSpec`) that flows through every stage.

A robot is described once, by a builder or from a URDF (:meth:`RobotSpec.from_urdf`), and
written for each engine from there: :meth:`RobotSpec.to_urdf` (Pinocchio),
:meth:`RobotSpec.to_mjcf` (MuJoCo), :meth:`RobotSpec.reduced` (the reduced attitude model)
and :meth:`RobotSpec.plant` (the forward dynamics about the CoM).
"""

from reorient.robot.bodies import DescriptionWarning, RigidBody, UnphysicalBodyError, rigid_bodies
from reorient.robot.mjcf import INERTIA_FLOOR, ROOT_JOINT
from reorient.robot.parts import JOINT_TYPES, AppendageGroup, Joint, Link, Mimic
from reorient.robot.spec import RobotSpec, pinocchio_order
from reorient.robot.urdf import FixedBaseError

__all__ = [
    "INERTIA_FLOOR",
    "JOINT_TYPES",
    "ROOT_JOINT",
    "AppendageGroup",
    "DescriptionWarning",
    "FixedBaseError",
    "Joint",
    "Link",
    "Mimic",
    "RigidBody",
    "RobotSpec",
    "UnphysicalBodyError",
    "pinocchio_order",
    "rigid_bodies",
]

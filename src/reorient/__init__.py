"""reorient: inertial reorientation of robots by tails, reaction wheels and limbs.

The front door re-exports the public names; it computes nothing.
"""

from reorient.errors import (
    InfeasibleError,
    InvalidParameterError,
    NotApplicableError,
    ReorientError,
    SingularityError,
    UnrealizableError,
)
from reorient.motor import Motor
from reorient.sim.core import Event, Status, Trajectory, joint_limit, simulate

__all__ = [
    "Event",
    "InfeasibleError",
    "InvalidParameterError",
    "Motor",
    "NotApplicableError",
    "ReorientError",
    "SingularityError",
    "Status",
    "Trajectory",
    "UnrealizableError",
    "joint_limit",
    "simulate",
]

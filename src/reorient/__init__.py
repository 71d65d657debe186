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
from reorient.models.biped import BipedParams, WheeledBipedSagittal
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.models.limbs import LimbAssemblage
from reorient.models.planar import DimensionlessTail, PlanarTwoBody
from reorient.motor import Motor
from reorient.sim.core import Event, Status, Trajectory, joint_limit, simulate

__all__ = [
    "BipedParams",
    "DimensionlessTail",
    "Event",
    "HybridParams",
    "HybridTailWheel",
    "InfeasibleError",
    "InvalidParameterError",
    "LimbAssemblage",
    "Motor",
    "NotApplicableError",
    "PlanarTwoBody",
    "ReorientError",
    "SingularityError",
    "Status",
    "Trajectory",
    "UnrealizableError",
    "WheeledBipedSagittal",
    "joint_limit",
    "simulate",
]

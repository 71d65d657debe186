"""reorient: inertial reorientation of robots by tails, reaction wheels and limbs.

The front door re-exports the public names; it computes nothing. Importing it loads only the
error classes: every other name is imported on first use (PEP 562 module ``__getattr__``), so
``import reorient`` stays fast and never loads MuJoCo, Pinocchio, numba, matplotlib or scipy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from reorient.errors import (
    InfeasibleError,
    InvalidParameterError,
    NotApplicableError,
    ReorientError,
    SingularityError,
    UnrealizableError,
)

if TYPE_CHECKING:
    from reorient.models.biped import BipedParams, WheeledBipedSagittal
    from reorient.models.hybrid import HybridParams, HybridTailWheel
    from reorient.models.limbs import LimbAssemblage
    from reorient.models.planar import DimensionlessTail, PlanarTwoBody
    from reorient.motor import Motor
    from reorient.sim.core import Event, Status, Trajectory, joint_limit, simulate

#: public name -> the module it is imported from on first use
_LAZY: dict[str, str] = {
    "BipedParams": "reorient.models.biped",
    "WheeledBipedSagittal": "reorient.models.biped",
    "HybridParams": "reorient.models.hybrid",
    "HybridTailWheel": "reorient.models.hybrid",
    "LimbAssemblage": "reorient.models.limbs",
    "DimensionlessTail": "reorient.models.planar",
    "PlanarTwoBody": "reorient.models.planar",
    "Motor": "reorient.motor",
    "Event": "reorient.sim.core",
    "Status": "reorient.sim.core",
    "Trajectory": "reorient.sim.core",
    "joint_limit": "reorient.sim.core",
    "simulate": "reorient.sim.core",
}


def __getattr__(name: str) -> Any:
    """Import a public name on first access and keep it in the module namespace."""
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'reorient' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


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

"""reorient: inertial reorientation of robots by tails, reaction wheels and limbs.

The front door re-exports the public names; it computes nothing. Importing it loads only the
error classes (every class of :mod:`reorient.errors`): every other name is imported on first
use (PEP 562 module ``__getattr__``), so ``import reorient`` stays fast and never loads MuJoCo,
Pinocchio, numba, matplotlib or scipy. The hubs a first script reaches for are here:
:class:`RobotSpec` (one robot description), :func:`falling` and :func:`run` (the scenarios),
:func:`design` (sizing), :class:`ReorientationQP` (the 3-D controller), :func:`rollout_batch`
(compiled rollouts), :func:`simulate` and the models.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from reorient import errors as _errors
from reorient.errors import (
    DriftError,
    InfeasibleError,
    InvalidParameterError,
    InvalidTypeError,
    NotApplicableError,
    ReorientError,
    SimulationFailedError,
    SingularityError,
    SolverError,
    UnknownNameError,
    UnrealizableError,
)

#: every error class of :mod:`reorient.errors` (new ones are exported as they are added)
_ERRORS: dict[str, type[ReorientError]] = {
    name: value for name, value in vars(_errors).items()
    if isinstance(value, type) and issubclass(value, ReorientError)}
globals().update(_ERRORS)

if TYPE_CHECKING:
    from reorient.control.qp import ReorientationQP
    from reorient.design.sizing import design
    from reorient.models.biped import BipedParams, WheeledBipedSagittal
    from reorient.models.hybrid import HybridParams, HybridTailWheel
    from reorient.models.limbs import LimbAssemblage
    from reorient.models.planar import DimensionlessTail, PlanarTwoBody
    from reorient.motor import Motor
    from reorient.robot.spec import RobotSpec
    from reorient.scenarios.fall import falling
    from reorient.scenarios.registry import run
    from reorient.sim.batch import rollout_batch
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
    "RobotSpec": "reorient.robot.spec",
    "falling": "reorient.scenarios.fall",
    "run": "reorient.scenarios.registry",
    "design": "reorient.design.sizing",
    "ReorientationQP": "reorient.control.qp",
    "rollout_batch": "reorient.sim.batch",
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
    "DriftError",
    "Event",
    "HybridParams",
    "HybridTailWheel",
    "InfeasibleError",
    "InvalidParameterError",
    "InvalidTypeError",
    "LimbAssemblage",
    "Motor",
    "NotApplicableError",
    "PlanarTwoBody",
    "ReorientError",
    "ReorientationQP",
    "RobotSpec",
    "SimulationFailedError",
    "SingularityError",
    "SolverError",
    "Status",
    "Trajectory",
    "UnknownNameError",
    "UnrealizableError",
    "WheeledBipedSagittal",
    "design",
    "falling",
    "joint_limit",
    "rollout_batch",
    "run",
    "simulate",
]
__all__ += sorted(set(_ERRORS) - set(__all__))  # an error class added to reorient.errors

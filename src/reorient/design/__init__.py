"""Sizing an appendage and its motor from a task; parameter sweeps.

The package is callable as :func:`~reorient.design.sizing.design`: ``reorient.design`` names
both this package (bound on the top-level package when it is imported) and the front door's
hub, and ``reorient.design(rotation, duration, ...)`` sizes a tail whichever was reached first.
"""

import sys
import types
from typing import Any

from reorient.design.compare import AppendageComparison, compare_appendages, quadruped_appendages
from reorient.design.gearing import GearingStudy, gearing
from reorient.design.sizing import (
    DesignReport,
    design,
    max_rejectable_rate,
    max_rejectable_rate_with_motor,
    min_tail_mass,
    stroke_rotation,
    tail_model,
)


class _CallableModule(types.ModuleType):
    """This package, called: :func:`~reorient.design.sizing.design`."""

    def __call__(self, *args: Any, **kwargs: Any) -> DesignReport:
        return design(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

__all__ = ["AppendageComparison", "DesignReport", "GearingStudy", "compare_appendages", "design", "gearing",
           "max_rejectable_rate", "max_rejectable_rate_with_motor", "min_tail_mass",
           "quadruped_appendages", "stroke_rotation", "tail_model"]

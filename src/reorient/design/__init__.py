"""Sizing an appendage and its motor from a task; parameter sweeps."""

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

__all__ = ["AppendageComparison", "DesignReport", "GearingStudy", "compare_appendages", "design", "gearing",
           "max_rejectable_rate", "max_rejectable_rate_with_motor", "min_tail_mass",
           "quadruped_appendages", "stroke_rotation", "tail_model"]

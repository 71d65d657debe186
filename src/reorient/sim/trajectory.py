"""Re-export of :mod:`reorient.trajectory` (the run contracts moved below ``control`` and
``sim``); import from there."""

from reorient.trajectory import (
    DRIFT_FLOOR,
    DRIFT_SAFETY,
    DRIFT_TOL,
    SCALE_SAMPLES,
    Controller,
    EventRecord,
    Status,
    Trajectory,
    drift_text,
    momentum_scale,
    relative_drift,
    step_for_drift,
    velocity_columns,
)

__all__ = [
    "DRIFT_FLOOR",
    "DRIFT_SAFETY",
    "DRIFT_TOL",
    "SCALE_SAMPLES",
    "Controller",
    "EventRecord",
    "Status",
    "Trajectory",
    "drift_text",
    "momentum_scale",
    "relative_drift",
    "step_for_drift",
    "velocity_columns",
]

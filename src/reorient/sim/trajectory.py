"""Re-export of :mod:`reorient.trajectory` (the run contracts moved below ``control`` and
``sim``); import from there."""

from reorient.trajectory import (
    DRIFT_FLOOR,
    DRIFT_SAFETY,
    DRIFT_TOL,
    Controller,
    EventRecord,
    Status,
    Trajectory,
    drift_text,
    relative_drift,
    step_for_drift,
)

__all__ = ["DRIFT_FLOOR", "DRIFT_SAFETY", "DRIFT_TOL", "Controller", "EventRecord", "Status", "Trajectory",
           "drift_text", "relative_drift", "step_for_drift"]

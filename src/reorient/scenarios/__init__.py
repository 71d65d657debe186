"""Built-in scenarios and the functions that run them."""

from reorient.scenarios.fall import FallResult, FallRun, FallSetup, fall_setup, falling

__all__ = ["FallResult", "FallRun", "FallSetup", "fall_setup", "falling"]

"""Built-in scenarios and the functions that run them."""

from reorient.scenarios.fall import FallResult, FallRun, falling

__all__ = ["FallResult", "FallRun", "falling"]

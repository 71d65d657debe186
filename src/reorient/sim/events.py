"""Re-export of :mod:`reorient.events` (events moved below ``control`` and ``sim``); import
from there."""

from reorient.events import EVENT_BRACKET, EVENT_ITERATIONS, Event, check_initial, crossings, joint_limit

__all__ = ["EVENT_BRACKET", "EVENT_ITERATIONS", "Event", "check_initial", "crossings", "joint_limit"]

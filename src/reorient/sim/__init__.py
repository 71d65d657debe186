"""Integration, events and rollouts."""

from reorient.sim.core import Event, EventRecord, Status, Trajectory, joint_limit, simulate

__all__ = ["Event", "EventRecord", "Status", "Trajectory", "joint_limit", "simulate"]

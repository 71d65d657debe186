"""Sizing an appendage and its motor from a task; parameter sweeps."""

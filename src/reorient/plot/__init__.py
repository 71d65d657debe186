"""Figures. This package is the only place that imports matplotlib; one module per topic."""

from reorient.plot.trajectory import plot_trajectory, save

__all__ = ["plot_trajectory", "save"]

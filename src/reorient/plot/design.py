"""Design figures: a sized motor's torque-speed band with the manoeuvre's demand, and the
cross-appendage comparison."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np


def plot_design(report: Any, ax: Any = None) -> Any:
    """The designed motor's joint-side torque-speed band (:meth:`Motor.torque_bounds`) with
    the manoeuvre's peak torque and peak speed marked; returns the axes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 3.5))
    motor = report.motor
    speed = np.linspace(0.0, motor.output_no_load_speed, 200)
    _, upper = motor.torque_bounds(speed)
    ax.plot(speed, upper, label="motor band (joint side)")
    ax.axhline(report.peak_torque, ls="--", color="k", lw=1, label="peak torque used")
    ax.axvline(report.peak_speed, ls=":", color="k", lw=1, label="peak speed (template)")
    ax.set_xlabel("joint speed (rad/s)")
    ax.set_ylabel("torque (N m)")
    ax.set_title(f"tail {report.model.appendage_mass:.3g} kg, motor {report.peak_power:.3g} W")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.figure.tight_layout()
    return ax


def plot_appendage_comparison(comparison: Any, axes: Any = None) -> Any:
    """Peak power each appendage needs for the task, and its fastest turn at the common power
    budget, as bars; returns the axes."""
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    names = [r.name.replace("_", "\n") for r in comparison.rows]
    axes[0].bar(names, [r.peak_power for r in comparison.rows])
    axes[0].set_ylabel("peak power (W)")
    axes[1].bar(names, [r.time_at_budget for r in comparison.rows])
    axes[1].set_ylabel(f"time at {comparison.power_budget:.3g} W (s)")
    for ax in axes:
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].figure.suptitle(f"turn {np.degrees(comparison.rotation):.3g} deg in "
                            f"{comparison.duration:g} s")
    axes[0].figure.tight_layout()
    return axes

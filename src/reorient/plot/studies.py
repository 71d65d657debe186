"""Figures of the five simulation studies of the planar tail paper (sec. 5; panels as in the
captions of its Figs. 1-5).

(a) body angle, (b) tail angle, (c) motor torque, (d) motor speed, (e) torque-speed
plane, (f) motor power ``tau q_dot``, one curve per variant.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from reorient.control import motor_power


def plot_study(result: Any) -> Any:
    """Six-panel figure of a :class:`reorient.scenarios.studies.StudyResult`; returns the figure."""
    spec = result.spec
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    (a, b, c), (d, e, f) = axes
    for value, traj in zip(spec.values, result.runs, strict=True):
        label = f"{spec.parameter} = {value:g} {spec.unit}"
        tau = traj.u[:, 0]
        speed = traj.state("q_dot")
        a.plot(traj.t, np.degrees(traj.state("theta")), label=label, lw=2)
        b.plot(traj.t, np.degrees(traj.state("q")))
        c.plot(traj.t, tau)
        d.plot(traj.t, speed)
        e.plot(speed, tau)
        f.plot(traj.t, motor_power(traj))
    panels = [(a, "(a) body angle", "time (s)", "body angle θ (deg)"),
              (b, "(b) tail angle", "time (s)", "tail angle q (deg)"),
              (c, "(c) motor torque", "time (s)", "torque τ (N m)"),
              (d, "(d) motor speed", "time (s)", "tail speed q̇ (rad/s)"),
              (e, "(e) torque-speed", "tail speed q̇ (rad/s)", "torque τ (N m)"),
              (f, "(f) motor power", "time (s)", "power τ q̇ (W)")]
    for ax, title, xl, yl in panels:
        ax.set_title(title)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(True, alpha=0.3)
    a.legend(fontsize=7, loc="best")
    fig.suptitle(f"planar tail paper, study {spec.number}: {spec.caption}")
    return fig

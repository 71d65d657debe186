"""Figures of the hybrid tail + wheel robot's fall (:func:`reorient.scenarios.falling`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

_STYLES = {"tail": "--", "wheels": ":", "hybrid": "-"}


def plot_fall(result: Any) -> Any:
    """Attitude, appendage angles and rates, and motor torques of every configuration of a
    :class:`~reorient.scenarios.fall.FallResult`, with the tail stops and touchdown marked.

    Returns the figure (2 x 3 axes); save it with :func:`reorient.plot.trajectory.save`.
    """
    fig = plot_fall_runs(result.runs, result.params.tail_limits, result.flight_time)
    fig.suptitle(f"fall from {result.height:g} m (t_f = {result.flight_time:.3f} s): "
                 "tail only (--), wheels only (:), hybrid (-)", fontsize=11)
    return fig


def plot_fall_runs(runs: Sequence[Any], tail_limits: tuple[float, float] | None = None,
                   touchdown: float | None = None) -> Any:
    """The panels of :func:`plot_fall` for ``runs`` (:class:`~reorient.scenarios.fall.FallRun`);
    ``tail_limits`` (rad) and the ``touchdown`` time (s) are drawn when given."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    (ax_rp, ax_yaw, ax_tail), (ax_tail_rate, ax_wheel_rate, ax_tau) = axes
    for run in runs:
        ls = _STYLES.get(run.name, "-")
        traj = run.trajectory
        t = traj.t
        yaw, pitch, roll = np.degrees(run.theta).T
        ax_rp.plot(t, roll, ls, color="C0", label=f"roll, {run.name}")
        ax_rp.plot(t, pitch, ls, color="C1", label=f"pitch, {run.name}")
        ax_yaw.plot(t, yaw, ls, color="C2", label=run.name)
        ax_tail.plot(t, np.degrees(traj.state("tail")), ls, color="C3", label=run.name)
        ax_tail_rate.plot(t, traj.state("tail_dot"), ls, color="C3", label=run.name)
        ax_wheel_rate.plot(t, traj.state("wheel_1_dot"), ls, color="C4", label=run.name)
        ax_tau.plot(t, traj.u[:, traj.input_names.index("tau_tail")], ls, color="C3",
                    label=f"tail, {run.name}")
        ax_tau.plot(t, traj.u[:, traj.input_names.index("tau_wheel_1")], ls, color="C4",
                    label=f"one wheel, {run.name}")
    for v in np.degrees(tail_limits) if tail_limits is not None else ():
        ax_tail.axhline(v, color="k", lw=0.8, alpha=0.5)
    labels = [("roll and pitch (deg)", ax_rp), ("yaw (deg)", ax_yaw),
              ("tail angle (deg), stops in black", ax_tail), ("tail rate (rad/s)", ax_tail_rate),
              ("wheel rate (rad/s)", ax_wheel_rate), ("motor torque (N m)", ax_tau)]
    for text, ax in labels:
        ax.set_title(text, fontsize=10)
        ax.grid(True, alpha=0.3)
        if touchdown is not None:
            ax.axvline(touchdown, color="k", lw=0.8, alpha=0.4)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    ax_rp.legend(fontsize=7, ncol=2)
    ax_tau.legend(fontsize=7, ncol=2)
    ax_yaw.legend(fontsize=7)
    return fig

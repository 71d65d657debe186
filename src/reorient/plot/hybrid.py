"""Figures of a robot's fall (:func:`reorient.scenarios.falling`): attitude, appendages, torques."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

#: line style per configuration name (others: solid); colour per appendage group
_STYLES = {"tail": "--", "wheels": ":", "hybrid": "-", "all": "-"}


def plot_fall(result: Any) -> Any:
    """Attitude, appendage angles and rates, and motor torques of every configuration of a
    :class:`~reorient.scenarios.fall.FallResult`, with the stops and touchdown marked.

    Returns the figure (2 x 3 axes); save it with :func:`reorient.plot.trajectory.save`.
    """
    limits = dict(zip(result.robot.appendage_names, _limits(result), strict=True))
    fig = plot_fall_runs(result.runs, limits, result.flight_time)
    fig.suptitle(f"{result.robot.name} dropped from {result.height:g} m "
                 f"(t_f = {result.flight_time:.3f} s)", fontsize=11)
    return fig


def _limits(result: Any) -> list[tuple[float, float]]:
    joints = {j.name: j for j in result.robot.joints}
    return [g.coordinate_range(joints) for g in result.robot.appendages]


def plot_fall_runs(runs: Sequence[Any], limits: dict[str, tuple[float, float]] | None = None,
                   touchdown: float | None = None) -> Any:
    """The panels of :func:`plot_fall` for ``runs`` (:class:`~reorient.scenarios.fall.FallRun`);
    the groups' ``limits`` (rad) and the ``touchdown`` time (s) are drawn when given. Colour
    is the appendage group, line style the configuration (legends say which). Each group is
    drawn by its first joint (one motor of a coupled group); when some groups have stops, the
    angle panel shows only those (a free wheel's angle would dwarf them)."""
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    (ax_rp, ax_yaw, ax_angle), (ax_rate, ax_drift, ax_tau) = axes
    limited = {g for g, (lo, hi) in (limits or {}).items() if np.isfinite(lo) or np.isfinite(hi)}
    groups: list[str] = []
    styles: dict[str, str] = {}
    for k, run in enumerate(runs):
        ls = _STYLES.get(run.name, ("-", "--", ":", "-.")[k % 4])
        styles[run.name] = ls
        traj = run.trajectory
        t = traj.t
        yaw, pitch, roll = np.degrees(run.theta).T
        ax_rp.plot(t, roll, ls, color="C0")
        ax_rp.plot(t, pitch, ls, color="C1")
        ax_yaw.plot(t, yaw, ls, color="C2")
        h = np.asarray(traj.momentum).reshape(len(t), -1)
        ax_drift.plot(t, np.linalg.norm(h - h[0], axis=1), ls, color="k")
        for g in run.peak_torque:
            if g not in groups:
                groups.append(g)
            c = f"C{3 + groups.index(g) % 7}"
            joint = run.joints[g][0]
            if not limited or g in limited:
                ax_angle.plot(t, np.degrees(traj.state(joint)), ls, color=c)
            ax_rate.plot(t, traj.state(f"{joint}_dot"), ls, color=c)
            ax_tau.plot(t, traj.u[:, traj.input_names.index(f"tau_{joint}")], ls, color=c)
    for g, (lo, hi) in (limits or {}).items():
        if g in groups:
            c = f"C{3 + groups.index(g) % 7}"
            for v in (lo, hi):
                if np.isfinite(v):
                    ax_angle.axhline(np.degrees(v), color=c, lw=0.8, alpha=0.5)
    angle_title = ("angle of the groups with stops (stops: thin lines)" if limited
                   else "appendage angle")
    titles = [(ax_rp, "roll and pitch", "angle (deg)"), (ax_yaw, "yaw", "angle (deg)"),
              (ax_angle, angle_title, "angle (deg)"), (ax_rate, "appendage rate", "rate (rad/s)"),
              (ax_drift, "momentum drift |h(t) - h(0)|", "drift (kg m²/s)"),
              (ax_tau, "motor torque (one joint per group)", "torque (N m)")]
    for ax, title, ylabel in titles:
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if touchdown is not None:
            ax.axvline(touchdown, color="k", lw=0.8, alpha=0.4)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    # legends in words: configurations by line style, axes and groups by colour
    runs_legend = [Line2D([], [], color="k", ls=ls, label=_label(name)) for name, ls in styles.items()]
    ax_yaw.legend(handles=runs_legend, fontsize=7, loc="best")
    ax_rp.legend(handles=[Line2D([], [], color="C0", label="roll"),
                          Line2D([], [], color="C1", label="pitch")], fontsize=7, loc="best")
    ax_tau.legend(handles=[Line2D([], [], color=f"C{3 + i % 7}", label=g) for i, g in enumerate(groups)],
                  fontsize=7, loc="best", ncol=1 + len(groups) // 6)
    return fig


def _label(configuration: str) -> str:
    """A configuration's name in words (``tail`` -> ``tail only``)."""
    return {"tail": "tail only", "wheels": "wheels only", "hybrid": "tail + wheels",
            "all": "all groups"}.get(configuration, configuration.replace("+", " + "))

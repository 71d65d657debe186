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
    names = ", ".join(f"{r.name} ({_STYLES.get(r.name, '-')})" for r in result.runs)
    fig.suptitle(f"{result.robot.name} dropped from {result.height:g} m "
                 f"(t_f = {result.flight_time:.3f} s): {names}", fontsize=11)
    return fig


def _limits(result: Any) -> list[tuple[float, float]]:
    joints = {j.name: j for j in result.robot.joints}
    return [g.coordinate_range(joints) for g in result.robot.appendages]


def plot_fall_runs(runs: Sequence[Any], limits: dict[str, tuple[float, float]] | None = None,
                   touchdown: float | None = None) -> Any:
    """The panels of :func:`plot_fall` for ``runs`` (:class:`~reorient.scenarios.fall.FallRun`);
    the groups' ``limits`` (rad) and the ``touchdown`` time (s) are drawn when given. Each
    group is drawn by its first joint (one motor of a coupled group)."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    (ax_rp, ax_yaw, ax_angle), (ax_rate, ax_drift, ax_tau) = axes
    groups: list[str] = []
    for run in runs:
        ls = _STYLES.get(run.name, "-")
        traj = run.trajectory
        t = traj.t
        yaw, pitch, roll = np.degrees(run.theta).T
        ax_rp.plot(t, roll, ls, color="C0", label=f"roll, {run.name}")
        ax_rp.plot(t, pitch, ls, color="C1", label=f"pitch, {run.name}")
        ax_yaw.plot(t, yaw, ls, color="C2", label=run.name)
        h = np.asarray(traj.momentum)
        h = h.reshape(len(t), -1)
        ax_drift.plot(t, np.linalg.norm(h - h[0], axis=1), ls, color="k", label=run.name)
        for g in run.peak_torque:
            if g not in groups:
                groups.append(g)
            c = f"C{3 + groups.index(g) % 7}"
            joint = _first_joint(traj, g, run)
            label = f"{g}, {run.name}"
            ax_angle.plot(t, np.degrees(traj.state(joint)), ls, color=c, label=label)
            ax_rate.plot(t, traj.state(f"{joint}_dot"), ls, color=c, label=label)
            ax_tau.plot(t, traj.u[:, traj.input_names.index(f"tau_{joint}")], ls, color=c,
                        label=label)
    for g, (lo, hi) in (limits or {}).items():
        if g in groups:
            c = f"C{3 + groups.index(g) % 7}"
            for v in (lo, hi):
                if np.isfinite(v):
                    ax_angle.axhline(np.degrees(v), color=c, lw=0.8, alpha=0.5)
    titles = [(ax_rp, "roll and pitch", "angle (deg)"), (ax_yaw, "yaw", "angle (deg)"),
              (ax_angle, "appendage angle (stops: thin lines)", "angle (deg)"),
              (ax_rate, "appendage rate", "rate (rad/s)"),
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
    for ax in (ax_rp, ax_tau, ax_yaw):
        ax.legend(fontsize=7, ncol=2, loc="best")
    return fig


def _first_joint(traj: Any, group: str, run: Any) -> str:
    """The first joint of ``group`` in ``traj`` (a group's joints are the trajectory's names)."""
    names = [n for n in traj.state_names if n == group or n.startswith(group)]
    return names[0] if names else group

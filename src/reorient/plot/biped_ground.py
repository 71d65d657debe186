"""Figures of the wheeled biped on the ground: balance after a push, and the jump with its phases
shaded (takeoff, flight, landing, balance)."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

#: shading of each phase of a jump
PHASE_COLORS = {"takeoff": "tab:orange", "flight": "tab:blue", "landing": "tab:red",
                "balance": "tab:green"}
#: state columns of the joints (wheel motor, knee, hip)
JOINT_COLUMNS = (("theta1", "wheel motor"), ("theta2", "knee"), ("theta3", "hip"))


def plot_balance(result: Any, axes: Any = None) -> Any:
    """Torso pitch in MuJoCo and in the rolling model, and the joint torques, of a
    :class:`~reorient.scenarios.biped_ground.BalanceResult`; returns the axes."""
    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    t = result.trajectory.t
    axes[0].plot(t, np.degrees(result.torso_pitch), label="MuJoCo (contact)")
    axes[0].plot(result.model_trajectory.t, np.degrees(result.model_torso_pitch), "--",
                 label="rolling model")
    axes[0].set_ylabel("torso pitch (deg)")
    axes[0].legend()
    for j, (_, word) in enumerate(JOINT_COLUMNS):
        axes[1].plot(t, result.trajectory.u[:, j], label=word)
    axes[1].set_ylabel("torque (N m)")
    axes[1].set_xlabel("t (s)")
    axes[1].legend()
    axes[0].set_title(f"push {result.push:g} rad/s")
    return axes


def _shade(ax: Any, phases: dict[str, float], t_end: float) -> None:
    starts = sorted(phases.items(), key=lambda kv: kv[1])
    for i, (name, start) in enumerate(starts):
        end = starts[i + 1][1] if i + 1 < len(starts) else t_end
        ax.axvspan(start, end, color=PHASE_COLORS.get(name, "0.8"), alpha=0.12, lw=0)


def plot_jump(result: Any, axes: Any = None) -> Any:
    """Torso pitch, joint angles, axle height and wheel angle of a
    :class:`~reorient.scenarios.biped_ground.JumpResult`, phases shaded; returns the axes."""
    if axes is None:
        _, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    traj = result.trajectory
    t = traj.t
    axes[0].plot(t, np.degrees(result.torso_pitch))
    axes[0].set_ylabel("torso pitch (deg)")
    for name, word in JOINT_COLUMNS[1:]:
        axes[1].plot(t, traj.x[:, traj.state_names.index(name)], label=word)
    axes[1].set_ylabel("joint (rad)")
    axes[1].legend()
    axes[2].plot(t, traj.x[:, traj.state_names.index("y0")])
    axes[2].set_ylabel("axle height (m)")
    axes[3].plot(t, traj.x[:, traj.state_names.index("theta0")])
    axes[3].set_ylabel("wheel angle (rad)")
    axes[3].set_xlabel("t (s)")
    for ax in axes:
        _shade(ax, result.phases, float(t[-1]))
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.3) for c in PHASE_COLORS.values()]
    axes[0].legend(handles, list(PHASE_COLORS), ncol=4, fontsize="small")
    mode = "with" if result.options.flight_control else "without"
    axes[0].set_title(f"jump to {result.options.height:g} m {mode} flight control")
    return axes


__all__ = ["plot_balance", "plot_jump"]

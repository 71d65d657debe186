"""Figures for the wheeled biped (the wheeled-foot biped dynamics appendix): stick figures,
stance and flight runs."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from reorient.models.biped import BipedParams, WheelParams, link_points

#: legend words of the joint torques (wheel motor, knee, hip)
JOINT_WORDS = {"tau1": "wheel", "tau2": "knee", "tau3": "hip"}


def draw_biped(params: BipedParams, wheel: WheelParams, q: np.ndarray, theta0: float,
               base: np.ndarray, ax: Any = None, **style: Any) -> Any:
    """Draw wheel, shank, thigh and torso at one configuration; returns the axes.

    The chain is one line (axle, knee, hip, torso top), then the wheel and one spoke.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 4))
    pts = link_points(params, q, theta0, base)
    (line,) = ax.plot(pts[:, 0], pts[:, 1], "-o", ms=3, **style)
    ax.add_patch(plt.Circle(tuple(pts[0]), wheel.radius, fill=False, color=line.get_color()))
    spoke = pts[0] + wheel.radius * np.array([-np.sin(theta0), np.cos(theta0)])
    ax.plot([pts[0, 0], spoke[0]], [pts[0, 1], spoke[1]], color=line.get_color(), lw=0.8)
    ax.set_aspect("equal")
    return ax


def plot_stance(result: Any, axes: Any = None) -> Any:
    """Torso pitch error and joint torques of a :class:`StanceResult`; returns the axes."""
    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    df = result.to_pandas()
    axes[0].plot(df["t"], np.degrees(df["torso_pitch_error"]))
    axes[0].set_ylabel("torso pitch error (deg)")
    for name, words in JOINT_WORDS.items():
        axes[1].plot(df["t"], df[name], label=words)
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("joint torque (N m)")
    axes[1].legend(loc="best", fontsize="small")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return axes


def plot_flight(correction: Any, ax: Any = None) -> Any:
    """Torso pitch against time for each strategy of a :class:`FlightCorrection`."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    for stroke in correction.strokes:
        pitch = stroke.torso_pitch
        ax.plot(stroke.trajectory.t, np.degrees(pitch - pitch[0]), label=stroke.strategy)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("torso pitch change (deg)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return ax

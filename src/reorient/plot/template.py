"""Template figures: optimal-gearing constants against the current limit (seed 002 Fig. 1) and
the template against the nonlinear tail."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from reorient.analysis.template import optimal_gearing

#: current limits drawn by default, (0, 1]
DEFAULT_BETAS = np.linspace(0.05, 1.0, 39)


def plot_gearing_constants(betas: Sequence[float] | np.ndarray = DEFAULT_BETAS) -> Any:
    """Three stacked axes over ``beta``: switch fraction ``t~_c / t~_h``, no-load speed ratio
    ``k_s`` and power constant ``k_p`` (seed 002 Fig. 1, top to bottom); returns the figure."""
    b = np.asarray(betas, dtype=float)
    g = [optimal_gearing(float(v)) for v in b]
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(5, 6))
    for ax, (label, values) in zip(axes, (
            ("t_c / t_h", [x.switch_fraction for x in g]),
            ("k_s", [x.k_s for x in g]),
            ("k_p", [x.k_p for x in g])), strict=True):
        ax.plot(b, values, label=label)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("current limit beta")
    fig.tight_layout()
    return fig


def plot_tail_comparison(comparison: Any, ax: Any = None) -> Any:
    """Body angle of the nonlinear run of a
    :class:`~reorient.scenarios.template_tail.NonlinearTailComparison` against time, with the
    template's final angle ``theta_bf`` and halting time ``t_f`` marked; returns the axes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    traj = comparison.trajectory
    ax.plot(traj.t, np.degrees(traj.state("theta")), label="body angle, nonlinear tail")
    ax.axhline(np.degrees(comparison.predicted_rotation), ls="--", color="k", lw=1,
               label="template theta_bf")
    ax.axvline(comparison.predicted_time, ls=":", color="k", lw=1, label="template t_f")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("theta (deg)")
    ax.set_title(f"xi = {comparison.xi:g}, eta = {comparison.eta:g}, "
                 f"stroke {comparison.stroke:g} rad")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return ax

"""Template figures: optimal-gearing constants against the current limit (the motor template
report, Fig. 1) and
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
    ``k_s`` and power constant ``k_p`` (the motor template report, Fig. 1, top to bottom), all
    dimensionless; returns the figure."""
    b = np.asarray(betas, dtype=float)
    g = [optimal_gearing(float(v)) for v in b]
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(5, 6))
    for ax, (label, values) in zip(axes, (
            ("switch fraction t_c / t_h (-)", [x.switch_fraction for x in g]),
            ("speed ratio k_s (-)", [x.k_s for x in g]),
            ("power constant k_p (-)", [x.k_p for x in g])), strict=True):
        ax.plot(b, values)
        ax.set_ylabel(label, fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("current limit β (fraction of stall torque, -)")
    fig.tight_layout()
    return fig


def plot_tail_comparison(comparison: Any, ax: Any = None) -> Any:
    """Body angle of the nonlinear run of a
    :class:`~reorient.scenarios.template_tail.NonlinearTailComparison` against time, with the
    template's final angle ``theta_bf`` and halting time ``t_f`` marked; returns the axes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    traj = comparison.trajectory
    ax.plot(traj.t, np.degrees(traj.state("theta")), lw=2.5, alpha=0.7,
            label="nonlinear tail (simulated)")
    ax.axhline(np.degrees(comparison.predicted_rotation), ls="--", color="k", lw=1,
               label="template: final angle")
    ax.axvline(comparison.predicted_time, ls=":", color="k", lw=1, label="template: halting time")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("body angle θ (deg)")
    ax.set_title(f"ξ = {comparison.xi:g}, η = {comparison.eta:g}, "
                 f"stroke {comparison.stroke:g} rad")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize="small")
    return ax

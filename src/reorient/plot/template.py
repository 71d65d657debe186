"""Template figures: optimal-gearing constants against the current limit (seed 002 Fig. 1)."""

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

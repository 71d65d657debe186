"""The zero-momentum connection of limb assemblages (seed 002 sec. V) over the limb angle."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from reorient.models.limbs import LimbAssemblage

#: samples of the relative limb angle over one turn
N_SAMPLES = 361


def plot_connection(assemblages: Mapping[str, LimbAssemblage], ax: Any = None) -> Any:
    """Plot ``-d theta_b / d theta_r`` at zero momentum against ``theta_r`` (deg); returns the axes.

    One solid line per labelled assemblage, and its ``xi`` dashed in the same colour (the two
    coincide when criterion (79) holds).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    theta_r = np.linspace(-np.pi, np.pi, N_SAMPLES)
    for label, asm in assemblages.items():
        (line,) = ax.plot(np.degrees(theta_r), -asm.connection(theta_r), label=label)
        ax.axhline(asm.xi, ls="--", lw=1, color=line.get_color())
    ax.set_xlabel("theta_r (deg)")
    ax.set_ylabel("-d theta_b / d theta_r")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return ax

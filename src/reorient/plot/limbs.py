"""The zero-momentum connection of limb assemblages (the motor template report, sec. V) over
the limb angle."""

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
        ax.axhline(asm.xi, ls="--", lw=1, color=line.get_color(), label=f"{label}: its ξ")
    ax.set_xlabel("limb angle θ_r relative to the body (deg)")
    ax.set_ylabel("body turn per limb turn −dθ_b/dθ_r (-)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax

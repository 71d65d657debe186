"""Time histories of a :class:`~reorient.sim.core.Trajectory`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt


def plot_trajectory(traj: Any, names: Sequence[str] | None = None, ax: Any = None,
                    deg: bool = True, overlays: Mapping[str, Any] | None = None) -> Any:
    """Plot the named states of ``traj`` against time; returns the axes.

    Angles (states not ending in ``_dot``) are shown in degrees when ``deg``. ``overlays``
    maps a label to a series over ``traj.t`` drawn dashed (e.g. a closed-form prediction).
    """
    import numpy as np

    names = list(names) if names is not None else [n for n in traj.state_names
                                                    if not n.endswith("_dot")]
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    for n in names:
        y = traj.state(n)
        ax.plot(traj.t, np.degrees(y) if deg else y, label=n)
    for label, y in (overlays or {}).items():
        ax.plot(traj.t, np.degrees(y) if deg else y, "--", color="k", lw=1, label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (deg)" if deg else "value (SI)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return ax


def plot_demo(demo: Any, ax: Any = None) -> Any:
    """Body and tail angle of a :class:`~reorient.scenarios.demo.PlanarDemo`, with the body
    angle of the closed form (seed 001 eq. (7)) dashed; returns the axes."""
    ax = plot_trajectory(demo.trajectory, names=["theta", "q"], ax=ax,
                         overlays={"theta, closed form (eq. 7)": demo.closed_form()})
    ax.set_title("seed 001 quadruped: tail stroke at zero momentum")
    return ax


def save(fig_or_ax: Any, path: str | Path) -> Path:
    """Save a figure (or the figure of an axes, or of an array of axes) to ``path``, creating
    folders; returns the path."""
    import numpy as np

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(fig_or_ax, np.ndarray):
        fig_or_ax = fig_or_ax.flat[0]
    fig = fig_or_ax.figure if hasattr(fig_or_ax, "figure") and fig_or_ax.figure else fig_or_ax
    fig.tight_layout()
    fig.savefig(p, dpi=120)
    plt.close(fig)
    return p

"""Time histories of a :class:`~reorient.sim.core.Trajectory`, each quantity on an axis with
its unit."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from reorient.errors import InvalidParameterError

#: legend words for the state and input names the models use (others are shown as named)
WORDS: Mapping[str, str] = {
    "theta": "body θ", "q": "appendage q", "theta_dot": "body θ̇", "q_dot": "appendage q̇",
    "tau": "appendage torque τ", "momentum": "angular momentum",
    "omega_x": "body ω_x", "omega_y": "body ω_y", "omega_z": "body ω_z",
}
#: quaternion components of a floating base (unitless)
QUATERNION = frozenset({"q_w", "q_x", "q_y", "q_z"})
#: the drawing of a simulated line and of the closed-form overlay on top of it: the thick pale
#: line stays visible under the thin dashed one where they agree
SIMULATED_STYLE: Mapping[str, Any] = {"lw": 3.0, "alpha": 0.55}
OVERLAY_STYLE: Mapping[str, Any] = {"ls": (0, (4, 2)), "color": "k", "lw": 1.3}


def kind(name: str, input_names: Sequence[str] = ()) -> str:
    """The quantity a trajectory column holds: ``"torque"`` (inputs), ``"momentum"``,
    ``"time"``, ``"quaternion"``, ``"rate"`` (``*_dot``, ``omega_*``) or ``"angle"``."""
    if name in input_names or name.startswith("tau"):
        return "torque"
    if name.startswith("momentum"):
        return "momentum"
    if name == "t":
        return "time"
    if name in QUATERNION:
        return "quaternion"
    if name.endswith("_dot") or name.startswith("omega"):
        return "rate"
    return "angle"


def axis_label(quantity: str, deg: bool = True) -> str:
    """The y-axis label, with its unit, of a :func:`kind` of quantity."""
    return {"angle": "angle (deg)" if deg else "angle (rad)",
            "rate": "angular rate (deg/s)" if deg else "angular rate (rad/s)",
            "torque": "torque (N m)", "momentum": "angular momentum (kg m²/s)",
            "time": "time (s)", "quaternion": "quaternion component (-)"}[quantity]


def _scale(quantity: str, deg: bool) -> float:
    return float(np.degrees(1.0)) if deg and quantity in ("angle", "rate") else 1.0


def plot_trajectory(traj: Any, names: Sequence[str] | None = None, ax: Any = None,
                    deg: bool = True, overlays: Mapping[str, Any] | None = None) -> Any:
    """Plot the named columns of ``traj`` (any of :meth:`Trajectory.to_pandas`: states,
    inputs such as ``tau``, ``momentum``) against time.

    Default ``names``: the states that are not rates. Each kind of quantity (:func:`kind`) gets
    its own panel with its unit on the axis: angles and rates in degrees when ``deg`` (else
    rad), torques in N m, momentum in kg m²/s. Returns the axes when one kind is plotted, else
    the array of stacked axes (``ax`` may then not be given). ``overlays`` maps a label to a
    series over ``traj.t`` in SI units of the first name's kind, drawn thin and dashed on top
    of the simulated lines (e.g. a closed-form prediction).
    """
    table = traj.to_pandas()
    names = list(names) if names is not None else [
        n for n in traj.state_names if kind(n, traj.input_names) in ("angle", "quaternion")]
    missing = [n for n in names if n not in table.columns]
    if missing:
        raise KeyError(f"no column {missing[0]!r}; columns are {tuple(table.columns)}")
    quantities = list(dict.fromkeys(kind(n, traj.input_names) for n in names))
    if ax is not None and len(quantities) > 1:
        raise InvalidParameterError("names", names, f"one kind of quantity when ax is given "
                                    f"(these are {', '.join(quantities)})")
    if ax is None:
        _, axes = plt.subplots(len(quantities), 1, sharex=True, squeeze=False,
                               figsize=(6, 1.0 + 2.5 * len(quantities)))
        axes = axes[:, 0]
    else:
        axes = np.array([ax])
    for a, quantity in zip(axes, quantities, strict=True):
        s = _scale(quantity, deg)
        for n in (n for n in names if kind(n, traj.input_names) == quantity):
            a.plot(traj.t, s * table[n].to_numpy(), label=WORDS.get(n, n), **SIMULATED_STYLE)
        if quantity == quantities[0]:
            for label, y in (overlays or {}).items():
                a.plot(traj.t, s * np.asarray(y), label=label, **OVERLAY_STYLE)
        a.set_ylabel(axis_label(quantity, deg))
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    return axes[0] if len(axes) == 1 else axes


def plot_demo(demo: Any, ax: Any = None) -> Any:
    """Body and tail angle of a :class:`~reorient.scenarios.demo.PlanarDemo`, with the body
    angle of the closed form (the planar tail paper, eq. (7)) dashed; returns the axes."""
    ax = plot_trajectory(demo.trajectory, names=["theta", "q"], ax=ax,
                         overlays={"body θ, closed form (eq. 7)": demo.closed_form()})
    ax.set_title("quadruped of the planar tail paper: tail stroke at zero momentum",
                 fontsize="medium")
    return ax


def save(fig_or_ax: Any, path: str | Path) -> Path:
    """Save a figure (or the figure of an axes, or of an array of axes) to ``path``, creating
    folders; returns the path."""
    from reorient.files import atomic_path

    p = Path(path)
    if isinstance(fig_or_ax, np.ndarray):
        fig_or_ax = fig_or_ax.flat[0]
    fig = fig_or_ax.figure if hasattr(fig_or_ax, "figure") and fig_or_ax.figure else fig_or_ax
    fig.tight_layout()
    try:
        with atomic_path(p) as tmp:  # written whole or not at all
            fig.savefig(tmp, dpi=120, format=p.suffix.lstrip(".") or "png")
    finally:
        plt.close(fig)
    return p

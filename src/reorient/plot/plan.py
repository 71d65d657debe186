"""Figure of a :class:`~reorient.plan.result.Plan`: its states and inputs against time, the
collocation points marked."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np


def plot_plan(plan: Any, ax: Any = None) -> Any:
    """Two stacked axes: the angle states (deg) and the inputs against time (s), the Hermite-
    Simpson interpolants as lines and the collocation points as dots; returns the axes."""
    if ax is None:
        _, ax = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    top, bottom = ax
    s = np.linspace(0.0, plan.duration, 20 * plan.nodes + 1)
    xs, us = plan.sample(s, "quadratic")
    angles = [i for i, n in enumerate(plan.state_names) if not n.endswith("_dot")
              and not n.startswith("q_")]
    for i in angles:
        line, = top.plot(s, np.degrees(xs[:, i]), label=plan.state_names[i])
        top.plot(plan.t, np.degrees(plan.x[:, i]), ".", color=line.get_color(), ms=3)
    for j, name in enumerate(plan.input_names):
        line, = bottom.plot(s, us[:, j], label=name)
        bottom.plot(plan.t, plan.u[:, j], ".", color=line.get_color(), ms=3)
    top.set_ylabel("angle (deg)")
    bottom.set_ylabel("input (N m or rad/s²)")
    bottom.set_xlabel("time (s)")
    state = "feasible" if plan.feasible else "INFEASIBLE"
    top.set_title(f"{plan.kind.replace('_', ' ')}: {plan.duration:.4g} s ({state})")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small")
    return ax

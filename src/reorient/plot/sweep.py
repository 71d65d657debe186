"""The figure of a sweep: a metric over the swept parameters, infeasible points marked."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import matplotlib.pyplot as plt
import numpy as np

if TYPE_CHECKING:
    import pandas as pd

#: columns of a sweep table that are not metrics
_NOT_METRICS = frozenset({"point", "status"})


def plot_sweep(table: pd.DataFrame, parameters: Sequence[str], metric: str | None = None) -> Any:
    """``metric`` (default: the table's first numeric metric) against the first swept
    parameter (one parameter), or coloured over the first two; rows whose ``status`` is not
    ``"ok"`` are drawn as red crosses. Returns the figure."""
    params = list(parameters)
    feasible = (table["status"] == "ok").to_numpy()
    numeric = [c for c in table.columns if c not in _NOT_METRICS and c not in params
               and np.issubdtype(table[c].dtype, np.number)]
    name = metric if metric is not None else (numeric[0] if numeric else None)
    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    x = table[params[0]].to_numpy()
    if name is None or name not in table:
        ax.set_title("no metric to show")
        value = np.full(len(table), np.nan)
    else:
        value = table[name].to_numpy(dtype=float)
    if len(params) == 1:
        ax.plot(x[feasible], value[feasible], "o", ms=4)
        ax.set_ylabel(name or "")
        bad_y = np.full(int((~feasible).sum()), np.nanmin(value) if np.isfinite(value).any() else 0.0)
        ax.plot(x[~feasible], bad_y, "x", color="red", label="infeasible")
    else:
        y = table[params[1]].to_numpy()
        sc = ax.scatter(x[feasible], y[feasible], c=value[feasible], s=18, cmap="viridis")
        fig.colorbar(sc, ax=ax, label=name or "")
        ax.plot(x[~feasible], y[~feasible], "x", color="red", label="infeasible")
        ax.set_ylabel(params[1])
    ax.set_xlabel(params[0])
    if (~feasible).any():
        ax.legend(loc="best")
    ax.set_title(f"sweep: {len(table)} points, {int((~feasible).sum())} infeasible",
                 fontsize="medium", loc="left")
    fig.tight_layout()
    return fig


def plot_success(table: pd.DataFrame, success: pd.Series, x: str, y: str, bins: int = 6,
                 names: tuple[str, str] | None = None) -> Any:
    """Success rate (share of ``success``) over ``bins x bins`` cells of parameters ``x`` and
    ``y`` (drawn in degrees, the parameters being angles in rad; ``names`` labels them, default
    the key paths); empty cells blank."""
    names = names or (x, y)
    xs, ys = np.degrees(table[x].to_numpy(float)), np.degrees(table[y].to_numpy(float))
    s = np.asarray(success, dtype=float)
    ex = np.linspace(xs.min(), xs.max(), bins + 1)
    ey = np.linspace(ys.min(), ys.max(), bins + 1)
    count, _, _ = np.histogram2d(xs, ys, [ex, ey])
    hits, _, _ = np.histogram2d(xs, ys, [ex, ey], weights=s)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(count > 0, hits / count, np.nan)
    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    mesh = ax.pcolormesh(ex, ey, rate.T, vmin=0.0, vmax=1.0, cmap="RdYlGn")
    fig.colorbar(mesh, ax=ax, label="success rate")
    ax.plot(xs[s < 1], ys[s < 1], "x", color="black", ms=4, label="failed")
    ax.set_xlabel(f"release {names[0]} (deg)")
    ax.set_ylabel(f"release {names[1]} (deg)")
    ax.set_title(f"{int(s.sum())} of {len(s)} releases landed level")
    fig.tight_layout()
    return fig


def plot_envelope(tables: dict[str, tuple[pd.DataFrame, pd.Series]], x: str, y: str, h: str,
                  title: str) -> Any:
    """Landing envelope maps side by side: one column per controller (``tables``: its sweep
    table and success marks), one row per value of ``h`` (the height, m); each cell of the
    release grid over ``x`` and ``y`` (rad, drawn in degrees) green when that release landed,
    red when not, with the controller's success rate in the panel's title."""
    heights = sorted({float(v) for table, _ in tables.values() for v in table[h]})
    fig, axes = plt.subplots(len(heights), len(tables), squeeze=False,
                             figsize=(4.2 * len(tables), 3.4 * len(heights)))
    for j, (name, (table, ok)) in enumerate(tables.items()):
        for i, height in enumerate(heights):
            ax = axes[i, j]
            rows = table[h].to_numpy(float) == height
            xs = np.degrees(table[x].to_numpy(float)[rows])
            ys = np.degrees(table[y].to_numpy(float)[rows])
            s = np.asarray(ok, dtype=float)[rows]
            ux, uy = np.unique(xs), np.unique(ys)
            grid = np.full((len(uy), len(ux)), np.nan)
            grid[np.searchsorted(uy, ys), np.searchsorted(ux, xs)] = s

            def edges(v: np.ndarray) -> np.ndarray:
                if len(v) == 1:
                    return np.array([v[0] - 1.0, v[0] + 1.0])
                mid = 0.5 * (v[1:] + v[:-1])
                return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])

            ax.pcolormesh(edges(ux), edges(uy), grid, vmin=0.0, vmax=1.0, cmap="RdYlGn")
            ax.set_title(f"{name}, {height:g} m: {int(s.sum())} of {len(s)} landed "
                         f"({s.mean():.0%})", fontsize=9)
            ax.set_xlabel("release roll (deg)")
            ax.set_ylabel("release pitch (deg)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig

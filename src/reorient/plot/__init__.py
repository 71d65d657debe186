"""Figures. This package is the only place that imports matplotlib; one module per topic.

:func:`figure` draws a :class:`~reorient.results.Result` whose class registers no figure of its
own (:data:`FIGURES`, by class name), e.g. the design layer's, which may not plot;
:func:`animate` writes the GIF of a result whose class has one (:data:`ANIMATIONS`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from reorient.plot.animate import ANIMATIONS, animate
from reorient.plot.design import plot_appendage_comparison, plot_design, plot_gearing, plot_motor_use
from reorient.plot.trajectory import plot_trajectory, save

#: the figure of each result class that does not forward to one itself
FIGURES: dict[str, Callable[..., Any]] = {
    "DesignReport": plot_design,
    "AppendageComparison": plot_appendage_comparison,
    "GearingStudy": plot_gearing,
}


def figure(result: Any, *args: Any, **kwargs: Any) -> Any:
    """Draw ``result`` with the figure registered for its class (:data:`FIGURES`)."""
    try:
        draw = FIGURES[type(result).__name__]
    except KeyError:
        raise TypeError(f"no figure for {type(result).__name__}; "
                        f"figures exist for {sorted(FIGURES)}") from None
    return draw(result, *args, **kwargs)


__all__ = ["ANIMATIONS", "FIGURES", "animate", "figure", "plot_appendage_comparison", "plot_design",
           "plot_gearing", "plot_motor_use", "plot_trajectory", "save"]

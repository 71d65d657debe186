"""Figures as PNG bytes, for pages that embed them (:mod:`reorient.report`)."""

from __future__ import annotations

import io
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

#: resolution of embedded figures (dots per inch)
REPORT_DPI = 110


def png_bytes(fig_or_ax: Any) -> bytes:
    """A figure (or the figure of an axes, or of an array of axes) as PNG bytes; the figure
    is closed."""
    if isinstance(fig_or_ax, np.ndarray):
        fig_or_ax = fig_or_ax.flat[0]
    fig = fig_or_ax.figure if getattr(fig_or_ax, "figure", None) else fig_or_ax
    buffer = io.BytesIO()
    try:
        fig.tight_layout()
        fig.savefig(buffer, format="png", dpi=REPORT_DPI)
    finally:
        plt.close(fig)
    return buffer.getvalue()

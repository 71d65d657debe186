"""Figure of the limb connection: the drawn data are the model's, not a restyled copy."""

from __future__ import annotations

import numpy as np

from reorient.models.limbs import LimbAssemblage
from reorient.plot.limbs import plot_connection


def test_plot_connection_draws_connection_and_xi():
    tripod = LimbAssemblage(7.5, 0.08, [0.2, 0.2, 0.0, 0.0, -0.2, -0.2], [0.08] * 6,
                            [1.0, -1.0, -1.0, 1.0, 1.0, -1.0], [0.1] * 6, [2e-4] * 6)
    tail = LimbAssemblage(30.0, 2.0, [-0.4], [0.4], [1.0], [1.5], [0.0])
    ax = plot_connection({"tripod": tripod, "tail": tail})
    curves = [ln for ln in ax.get_lines() if ln.get_label() in ("tripod", "tail")]
    assert [ln.get_label() for ln in curves] == ["tripod", "tail"]
    for ln, asm in zip(curves, (tripod, tail), strict=True):
        x, y = ln.get_data()
        np.testing.assert_allclose(y, -asm.connection(np.radians(x)), rtol=1e-12)
    xi_lines = [ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    np.testing.assert_allclose(xi_lines, [tripod.xi, tail.xi], rtol=1e-15)
    # configuration independent: the curve is flat at xi; the tail's is not
    assert np.ptp(curves[0].get_ydata()) < 1e-14 < np.ptp(curves[1].get_ydata())

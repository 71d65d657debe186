"""Figure of the optimal-gearing constants: the drawn data are optimal_gearing's."""

from __future__ import annotations

import numpy as np

from reorient.analysis.template import optimal_gearing
from reorient.plot.template import plot_gearing_constants


def test_plot_gearing_constants_draws_the_optimum() -> None:
    betas = np.array([0.25, 0.5, 1.0])
    fig = plot_gearing_constants(betas)
    axes = fig.get_axes()
    assert [ax.get_ylabel() for ax in axes] == ["switch fraction t_c / t_h (-)", "speed ratio k_s (-)",
                                               "power constant k_p (-)"]
    kp = axes[2].get_lines()[0].get_ydata()
    np.testing.assert_allclose(kp, [optimal_gearing(b).k_p for b in betas], rtol=1e-15)
    assert np.all(np.diff(kp) < 0)  # the power constant falls as the current limit is lifted

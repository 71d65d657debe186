"""The default job: simulated body rotation equals the closed form of seed 001 eq. (7)."""

from __future__ import annotations

import numpy as np

from reorient.scenarios.demo import planar_demo


def test_planar_demo_agrees_with_closed_form():
    result = planar_demo(out_dir=None)
    assert abs(result.simulated_rotation - result.closed_form_rotation) < 1e-8
    assert np.degrees(abs(result.simulated_rotation)) > 10.0  # the stroke really turns the body
    h_scale = result.model.d11 * np.max(np.abs(result.trajectory.state("q_dot")))
    assert result.momentum_drift < 1e-8 * h_scale

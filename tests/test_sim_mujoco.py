"""MuJoCo as an independent engine for the planar model (seed 001 Table 1)."""

from __future__ import annotations

import numpy as np
import pytest

from reorient import simulate
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.sim.mujoco import planar_open_loop_batch, planar_rollout


@pytest.mark.parametrize("model", [machairas_quadruped(),
                                   PlanarTwoBody(20.0, 1.2, 2.0, 0.03, 0.35, 0.5),
                                   PlanarTwoBody.tail_at_com(30.0, 2.0, 1.5, 0.4),
                                   PlanarTwoBody.offset_wheel(30.0, 2.0, 0.5, 0.004, 0.3),
                                   PlanarTwoBody.beanie(30.0, 2.0, 0.5, 0.004)])
def test_closed_loop_matches_mujoco(model):
    """Same feedback law, same zero-order hold, both RK4: the engines agree to round-off."""
    ctrl = lambda t, x: 2.0 * np.sin(20 * t) - 0.5 * x[3] - 3.0 * x[1]  # noqa: E731
    x0 = np.array([0.1, 0.3, 0.5, -2.0])
    t, xm = planar_rollout(model, ctrl, x0, 0.5)
    ours = simulate(model, ctrl, x0, 0.5, control_period=1e-3)
    np.testing.assert_allclose(ours.t, t, atol=1e-12)
    np.testing.assert_allclose(ours.x, xm, rtol=0, atol=1e-11)
    assert np.ptp(xm[:, 0]) > 1e-3  # the body really moved


def test_open_loop_batch_matches_mujoco_rollout(rng):
    model = PlanarTwoBody(20.0, 1.2, 2.0, 0.03, 0.35, 0.5)
    x0 = rng.uniform(-1, 1, (4, 4))
    U = rng.uniform(-2, 2, (4, 200))
    xm = planar_open_loop_batch(model, x0, U)
    for i in range(4):
        ours = simulate(model, lambda t, x, i=i: U[i, min(round(t / 1e-3), 199)], x0[i], 0.2,
                        control_period=1e-3)
        np.testing.assert_allclose(ours.x[1:], xm[i], rtol=0, atol=1e-11)

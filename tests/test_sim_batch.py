"""Batch rollouts equal one-by-one simulation and conserve momentum."""

from __future__ import annotations

import numpy as np
import pytest

from reorient import InvalidParameterError, simulate
from reorient.models.presets import machairas_quadruped
from reorient.sim.batch import rollout_batch


def test_batch_equals_single_runs(rng):
    model = machairas_quadruped()
    X0 = rng.uniform(-1, 1, (16, 4))
    ctrl = lambda t, X: 2.0 * np.sin(15 * t) - 0.3 * np.asarray(X)[..., 3]  # noqa: E731
    batch = rollout_batch(model, ctrl, X0, 0.3)
    assert batch.x.shape == (301, 16, 4)
    for i in (0, 7, 15):
        single = simulate(model, lambda t, x: ctrl(t, x), X0[i], 0.3)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=0, atol=1e-13)
        np.testing.assert_allclose(batch.u[:, i, 0], single.u[:, 0], atol=1e-13)
    H = model.momentum(batch.x)
    assert np.max(np.abs(H - H[0])) < 1e-9 * np.max(np.abs(H[0]))


def test_batch_rejects_bad_shapes():
    with pytest.raises(InvalidParameterError, match="x0"):
        rollout_batch(machairas_quadruped(), lambda t, X: 0.0, np.zeros((3, 3)), 0.1)


def test_batch_accepts_scalar_and_column_inputs_and_rejects_others():
    model = machairas_quadruped()
    X0 = np.zeros((3, 4))
    a = rollout_batch(model, lambda t, X: 1.0, X0, 0.05)
    b = rollout_batch(model, lambda t, X: np.ones((3, 1)), X0, 0.05)
    np.testing.assert_array_equal(a.x, b.x)
    with pytest.raises(InvalidParameterError, match="controller output"):
        rollout_batch(model, lambda t, X: np.ones(2), X0, 0.05)

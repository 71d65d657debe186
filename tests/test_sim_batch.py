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


@pytest.mark.parametrize(("t_final", "n"), [(0.0105, 11), (5e-4, 1), (1e-13, 1)])
def test_batch_runs_on_the_schedule_of_simulate(rng, t_final, n):
    """A run ends at ``t_final`` (a t_final below dt is one short step, not no step), on the
    samples of ``simulate``, and records eq. (1)'s momentum, conserved."""
    model = machairas_quadruped()
    X0 = rng.uniform(-1, 1, (5, 4))
    ctrl = lambda t, X: 2.0 * np.sin(15 * t) - 0.3 * np.asarray(X)[..., 3]  # noqa: E731
    batch = rollout_batch(model, ctrl, X0, t_final)
    assert batch.t[-1] == t_final and batch.x.shape == (n + 1, 5, 4)
    for i in (0, 4):
        single = simulate(model, ctrl, X0[i], t_final)
        np.testing.assert_array_equal(batch.t, single.t)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(batch.momentum, model.momentum(batch.x))
    assert np.max(np.abs(batch.momentum - batch.momentum[0])) < 1e-12
    assert np.abs(batch.x[-1] - X0).max() > 0.0  # even the 1e-13 s run took its step


def test_batch_sample_and_hold_is_simulates(rng):
    model = machairas_quadruped()
    X0 = rng.uniform(-1, 1, (4, 4))
    ctrl = lambda t, X: 2.0 * np.sin(15 * t) - 0.3 * np.asarray(X)[..., 3]  # noqa: E731
    batch = rollout_batch(model, ctrl, X0, 0.1, control_period=5e-3)
    for i in range(4):
        single = simulate(model, ctrl, X0[i], 0.1, control_period=5e-3)
        np.testing.assert_allclose(batch.u[:, i], single.u, rtol=0, atol=1e-13)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=0, atol=1e-13)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_diverging_row_does_not_stop_the_others(rng):
    model = machairas_quadruped()
    X0 = rng.uniform(-1, 1, (3, 4))
    ctrl = lambda t, X: np.where(np.arange(len(X)) == 0, 1e300 * (1 + X[:, 3] ** 2), 1.0)  # noqa: E731
    batch = rollout_batch(model, ctrl, X0, 0.05)
    assert len(batch.t) == 51 and not np.all(np.isfinite(batch.x[-1, 0]))
    for i in (1, 2):
        single = simulate(model, lambda t, x: 1.0, X0[i], 0.05)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=0, atol=1e-13)

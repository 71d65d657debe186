"""ShapePD, the controller that proves the composed compiled path: one file gives a controller
for the Python loop (reorient.simulate on Pinocchio's ABA) and the compiled loop
(drive(CompiledFloating(plant), ...), the loop reorient.sim.compose builds from the plant's and
the controller's compiled steps). Checked against each other, against the numpy law, and
against the physics: internal torques conserve the angular momentum while the shape settles
on its target."""

from __future__ import annotations

import numpy as np
import pytest

from reorient.control.shape_pd import ShapePD, shape_pd_step
from reorient.errors import InvalidParameterError
from reorient.models.hybrid import HybridParams
from reorient.scenarios.fall import fall_setup
from reorient.sim.core import Status, simulate
from reorient.sim.floating_loop import CompiledFloating, simulate_compiled
from reorient.sim.loop import drive


@pytest.fixture(scope="module")
def setup():
    return fall_setup(HybridParams.default(), configurations=("hybrid",))


def _controller(plant, **kw):
    names = plant.layout.names[plant.layout.slice("joints")]
    free = (0.0,) * (len(names) - 1)  # the tail to 0.6 rad, the wheels left free
    return ShapePD(plant.layout, {names[0]: 0.6}, kp=kw.get("kp", (2.0, *free)),
                   kd=(0.3, *free), torque_limit=kw.get("torque_limit", np.inf))


def test_the_compiled_step_is_the_numpy_law(setup, rng):
    plant = setup.stops or setup.plant
    ctrl = _controller(plant, torque_limit=0.05)
    starts = plant.layout.starts()
    for _ in range(20):
        x = rng.normal(size=len(plant.layout.names))
        u = np.empty(len(plant.input_names))
        assert shape_pd_step(ctrl.compiled_step().data, 0.0, x, starts, u) == 0
        np.testing.assert_array_equal(u, ctrl(0.0, x))


def test_both_loops_agree_and_the_shape_settles_with_momentum_kept(setup):
    plant = setup.stops or setup.plant
    ctrl = _controller(plant)
    t_final, dt, period = 1.0, setup.dt, setup.control_period
    fast = drive(CompiledFloating(plant), ctrl, setup.x0, t_final, dt, period)
    slow = simulate(plant, ctrl, setup.x0, t_final, dt=dt, control_period=period)
    assert fast.status == slow.status == Status.COMPLETED
    scale = max(1.0, float(np.abs(slow.x).max()))
    np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(fast.u, slow.u, rtol=0, atol=1e-10 * max(1.0, np.abs(slow.u).max()))
    # physics: the joints' torques are internal, so h^O stays (the plant's momentum, and
    # Pinocchio's through the Python loop agreeing above); the tail reaches its target
    h = fast.momentum
    assert np.abs(h - h[0]).max() <= 1e-9 * max(1.0, np.abs(h[0]).max())
    tail = plant.layout.slice("joints").start
    assert abs(fast.x[0, tail] - 0.6) > 0.3 and abs(fast.x[-1, tail] - 0.6) < 0.01
    # the same run through the compiled entry, and the engine's Python loop for a continuous law
    again = simulate_compiled(plant, ctrl, setup.x0, t_final, dt, period)
    np.testing.assert_array_equal(again.x, fast.x)
    continuous = drive(CompiledFloating(plant), ctrl, setup.x0, 0.01, dt)
    reference = simulate(plant, ctrl, setup.x0, 0.01, dt=dt)
    np.testing.assert_array_equal(continuous.x, reference.x)


def test_bad_settings_are_named(setup):
    plant = setup.stops or setup.plant
    with pytest.raises(InvalidParameterError, match="kp"):
        _controller(plant, kp=-1.0)
    with pytest.raises(InvalidParameterError, match="targets"):
        ShapePD(plant.layout, {"nope": 1.0}, 1.0, 0.1)
    with pytest.raises(InvalidParameterError, match="compiled step"):
        simulate_compiled(plant, lambda t, x: np.zeros(len(plant.input_names)), setup.x0, 0.1,
                          setup.dt, setup.control_period)

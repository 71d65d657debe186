"""MuJoCo as an independent engine for the planar model (seed 001 Table 1)."""

from __future__ import annotations

import numpy as np
import pytest

from reorient import Status, Trajectory, joint_limit, simulate
from reorient.control.feedback import TailAngleController
from reorient.control.quintic import Quintic
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.sim.loop import drive
from reorient.sim.mujoco import planar_engine, planar_open_loop_batch, planar_rollout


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


def test_planar_rollout_ends_at_t_final_and_takes_the_librarys_controllers():
    """A 10.5 ms run ends at 10.5 ms (it used to end at 11 ms) with the short last step taken
    in MuJoCo too; a library controller returning an array (the tail-angle law of seed 001
    eq. (10)) drives it without a float() wrapper."""
    model = machairas_quadruped()
    x0 = np.array([0.1, 0.3, 0.5, -2.0])
    law = TailAngleController(model, Quintic.rest_to_rest(0.2, 0.3, 0.8), kp=100.0, kv=20.0,
                              h0=float(model.momentum(x0)))
    assert isinstance(law(0.0, x0), np.ndarray)
    t, xm = planar_rollout(model, law, x0, 0.0105)
    assert t[-1] == 0.0105 and len(t) == 12
    ours = simulate(model, law, x0, 0.0105, control_period=1e-3)
    np.testing.assert_array_equal(ours.t, t)
    np.testing.assert_allclose(ours.x, xm, rtol=0, atol=1e-11)
    assert abs(xm[-1, 1] - xm[-2, 1]) > 1e-4  # the last half step moved the tail


def test_mujoco_engine_returns_a_trajectory_with_its_own_momentum():
    """``drive`` on the MuJoCo engine: the recorded momentum is MuJoCo's ``subtree_angmom``
    about the system CoM, which is eq. (1) of every sample (so the slides placed the CoM at
    rest) and stays at its initial value."""
    model = PlanarTwoBody(20.0, 1.2, 2.0, 0.03, 0.35, 0.5)
    x0 = np.array([0.1, 0.3, 0.5, -2.0])
    ctrl = lambda t, x: 2.0 * np.sin(20 * t) - 0.5 * x[3] - 3.0 * x[1]  # noqa: E731
    traj = drive(planar_engine(model), ctrl, x0, 0.3)
    assert isinstance(traj, Trajectory) and traj.state_names == model.state_names
    np.testing.assert_allclose(traj.momentum, model.momentum(traj.x), rtol=0, atol=1e-12)
    assert traj.momentum_drift() < 1e-12 and abs(traj.momentum[0]) > 0.1
    ours = simulate(model, ctrl, x0, 0.3, control_period=1e-3)
    np.testing.assert_allclose(traj.u, ours.u, rtol=0, atol=1e-10)


def test_joint_stop_is_located_in_mujoco_as_in_simulate():
    """Events are the loop's: MuJoCo re-runs the step from its snapshot to find the stop."""
    model = machairas_quadruped()
    stop = [joint_limit(1, -0.5, 0.5, name="tail stop")]
    mj = drive(planar_engine(model), lambda t, x: 4.0, [0, 0, 0, 0], 1.0, events=stop)
    ours = simulate(model, lambda t, x: 4.0, [0, 0, 0, 0], 1.0, events=stop, control_period=1e-3)
    assert mj.status is ours.status is Status.EVENT
    assert mj.t[-1] == pytest.approx(ours.t[-1], abs=1e-12) and mj.t[-1] < 0.5
    assert mj.x[-1, 1] == pytest.approx(0.5, abs=1e-9) and np.all(mj.x[:, 1] <= 0.5 + 1e-12)
    np.testing.assert_allclose(mj.x, ours.x, rtol=0, atol=1e-11)
    # the engine was left at the crossing: its momentum there is eq. (1) of the reported state
    assert mj.momentum[-1] == pytest.approx(float(model.momentum(mj.x[-1])), abs=1e-12)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("torque", [1e200, 1e12])  # MuJoCo zeroes the ctrl / resets on qacc
def test_an_unstable_mujoco_step_fails_the_run_instead_of_resetting_it(torque):
    traj = drive(planar_engine(machairas_quadruped()), lambda t, x: torque, [0, 0.3, 0, 0], 0.01)
    assert traj.status is Status.FAILED and "unstable" in traj.message
    assert len(traj.t) == 1 and len(traj.u) == 1

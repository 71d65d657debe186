"""The two-axis tail end to end: description, reduced model, plant, a run (MuJoCo in
tests/test_builders.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from reorient.errors import InvalidParameterError
from reorient.robot.tail2 import PITCH_JOINT, YAW_JOINT, TwoAxisTail, TwoAxisTailParams, two_axis_tail
from reorient.rotations import matrix_to_euler, quat_to_matrix
from reorient.sim.core import simulate

PERIOD = 0.4  # s, one loop of the tail tip
AMPLITUDE = (0.6, 0.4)  # rad, yaw and pitch


def _loop(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed loop in (yaw, pitch): an ellipse traversed once in PERIOD (angle, rate, acc)."""
    w = 2.0 * np.pi / PERIOD
    a, b = AMPLITUDE
    s, c = np.sin(w * t), np.cos(w * t)
    return (np.array([a * s, b * (1.0 - c)]), np.array([a * w * c, b * w * s]),
            np.array([-a * w * w * s, b * w * w * c]))


def test_spec_carries_the_joints_limits_and_motors():
    p = TwoAxisTailParams()
    spec = two_axis_tail(p)
    assert spec.appendage_names == (YAW_JOINT, PITCH_JOINT)
    assert spec.joint(YAW_JOINT).axis == (0.0, 0.0, 1.0) and spec.joint(PITCH_JOINT).axis == (0.0, 1.0, 0.0)
    assert (spec.joint(PITCH_JOINT).lower, spec.joint(PITCH_JOINT).upper) == p.pitch_limits
    assert spec.appendages[0].motor is p.yaw_motor
    assert spec.total_mass == pytest.approx(p.body_mass + p.yoke_mass + p.tail_mass, rel=1e-15)


def test_yaw_stroke_turns_the_body_about_z_only_at_zero_pitch():
    # at theta = 0 the tail swings in the body's x-y plane: J's yaw column has no pitch/roll part
    J = TwoAxisTail(TwoAxisTailParams()).jacobian(np.zeros(3), np.zeros(2))
    assert J[0, 0] < 0.0 and np.allclose(J[1:, 0], 0.0, atol=1e-15)
    assert J[1, 1] < 0.0 and np.allclose(J[[0, 2], 1], 0.0, atol=1e-15)


def test_closed_loop_stroke_nets_a_rotation_the_reduced_model_predicts():
    # the plant (Pinocchio ABA from the spec) tracks a closed (yaw, pitch) loop by computed
    # joint rates; the body's attitude after the loop equals theta_dot = J(theta, phi) phi_dot
    # integrated along the recorded phi(t) (an independent route: analytic J, no plant), and is
    # not zero: the two-axis tail is non-holonomic at zero momentum
    spec = two_axis_tail()
    plant = spec.plant()
    model = TwoAxisTail(TwoAxisTailParams())
    kp, kd = 1e4, 200.0
    M = plant.reduced.joint_inertia

    def servo(t: float, x: np.ndarray) -> np.ndarray:
        _, phi, _, rate = plant.layout.split(x)
        ref, ref_dot, ref_ddot = _loop(t)
        return M(phi) @ (ref_ddot + kp * (ref - phi) + kd * (ref_dot - rate))

    x0 = plant.initial_state(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(2), _loop(0.0)[1])
    traj = simulate(plant, servo, x0, PERIOD, dt=2e-4)
    assert traj.momentum_drift() < 1e-10  # kg m^2/s; the tail carries ~5e-2 of it
    quat, phi, _, rate = plant.layout.split(traj.x)
    assert np.abs(phi[-1] - _loop(PERIOD)[0]).max() < 1e-2  # the loop closes

    # phi and phi_dot between the recorded samples (0.2 ms apart): cubic splines
    phi_s, rate_s = CubicSpline(traj.t, phi), CubicSpline(traj.t, rate)
    sol = solve_ivp(lambda t, th: model.jacobian(th, phi_s(t)) @ rate_s(t), (0.0, PERIOD),
                    np.zeros(3), method="DOP853", rtol=1e-11, atol=1e-12)
    theta_plant = matrix_to_euler(quat_to_matrix(quat[-1]))
    assert np.abs(theta_plant - sol.y[:, -1]).max() < 1e-8  # measured 1.9e-10 rad
    assert np.abs(theta_plant).max() > 0.5  # a net turn from a closed stroke: 41.6 deg of roll


def test_bad_parameters_are_named():
    with pytest.raises(InvalidParameterError, match="tail_mass"):
        TwoAxisTailParams(tail_mass=-1.0)
    with pytest.raises(InvalidParameterError, match=r"(?s)tail_inertia .* triangle inequality"):
        TwoAxisTailParams(tail_inertia=np.diag([1e-6, 1e-6, 3e-4]))
    with pytest.raises(InvalidParameterError, match="pitch_limits"):
        TwoAxisTailParams(pitch_limits=(0.2, 1.0))
    with pytest.raises(InvalidParameterError, match="shape"):
        TwoAxisTail(TwoAxisTailParams()).mass_matrix(np.zeros(3))

"""Feedback-linearising controllers of seed 001 eqs. (10) and (12) on the planar model."""

from __future__ import annotations

import numpy as np
import pytest

from reorient.control import BodyAngleController, Quintic, TailAngleController
from reorient.errors import InvalidParameterError, SingularityError
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.sim.core import simulate

KP, KV = 400.0, 40.0  # critically damped error dynamics, double pole at -20 rad/s


def _pd_error(e0: float, t: np.ndarray, kp: float = KP, kv: float = KV) -> np.ndarray:
    """Closed form of e'' + kv e' + kp e = 0, e(0) = e0, e'(0) = 0, critically damped."""
    w = np.sqrt(kp)
    assert kv == pytest.approx(2.0 * w)
    return e0 * (1.0 + w * t) * np.exp(-w * t)


def test_body_angle_tracks_quintic_exactly_at_zero_momentum() -> None:
    model = machairas_quadruped()
    ref = Quintic.rest_to_rest(0.15, 0.0, np.radians(3.0))
    traj = simulate(model, BodyAngleController(model, ref, KP, KV), [0, 0, 0, 0], 0.15, dt=5e-4)
    err = np.abs(traj.state("theta") - ref(traj.t)[0])
    assert err.max() < 1e-6  # measured ~1e-11
    assert traj.momentum_drift() < 1e-9
    # the body stops and, at zero momentum, so does the tail (eq. (1))
    assert abs(traj.state("theta_dot")[-1]) < 1e-9
    assert abs(traj.state("q_dot")[-1]) < 1e-8


def test_body_angle_tracks_with_nonzero_momentum_and_the_tail_keeps_spinning() -> None:
    model = machairas_quadruped()
    h0 = 0.5  # kg m^2/s, the body tumbles at h0 / M00 when left alone
    ref = Quintic.rest_to_rest(0.2, 0.0, np.radians(5.0))
    x0 = [0.0, 0.0, 0.0, h0 / model.mass_matrix(0.0)[0, 1]]  # body at rest, tail carries h0
    assert model.momentum(np.array(x0)) == pytest.approx(h0)
    traj = simulate(model, BodyAngleController(model, ref, KP, KV, h0=h0), x0, 0.3, dt=5e-4)
    assert np.abs(traj.state("theta") - ref(traj.t)[0]).max() < 1e-6
    # after the reference comes to rest the tail must spin at h0 / M01(q) (eq. (1))
    q_end = traj.state("q")[-1]
    assert traj.state("q_dot")[-1] == pytest.approx(h0 / model.mass_matrix(q_end)[0, 1], rel=1e-6)
    assert abs(traj.state("q")[-1] - traj.state("q")[-200]) > 0.05  # still moving


def test_body_angle_error_obeys_the_linear_error_dynamics() -> None:
    # eq. (12) makes e'' + kv e' + kp e = 0 exactly; compare with its closed-form solution
    model = machairas_quadruped()
    e0 = np.radians(2.0)
    ref = Quintic.rest_to_rest(0.3, 0.0, 0.0)  # regulate to 0 from theta(0) = -e0
    h0 = 0.2
    x0 = np.array([-e0, 0.3, 0.0, h0 / model.mass_matrix(0.3)[0, 1]])
    traj = simulate(model, BodyAngleController(model, ref, KP, KV, h0=h0), x0, 0.3, dt=2e-4)
    np.testing.assert_allclose(-traj.state("theta"), _pd_error(e0, traj.t), atol=1e-9)


def test_body_controller_with_wrong_momentum_does_not_track() -> None:
    # the law recovers q_dot from eq. (1) with the h0 it is given: a wrong h0 is a wrong model
    model = machairas_quadruped()
    ref = Quintic.rest_to_rest(0.15, 0.0, np.radians(3.0))
    x0 = [0.0, 0.0, 0.0, 0.5 / model.mass_matrix(0.0)[0, 1]]
    traj = simulate(model, BodyAngleController(model, ref, KP, KV, h0=0.0), x0, 0.15, dt=5e-4)
    # measured 7.8e-5 rad (the PD part rejects most of it) against ~1e-11 with the true h0
    assert np.abs(traj.state("theta") - ref(traj.t)[0]).max() > 1e-5


def test_tail_angle_error_obeys_the_linear_error_dynamics_with_momentum() -> None:
    model = machairas_quadruped()
    h0 = 1.5  # large enough that G(q, h0^2) matters
    ref = Quintic.rest_to_rest(0.25, 0.4, -0.6)
    e0 = 0.1
    q0 = 0.4 - e0
    x0 = np.array([0.0, q0, model.body_rate(q0, 0.0, h0), 0.0])
    traj = simulate(model, TailAngleController(model, ref, KP, KV, h0=h0), x0, 0.4, dt=2e-4)
    e = ref(traj.t)[0] - traj.state("q")
    np.testing.assert_allclose(e, _pd_error(e0, traj.t), atol=1e-9)
    # the body drifts: it is not controlled and carries the momentum
    assert traj.state("theta")[-1] > 0.1
    # without the G(q, h0^2) term (h0 assumed 0) the same run no longer tracks
    wrong = simulate(model, TailAngleController(model, ref, KP, KV, h0=0.0), x0, 0.4, dt=2e-4)
    e_wrong = ref(wrong.t)[0] - wrong.state("q")
    # measured 5.1e-4 rad against 1e-9 with the G term
    assert np.abs(e_wrong - _pd_error(e0, wrong.t)).max() > 1e-4


def test_tail_angle_tracks_exactly_from_zero_error() -> None:
    model = PlanarTwoBody(30.0, 2.0, 1.5, 0.01, 0.3, 0.4)
    ref = Quintic.rest_to_rest(0.2, 0.0, 1.0)
    traj = simulate(model, TailAngleController(model, ref, KP, KV), [0, 0, 0, 0], 0.2, dt=5e-4)
    assert np.abs(traj.state("q") - ref(traj.t)[0]).max() < 1e-9
    assert traj.momentum_drift() < 1e-9


def test_body_controller_raises_where_the_tail_cannot_move_the_body() -> None:
    # r > l: M01 = mu l^2 + mu r l cos q vanishes at cos q = -l / r
    model = PlanarTwoBody.point_mass_tail(30.0, 2.0, 1.5, 0.45, 0.3)
    q_sing = np.arccos(-0.3 / 0.45)
    ref = Quintic.rest_to_rest(0.2, 0.0, 0.1)
    ctrl = BodyAngleController(model, ref, KP, KV)
    with pytest.raises(SingularityError, match="cannot accelerate the body"):
        ctrl(0.0, np.array([0.0, q_sing, 0.0, 0.0]))


def test_invalid_gains_raise() -> None:
    model = machairas_quadruped()
    ref = Quintic.rest_to_rest(0.2, 0.0, 0.1)
    with pytest.raises(InvalidParameterError, match=r"kp = -1\.0 is invalid: must be >= 0"):
        BodyAngleController(model, ref, -1.0, KV)
    with pytest.raises(InvalidParameterError, match="h0 = nan is invalid"):
        TailAngleController(model, ref, KP, KV, h0=float("nan"))

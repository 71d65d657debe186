"""Figures a reader understands: units on every axis, legends in words, overlays that leave the
simulated line visible, and the motor band drawn from the motor's own line."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import reorient
from reorient.models.presets import machairas_quadruped
from reorient.plot import plot_motor_use, plot_trajectory


@pytest.fixture(scope="module")
def traj():
    model = machairas_quadruped()
    return reorient.simulate(model, lambda t, x: 2.0 * np.cos(8.0 * t), [0.0, 1.0, 0.0, 0.0], 0.3,
                             dt=1e-3)


def test_rates_and_torque_get_their_own_units(traj):
    rates, torque = plot_trajectory(traj, names=["theta_dot", "q_dot", "tau"])
    assert rates.get_ylabel() == "angular rate (deg/s)"
    assert torque.get_ylabel() == "torque (N m)"
    assert torque.get_xlabel() == "time (s)"
    # the rate is drawn in deg/s: the raw state times 180/pi
    np.testing.assert_allclose(rates.lines[1].get_ydata(), traj.x[:, 3] * 180.0 / np.pi, rtol=1e-15)
    # `tau` is a column of to_pandas(), so it can be plotted (it is the applied input u)
    np.testing.assert_array_equal(torque.lines[0].get_ydata(), traj.u[:, 0])
    assert [t.get_text() for t in rates.get_legend().get_texts()] == ["body θ̇", "appendage q̇"]
    assert plot_trajectory(traj, names=["theta_dot"], deg=False).get_ylabel() == \
        "angular rate (rad/s)"
    plt.close("all")


def test_unknown_names_and_mixed_kinds_on_one_axes_are_refused(traj):
    with pytest.raises(KeyError, match="no column 'nope'"):
        plot_trajectory(traj, names=["nope"])
    _, ax = plt.subplots()
    with pytest.raises(reorient.InvalidParameterError, match="one kind of quantity"):
        plot_trajectory(traj, names=["theta", "tau"], ax=ax)
    plt.close("all")


def test_closed_form_overlay_leaves_the_simulated_line_visible(traj):
    # a closed form distinct from the run (half its body angle), so each line is checked
    # against its own data, in degrees, not the one against the other
    closed = 0.5 * traj.state("theta")
    ax = plot_trajectory(traj, names=["theta"], overlays={"closed form": closed})
    simulated, overlay = ax.lines
    assert simulated.get_linewidth() > 2 * overlay.get_linewidth() * 0.99
    assert simulated.get_linestyle() == "-" and overlay.get_linestyle() != "-"
    np.testing.assert_allclose(simulated.get_ydata(), traj.state("theta") * 180.0 / np.pi, rtol=1e-15)
    np.testing.assert_allclose(overlay.get_ydata(), closed * 180.0 / np.pi, rtol=1e-15)
    assert np.ptp(traj.state("theta")) > 0  # the two curves differ
    assert ax.get_ylabel() == "angle (deg)"
    plt.close("all")


def test_motor_use_band_is_the_motor_line_and_power_is_tau_times_speed(traj):
    motor = reorient.Motor.from_output(stall_torque=10.0, no_load_speed=5.0, current_limit=0.5)
    axes = plot_motor_use(traj, motor)
    band = axes[0, 0].collections[0].get_paths()[0].vertices
    # upper edge on the driving side: min(beta tau_s, tau_s (1 - w / w0)) written out
    w = band[:, 0]
    top = band[:, 1] >= np.minimum(5.0, 10.0 * (1.0 - w / 5.0)) - 1e-9
    upper = band[top]
    assert len(upper) >= len(np.unique(w)) // 2  # the whole upper edge, not a few points
    np.testing.assert_allclose(upper[:, 1], np.minimum(5.0, 10.0 * (1.0 - upper[:, 0] / 5.0)),
                               atol=1e-9)
    power = axes[1, 1].lines[0].get_ydata()
    np.testing.assert_allclose(power, traj.u[:, 0] * traj.x[:, 3], rtol=1e-15)
    assert motor.rated_power == pytest.approx(10.0 * 5.0 / 4.0, rel=1e-15)
    for ax in axes.flat:
        assert "(" in ax.get_ylabel() and "(" in ax.get_xlabel()  # every axis has its unit
    plt.close("all")

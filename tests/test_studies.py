"""Seed 001 sec. 5: the five simulation studies and their stated conclusions, as measured facts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq

from reorient.analysis.holonomy import body_rotation
from reorient.control import motor_power
from reorient.errors import InfeasibleError, InvalidParameterError
from reorient.models.presets import machairas_quadruped
from reorient.studies import MACHAIRAS_STUDIES, machairas, profile_asymmetry, run_study, save_machairas

PEAKS = ["peak_torque", "peak_speed", "peak_power"]


@pytest.fixture(scope="module")
def tables() -> dict[int, pd.DataFrame]:
    return {n: machairas(n) for n in MACHAIRAS_STUDIES}


def _decreasing(s: pd.Series) -> bool:
    return bool(np.all(np.diff(s.to_numpy()) < 0))


def _increasing(s: pd.Series) -> bool:
    return bool(np.all(np.diff(s.to_numpy()) > 0))


def test_tables_have_one_row_per_variant_and_track_exactly(tables: dict[int, pd.DataFrame]
                                                           ) -> None:
    for n, df in tables.items():
        spec = MACHAIRAS_STUDIES[n]
        assert list(df.columns[:4]) == [spec.parameter, *PEAKS]
        np.testing.assert_array_equal(df[spec.parameter], spec.values)
        assert (df[PEAKS] > 0).all().all()
        assert df.tracking_error.max() < 1e-6  # measured <= 1.5e-10 rad
        # zero momentum kept by RK4 to 1.2e-8 kg m^2/s (the tail term M01 q_dot reaches ~6)
        assert df.momentum_drift.max() < 1e-7


def test_study1_heavier_tails_need_less_speed_and_power(tables: dict[int, pd.DataFrame]) -> None:
    # sec. 5.1: "for greater tail mass the maximum motor speed decreases" and "the power ...
    # is much greater for lower tail mass". Measured (q0 = 0): 9.97 -> 2.47 rad/s, 90 -> 21 W.
    df = tables[1]
    assert _decreasing(df.peak_speed) and _decreasing(df.peak_power)
    assert df.peak_power.iloc[0] > 4 * df.peak_power.iloc[-1]


def test_study1_torque_trend_depends_on_the_unstated_initial_tail_angle(
        tables: dict[int, pd.DataFrame]) -> None:
    # sec. 5.1 also says "the maximum torque slightly increases" with tail mass. MEASURED: with
    # the tail starting straight out (q0 = 0) the peak torque slightly DECREASES
    # (15.27 -> 13.64 N m): at q0 = 0 and r = l, D*(0) = -I0/2 for any tail mass, and a lighter
    # tail sweeps further into larger |D*(q)| = (I0 + mu l^2 sin^2 q) / (1 + cos q).
    # The seed does not state q0; starting at q0 = pi/2 the stated trend appears (+40 %).
    df = tables[1]
    assert _decreasing(df.peak_torque)
    assert df.peak_torque.iloc[0] / df.peak_torque.iloc[-1] == pytest.approx(1.12, abs=0.01)
    tilted = run_study(1, q0=np.pi / 2, steps=500).table()
    assert _increasing(tilted.peak_torque)
    assert _decreasing(tilted.peak_speed) and _decreasing(tilted.peak_power)


def test_study2_longer_tails_need_less_speed_and_power_more_torque(
        tables: dict[int, pd.DataFrame]) -> None:
    # sec. 5.2: "similar conclusions with the previous case"; measured: speed 10.1 -> 3.2 rad/s,
    # power 64 -> 30 W, torque 11.0 -> 15.2 N m (torque rises, as sec. 5.1 states for mass)
    df = tables[2]
    assert _decreasing(df.peak_speed) and _decreasing(df.peak_power)
    assert _increasing(df.peak_torque)


def test_study3_profiles_symmetric_only_at_the_com_and_demands_fall_with_r(
        tables: dict[int, pd.DataFrame]) -> None:
    # sec. 5.3: symmetric profiles at r = 0, broken by the hinge force otherwise; torque, speed
    # and power decrease as r grows. Measured: asymmetry 1e-9 at r = 0, 0.08-0.13 otherwise;
    # torque 50.4 -> 34.8 N m, speed 16.0 -> 10.9 rad/s, power 497 -> 209 W.
    df = tables[3]
    assert df.asymmetry.iloc[0] < 1e-6
    assert (df.asymmetry.iloc[1:] > 0.05).all()
    for col in PEAKS:
        assert _decreasing(df[col]), col
    # r = 0 in closed form, eq. (4): I0 theta_dd = -tau and q_dot = -theta_dot (I0 + mu l^2)/(mu l^2);
    # the rest-to-rest quintic peaks at |theta_dd| = (10/sqrt 3) d/T^2 and theta_dot = (15/8) d/T
    d, T, mu_l2 = np.radians(10.0), 0.2, 30.0 * 1.5 / 31.5 * 0.4**2
    assert df.peak_torque.iloc[0] == pytest.approx(2.0 * 10.0 / np.sqrt(3.0) * d / T**2, rel=1e-4)
    assert df.peak_speed.iloc[0] == pytest.approx(15.0 / 8.0 * d / T * (2.0 + mu_l2) / mu_l2,
                                                  rel=1e-4)
    # torque and power are antisymmetric at r = 0 (measured defect 3e-8), not otherwise
    runs = run_study(3, steps=500).runs
    tau = [traj.u[:, 0] for traj in runs]
    power = [motor_power(traj) for traj in runs]
    assert profile_asymmetry(tau[0], odd=True) < 1e-6
    assert profile_asymmetry(power[0], odd=True) < 1e-6
    assert min(profile_asymmetry(y, odd=True) for y in tau[1:] + power[1:]) > 0.05
    # cross-check of the defect itself on a plainly odd and a plainly even profile
    s = np.linspace(-1.0, 1.0, 101)
    assert profile_asymmetry(s**3, odd=True) < 1e-15 and profile_asymmetry(s**2) < 1e-15
    assert profile_asymmetry(s**3) == pytest.approx(2.0)


def test_study4_shorter_maneuvers_need_more_and_the_stroke_is_time_invariant(
        tables: dict[int, pd.DataFrame]) -> None:
    # sec. 5.4: shorter maneuvers need more torque, speed and power; the tail stroke is the
    # same for every maneuver time (zero momentum: the constraint is holonomic, eq. (7)).
    df = tables[4]
    for col in PEAKS:
        assert _decreasing(df[col]), col
    assert np.ptp(df.tail_stroke) < 1e-8
    # independent route: the stroke that eq. (7) maps to the 10 deg body rotation
    stroke = float(df.tail_stroke.iloc[0])
    assert float(body_rotation(machairas_quadruped(), 0.0, stroke)) == pytest.approx(
        np.radians(10.0), rel=1e-9)
    # time scaling t -> T s of a zero-momentum rest-to-rest maneuver: torque ~ 1/T^2,
    # speed ~ 1/T, power ~ 1/T^3 (measured to 1.4e-7: the RK4 grid scales with T too)
    T = df.maneuver_time.to_numpy()
    for col, k in (("peak_torque", 2), ("peak_speed", 1), ("peak_power", 3)):
        scaled = df[col].to_numpy() * T**k
        np.testing.assert_allclose(scaled, scaled[0], rtol=1e-6, err_msg=col)


def test_study5_larger_body_inertia_needs_more_of_everything(
        tables: dict[int, pd.DataFrame]) -> None:
    # sec. 5.5: greater body MoI -> greater power, torque and speed. Measured over the caption's
    # 1.5-3.5 kg m^2: torque 10.3 -> 24.9 N m, speed 3.5 -> 6.4 rad/s, power 22 -> 97 W.
    df = tables[5]
    np.testing.assert_array_equal(df.body_inertia, [1.5, 2.0, 2.5, 3.0, 3.5])
    for col in PEAKS:
        assert _increasing(df[col]), col


def test_simulated_tail_motion_matches_the_inverted_holonomy() -> None:
    # independent route: at zero momentum theta(t) = theta_d(t) fixes q(t) through eq. (7);
    # invert it by root finding and compare with the closed-loop simulation
    result = run_study(1, steps=500)
    model = machairas_quadruped()  # variant 3: m1 = 1.5 kg, the base case
    traj, ref = result.runs[2], result.references[2]
    theta_d, theta_dot_d, _ = ref(traj.t)
    q_inv = np.array([brentq(lambda q, th=th: float(body_rotation(model, 0.0, q)) - th,
                             -np.pi + 1e-6, 1e-9) if th > 0 else 0.0 for th in theta_d])
    np.testing.assert_allclose(traj.state("q"), q_inv, atol=1e-9)
    # dtheta/dq = connection at zero momentum gives the tail rate
    q_dot = np.divide(theta_dot_d, model.connection(q_inv))
    # RK4 at 1 ms: 4e-8 rad/s near the end against a 4.2 rad/s peak
    np.testing.assert_allclose(traj.state("q_dot"), q_dot, atol=1e-7)


def test_save_writes_csv_and_png(tmp_path: Path) -> None:
    paths = save_machairas(tmp_path / "out", studies=(2,))
    assert [p.name for p in paths] == ["machairas_study2.csv", "machairas_study2.png"]
    df = pd.read_csv(paths[0])
    assert list(df.columns[:4]) == ["appendage_length (m)", "peak_torque (N m)",
                                    "peak_speed (rad/s)", "peak_power (W)"]
    assert paths[1].stat().st_size > 10_000


def test_unknown_study_and_infeasible_start_raise() -> None:
    with pytest.raises(InvalidParameterError, match=r"study = 6 is invalid: must be one of"):
        machairas(6)
    # from q0 = -pi/2 a 0.5 kg tail must sweep past q = -pi (M01 = 0 for r = l) to give 3 deg
    with pytest.raises(InfeasibleError, match=r"appendage_mass = 0\.5: .* at q = -3\.142 rad"):
        run_study(1, q0=-np.pi / 2, steps=100)
    # the check is eq. (7) up to the singular angle: 0.5 kg gets there short of 3 deg,
    # 1.5 kg does not (and its run then tracks)
    light, base = machairas_quadruped(appendage_mass=0.5), machairas_quadruped()
    assert float(body_rotation(light, -np.pi / 2, -np.pi)) < np.radians(3.0)
    assert float(body_rotation(base, -np.pi / 2, -np.pi)) > np.radians(3.0)


@pytest.mark.parametrize(("steps", "bound"), [(0, r"an integer in \[2, 100000\]"),
                                              (-5, r"an integer in \[2, 100000\]"),
                                              (10**6, r"an integer in \[2, 100000\]"),
                                              (1.5, "an integer, not float"), (True, "an integer, not bool")])
def test_run_study_rejects_bad_step_counts(steps, bound):
    with pytest.raises(InvalidParameterError, match=rf"steps = .* must be {bound}"):
        run_study(1, steps=steps)

"""Design figures: a sized motor's torque-speed band with the manoeuvre's demand, and the
cross-appendage comparison."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

#: bar labels in words for the appendages of :func:`reorient.design.quadruped_appendages`
APPENDAGE_WORDS = {"tail": "tail", "wheel_offset": "wheel\nat hinge", "wheel_com": "wheel\nat CoM",
                   "legs": "four legs"}

def plot_design(report: Any, ax: Any = None) -> Any:
    """The designed motor's joint-side torque-speed band (:meth:`Motor.torque_bounds`) with
    the manoeuvre's peak torque and peak speed marked; the title gives the motor's rated power
    and the peak power the simulated manoeuvre draws; returns the axes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 3.5))
    motor = report.motor
    speed = np.linspace(0.0, motor.output_no_load_speed, 200)
    _, upper = motor.torque_bounds(speed)
    ax.plot(speed, upper, label="motor band (joint side)")
    ax.axhline(report.peak_torque, ls="--", color="k", lw=1, label="peak torque used")
    ax.axvline(report.peak_speed, ls=":", color="k", lw=1, label="peak speed (template)")
    ax.set_xlabel("joint speed (rad/s)")
    ax.set_ylabel("torque (N m)")
    drawn = "" if np.isnan(report.peak_power) else f", draws up to {report.peak_power:.3g} W"
    ax.set_title(f"tail {report.model.appendage_mass:.3g} kg; motor rated "
                 f"{report.rated_power:.3g} W{drawn}", fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    ax.figure.tight_layout()
    return ax


def plot_appendage_comparison(comparison: Any, axes: Any = None) -> Any:
    """Rated motor power each appendage needs for the task, and its fastest turn at the common
    power budget, as bars; returns the axes."""
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    names = [APPENDAGE_WORDS.get(r.name, r.name.replace("_", "\n")) for r in comparison.rows]
    axes[0].bar(names, [r.rated_power for r in comparison.rows])
    axes[0].set_ylabel("rated motor power (W)")
    axes[1].bar(names, [r.time_at_budget for r in comparison.rows])
    axes[1].set_ylabel(f"fastest turn at {comparison.power_budget:.3g} W (s)")
    for ax in axes:
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].figure.suptitle(f"turn {np.degrees(comparison.rotation):.3g} deg in "
                            f"{comparison.duration:g} s")
    axes[0].figure.tight_layout()
    return axes


def plot_motor_use(traj: Any, motor: Any, torque: str = "tau", speed: str = "q_dot",
                   axes: Any = None, angle: str = "q") -> Any:
    """What a run asks of ``motor`` (a :class:`~reorient.motor.Motor`), against what it can give.

    Six panels: (a) the run's path in the torque-speed plane inside the motor's four-quadrant
    band (:meth:`Motor.torque_bounds`); (b) torque against time between the bounds at the
    run's speed; (c) joint speed against time with the no-load speed; (d) mechanical power
    ``tau q_dot`` against time with the rated power; (e) the motor current against the
    amplifier's limit and (f) the electrical power drawn and the copper loss, with the energy
    (:func:`reorient.electrical.motor_use`); without a supply voltage (e) and (f) say so.
    ``torque``, ``speed`` and ``angle`` name the input and states of ``traj`` the motor drives.
    Returns the 3 x 2 axes.
    """
    from reorient.electrical import motor_use

    if axes is None:
        _, axes = plt.subplots(3, 2, figsize=(10, 9.5))
    (a, b), (c, d), (e, f) = axes
    t = traj.t
    tau = traj.u[:, traj.input_names.index(torque)]
    w = traj.state(speed)
    use = motor_use(traj, motor, torque, speed, angle)
    w0 = motor.output_no_load_speed
    grid = np.linspace(-w0, w0, 401)
    lo, hi = motor.torque_bounds(grid)
    a.fill_between(grid, lo, hi, color="C0", alpha=0.15, label="motor band")
    a.plot(w, tau, color="C3", lw=2, label="run")
    a.set_xlabel("joint speed (rad/s)")
    a.set_ylabel("torque (N m)")
    a.set_title("(a) torque-speed plane", fontsize="medium")
    lo_t, hi_t = motor.torque_bounds(w)
    b.plot(t, tau, color="C3", lw=2, label="torque")
    b.plot(t, hi_t, "k--", lw=1, label="band at this speed")
    b.plot(t, lo_t, "k--", lw=1)
    b.set_ylabel("torque (N m)")
    b.set_title("(b) torque", fontsize="medium")
    c.plot(t, w, color="C3", lw=2, label="joint speed")
    for sign in (1.0, -1.0):
        c.axhline(sign * w0, color="k", ls=":", lw=1, label="no-load speed" if sign > 0 else None)
    c.set_ylabel("joint speed (rad/s)")
    c.set_title("(c) speed", fontsize="medium")
    power = use.mechanical_power
    d.plot(t, power, color="C3", lw=2, label="mechanical power τ q̇")
    for sign in (1.0, -1.0):
        d.axhline(sign * motor.rated_power, color="k", ls=":", lw=1,
                  label=f"rated power {motor.rated_power:.3g} W" if sign > 0 else None)
    d.set_ylabel("mechanical power (W)")
    d.set_title(f"(d) mechanical power, peak {np.max(np.abs(power)):.3g} W", fontsize="medium")
    e.set_ylabel("current (A)")
    f.set_ylabel("electrical power (W)")
    if use.electrical is None:
        for ax, letter in ((e, "e"), (f, "f")):
            ax.text(0.5, 0.5, "no supply voltage given:\nthe electrical side is unknown",
                    ha="center", va="center", transform=ax.transAxes)
            ax.set_title(f"({letter}) electrical side unknown", fontsize="medium")
    else:
        el = use.electrical
        e.plot(t, el.current, color="C3", lw=2, label="current")
        for sign in (1.0, -1.0):
            e.axhline(sign * use.current_bound, color="k", ls="--", lw=1,
                      label=f"limit {use.current_bound:.3g} A" if sign > 0 else None)
        e.set_title(f"(e) current, peak {use.peak_current:.3g} A (terminal voltage peak "
                    f"{use.peak_voltage:.3g} of {use.supply_voltage:g} V)", fontsize="medium")
        f.plot(t, el.power, color="C3", lw=2, label="drawn v i")
        f.plot(t, el.copper_loss, color="C1", lw=1.5, label="copper loss R i²")
        f.set_title(f"(f) electrical power, {use.energy:.3g} J drawn "
                    f"({use.copper_energy:.3g} J lost)", fontsize="medium")
    for ax in (b, c, d, e, f):
        ax.set_xlabel("time (s)")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
    axes[0, 0].figure.tight_layout()
    return axes


def plot_gearing(study: Any, ax: Any = None) -> Any:
    """A :class:`~reorient.design.gearing.GearingStudy`: the template's halting time against
    gear ratio (log scale) with and without the rotor, the duration asked for, the band of
    ratios that meet it and the optimum. Returns the axes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.2))
    ax.semilogx(study.ratios, study.times, color="C3", lw=2, label="template, rotor included")
    ax.semilogx(study.ratios, study.rotorless_times, color="C0", lw=1.5, ls="--",
                label="template, no rotor")
    ax.axhline(study.duration, color="k", ls=":", lw=1, label=f"duration {study.duration:g} s")
    if study.feasible_gear_ratios is not None:
        ax.axvspan(*study.feasible_gear_ratios, color="C2", alpha=0.12, label="ratios that meet it")
    ax.plot([study.optimal_gear_ratio], [study.minimum_time], "o", color="C3",
            label=f"optimum {study.optimal_gear_ratio:.3g}:1, {study.minimum_time:.3g} s")
    ax.plot([study.rotorless_optimal_gear_ratio], [study.rotorless_minimum_time], "s", color="C0",
            label=f"no rotor {study.rotorless_optimal_gear_ratio:.3g}:1")
    if study.planner_time is not None:
        ax.plot([study.optimal_gear_ratio], [study.planner_time], "x", color="k", ms=9,
                label=f"planner {study.planner_time:.3g} s")
    finite = study.times[np.isfinite(study.times)]
    if finite.size:
        ax.set_ylim(0.0, min(float(np.max(finite)), 4.0 * study.minimum_time))
    ax.set_xlabel("gear ratio G (motor turns per joint turn)")
    ax.set_ylabel("time to turn the body (s)")
    ax.set_title(f"body rotation {np.degrees(study.rotation):.3g} deg: time against gear ratio",
                 fontsize="medium")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.figure.tight_layout()
    return ax

"""The task verdict of every run (:mod:`reorient.verdict`): met or missed, by how much, why.

Oracles: the body angle, rate and tail angle read back from ``trajectory.parquet`` (the
shortfall is ``rotation - theta(end)`` there, the stroke reached is ``q(end)``), trajectories
built by hand whose verdict follows from their numbers, and the motor's band evaluated
directly (:meth:`Motor.torque_bounds`) for the saturation.
"""

from __future__ import annotations

import json
import math
import re
import typing

import numpy as np
import pandas as pd
import pytest

from reorient.cli import main
from reorient.errors import InvalidParameterError
from reorient.motor import Motor
from reorient.scenarios import SCENARIOS, FallOptions
from reorient.scenarios.files import builtin, load, loads
from reorient.scenarios.planar import PlanarOptions
from reorient.trajectory import EventRecord, Trajectory
from reorient.verdict import (
    LEVEL_TOLERANCE,
    REASONS,
    ROTATION_TOLERANCE,
    Reason,
    Verdict,
    attitude_verdict,
    planar_verdict,
    saturated_fraction,
    saturation,
)

#: the issue's lizard: a 1.5 kg, 0.004 kg m^2 body, a 0.12 kg point-mass tail 0.12 m from a
#: hinge at the body's CoM, 60 deg in 0.3 s through a 7.4 V / 1.1 ohm / 0.008 N m/A / 6 A motor
#: at 100:1: the quintic stroke needs 22.9 rad/s of the tail, the motor gives at most 9.25
LIZARD = """
name = "lizard"
[robot]
builder = "planar"
[robot.body]
mass = 1.5
inertia = 0.004
[robot.tail]
mass = 0.12
inertia = 0.0
length = 0.12
hinge_offset = 0.0
[motors.tail]
voltage = 7.4
resistance = 1.1
torque_constant = 0.008
gear_ratio = 100.0
max_current = 6.0
[task]
scenario = "planar"
rotation_deg = 60.0
duration = 0.3
[controller]
kind = "quintic"
"""


def test_the_lizards_100_to_1_quintic_misses_and_says_by_how_much(tmp_path, capsys):
    path = tmp_path / "lizard.toml"
    path.write_text(LIZARD)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 1
    io = capsys.readouterr()
    first, second = io.out.splitlines()[:2]
    samples = pd.read_parquet(out / "trajectory.parquet")
    short = 60.0 - math.degrees(samples["theta"].iloc[-1])
    reached = math.degrees(samples["q"].iloc[-1])
    assert 5.0 < short < 20.0 and -200.0 < reached < -150.0  # the geometry misses by a lot
    assert first.startswith("task MISSED: turn the body 60 deg in 0.3 s: short by "
                            f"{short:.3g} deg") and "still turning" in first
    assert "the motor saturated" in first and "mostly on its voltage line" in first
    # the stroke reached, from the trajectory, beside the one planned (-210 deg)
    assert f"-> {reached:.4g} deg reached (-210 deg planned)" in second
    assert io.err.startswith("error: lizard: task MISSED") and io.err.count("\n") == 1
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary)[:2] == ["task_met", "task_error_deg"]  # the verdict first
    assert summary["task_met"] is False
    assert summary["task_error_deg"] == pytest.approx(-short, abs=1e-9)
    assert [r["kind"] for r in summary["task_reasons"]] == ["short", "turning", "saturated"]
    body = (out / "report.html").read_text().split("<body>")[1]
    banner = body.split("<h2>")[0]
    assert banner.index('id="verdict"') < banner.index('id="status"')
    assert '<div class="flag" id="verdict">task MISSED' in banner
    assert 'class="ok"' not in banner  # no green banner over a missed task
    assert main(["run", str(path), "--out", str(out), "--json"]) == 1
    printed = json.loads(capsys.readouterr().out)
    assert printed["task_met"] is False and printed["task_error_deg"] == pytest.approx(-short)
    assert {"scenario", "final_attitude_error", "report", "flagged", "status"} <= set(printed)


def test_a_wide_tolerance_does_not_pass_a_body_still_turning(capsys, tmp_path):
    """At 20 deg the shortfall is accepted, but the body still turns at the end."""
    sf = loads(LIZARD.replace('duration = 0.3', 'duration = 0.3\ntolerance_deg = 20.0'))
    v = sf.run().verdict
    assert v.met is False and [r.kind for r in v.reasons] == ["turning", "saturated"]
    assert v.tolerance == pytest.approx(math.radians(20.0))


def test_the_default_quadruped_meets_its_task_and_exits_0(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "quadruped-tail", "-s", "validation.mujoco=false", "--out", str(out)]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    samples = pd.read_parquet(out / "trajectory.parquet")
    err = math.degrees(samples["theta"].iloc[-1]) - 10.0
    assert first == f"task met: turn the body 10 deg in 0.3 s, error {err:+.3g} deg within 1 deg"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["task_met"] is True and summary["task_tolerance_deg"] == pytest.approx(1.0)
    assert '<div class="ok" id="verdict">task met' in (out / "report.html").read_text()


@pytest.mark.parametrize(("scenario", "key"), [("planar", "task.tolerance_deg"),
                                                ("fall", "task.tolerance_deg")])
@pytest.mark.parametrize("value", ["0", "-1.0"])
def test_a_tolerance_not_above_zero_is_refused_naming_the_key(scenario, key, value, capsys):
    name = "quadruped-tail" if scenario == "planar" else "hybrid-fall"
    assert main(["run", name, "-s", f"{key}={value}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{key}: must be > 0" in err
    with pytest.raises(InvalidParameterError, match="tolerance"):
        PlanarOptions(tolerance=float(value))
    with pytest.raises(InvalidParameterError, match="tolerance"):
        FallOptions(tolerance=float(value))


def test_the_tolerance_key_is_read_in_degrees():
    assert load("quadruped-tail", {"task.tolerance_deg": "0.5"}).options.tolerance == \
        pytest.approx(math.radians(0.5))
    assert load("hybrid-fall", {"task.tolerance_deg": "2"}).options.tolerance == \
        pytest.approx(math.radians(2.0))
    assert PlanarOptions().tolerance == ROTATION_TOLERANCE
    assert FallOptions().tolerance == LEVEL_TOLERANCE


def test_every_scenario_states_a_verdict_or_that_it_has_none():
    """Each registered scenario's result class has a ``verdict`` (and so every built-in file,
    which runs one of them or the planar scenario)."""
    from reorient.scenarios.planar import PlanarManeuver, planar_scenario

    kinds = {load(n).scenario.name for n in builtin()}
    assert kinds <= set(SCENARIOS) | {"planar"}
    classes = {name: typing.get_type_hints(sc.runner)["return"] for name, sc in SCENARIOS.items()}
    classes["planar"] = typing.get_type_hints(planar_scenario().runner)["return"]
    assert classes["planar"] is PlanarManeuver
    for name, cls in classes.items():
        assert isinstance(getattr(cls, "verdict", None), property), name


# --- the checks, on trajectories made by hand -----------------------------------------------

def _planar(theta, rate, q, tau=None, t_end=0.4, events=()):
    n = len(theta)
    t = np.linspace(0.0, t_end, n)
    x = np.column_stack([theta, q, rate, np.gradient(q, t)])
    u = np.zeros((n, 1)) if tau is None else np.asarray(tau, float).reshape(n, 1)
    return Trajectory(t, x, u, np.zeros(n), ("theta", "q", "theta_dot", "q_dot"), ("tau",),
                      events=tuple(events))


def test_the_planar_checks_follow_the_numbers():
    n = 41
    rest = np.zeros(n)
    q = np.linspace(0.0, -1.0, n)
    target = math.radians(30.0)
    tol = math.radians(1.0)
    ok = planar_verdict(_planar(np.full(n, target - 0.5 * tol), rest, q), target, 0.3, tol)
    assert ok.met is True and ok.reasons == () and ok.error == pytest.approx(-0.5 * tol)
    short = planar_verdict(_planar(np.full(n, target - 3 * tol), rest, q), target, 0.3, tol)
    assert short.met is False and short.reasons == (Reason("short", "short by 3 deg"),)
    over = planar_verdict(_planar(np.full(n, -target - 2 * tol), rest, q), -target, 0.3, tol)
    assert [r.kind for r in over.reasons] == ["over"] and "past the target by 2 deg" in over.reason
    # 0.1 rad/s for another 0.3 s is 1.7 deg: still turning; 0.05 rad/s is 0.86 deg: at rest
    for rate, turning in ((0.1, True), (0.05, False)):
        v = planar_verdict(_planar(np.full(n, target), np.full(n, rate), q), target, 0.3, tol)
        assert v.met is (not turning)
    stopped = planar_verdict(_planar(np.full(n, target), rest, q), target, 0.3, tol,
                             stops=(-1.0, 1.0))
    assert [r.kind for r in stopped.reasons] == ["stop"] and "-57.3 deg" in stopped.reason
    free = planar_verdict(_planar(np.full(n, target), rest, q), target, 0.3, tol, stops=(-1.1, 1.0))
    assert free.met is True
    event = EventRecord("tail stop", 0.2, np.zeros(4))
    hit = planar_verdict(_planar(np.full(n, target), rest, q, events=[event]), target, 0.3, tol)
    assert [r.kind for r in hit.reasons] == ["stop"] and "tail stop at t = 0.2 s" in hit.reason
    with pytest.raises(InvalidParameterError, match="tolerance"):
        planar_verdict(_planar(np.full(n, target), rest, q), target, 0.3, 0.0)


def test_saturation_is_the_share_of_the_stroke_on_the_band():
    """Half the stroke's samples at the band's edge (computed from the motor's line at the
    run's speed), the rest inside it; samples after the stroke are not counted."""
    motor = Motor.from_output(2.0, 10.0, current_limit=0.8)
    n = 41
    q = np.linspace(0.0, 2.0, n)  # q_dot = 5 rad/s: the band's top is min(1.6, 2 (1 - 0.5)) = 1
    traj = _planar(np.zeros(n), np.zeros(n), q)
    lo, hi = motor.torque_bounds(traj.state("q_dot"))
    stroke = traj.t <= 0.2
    edge = np.where(stroke & (np.arange(n) % 2 == 0), hi, 0.5 * hi)
    edge[~stroke] = hi[~stroke]
    traj = _planar(np.zeros(n), np.zeros(n), q, tau=edge)
    expected = np.mean(np.arange(n)[stroke] % 2 == 0)
    assert saturated_fraction(traj, motor, 0.2) == pytest.approx(expected)
    assert hi[0] == pytest.approx(1.0)
    # the lower edge at +5 rad/s is the current limit -1.6 N m (-2 (1 + 0.5) = -3 is beyond it)
    whole = _planar(np.zeros(n), np.zeros(n), q, tau=lo)
    assert lo[0] == pytest.approx(-1.6)
    missed = planar_verdict(whole, 1.0, 0.2, 0.01, motor)
    assert missed.reasons[-1] == Reason("saturated", "the motor saturated for the whole stroke "
                                        "(mostly at its current limit)")
    assert saturation(traj, motor, 0.2) == (pytest.approx(expected), 0.0)  # the voltage line


def test_a_level_landing():
    tol = math.radians(5.0)
    assert attitude_verdict((1.0, 0.01, -0.02), tol).met is True  # yaw is free
    v = attitude_verdict((0.0, math.radians(-7.0), 0.0), tol, {"tail": -0.001, "wheel": 0.2})
    assert v.met is False and [r.kind for r in v.reasons] == ["level", "stop"]
    assert v.error == pytest.approx(math.radians(7.0)) and "pitch off level by -7 deg" in v.reason


def test_a_verdict_line_and_its_fields():
    v = Verdict("turn", False, math.radians(-2.0), math.radians(1.0), (Reason("short", "short by 2 deg"),))
    assert v.line() == "task MISSED: turn: short by 2 deg (tolerance 1 deg)"
    assert v.fields()["task_met"] is False and v.fields()["task_error_deg"] == pytest.approx(-2.0)
    none = Verdict.no_task("a comparison")
    assert none.line() == "no task to verify: a comparison" and none.fields()["task_met"] is None
    assert re.fullmatch(r"[a-z]+(, [a-z]+)*", ", ".join(REASONS))
    with pytest.raises(InvalidParameterError, match="kind"):
        Reason("late", "x")

"""Plausibility warnings at the edge (:mod:`reorient.plausible`): an angle that looks given in
the wrong unit is a warning, never an error, and the command prints it as one ``note:`` line.

Oracle: the rules written out in the module docstring, applied by hand to each value.
"""

from __future__ import annotations

import math
import warnings

import pytest

from reorient.cli import main
from reorient.plausible import PlausibilityWarning, degrees_look_like_radians, radians_look_like_degrees
from reorient.scenarios.files import builtin, load


@pytest.mark.parametrize(("key", "value", "looks"), [
    ("task.rotation_deg", math.radians(60.0), True),   # 1.0472: 60 deg read as radians
    ("task.rotation_deg", 1.5708, True),               # 90.0002 deg
    ("task.rotation_deg", -0.5236, True),              # -30.0 deg
    ("task.rotation_deg", 1.05, False),                # 60.16 deg: not round to 0.05 deg
    ("task.rotation_deg", 60.0, False),
    ("task.rotation_deg", 3.0, False),                 # a whole number: degrees
    ("task.rotation_deg", 0.05, True),                 # a 0.05 deg rotation
    ("task.q0_deg", 0.05, False),                      # not a rotation or a stop
    ("task.q0_deg", 0.0, False),
    ("task.tolerance_deg", 0.0873, True),              # 5.002 deg
    ("task.tolerance_deg", 0.5, False),
    ("robot.tail.limits_deg", -0.08, True),
    ("task.rotation_deg", 7.0, False),                 # over a turn as radians: not radians
])
def test_the_degree_rule(key, value, looks):
    assert (degrees_look_like_radians(key, value) is not None) is looks


@pytest.mark.parametrize(("value", "looks"), [(60.0, True), (-40.0, True), (1.05, False),
                                              (2 * math.pi, False), (6.3, True)])
def test_the_radian_rule(value, looks):
    assert (radians_look_like_degrees("initial_attitude", value) is not None) is looks


def test_a_degree_key_in_radians_warns_and_still_loads():
    with pytest.warns(PlausibilityWarning, match=r"task.rotation_deg = 1.0472 .* 60 deg"):
        sf = load("quadruped-tail", {"task.rotation_deg": "1.0472"})
    assert sf.options.rotation == pytest.approx(math.radians(1.0472))
    with pytest.warns(PlausibilityWarning, match=r"robot.tail.limits_deg"):
        load("hybrid-fall", {"robot.tail.limits_deg": "[-1.5708, 1.5708]"})


def test_the_builtin_files_raise_no_note():
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        for name in builtin():
            load(name)


def test_the_command_prints_one_note_line_and_runs(tmp_path, capsys):
    """A demo stroke of 6.5 rad (372 deg, meant as degrees?) and a 30 deg rotation in radians."""
    assert main(["run", "demo", "-s", "stroke=0,6.5", "-s", "dt=0.00025", "--out",
                 str(tmp_path)]) == 0
    notes = [line for line in capsys.readouterr().err.splitlines() if line.startswith("note: ")]
    assert len(notes) == 1 and "stroke = 6.5 is in radians" in notes[0]
    assert main(["run", "quadruped-tail", "-s", "task.rotation_deg=0.5236", "-s",
                 "validation.mujoco=false", "--out", str(tmp_path / "q")]) == 0
    err = capsys.readouterr().err
    assert err.count("note: task.rotation_deg = 0.5236 is in degrees") == 1

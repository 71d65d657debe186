"""``reorient envelope``: the landing maps of a fall per controller (issue 23), on the sweep
machinery (resumable); each release's verdict checked against the fall flown directly."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from reorient.cli import cli
from reorient.errors import InvalidParameterError
from reorient.scenarios import falling
from reorient.sweep.envelope import envelope


def test_the_envelope_maps_each_controller_on_the_same_releases(tmp_path):
    env = envelope("hybrid-fall", tmp_path, roll_deg=(20.0, 60.0), pitch_deg=(-40.0, -40.0),
                   roll_steps=2, pitch_steps=1)
    assert set(env.success_rate) == {"qp", "plan"} and env.n == {"qp": 2, "plan": 2}
    assert env.figure.exists()
    # each release's success is the verdict of the same fall flown directly
    for controller in ("qp", "plan"):
        landed = sum(falling(height=1.0, initial_attitude=(0.0, math.radians(-40.0), math.radians(r)),
                             configurations=("hybrid",), controller=controller).verdict.met
                     for r in (20.0, 60.0))
        assert env.successes[controller] == landed
    again = envelope("hybrid-fall", tmp_path, roll_deg=(20.0, 60.0), pitch_deg=(-40.0, -40.0),
                     roll_steps=2, pitch_steps=1)
    assert all(not r.computed for r in again.reports.values())   # resumed: nothing re-flown


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"roll_steps": 0}, "roll_steps"), ({"pitch_steps": -1}, "pitch_steps"),
    ({"heights": ()}, "heights"), ({"controllers": ("pid",)}, "controllers"),
    ({"roll_deg": (10.0, -10.0)}, "roll_deg"),
])
def test_an_envelope_grid_with_no_points_is_named(tmp_path, kwargs, name):
    with pytest.raises(InvalidParameterError) as exc:
        envelope("hybrid-fall", tmp_path, **kwargs)
    assert exc.value.field == name


def test_the_command_prints_the_success_rate_per_controller(tmp_path):
    runner = CliRunner()
    out = tmp_path / "env"
    res = runner.invoke(cli, ["envelope", "hybrid-fall", "--out", str(out), "--roll-deg", "30", "30",
                              "--pitch-deg", "0", "0", "--roll-steps", "1", "--pitch-steps", "1",
                              "--controller", "qp", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["success_rate"] == {"qp": 1.0}
    bad = runner.invoke(cli, ["envelope", "hybrid-fall", "--out", str(tmp_path / "bad"),
                              "--roll-steps", "0"])
    assert bad.exit_code == 2 and bad.output.count("\n") == 1 and "roll_steps" in bad.output

"""The registry is the only scenario source: each entry states its keys, controller kinds,
robots and step count, and its result class declares the error it reports first; sweeps,
``-s`` and files share one key language (the paths ``reorient scenarios --show`` prints)."""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from pathlib import Path

import pytest

from reorient.cli import main
from reorient.results import Result
from reorient.scenarios import SCENARIOS, FallOptions, FlightOptions, register
from reorient.scenarios.files import defaults_text, loads, option_path, predicted_steps
from reorient.scenarios.registry import step_count
from reorient.sweep.spec import SweepSpec


def test_every_scenario_counts_its_steps_and_reads_back_its_defaults():
    for name, sc in SCENARIOS.items():
        options = sc.options()
        n = predicted_steps(name, options)
        assert isinstance(n, int) and n > 0, name
        assert loads(defaults_text(sc)).options == options, name  # --show's text is the defaults


def test_the_step_counts_follow_the_options():
    flight = SCENARIOS["biped-flight"]
    base = flight.steps(FlightOptions())
    assert flight.steps(FlightOptions(flight_time=0.8)) == 2 * base
    assert flight.steps(FlightOptions(dt=5e-4)) == 2 * base
    fall = SCENARIOS["fall"]
    one = fall.steps(FallOptions(configurations=("hybrid",)))
    assert one == math.ceil(math.sqrt(2.0 * 1.0 / 9.80665) / 1e-3)  # t_f = sqrt(2 h / g)
    assert fall.steps(FallOptions()) == 3 * one  # tail, wheels, hybrid


def test_a_scenario_must_state_its_step_count():
    @dataclasses.dataclass(frozen=True)
    class Options:
        dt: float = 1e-3

    with pytest.raises(TypeError, match="steps"):
        register("unstepped", Options, "no step count")  # type: ignore[call-arg]
    with pytest.raises(Exception, match="steps"):
        register("unstepped", Options, "no step count", steps=None)  # type: ignore[arg-type]
    assert "unstepped" not in SCENARIOS
    with pytest.raises(Exception, match="dt"):
        step_count("duration", 1.0, 1.0, 0.0)


def test_every_result_class_declares_its_primary_error():
    for name, sc in SCENARIOS.items():
        cls = typing.get_type_hints(sc.runner)["return"]
        assert issubclass(cls, Result) and cls.primary_error is not Result.primary_error, name


def test_option_paths_are_the_file_keys():
    fall = SCENARIOS["fall"]
    assert option_path(fall, "task.height")[0] == "height"
    path, convert = option_path(fall, "task.pitch_deg")
    assert path == "initial_attitude.1" and convert(30.0) == pytest.approx(math.radians(30.0))
    assert option_path(fall, "controller.control_period")[0] == "control_period"
    assert fall.key_path("control_period") == "controller.control_period"
    with pytest.raises(Exception, match=r"task\.heigth: .*did you mean height\?"):
        option_path(fall, "task.heigth")
    with pytest.raises(Exception, match=r"taks: .*did you mean task"):
        option_path(fall, "taks.height")


def test_a_sweep_takes_the_keys_scenarios_show_prints(capsys):
    assert main(["scenarios", "--show", "biped-flight"]) == 0
    shown = capsys.readouterr().out
    assert "flight_time = 0.4" in shown and "[task]" in shown
    spec = SweepSpec.from_mapping({
        "scenario": "fall", "method": "grid",
        "parameters": {"task.height": {"values": [0.5]},
                       "task.pitch_deg": {"values": [-20.0]}},
        "fixed": {"controller.gain": 12.0}})
    opts = spec.options(spec.points()[0])
    assert opts.height == 0.5 and opts.gain == 12.0
    assert opts.initial_attitude[1] == pytest.approx(math.radians(-20.0))
    assert opts.initial_attitude[2] == FallOptions().initial_attitude[2]
    old = SweepSpec.from_mapping({"scenario": "fall", "method": "grid",  # the options' own paths
                                  "parameters": {"height": {"values": [0.5]}}})
    assert old.options(old.points()[0]).height == 0.5
    flight = SweepSpec.from_mapping({"scenario": "biped-flight", "method": "grid",
                                     "parameters": {"task.flight_time": {"values": [0.3]}}})
    assert flight.options(flight.points()[0]) == FlightOptions(flight_time=0.3)


def test_set_on_a_registered_scenario_takes_key_paths_and_deg_keys(tmp_path, capsys):
    from reorient.cli import _resolve

    sf = _resolve("demo", ("task.stroke_deg=[-30, 30]",))
    assert sf.options.stroke == pytest.approx((math.radians(-30), math.radians(30)))
    assert _resolve("demo", ("stroke=-0.5,0.5",)).options.stroke == (-0.5, 0.5)  # a bare option
    assert _resolve("fall", ("task.roll_deg=10",)).options.initial_attitude[2] == pytest.approx(
        math.radians(10))
    assert main(["validate", "demo", "-s", "task.duration=0.2"]) == 2
    assert "a scenario with a MuJoCo twin" in capsys.readouterr().err  # refused, one line
    assert main(["validate", "quadruped-tail", "-s", "task.rotation_deg=5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["passed"] is True
    assert main(["run", "fall", "-s", "controller.gain=-1", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith("error: controller.gain:")


def test_run_json_carries_the_primary_error(tmp_path, capsys):
    assert main(["run", "demo", "-s", "task.duration=0.2", "--out", str(tmp_path), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    summary = json.loads(Path(tmp_path / "summary.json").read_text())
    assert printed["primary_error"]["values"] == printed["final_attitude_error"]
    assert summary["primary_error"] == printed["primary_error"]


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc")
def test_out_in_proc_names_the_real_problem(capsys):
    assert main(["run", "demo", "--out", "/proc/x"]) == 2
    err = capsys.readouterr().err
    assert "cannot create a folder in /proc: it exists but takes no new folders" in err

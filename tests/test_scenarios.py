"""The scenario registry and the Result contract.

Every runner is registered once (name -> runner, options dataclass, description); its public
function takes its defaults from that dataclass; every result gives a table, a figure, a
summary and a JSON-ready dict whose numbers are the run's, exactly. The physics read back
from the JSON is checked against the oracle each scenario's own tests use (closed form eq. (7),
the template at eta = 0, conserved momentum, motor bands).
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
from collections.abc import Callable
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from reorient.cli import main
from reorient.errors import InvalidParameterError
from reorient.results import Result, jsonable
from reorient.scenarios import (
    SCENARIOS,
    FallOptions,
    FlightOptions,
    StanceOptions,
    StudyOptions,
    TailComparisonOptions,
    fall_setup,
    falling,
    flight_correction,
    nonlinear_tail_comparison,
    planar_demo,
    run,
    run_study,
    scenario,
    stance_demo,
)
from reorient.scenarios.biped import default_motors
from reorient.sim.core import Status, Trajectory

NAMES = {"fall", "planar", "biped-stance", "biped-flight", "template-tail", "machairas", "demo",
         "biped-balance", "biped-jump"}


def test_the_registry_holds_every_runner_once() -> None:
    assert set(SCENARIOS) == NAMES
    for name, sc in SCENARIOS.items():
        assert sc.name == name
        assert dataclasses.is_dataclass(sc.options) and sc.options.__dataclass_params__.frozen
        assert sc.description and "\n" not in sc.description
        sc.options()  # every option has a default


def test_the_cli_lists_the_registry(capsys) -> None:
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    listed = {line.split(":")[0] for line in out.splitlines() if not line.startswith(" ")}
    assert listed == NAMES
    assert "    height = 1\n" in out and "    configurations = \n" in out


@pytest.mark.parametrize(("function", "options"), [
    (falling, FallOptions), (fall_setup, FallOptions), (stance_demo, StanceOptions),
    (flight_correction, FlightOptions), (nonlinear_tail_comparison, TailComparisonOptions),
    (run_study, StudyOptions),
])
def test_public_functions_take_their_defaults_from_the_options(function: Callable[..., Any],
                                                               options: type) -> None:
    defaults = options()
    shared = 0
    for name, p in inspect.signature(function).parameters.items():
        if p.default is inspect.Parameter.empty:
            continue
        assert getattr(defaults, name) == (tuple(p.default) if isinstance(p.default, tuple)
                                           else p.default), name
        shared += 1
    assert shared >= 2


def test_cli_defaults_are_the_options() -> None:
    import click

    from reorient.cli import biped, fall

    params = {p.name: p for p in fall.params}
    assert params["height"].get_default(click.Context(fall)) == FallOptions.height
    shown = {name: params[name].get_help_record(click.Context(fall))[1]
             for name in ("height", "roll_deg", "pitch_deg")}
    assert shown["height"].endswith(f"[default: {FallOptions.height}]")
    assert shown["roll_deg"].endswith(f"[default: ({math.degrees(FallOptions.initial_attitude[2]):g})]")
    assert shown["pitch_deg"].endswith(f"[default: ({math.degrees(FallOptions.initial_attitude[1]):g})]")
    assert {p.name: p for p in biped.params}["flight_time"].get_default(click.Context(biped)) == \
        FlightOptions.flight_time


def test_options_parse_from_text_and_refuse_what_text_cannot_set() -> None:
    fall = scenario("fall")
    assert fall.parse({"height": "0.5", "configurations": "tail, hybrid",
                       "initial_rate": "0.1,0,-0.2"}) == FallOptions(
        height=0.5, configurations=("tail", "hybrid"), initial_rate=(0.1, 0.0, -0.2))
    with pytest.raises(InvalidParameterError, match="option = 'heigth' is invalid"):
        fall.parse({"heigth": "1"})
    with pytest.raises(InvalidParameterError, match="robot = 'x' is invalid: must be set from"):
        fall.parse({"robot": "x"})
    with pytest.raises(InvalidParameterError, match="height = 'tall' is invalid: must be of type"):
        fall.parse({"height": "tall"})
    with pytest.raises(InvalidParameterError, match=r"height = -1\.0 is invalid: must be > 0"):
        fall.parse({"height": "-1"})
    assert scenario("machairas").parse({"study": "4"}).study == 4
    with pytest.raises(InvalidParameterError, match="scenario = 'nope' is invalid"):
        scenario("nope")


def test_a_registered_run_equals_the_named_function() -> None:
    via_registry = run("template-tail", eta=1.0, beta=0.5, switch="angle")
    direct = nonlinear_tail_comparison(0.2, 1.0, 1.5, beta=0.5, switch="angle")
    assert via_registry.figures() == direct.figures()
    np.testing.assert_array_equal(via_registry.trajectory.x, direct.trajectory.x)
    demo = run("demo")
    np.testing.assert_array_equal(demo.trajectory.x, planar_demo(out_dir=None).trajectory.x)
    with pytest.raises(InvalidParameterError, match=r"options = .* must be a DemoOptions"):
        scenario("demo").run(FallOptions())


def _trajectory(d: dict[str, Any]) -> dict[str, np.ndarray]:
    return {k: np.array(d[k], dtype=float) for k in ("t", "x", "u", "momentum")}


def _demo(d: dict[str, Any]) -> None:
    # seed 001 eq. (7): the body rotation is fixed by the tail stroke alone
    assert abs(d["simulated_rotation"] - d["closed_form_rotation"]) < 1e-8


def _tail(d: dict[str, Any]) -> None:
    # eta = 0 makes the tail exactly the template
    assert abs(d["angle_error"]) < 1e-8 and abs(d["time_error"]) < 1e-8


def _fall(d: dict[str, Any]) -> None:
    (hybrid,) = d["runs"]
    h = _trajectory(hybrid["trajectory"])["momentum"]
    assert np.abs(h - np.array(d["h_world"])).max() < 1e-9   # uniform gravity: no torque about G
    assert hybrid["trajectory"]["status"] == Status.COMPLETED.value


def _stance(d: dict[str, Any]) -> None:
    # the chain's momentum about the axle is a number at every sample (the driven base changes
    # it); the clock state is the time; torques within the motors
    assert all(v is not None for v in d["trajectory"]["momentum"])
    traj = _trajectory(d["trajectory"])
    assert np.allclose(traj["x"][:, -1], traj["t"], atol=1e-12)
    limits = [m.torque_limit for m in default_motors()]
    assert np.all(np.array(d["peak_torque"]) <= np.array(limits) * (1 + 1e-12))


def _flight(d: dict[str, Any]) -> None:
    for s in d["strokes"]:
        h = _trajectory(s["trajectory"])["momentum"]
        assert np.abs(h - h[0]).max() < 2e-8  # L_G conserved in flight (RK4 at 1 ms)


def _balance(d: dict[str, Any]) -> None:
    assert d["recovered"] is True and d["max_pitch_error"] < 0.5  # a 1 rad/s push, in MuJoCo


def _jump(d: dict[str, Any]) -> None:
    assert d["landed_upright"] is True and 0.1 < d["apex_height"] < 0.2  # asked 0.15 m


def _study(d: dict[str, Any]) -> None:
    for traj in d["runs"]:
        assert np.abs(np.array(traj["momentum"])).max() < 1e-7  # from rest at zero momentum


CASES = {
    "demo": ({}, _demo),
    "template-tail": ({"eta": 0.0}, _tail),
    "fall": ({"height": 0.05, "configurations": ("hybrid",)}, _fall),
    "biped-stance": ({"speed": 0.5, "cruise": 0.0}, _stance),
    "biped-flight": ({"flight_time": 0.3}, _flight),
    "machairas": ({"study": 2}, _study),
    "biped-balance": ({"push": 1.0, "duration": 0.5}, _balance),
    "biped-jump": ({"height": 0.15}, _jump),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request) -> tuple[str, Result, Callable[[dict[str, Any]], None]]:
    overrides, physics = CASES[request.param]
    return request.param, run(request.param, **overrides), physics


def test_every_result_is_a_table_a_figure_a_summary_and_json(case) -> None:
    _, result, physics = case
    assert isinstance(result, Result)
    table = result.to_pandas()
    assert isinstance(table, pd.DataFrame) and len(table) > 0
    text = result.summary()
    assert isinstance(text, str) and 0 < len(text.splitlines()) <= 12
    figure = result.plot()
    assert figure is not None
    plt.close("all")
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["type"] == type(result).__name__
    physics(data)


def _pairs(result: Result, data: dict[str, Any]) -> list[tuple[Trajectory, dict[str, Any]]]:
    """Every trajectory of ``result`` with its entry in ``data``."""
    out = [(result.trajectory, data["trajectory"])] if hasattr(result, "trajectory") else []
    for field in ("runs", "strokes"):
        for obj, d in zip(getattr(result, field, ()), data.get(field, ()), strict=True):
            out.append((obj, d) if isinstance(obj, Trajectory) else (obj.trajectory, d["trajectory"]))
    return out


def test_the_json_carries_the_numbers_exactly(case) -> None:
    _, result, _ = case
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    pairs = _pairs(result, data)
    assert pairs
    for traj, d in pairs:
        got = _trajectory(d)
        np.testing.assert_array_equal(got["t"], traj.t)
        np.testing.assert_array_equal(got["x"], traj.x)
        np.testing.assert_array_equal(got["u"], traj.u)


def test_jsonable_maps_numpy_enums_and_non_finite_values() -> None:
    @dataclasses.dataclass(frozen=True)
    class Point:
        x: np.ndarray
        n: np.int64

    out = jsonable({"a": Point(np.array([1.5, np.nan]), np.int64(3)), "s": Status.COMPLETED,
                    "f": np.float64(np.inf), 2: (True, np.bool_(False))})
    assert out == {"a": {"type": "Point", "x": [1.5, None], "n": 3}, "s": Status.COMPLETED.value,
                   "f": None, "2": [True, False]}
    json.dumps(out, allow_nan=False)
    with pytest.raises(TypeError, match="object has no JSON form"):
        jsonable(object())


def test_cli_run_writes_table_json_and_figure(tmp_path, capsys) -> None:
    assert main(["run", "template-tail", "-s", "eta=0", "-s", "stroke=1.0",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "tail xi = 0.2, eta = 0, stroke 1 rad" in out
    data = json.loads((tmp_path / "template-tail.json").read_text())
    assert data["stroke"] == 1.0 and abs(data["angle_error"]) < 1e-8
    assert pd.read_csv(tmp_path / "template-tail.csv")["eta"].iloc[0] == 0.0
    assert (tmp_path / "template-tail.png").stat().st_size > 10_000


@pytest.mark.parametrize(("argv", "err"), [
    (["run", "nope"], "error: scenario = 'nope' is invalid: must be one of"),
    (["run", "demo", "-s", "duration"], "error: Invalid value for --set: 'duration' is not "
                                        "KEY=VALUE"),
    (["run", "demo", "-s", "duration=-1"], "error: task.duration: must be > 0, got -1"),
    (["run", "biped-flight", "-s", "task.flight_time=-1"], "error: task.flight_time: must be > 0, got -1"),
    (["run", "fall", "-s", "simulation.dt=0.0015"], "error: controller.control_period: must be a whole "
                                                    "multiple of dt = 0.0015 s, got 0.002"),
])
def test_cli_run_bad_input_is_one_line(argv, err, capsys) -> None:
    assert main(argv) == 2
    msg = capsys.readouterr().err
    assert msg.startswith(err) and msg.count("\n") == 1

"""Sweeps: the spec's points, the store's atomic chunks, kill-and-resume, executors agree.

Independent routes: the points against scipy.stats.qmc / numpy drawn here, each row against the
scenario run directly at that point's options, a resumed store against a fresh evaluation of
its chunks, and one sweep's rows on three executors against each other.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from scipy.stats import qmc

from reorient.errors import InvalidParameterError
from reorient.scenarios import scenario
from reorient.sweep import SweepSpec, evaluate_chunk, metrics_of, run_sweep
from reorient.sweep.cli import sweep
from reorient.sweep.executors import executor
from reorient.sweep.store import Store, chunk_name

#: a fast scenario: the demo's tail stroke, short
FAST = {"scenario": "demo", "method": "lhs", "n": 8, "seed": 3, "chunk": 2,
        "parameters": {"duration": {"low": 0.04, "high": 0.06}, "kp": {"values": [200.0, 400.0]}},
        "fixed": {"settle": 0.0}}


def _toml(path: Path, body: str) -> Path:
    path.write_text(textwrap.dedent(body))
    return path


def test_points_of_each_method_are_the_samplers():
    base = {"scenario": "demo", "n": 16, "seed": 7,
            "parameters": {"duration": {"low": 0.1, "high": 0.3}, "kv": {"low": 10.0, "high": 50.0}}}
    lo, hi = np.array([0.1, 10.0]), np.array([0.3, 50.0])
    for method, u in (("sobol", qmc.Sobol(2, scramble=True, seed=7).random(16)),
                      ("lhs", qmc.LatinHypercube(2, seed=7).random(16)),
                      ("random", np.random.default_rng(7).random((16, 2)))):
        pts = SweepSpec.from_mapping({**base, "method": method}).points()
        got = np.array([[p["duration"], p["kv"]] for p in pts])
        np.testing.assert_allclose(got, lo + (hi - lo) * u, rtol=0, atol=1e-15)
    # a Latin hypercube puts exactly one point in each of the n strata of every axis
    pts = SweepSpec.from_mapping({**base, "method": "lhs"}).points()
    strata = np.floor((np.array([p["kv"] for p in pts]) - 10.0) / 40.0 * 16).astype(int)
    assert sorted(strata) == list(range(16))
    grid = SweepSpec.from_mapping({"scenario": "demo", "method": "grid", "n": 3, "parameters": {
        "duration": {"low": 0.1, "high": 0.3}, "stroke.1": {"values": [0.5, 1.0]}}}).points()
    assert len(grid) == 6 and grid[0] == {"duration": 0.1, "stroke.1": 0.5}
    assert sorted({p["duration"] for p in grid}) == list(np.linspace(0.1, 0.3, 3))


def test_key_paths_set_the_options():
    spec = SweepSpec.from_mapping({"scenario": "fall", "method": "grid", "parameters": {
        "initial_attitude.1": {"values": [0.25]}, "height": {"values": [0.7]}},
        "fixed": {"configurations": ["hybrid"]}})
    opts = spec.options(spec.points()[0])
    default = scenario("fall").options()
    assert opts.initial_attitude == (default.initial_attitude[0], 0.25, default.initial_attitude[2])
    assert opts.height == 0.7 and opts.configurations == ("hybrid",)


@pytest.mark.parametrize(("mapping", "field"), [
    ({}, "scenario"),
    ({"scenario": "demo", "parameters": {}}, "parameters"),
    ({"scenario": "nope", "parameters": {"kp": {"values": [1.0]}}}, "scenario"),
    ({"scenario": "demo", "parameters": {"no_such.key": {"values": [1.0]}}}, "parameters"),
    ({"scenario": "demo", "parameters": {"stroke.5": {"values": [1.0]}}}, "parameters"),
    ({"scenario": "demo", "n": 4, "parameters": {"kp": {"low": 2.0, "high": 1.0}}}, "parameters.kp"),
    ({"scenario": "demo", "method": "grid", "parameters": {"kp": {"low": 1.0, "high": 2.0}}}, "n"),
    ({"scenario": "demo", "method": "halton", "n": 2, "parameters": {"kp": {"values": [1.0]}}},
     "method"),
    ({"scenario": "demo", "parameters": {"kp": {"values": [1.0], "low": 0.0}}}, "parameters.kp"),
    ({"scenario": "demo", "bogus": 1, "parameters": {"kp": {"values": [1.0]}}}, "spec"),
    ({"scenario": "demo", "parameters": {"kp": {"values": [1.0]}}, "fixed": {"kp": 2.0}}, "fixed"),
])
def test_bad_specs_are_refused(mapping, field):
    with pytest.raises(InvalidParameterError, match=field):
        SweepSpec.from_mapping(mapping)


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path):
    spec = _toml(tmp_path / "s.toml", """
        scenario = "demo"
        method = "random"
        n = 2
        [parameters]
        kp = { low = 5.0, high = 1.0 }
        """)
    r = CliRunner().invoke(sweep, [str(spec), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and r.output.count("\n") == 1 and r.output.startswith("error:")
    r = CliRunner().invoke(sweep, [str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "readable TOML" in r.output


def test_rows_are_the_scenario_run_at_each_point(tmp_path):
    spec = SweepSpec.from_mapping(FAST)
    report = run_sweep(spec, tmp_path / "o")
    df = pd.read_parquet(tmp_path / "o").sort_values("point", ignore_index=True)
    assert list(df["point"]) == list(range(8)) and report.computed == (0, 1, 2, 3)
    assert (tmp_path / "o" / "_sweep.png").stat().st_size > 0
    for i in (0, 5):
        row = df.iloc[i]
        direct = scenario("demo").run(spec.options(spec.points()[i]))
        assert row["duration"] == spec.points()[i]["duration"]
        assert row["simulated_rotation"] == direct.simulated_rotation
        assert row["status"] == "ok"
    # the body rotation of a rest-to-rest stroke at zero momentum is the closed form (eq. 7)
    np.testing.assert_allclose(df["simulated_rotation"], df["closed_form_rotation"], atol=1e-6)
    again = run_sweep(spec, tmp_path / "o", figure=False)
    assert again.computed == () and again.skipped == (0, 1, 2, 3)
    other = SweepSpec.from_mapping({**FAST, "seed": 4})
    with pytest.raises(InvalidParameterError, match="out"):
        run_sweep(other, tmp_path / "o")


def test_infeasible_points_are_rows_with_their_error(tmp_path):
    spec = SweepSpec.from_mapping({"scenario": "demo", "method": "grid", "chunk": 1,
                                   "parameters": {"duration": {"values": [-1.0, 0.05]}},
                                   "fixed": {"settle": 0.0}})
    run_sweep(spec, tmp_path / "o")
    df = pd.read_parquet(tmp_path / "o").sort_values("point", ignore_index=True)
    assert df["status"][0].startswith("InvalidParameterError") and df["status"][1] == "ok"
    assert np.isnan(df["simulated_rotation"][0]) and np.isfinite(df["simulated_rotation"][1])


def test_kill_and_resume_computes_only_what_is_missing(tmp_path):
    spec_file = _toml(tmp_path / "s.toml", """
        scenario = "demo"
        method = "sobol"
        n = 16
        seed = 5
        chunk = 1
        [parameters]
        duration = { low = 0.1, high = 0.15 }
        """)
    out = tmp_path / "o"
    code = ("import sys; from reorient.sweep.cli import sweep; "
            "sweep([sys.argv[1], '--out', sys.argv[2], '--no-figure', '--no-progress'])")
    proc = subprocess.Popen([sys.executable, "-c", code, str(spec_file), str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if out.exists() and len(list(out.glob("chunk-*.parquet"))) >= 2:
            break
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    stale = out / ".chunk-00015.parquet.999999999.tmp"  # a dead writer's half-written chunk
    stale.write_bytes(b"partial")
    spec = SweepSpec.load(spec_file)
    chunks = {k: range(k, k + 1) for k in range(16)}
    before = Store(out).missing(chunks)
    assert 0 < len(before.chunks) < 16, "the kill landed before or after the whole sweep"
    report = run_sweep(spec, out, figure=False)
    assert report.computed == before.chunks
    df = pd.read_parquet(out)
    assert sorted(df["point"]) == list(range(16))  # none lost, none duplicated
    assert not list(out.glob(".*.tmp"))
    for k in (0, before.chunks[0], 15):
        _, rows = evaluate_chunk(spec.to_dict(), k)
        got = df[df["point"] == k].iloc[0]
        assert got["simulated_rotation"] == rows[0]["simulated_rotation"]


def test_a_corrupted_chunk_is_detected_and_recomputed(tmp_path):
    spec = SweepSpec.from_mapping(FAST)
    out = tmp_path / "o"
    run_sweep(spec, out, figure=False)
    clean = pd.read_parquet(out).sort_values("point", ignore_index=True)
    path = out / chunk_name(2)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    (out / chunk_name(3)).write_bytes(b"not parquet")
    report = run_sweep(spec, out, figure=False)
    assert report.corrupted == (2, 3) and report.computed == (2, 3)
    assert "corrupted" in report.summary()
    pd.testing.assert_frame_equal(pd.read_parquet(out).sort_values("point", ignore_index=True),
                                  clean)


def test_every_executor_writes_the_same_rows(tmp_path):
    spec = SweepSpec.from_mapping(FAST)
    tables = {}
    for name in ("inprocess", "processes", "dask"):
        run_sweep(spec, tmp_path / name, name, workers=2, figure=False)
        tables[name] = pd.read_parquet(tmp_path / name).sort_values("point", ignore_index=True)
    pd.testing.assert_frame_equal(tables["processes"], tables["inprocess"])
    pd.testing.assert_frame_equal(tables["dask"], tables["inprocess"])


def test_an_unreachable_scheduler_is_a_clear_error():
    with pytest.raises(InvalidParameterError, match="scheduler"), \
            executor("dask", scheduler="tcp://127.0.0.1:9", connect_timeout=0.5):
        pass
    with pytest.raises(InvalidParameterError, match="scheduler"), executor("processes",
                                                                            scheduler="x"):
        pass


def test_metrics_of_takes_numbers_and_table_cells():
    result = scenario("demo").run(scenario("demo").options(duration=0.05, settle=0.0))
    m = metrics_of(result)
    assert set(m) == {"simulated_rotation", "closed_form_rotation", "momentum_drift"}
    assert m["simulated_rotation"] == result.simulated_rotation


def test_fall_monte_carlo_is_a_sweep_and_success_is_the_touchdown(tmp_path):
    from reorient.plot.sweep import plot_success
    from reorient.sweep.montecarlo import fall_releases, fall_success

    spec = fall_releases(2, seed=1, chunk=1)
    run_sweep(spec, tmp_path / "o", figure=False)
    df = pd.read_parquet(tmp_path / "o").sort_values("point", ignore_index=True)
    ok = fall_success(df, tolerance=np.radians(5.0))
    for i in range(2):
        result = scenario("fall").run(spec.options(spec.points()[i]))
        roll_err, pitch_err = np.degrees(result.run("hybrid").touchdown_error[[2, 1]])
        margin = min(result.run("hybrid").limit_margin.values())
        assert bool(ok[i]) == bool(abs(roll_err) <= 5.0 and abs(pitch_err) <= 5.0 and margin >= 0)
    assert plot_success(df, ok, "initial_attitude.2", "initial_attitude.1", bins=2) is not None


def test_a_scenario_file_and_nested_key_paths(tmp_path):
    files = pytest.importorskip("reorient.scenarios.files")
    if "quadruped-tail" not in files.builtin():
        pytest.skip("no built-in planar scenario file")
    spec = SweepSpec.from_mapping({"scenario": "quadruped-tail", "method": "grid", "chunk": 1,
                                   "fixed": {"validate": False, "settle": 0.0},
                                   "parameters": {"model.appendage_mass": {"values": [1.0, 2.0]}}})
    opts = spec.options(spec.points()[1])
    assert opts.model.appendage_mass == 2.0 and opts.model.body_mass == 30.0
    run_sweep(spec, tmp_path / "o", figure=False)
    df = pd.read_parquet(tmp_path / "o").sort_values("point", ignore_index=True)
    assert list(df["model.appendage_mass"]) == [1.0, 2.0] and (df["status"] == "ok").all()
    direct = metrics_of(files.load("quadruped-tail").scenario.run(opts))
    assert all(df.iloc[1][k] == v for k, v in direct.items())


def test_cli_runs_a_spec_to_a_parquet_dataset(tmp_path):
    spec = _toml(tmp_path / "s.toml", """
        scenario = "demo"
        method = "grid"
        chunk = 2
        [parameters]
        duration = { values = [0.04, 0.05, 0.06] }
        [fixed]
        settle = 0.0
        """)
    r = CliRunner().invoke(sweep, [str(spec), "--out", str(tmp_path / "o"), "--no-progress"])
    assert r.exit_code == 0, r.output
    df = pd.read_parquet(tmp_path / "o")
    assert sorted(df["point"]) == [0, 1, 2] and sorted(df["duration"]) == [0.04, 0.05, 0.06]
    import pyarrow.parquet as pq

    meta = pq.read_schema(tmp_path / "o" / chunk_name(0)).metadata[b"reorient.sweep"]
    assert b'"scenario": "demo"' in meta and b"version" in meta


def test_fall_parameter_uncertainty_reaches_the_robot():
    files = pytest.importorskip("reorient.scenarios.files")
    if "hybrid-fall" not in files.builtin():
        pytest.skip("no built-in hybrid fall file")
    from reorient.sweep.montecarlo import fall_releases

    spec = fall_releases(4, seed=2, scenario="hybrid-fall", uncertainty={
        "robot.tail_mass": 0.1, "robot.tail_motor.stall_torque": 0.2, "robot.body_inertia.1.1": 0.1})
    base = files.load("hybrid-fall").options.robot
    for p in spec.points():
        robot = spec.options(p).robot
        assert robot.tail_mass == p["robot.tail_mass"]
        assert abs(robot.tail_mass / base.tail_mass - 1.0) <= 0.1
        assert robot.tail_motor.stall_torque == p["robot.tail_motor.stall_torque"]
        assert robot.body_inertia[1, 1] == p["robot.body_inertia.1.1"]
        assert robot.body_inertia[0, 0] == base.body_inertia[0, 0]
    assert base.body_inertia[1, 1] == files.load("hybrid-fall").options.robot.body_inertia[1, 1]


def test_robustness_command_counts_level_landings_and_resumes(tmp_path):
    """``reorient robustness``: the count it prints is the count of rows whose roll and pitch
    errors (the fall's own table, read back from Parquet) are within the tolerance with no stop
    margin below zero; one release's row equals the Python engine's fall at that release; a
    second run computes nothing; bad input is one line, exit 2."""
    from reorient.sweep.cli import robustness
    from reorient.sweep.montecarlo import SUCCESS_FIGURE, fall_releases

    out = tmp_path / "mc"
    args = ["--out", str(out), "--n", "8", "--seed", "4", "--tolerance-deg", "3", "--no-progress"]
    r = CliRunner().invoke(robustness, args)
    assert r.exit_code == 0, r.output
    df = pd.read_parquet(out).sort_values("point", ignore_index=True)
    level = ((df["hybrid: roll error (deg)"].abs() <= 3.0) & (df["hybrid: pitch error (deg)"].abs() <= 3.0)
             & (df[[c for c in df if c.endswith("limit margin (deg)")]] >= 0).all(axis=1))
    assert f"{int(level.sum())} of 8 releases landed level within 3 deg" in r.output
    assert (out / SUCCESS_FIGURE).stat().st_size > 0
    spec = fall_releases(8, seed=4)
    opts = spec.options(spec.points()[5])
    slow = scenario("fall").run(opts.__class__(**{**opts.__dict__, "engine": "python"}))
    np.testing.assert_allclose(df.loc[5, "hybrid: roll error (deg)"],
                               np.degrees(slow.run("hybrid").touchdown_error[2]), rtol=0, atol=1e-8)
    again = CliRunner().invoke(robustness, args)
    assert again.exit_code == 0 and "computed 0, already done 1" in again.output
    for bad, word in ((["--tolerance-deg", "-1"], "tolerance"), (["--uncertain", "robot"], "KEY=TOL"),
                      (["--configuration", "legs"], "configuration = 'legs'")):
        r = CliRunner().invoke(robustness, ["--out", str(tmp_path / "bad"), "--n", "2", *bad])
        assert r.exit_code == 2 and word in r.output, r.output
        assert "Traceback" not in r.output


def test_releases_default_to_the_configuration_using_every_group():
    from reorient.sweep.montecarlo import fall_releases

    assert dict(fall_releases(2).fixed)["configurations"] == ("hybrid",)
    two_axis = fall_releases(2, scenario="tail2-fall")
    assert dict(two_axis.fixed)["configurations"] == ("all",)
    assert two_axis.metric == "all: roll error (deg)"
    with pytest.raises(InvalidParameterError, match="scenario"):
        fall_releases(2, scenario="demo")

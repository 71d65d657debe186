"""Sweeps bounded up front and tied to their parent (issue 26).

* a spec is counted before a point is drawn: 10^8 points are refused at once naming ``n``,
  ``max_points`` lifts the limit, and a chunk's own slice of points equals the same points
  drawn whole (the samplers, independently: ``numpy`` / ``scipy.stats.qmc`` / ``itertools``);
* a point that errors is a counted row and ``reorient sweep`` exits 1;
* a SIGKILLed ``reorient sweep`` (``--executor processes`` or ``dask``) leaves no process
  behind (its session's processes listed from ``/proc``), and an interrupted write leaves no
  temporary file.
"""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.stats import qmc

from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.sweep import SweepSpec, run_sweep
from reorient.sweep.cli import sweep
from reorient.sweep.spec import MAX_POINTS

RANGE = {"duration": {"low": 0.1, "high": 0.2}}


def test_a_hundred_million_points_are_refused_before_any_is_drawn():
    start = time.perf_counter()
    with pytest.raises(InvalidParameterError, match=r"^n = 100000000 is invalid: .*max-points") as exc:
        SweepSpec.from_mapping({"scenario": "demo", "method": "sobol", "n": 10**8, "parameters": RANGE})
    assert exc.value.field == "n" and time.perf_counter() - start < 1.0
    # a grid of values lists only: the product is counted (10^4 x 10^4 = 10^8), naming parameters
    values = {"values": list(range(1, 10**4 + 1))}
    with pytest.raises(InvalidParameterError, match=r"^parameters = ") as exc:
        SweepSpec.from_mapping({"scenario": "demo", "method": "grid",
                                "parameters": {"kp": values, "kv": values}})
    spec = SweepSpec.from_mapping({"scenario": "demo", "method": "random", "n": MAX_POINTS + 1,
                                   "parameters": RANGE}, max_points=MAX_POINTS + 1)
    assert spec.n_points == MAX_POINTS + 1 and spec.n_chunks() == -(-(MAX_POINTS + 1) // 16)
    for bad, key in ((True, "n"), (2.0, "n")):
        with pytest.raises(InvalidTypeError, match=rf"^{key} = "):
            SweepSpec.from_mapping({"scenario": "demo", "method": "random", "n": bad, "parameters": RANGE})
    with pytest.raises(InvalidTypeError, match=r"^chunk = "):
        SweepSpec.from_mapping({"scenario": "demo", "method": "random", "n": 4, "chunk": True,
                                "parameters": RANGE})


def test_the_cli_refuses_a_huge_spec_in_one_line_and_max_points_lifts_it(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('scenario = "demo"\nmethod = "random"\nn = 100000000\n'
                    "[parameters]\nduration = { low = 0.1, high = 0.2 }\n")
    r = CliRunner().invoke(sweep, [str(spec), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and r.output.count("\n") == 1 and r.output.startswith("error: n = 100000000")
    assert not (tmp_path / "o").exists()
    r = CliRunner().invoke(sweep, [str(spec), "--out", str(tmp_path / "o"), "--max-points", "5"])
    assert r.exit_code == 2 and "at most 5 points" in r.output


@pytest.mark.parametrize("method", ["random", "sobol", "lhs", "grid"])
def test_a_chunk_draws_its_own_slice_of_the_same_points(method):
    axes = {"duration": {"low": 0.1, "high": 0.2}, "kp": {"values": [1.0, 2.0, 3.0]}}
    if method == "grid":
        axes["kv"] = {"values": [4.0, 5.0]}
    spec = SweepSpec.from_mapping({"scenario": "demo", "method": method, "n": 13 if method != "grid" else 3,
                                   "seed": 3, "parameters": axes})
    whole = spec.points()
    if method == "grid":
        want = [dict(zip(axes, c, strict=True)) for c in itertools.product(
            np.linspace(0.1, 0.2, 3), [1.0, 2.0, 3.0], [4.0, 5.0])]
    else:
        u = {"random": lambda: np.random.default_rng(3).random((13, 2)),
             "sobol": lambda: qmc.Sobol(2, scramble=True, seed=3).random(16)[:13],
             "lhs": lambda: qmc.LatinHypercube(2, seed=3).random(13)}[method]()
        want = [{"duration": 0.1 + 0.1 * a, "kp": [1.0, 2.0, 3.0][min(int(b * 3), 2)]} for a, b in u]
    assert len(whole) == spec.n_points == len(want)
    for got, ref in zip(whole, want, strict=True):
        assert got.keys() == ref.keys()
        np.testing.assert_allclose(list(got.values()), list(ref.values()), rtol=0, atol=1e-15)
    for a, b in ((0, 4), (4, 9), (9, 50), (5, 6)):
        assert spec.points(a, b) == whole[a:b]


def test_points_that_error_are_counted_and_exit_1(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(textwrap.dedent("""
        scenario = "demo"
        method = "grid"
        chunk = 1
        [fixed]
        settle = 0.0
        [parameters]
        duration = { values = [-1.0, -2.0, 0.05] }
        """))
    r = CliRunner().invoke(sweep, [str(spec), "--out", str(tmp_path / "o"), "--no-figure"])
    assert r.exit_code == 1, r.output
    assert r.output.startswith("[2 of 3 points failed; first: InvalidParameterError: duration = -1.0")
    assert r.output.rstrip().endswith("error: 2 of 3 points failed (first: InvalidParameterError: "
                                      "duration = -1.0 is invalid: must be > 0)")
    report = run_sweep(SweepSpec.load(spec), tmp_path / "o", figure=False)  # resumed: still counted
    assert report.computed == () and report.failed == 2


def _session(sid: int) -> list[int]:
    """Pids of the live (not zombie) processes of session ``sid``, read from /proc."""
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[3]) == sid and fields[0] != "Z":  # fields: state ppid pgrp session ...
            pids.append(int(entry))
    return pids


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_a_sigkilled_process_sweep_leaves_no_process_behind(tmp_path, executor):
    spec = tmp_path / "s.toml"
    spec.write_text('scenario = "demo"\nmethod = "sobol"\nn = 64\nchunk = 1\n'
                    "[parameters]\nduration = { low = 0.5, high = 0.6 }\n")
    out = tmp_path / "o"
    code = "import sys; from reorient.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", code, "sweep", str(spec), "--out", str(out),
                             "--executor", executor, "--workers", "2", "--no-progress",
                             "--no-figure"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and proc.poll() is None:
            if len(_session(proc.pid)) >= 4 and list(out.glob("chunk-*.parquet")):
                break  # the parent, two workers and the resource tracker (or Dask's nannies), chunks flowing
            time.sleep(0.05)
        alive = _session(proc.pid)
        assert proc.poll() is None and len(alive) >= 4, "the sweep did not start its workers"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and _session(proc.pid):
            time.sleep(0.1)
        assert _session(proc.pid) == [], f"left behind: {_session(proc.pid)} of {alive}"
    finally:
        for pid in _session(proc.pid):
            os.kill(pid, signal.SIGKILL)


def test_an_interrupted_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    from reorient.sweep import store

    def interrupted(fd: int) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(store.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        store._atomic_write(tmp_path / "x.json", b"{}")
    assert list(tmp_path.iterdir()) == []

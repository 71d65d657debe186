"""``reorient compile`` (reorient.scenarios.warm): its jobs reach every built-in scenario, it runs
them in fresh processes and says what it did; a complete run stamps the cache folder."""

from __future__ import annotations

from click.testing import CliRunner

from reorient.cli import cli
from reorient.scenarios import warm
from reorient.scenarios.files import builtin


def test_the_jobs_cover_every_builtin_scenario_and_every_job_is_grouped_once():
    assert set(builtin()) <= set(warm.JOBS)
    grouped = [name for group in warm.GROUPS for name in group]
    assert sorted(grouped) == sorted(warm.JOBS)
    from reorient.sim import batch_kernels

    kinds = {name for name in warm.JOBS if name.startswith("planar batch")}
    assert len(kinds) == 5 == len({batch_kernels.KIND_PD, batch_kernels.KIND_TIME_BANG,
                                   batch_kernels.KIND_EVENT_BANG, batch_kernels.KIND_TAIL,
                                   batch_kernels.KIND_BODY})


def test_a_partial_run_reports_its_jobs_and_leaves_no_stamp(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    report = warm.compile_kernels(1, groups=[("quadruped-tail",)])
    assert [name for name, _ in report.jobs] == ["quadruped-tail"]
    assert report.folder == tmp_path and report.processes == 1
    assert report.wall >= report.jobs[0][1] > 0.0
    assert not (tmp_path / warm.STAMP).exists()
    text = warm.describe(report)
    assert text.startswith(("compiled the kernels of 1 jobs", "kernels already compiled: 1 jobs"))
    assert "quadruped-tail" in text and str(tmp_path) in text


def test_ensure_compiled_does_nothing_once_stamped(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    (tmp_path / warm.STAMP).write_text("done\n")
    assert warm.ensure_compiled() is None


def test_a_bad_process_count_is_one_line_and_exit_2():
    result = CliRunner().invoke(cli, ["compile", "--processes", "0"])
    assert result.exit_code == 2 and "processes" in result.output

"""No scenario summarises a run it should not trust (issue 26, "honest results").

Every trajectory any run makes is given a status by the test (a data property on
:class:`~reorient.trajectory.Trajectory`, which wins over the stored field), and every
registered scenario (and the scenario files' ``planar``) is run with its defaults:

* every run FAILED: the scenario raises :class:`SimulationFailedError` (it checked the run,
  ``traj.check``, before building a result from it), never returns a result — the check
  ``biped_balance(push=1e300)`` once skipped, summarising a FAILED MuJoCo run as "recovered";
* every run INACCURATE: the result is returned, and its report record flags the run
  (:attr:`RunRecord.flagged`, the report's banner and exit status 1), so the summary never hides it.
"""

from __future__ import annotations

import warnings

import pytest

import reorient.scenarios  # noqa: F401  (registers every scenario)
from reorient.errors import SimulationFailedError
from reorient.report.record import RunRecord
from reorient.scenarios.planar import planar_scenario
from reorient.scenarios.registry import SCENARIOS
from reorient.trajectory import Status, Trajectory

#: options that keep a scenario's run short (the check does not depend on its length)
QUICK = {"biped-balance": {"duration": 0.2}, "biped-jump": {"settle": 0.1, "max_flight": 0.5},
         "biped-stance": {"cruise": 0.0}, "fall": {"height": 0.2}}


def _scenarios():
    out = dict(SCENARIOS)
    out.setdefault("planar", planar_scenario())
    return sorted(out.items())


def _forced(monkeypatch: pytest.MonkeyPatch, status: Status) -> None:
    def get(self: Trajectory) -> Status:
        return status

    def keep(self: Trajectory, value: Status) -> None:  # the dataclass init's store, ignored
        object.__setattr__(self, "_given_status", value)

    monkeypatch.setattr(Trajectory, "status", property(get, keep))


def _run(sc):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sc.run(**QUICK.get(sc.name, {}))


def test_every_scenario_is_listed():
    names = {name for name, _ in _scenarios()}
    assert {"biped-balance", "biped-jump", "biped-stance", "biped-flight", "demo", "fall",
            "planar", "template-tail"} <= names, names


@pytest.mark.parametrize(("name", "sc"), _scenarios(), ids=[n for n, _ in _scenarios()])
def test_a_failed_run_is_never_summarised(name, sc, monkeypatch):
    _forced(monkeypatch, Status.FAILED)
    with pytest.raises(SimulationFailedError):
        result = _run(sc)
        pytest.fail(f"{name} summarised a FAILED run: {result.summary()[:200]}")


@pytest.mark.parametrize(("name", "sc"), _scenarios(), ids=[n for n, _ in _scenarios()])
def test_an_inaccurate_run_is_flagged(name, sc, monkeypatch):
    _forced(monkeypatch, Status.INACCURATE)
    result = _run(sc)
    record = RunRecord(sc, result, "test", "0", "2026-01-01T00:00:00Z", 0.0)
    assert record.flagged, f"{name}: an INACCURATE run not flagged ({result.summary()[:200]})"
    assert record.failed

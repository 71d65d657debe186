"""Every runner: each module registers its scenarios in :mod:`.registry` (name -> runner,
options dataclass, description, file keys, step count); :func:`run` runs one by name.

* ``fall``: :func:`.fall.falling`, :class:`FallOptions` -> :class:`FallResult`
* ``planar``: :func:`.planar.run_planar`, :class:`~.planar.PlanarOptions` ->
  :class:`~.planar.PlanarManeuver`
* ``biped-stance``: :func:`.biped.stance_demo`, :class:`StanceOptions` -> :class:`StanceResult`
* ``biped-flight``: :func:`.biped.flight_correction`, :class:`FlightOptions` ->
  :class:`FlightCorrection`
* ``biped-balance``, ``biped-jump``: :mod:`.biped_ground`
* ``template-tail``: :func:`.template_tail.nonlinear_tail_comparison`,
  :class:`TailComparisonOptions` -> :class:`NonlinearTailComparison`
* ``machairas``: :func:`.studies.run_study`, :class:`StudyOptions` -> :class:`StudyResult`
* ``demo``: :func:`.demo.planar_demo`, :class:`DemoOptions` -> :class:`PlanarDemo`

The names below are imported on first use (PEP 562), so importing this package, its registry
or its file reader loads no scenario (and no numba, Pinocchio or MuJoCo) until one is asked for.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from reorient.scenarios.biped import (
        FlightCorrection,
        FlightOptions,
        StanceOptions,
        StanceResult,
        flight_correction,
        stance_demo,
    )
    from reorient.scenarios.biped_ground import (
        BalanceOptions,
        BalanceResult,
        JumpOptions,
        JumpResult,
        biped_balance,
        biped_jump,
    )
    from reorient.scenarios.demo import DemoOptions, PlanarDemo, planar_demo
    from reorient.scenarios.fall import (
        FallOptions,
        FallResult,
        FallRun,
        FallSetup,
        fall_setup,
        falling,
    )
    from reorient.scenarios.registry import SCENARIOS, Scenario, register, run, scenario
    from reorient.scenarios.studies import StudyOptions, StudyResult, machairas, run_study
    from reorient.scenarios.template_tail import (
        NonlinearTailComparison,
        TailComparisonOptions,
        nonlinear_tail_comparison,
    )

_MODULES = {
    "biped": ("FlightCorrection", "FlightOptions", "StanceOptions", "StanceResult",
              "flight_correction", "stance_demo"),
    "biped_ground": ("BalanceOptions", "BalanceResult", "JumpOptions", "JumpResult",
                     "biped_balance", "biped_jump"),
    "demo": ("DemoOptions", "PlanarDemo", "planar_demo"),
    "fall": ("FallOptions", "FallResult", "FallRun", "FallSetup", "fall_setup", "falling"),
    "registry": ("SCENARIOS", "Scenario", "register", "run", "scenario"),
    "studies": ("StudyOptions", "StudyResult", "machairas", "run_study"),
    "template_tail": ("NonlinearTailComparison", "TailComparisonOptions",
                      "nonlinear_tail_comparison"),
}
#: public name -> the module of this package it is imported from on first use
_LAZY = {name: module for module, names in _MODULES.items() for name in names}


def __getattr__(name: str) -> Any:
    """Import a public name on first access and keep it in the package namespace."""
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'reorient.scenarios' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f"reorient.scenarios.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "SCENARIOS",
    "BalanceOptions",
    "BalanceResult",
    "DemoOptions",
    "FallOptions",
    "FallResult",
    "FallRun",
    "FallSetup",
    "FlightCorrection",
    "FlightOptions",
    "JumpOptions",
    "JumpResult",
    "NonlinearTailComparison",
    "PlanarDemo",
    "Scenario",
    "StanceOptions",
    "StanceResult",
    "StudyOptions",
    "StudyResult",
    "TailComparisonOptions",
    "biped_balance",
    "biped_jump",
    "fall_setup",
    "falling",
    "flight_correction",
    "machairas",
    "nonlinear_tail_comparison",
    "planar_demo",
    "register",
    "run",
    "run_study",
    "scenario",
    "stance_demo",
]

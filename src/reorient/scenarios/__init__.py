"""Every runner: each module registers its scenarios in :mod:`.registry` (name -> runner,
options dataclass, description); :func:`run` runs one by name.

* ``fall``: :func:`.fall.falling`, :class:`FallOptions` -> :class:`FallResult`
* ``biped-stance``: :func:`.biped.stance_demo`, :class:`StanceOptions` -> :class:`StanceResult`
* ``biped-flight``: :func:`.biped.flight_correction`, :class:`FlightOptions` ->
  :class:`FlightCorrection`
* ``template-tail``: :func:`.template_tail.nonlinear_tail_comparison`,
  :class:`TailComparisonOptions` -> :class:`NonlinearTailComparison`
* ``machairas``: :func:`.studies.run_study`, :class:`StudyOptions` -> :class:`StudyResult`
* ``demo``: :func:`.demo.planar_demo`, :class:`DemoOptions` -> :class:`PlanarDemo`
"""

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
from reorient.scenarios.fall import FallOptions, FallResult, FallRun, FallSetup, fall_setup, falling
from reorient.scenarios.registry import SCENARIOS, Scenario, register, run, scenario
from reorient.scenarios.studies import StudyOptions, StudyResult, machairas, run_study
from reorient.scenarios.template_tail import (
    NonlinearTailComparison,
    TailComparisonOptions,
    nonlinear_tail_comparison,
)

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

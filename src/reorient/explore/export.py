"""The robot of a scenario file as URDF or MJCF text (``reorient export``).

The robot is the one the scenario runs (:func:`scenario_robot`): the planar builder's
description (:func:`reorient.robot.builders.planar`, with its motor) for a ``planar`` file,
the fall's :attr:`~reorient.scenarios.fall.FallOptions.spec` (the hybrid robot, a two-axis
tail, a URDF with its groups) for a ``fall`` file. Both writers are the description's own
(:meth:`~reorient.robot.spec.RobotSpec.to_urdf`, :meth:`~reorient.robot.spec.RobotSpec.to_mjcf`);
the MJCF is the model the scenario's MuJoCo check runs (a planar root for a planar robot,
gravity off: it does not act on the attitude about the CoM; the scenario's step ``dt``), so
``python -m mujoco.viewer --mjcf OUT`` opens the robot the check simulates.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from reorient.errors import InvalidParameterError
from reorient.files import atomic_path

if TYPE_CHECKING:
    from reorient.robot import RobotSpec
    from reorient.scenarios.files import ScenarioFile

#: the formats ``reorient export`` writes
FORMATS = ("urdf", "mjcf")


@dataclass(frozen=True)
class ScenarioRobot:
    """The robot a scenario runs: its :attr:`spec`, the MuJoCo step ``dt`` (s) its check
    takes, and the planar root joints of a planar robot (None: a free joint)."""

    spec: RobotSpec
    dt: float
    planar_root: tuple[str, ...] | None = None

    def text(self, fmt: str) -> str:
        """The robot as ``fmt`` (one of :data:`FORMATS`)."""
        if fmt == "urdf":
            return self.spec.to_urdf()
        if fmt == "mjcf":
            return self.spec.to_mjcf(self.dt, planar_root=self.planar_root)
        raise InvalidParameterError("format", fmt, f"one of {FORMATS}")


def scenario_robot(sf: ScenarioFile) -> ScenarioRobot:
    """The robot of a scenario file (module docstring); :class:`InvalidParameterError` for a
    scenario whose robot is not a description of its own (the registered runners)."""
    from reorient.scenarios.files import robot_scenarios

    kind = sf.scenario.name
    o = sf.options
    if kind == "planar":
        from reorient.robot import builders
        from reorient.sim.mujoco import PLANAR_ROOT

        return ScenarioRobot(builders.planar(o.model, o.motor), o.dt, PLANAR_ROOT)
    if kind == "fall":
        return ScenarioRobot(o.spec, o.dt)
    raise InvalidParameterError("scenario", kind, f"a scenario with a robot to export "
                                f"({', '.join(robot_scenarios())})")


def export(sf: ScenarioFile, fmt: str, out: str | Path) -> Path:
    """Write the robot of ``sf`` as ``fmt`` to ``out`` (whole or not at all,
    :func:`reorient.files.atomic_path`)."""
    text = scenario_robot(sf).text(fmt)
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(out)


__all__ = ["FORMATS", "ScenarioRobot", "export", "scenario_robot"]

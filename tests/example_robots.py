"""Every URDF of ``example-robot-data`` as a new user would bring it (issue 21's table).

:func:`case` loads one file and either refuses it for a stated reason (:data:`REASONS`) or
picks its appendage groups: the (at most :data:`GROUPS`) joints with known URDF effort and
velocity whose column of ``B`` (the momentum a unit rate moves, at the rest shape) is the
largest, each with the motor of its joints' ``<limit>`` (:meth:`AppendageGroup.urdf_limits`),
or :data:`USER_MOTOR` where those are placeholders (as a user would give one).
Shared by ``tests/test_robot_files.py`` and ``tools/robot_table.py``.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from importlib.metadata import distribution
from pathlib import Path

import numpy as np

from reorient.errors import InvalidParameterError
from reorient.models.stops import STOP_STEP_LIMIT
from reorient.motor import Motor
from reorient.robot import DescriptionWarning, FixedBaseError, RobotSpec, UnphysicalBodyError
from reorient.robot.stops import joint_stops
from reorient.scenarios.fall import DEFAULT_STEP, FallOptions, fall_step

ROBOTS = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")))
#: most appendage groups picked per robot
GROUPS = 3
#: the motor a user gives a group whose joints' URDF effort or velocity is a placeholder
USER_MOTOR = Motor.from_output(2.0, 20.0)
#: the stated reasons a file is refused, by the text its error carries
REASONS = {
    "fixed to the world": "cannot reorient in flight",
    "an unphysical moving body": "physical inertias (links merged across fixed joints)",
    "no links (an unexpanded xacro)": "expand the xacro first",
    "a <mimic> of a joint the file does not have": "mimic",
}


def files() -> list[Path]:
    """The 69 URDFs, sorted."""
    return sorted(ROBOTS.rglob("*.urdf"))


@dataclass(frozen=True)
class Case:
    """One file: ``spec`` with its groups and motors, or ``refusal`` (a key of
    :data:`REASONS`, or ``"no moving joint"``) with the error's text in ``message``."""

    path: Path
    spec: RobotSpec | None
    refusal: str = ""
    message: str = ""
    warnings: int = 0
    user_motor: bool = False
    """A group's joints give no effort or velocity (URDF placeholders): :data:`USER_MOTOR`."""

    @property
    def name(self) -> str:
        return str(self.path.relative_to(ROBOTS))

    @property
    def dt(self) -> float:
        """The fall's step: the default (:func:`reorient.scenarios.fall.fall_step`, 1 ms halved
        until every stop resolves: a stop that holds a strong motor on a light link rings fast)."""
        return fall_step(FallOptions(self.spec))

    @property
    def refused_at_default(self) -> bool:
        """A stop of this robot rings too fast for 1 ms (:func:`reorient.models.stops.check_step`)."""
        stops = joint_stops(self.spec).stops if self.spec is not None else ()
        return any(s.frequency * DEFAULT_STEP > STOP_STEP_LIMIT for s in stops)


def case(path: Path) -> Case:
    """Load ``path`` and pick its groups (module docstring)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DescriptionWarning)
        try:
            tree = RobotSpec.from_urdf(path)
        except (FixedBaseError, UnphysicalBodyError, InvalidParameterError) as exc:
            for reason, text in REASONS.items():
                if text in str(exc):
                    return Case(path, None, reason, str(exc))
            raise
        n_warnings = len(caught)
    joints = {j.name: j for j in tree.joints}
    moving = [j.name for j in tree.joints if j.moving and j.mimic is None]
    if not moving:
        return Case(path, None, "no moving joint", "nothing to reorient with")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        everything = RobotSpec.from_urdf(path, appendages=moving)
        reduced = everything.reduced()
        _, B = reduced.momentum_matrices(reduced.rest_shape)
        order = np.argsort(-np.linalg.norm(B, axis=0), kind="stable")[:GROUPS]
        picked = [everything.appendages[k].joints[0] for k in sorted(order)]
        spec = RobotSpec.from_urdf(path, appendages=picked)
        groups, user = [], False
        for g in spec.appendages:
            try:
                limits = g.urdf_limits(joints)
                motor = Motor.from_output(limits.effort, limits.velocity)
            except InvalidParameterError:  # a placeholder effort or velocity: the user's motor
                motor, user = USER_MOTOR, True
            groups.append(dataclasses.replace(g, motor=motor))
        spec = dataclasses.replace(spec, appendages=tuple(groups))
    return Case(path, spec, warnings=n_warnings, user_motor=user)

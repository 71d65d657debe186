"""A URDF quadruped (Unitree Go2, from the example-robot-data package) dropped from 1 m at a
roll of 20 deg, levelled before touchdown by swinging its twelve leg joints.

Each leg joint is its own appendage group, at a standing posture (phi = 0 there), driven by
a motor with the URDF joint's effort (stall torque, N m) and velocity (no-load speed, rad/s).
Run: ``python examples/urdf_quadruped.py`` (needs the test extra: ``example-robot-data``).
"""

import dataclasses
import math
from importlib.metadata import distribution
from pathlib import Path

import numpy as np

from reorient.motor import Motor
from reorient.robot import RobotSpec
from reorient.robot.parts import AppendageGroup
from reorient.scenarios import falling

URDF = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/go2_description/urdf/go2.urdf")))
POSTURE = {"hip": 0.0, "thigh": 0.8, "calf": -1.6}  # rad: a standing posture of each leg

joints = [f"{leg}_{j}_joint" for leg in ("FL", "FR", "RL", "RR") for j in POSTURE]
spec = RobotSpec.from_urdf(URDF, appendages=joints)
groups = tuple(AppendageGroup(j, (j,), offsets=(POSTURE[j.split("_")[1]],),
                              motor=Motor.from_output(spec.joint(j).effort, spec.joint(j).velocity))
               for j in joints)
go2 = dataclasses.replace(spec, appendages=groups)

print(f"{go2.name}: {len(go2.links)} links, {len(go2.appendages)} leg groups, "
      f"mass {sum(link.mass for link in go2.links):.4f} kg")
result = falling(go2, height=1.0, initial_attitude=(0.0, 0.0, math.radians(20.0)),
                 configurations=("all",))
yaw, pitch, roll = np.degrees(result.touchdown_error)
print(f"touchdown error: roll {roll:+.4f} deg, pitch {pitch:+.4f} deg, yaw {yaw:+.4f} deg")

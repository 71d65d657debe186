"""The wheeled biped on a floor in MuJoCo: real contact between a cylinder wheel and a plane.

The MJCF is the robot description's own (:func:`reorient.robot.builders.biped` written by
:func:`reorient.robot.mjcf.write_mjcf` as the planar chain of
:func:`reorient.sim.mujoco.biped_flight_mjcf`: slides ``x0``, ``y0``, hinge ``theta0`` on the wheel,
hinges ``theta1..3``, motors ``tau_theta1..3``, gravity ``(0, -g, 0)``, RK4), with contact
switched on and two geoms added (:func:`ground_mjcf`):

* the floor: a ``plane`` through the origin whose normal (its ``z`` axis) is world ``+y``;
* the wheel: a ``cylinder`` of the wheel radius about the wheel body's ``z`` axis (the axle),
  massless (the body's explicit ``<inertial>`` is the wheel's mass and inertia, so the geom
  adds none; MuJoCo uses the geom's inertia only for a body without ``<inertial>``).

The contact (MuJoCo documentation, Modeling: contact; XML reference: ``geom``, ``option``) has
``condim = 3`` (normal force and tangential friction, no torsional or rolling friction: the
rolling-without-slip model), sliding friction ``mu`` on both geoms (MuJoCo takes the larger),
an elliptic friction cone with ``impratio`` :data:`IMPRATIO` (friction much harder than the
normal direction, so the wheel's creep under traction is small), ``solref = (timeconst, 1)``
with ``timeconst`` :data:`CONTACT_TIMECONST` (critically damped, at least two steps: MuJoCo's
``refsafe``) and ``solimp`` :data:`CONTACT_SOLIMP` (impedance near 1: stiff, little leak). No
other body has a geom, so the wheel–floor pair is the only contact. The axle's height ``y0``
above the floor is the state's ``y0``: standing, the wheel radius less the contact's static
penetration (a few micrometres with these settings).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from reorient._validate import positive
from reorient.errors import InvalidParameterError
from reorient.models.biped import FLOATING_COORDINATES, FlightModel
from reorient.robot import builders
from reorient.robot.urdf import format_number, format_vector
from reorient.sim.hold import Controller
from reorient.sim.loop import drive
from reorient.sim.mujoco_engine import PlanarChain
from reorient.trajectory import Trajectory

#: contact time constant (s) and damping ratio of the wheel–floor contact
CONTACT_TIMECONST = 0.004
CONTACT_DAMPRATIO = 1.0
#: contact impedance ``(d0, d_width, width, midpoint, power)``
CONTACT_SOLIMP = (0.99, 0.99, 0.001, 0.5, 2.0)
#: ratio of frictional to normal constraint impedance (elliptic cone)
IMPRATIO = 10.0
#: the wheel cylinder's half width along the axle (m); it does not enter the planar dynamics
WHEEL_HALF_WIDTH = 0.02
#: default sliding friction coefficient (rubber on concrete)
DEFAULT_FRICTION = 1.0
#: names of the two geoms
FLOOR_GEOM, WHEEL_GEOM = "floor", "wheel_tyre"


def ground_mjcf(model: FlightModel, friction: float = DEFAULT_FRICTION, dt: float = 1e-3) -> str:
    """MJCF text of ``model``'s robot on a floor (module docstring); ``friction`` > 0, ``dt`` (s)
    at least half the contact time constant."""
    if not isinstance(model, FlightModel):
        raise InvalidParameterError("model", model, "a FlightModel")
    mu = positive("friction", friction)
    dt = positive("dt", dt)
    if CONTACT_TIMECONST < 2.0 * dt:
        raise InvalidParameterError("dt", dt, f"<= {CONTACT_TIMECONST / 2:g} s (two steps per "
                                    "contact time constant, MuJoCo's refsafe)")
    text = builders.biped(model.params, model.wheel).to_mjcf(
        dt, gravity=(0.0, -model.gravity, 0.0), planar_root=FLOATING_COORDINATES[:3])
    root = ET.fromstring(text)
    option = root.find("option")
    assert option is not None
    for flag in option.findall("flag"):
        option.remove(flag)
    option.set("cone", "elliptic")
    option.set("impratio", format_number(IMPRATIO))
    contact = {"condim": "3", "friction": format_vector([mu, 0.0, 0.0]),
               "solref": format_vector([CONTACT_TIMECONST, CONTACT_DAMPRATIO]),
               "solimp": format_vector(CONTACT_SOLIMP)}
    world = root.find("worldbody")
    assert world is not None
    ET.SubElement(world, "geom", name=FLOOR_GEOM, type="plane", size="0 0 1", pos="0 0 0",
                  zaxis="0 1 0", **contact)
    wheel = world.find("body")
    assert wheel is not None
    ET.SubElement(wheel, "geom", name=WHEEL_GEOM, type="cylinder", mass="0",
                  size=format_vector([model.wheel.radius, WHEEL_HALF_WIDTH]), **contact)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


class GroundChain(PlanarChain):
    """:func:`ground_mjcf` as an engine in ``FlightModel``'s layout; the contact is an external
    force, so a run is not held to momentum conservation."""

    momentum_conserved = False

    def __init__(self, model: FlightModel, friction: float = DEFAULT_FRICTION,
                 dt: float = 1e-3) -> None:
        super().__init__(ground_mjcf(model, friction, dt))
        self._floor = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)

    def contact_force(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Total floor reaction on the wheel ``(F_x, F_y)`` (N, world frame) at state ``x`` under
        the joint torques ``u``."""
        self.set_state(np.asarray(x, dtype=float))
        self.set_input(np.asarray(u, dtype=float))
        mujoco.mj_forward(self.model, self.data)
        total = np.zeros(3)
        wrench = np.zeros(6)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            mujoco.mj_contactForce(self.model, self.data, i, wrench)
            # wrench in the contact frame (rows of c.frame), on geom2 from geom1
            f = c.frame.reshape(3, 3).T @ wrench[:3]
            total += f if c.geom1 == self._floor else -f
        return total[:2]


def ground_rollout(model: FlightModel, controller: Controller, x0: np.ndarray, t_final: float,
                   friction: float = DEFAULT_FRICTION, dt: float = 1e-3,
                   control_period: float | None = None) -> Trajectory:
    """Closed-loop MuJoCo run of the biped on the floor, with :func:`reorient.simulate`'s hold
    and steps (:func:`reorient.sim.loop.drive`); ``x0`` in ``FlightModel``'s layout."""
    return drive(GroundChain(model, friction, dt), controller, x0, t_final, dt, control_period,
                 drift_tol=math.inf)


__all__ = ["CONTACT_SOLIMP", "CONTACT_TIMECONST", "DEFAULT_FRICTION", "IMPRATIO", "GroundChain",
           "ground_mjcf", "ground_rollout"]

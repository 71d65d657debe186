"""Builders: every robot family of the package as one :class:`~reorient.robot.spec.RobotSpec`.

Each builder writes the family's geometry and inertias once, as links and joints; the URDF,
the MJCF, the reduced model and the plant then come from the spec. The planar families (the planar
tail paper's body + appendage of every geometry, the motor template report's limb assemblage, the wheeled
biped appendix's biped) are
3-D trees whose joints all turn about the world ``z`` axis: their motion in the ``x-y`` plane
is the planar model's, and the out-of-plane inertias (which never act in the plane) copy the
in-plane one so every link obeys the triangle inequality.
"""

from __future__ import annotations

import math

import numpy as np

from reorient._validate import typed_args
from reorient.errors import InvalidParameterError
from reorient.models.biped import BipedParams, WheelParams
from reorient.models.hybrid import TAIL_JOINT, WHEEL_JOINTS, HybridParams, wheel_positions
from reorient.models.limbs import LimbAssemblage
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor
from reorient.robot.parts import AppendageGroup, Joint, Link, Mimic
from reorient.robot.spec import RobotSpec

#: the axis every planar joint turns about
_Z = (0.0, 0.0, 1.0)
#: joint names of the planar body + appendage and of the biped's three joints
PLANAR_JOINT = "q"
BIPED_JOINTS = ("theta1", "theta2", "theta3")


def _planar_inertia(value: float) -> np.ndarray:
    return float(value) * np.eye(3)


def _drive(motor: Motor) -> dict[str, float]:
    """URDF ``<limit>`` effort and velocity of a joint driven by ``motor``."""
    return {"effort": motor.torque_limit, "velocity": motor.output_no_load_speed}


#: radius of gyration (m) of a motor rotor drawn as its own link: its mass ``J_r / r^2``
#: (at most half the body's) moves from the body to the rotor at the body CoM, so the system's
#: mass, CoM and inertia stay the model's
ROTOR_GYRATION = 0.01
#: the rotor's joint in a planar spec
ROTOR_JOINT = "rotor"


@typed_args
def planar(model: PlanarTwoBody, motor: Motor | None = None) -> RobotSpec:
    """The planar tail paper's body + appendage: the body CoM at the root's origin, the hinge ``r`` along
    the body ``x`` axis, the appendage's CoM ``l`` along its own ``x`` axis, joint ``q`` about
    ``z`` (the planar tail paper Table 1), revolute within the model's stops if it has them,
    else continuous. A motor rotor (``model.rotor_inertia``, ``rotor_ratio``) is a real body:
    a link at the body CoM spinning about ``z`` on joint :data:`ROTOR_JOINT`, a ``<mimic>``
    follower of ``q`` with the gear ratio as multiplier (``rotor = G q`` relative to the body);
    the body keeps ``I0 - J_r``, so the locked system is the model's."""
    J, G = model.rotor_inertia, model.rotor_ratio
    if J >= model.body_inertia:
        raise InvalidParameterError("model.rotor_inertia", J, f"< body_inertia = {model.body_inertia:g} "
                                    "(the body's inertia counts its rotor locked)")
    m_rotor = min(0.5 * model.body_mass, J / ROTOR_GYRATION**2)
    links = [Link("body", model.body_mass - m_rotor, inertia=_planar_inertia(model.body_inertia - J)),
             Link("appendage", model.appendage_mass, (model.appendage_length, 0.0, 0.0),
                  _planar_inertia(model.appendage_inertia))]
    kind, limits = ("continuous", {}) if model.limits is None else \
        ("revolute", {"lower": model.limits[0], "upper": model.limits[1],
                      # the torque its stop holds (models.stops.joint_torques reads it)
                      "effort": model.stop_holding_torque or math.inf})
    joints = [Joint(PLANAR_JOINT, kind, "body", "appendage",
                    xyz=(model.hinge_offset, 0.0, 0.0), axis=_Z, **limits)]
    if J > 0.0:  # a thin disc: J_r about its spin axis, J_r / 2 across
        links.append(Link("rotor", m_rotor, inertia=np.diag([0.5 * J, 0.5 * J, J])))
        joints.append(Joint(ROTOR_JOINT, "continuous", "body", "rotor", axis=_Z,
                            mimic=Mimic(PLANAR_JOINT, G, 0.0)))
    return RobotSpec("planar_two_body", tuple(links), tuple(joints), "body",
                     (AppendageGroup(PLANAR_JOINT, (PLANAR_JOINT,), motor=motor),))


@typed_args
def limbs(model: LimbAssemblage, motor: Motor | None = None) -> RobotSpec:
    """The motor template report's assemblage: limb ``i`` pivots about ``z`` at ``ell_i`` along the body axis,
    its CoM ``s_i l_i`` along the limb axis; all limbs are one group ``limbs`` (the
    synchronised angle ``theta_r``, ratio 1 each)."""
    links = [Link("body", model.body_mass, inertia=_planar_inertia(model.body_inertia))]
    joints = []
    names = tuple(f"limb_{i + 1}" for i in range(model.n_limbs))
    for i, name in enumerate(names):
        links.append(Link(f"{name}_link", float(model.limb_masses[i]),
                          (float(model.phases[i] * model.limb_lengths[i]), 0.0, 0.0),
                          _planar_inertia(model.limb_inertias[i])))
        joints.append(Joint(name, "continuous", "body", f"{name}_link",
                            xyz=(float(model.pivot_positions[i]), 0.0, 0.0), axis=_Z))
    return RobotSpec("limb_assemblage", tuple(links), tuple(joints), "body",
                     (AppendageGroup("limbs", names, motor=motor),))


@typed_args
def hybrid(params: HybridParams, independent_wheels: bool = False) -> RobotSpec:
    """The hybrid robot appendix's robot (geometry in :mod:`reorient.models.hybrid`): tail hinge ``P =
    [-l_B, 0, 0]`` about body ``x`` with the tail CoM ``l_T`` along the tail's ``z``; wheels at
    ``W_i`` spinning about body ``y``, real bodies with their own inertia. Groups: ``wheel``
    (all four, one coordinate, driven by four wheel motors in parallel) and ``tail``; or one
    group per wheel with ``independent_wheels``."""
    p = params
    links = [Link("body", p.body_mass, inertia=p.body_inertia),
             Link("tail_link", p.tail_mass, (0.0, 0.0, p.l_T), p.tail_inertia)]
    joints = [Joint(TAIL_JOINT, "revolute", "body", "tail_link", xyz=(-p.l_B, 0.0, 0.0),
                    axis=(1.0, 0.0, 0.0), lower=p.tail_limits[0], upper=p.tail_limits[1],
                    **_drive(p.tail_motor))]
    for name, xyz in zip(WHEEL_JOINTS, wheel_positions(p), strict=True):
        links.append(Link(f"{name}_link", p.wheel_mass, inertia=np.diag(p.wheel_inertia)))
        joints.append(Joint(name, "continuous", "body", f"{name}_link", xyz=tuple(xyz),
                            axis=(0.0, 1.0, 0.0), **_drive(p.wheel_motor)))
    if independent_wheels:
        wheels = tuple(AppendageGroup(n, (n,), motor=p.wheel_motor) for n in WHEEL_JOINTS)
    else:
        wheels = (AppendageGroup("wheel", WHEEL_JOINTS, motor=p.wheel_coordinate_motor),)
    return RobotSpec("hybrid_tail_wheel", tuple(links), tuple(joints), "body",
                     (*wheels, AppendageGroup(TAIL_JOINT, (TAIL_JOINT,), motor=p.tail_motor)))


@typed_args
def biped(params: BipedParams | None = None, wheel: WheelParams | None = None) -> RobotSpec:
    """The wheeled biped appendix's wheeled biped in flight: the wheel (mass ``m0``, inertia ``I0`` at
    the axle)
    is the free root; shank, thigh and torso hang in series on joints ``theta1..3`` about
    ``z``. Each link points along its own ``+y``; with the lever table ``Lambda =
    BipedParams.levers`` link ``a``'s CoM is ``Lambda[a, a]`` along it and the next joint
    ``Lambda[2, a]`` along it (the conventions of :mod:`reorient.models.biped`); the joints
    turn freely (the flight model has no stops).
    """
    p = BipedParams.default() if params is None else params
    w = WheelParams.default() if wheel is None else wheel
    lam = p.levers
    names = ("wheel", "shank", "thigh", "torso")
    masses, inertias = (w.mass, p.m1, p.m2, p.m3), (w.inertia, p.I1, p.I2, p.I3)
    links = [Link(names[0], masses[0], inertia=_planar_inertia(inertias[0]))]
    joints = []
    for k, jname in enumerate(BIPED_JOINTS):
        links.append(Link(names[k + 1], masses[k + 1], (0.0, float(lam[k, k]), 0.0),
                          _planar_inertia(inertias[k + 1])))
        offset = 0.0 if k == 0 else float(lam[2, k - 1])
        joints.append(Joint(jname, "continuous", names[k], names[k + 1], xyz=(0.0, offset, 0.0),
                            axis=_Z))
    return RobotSpec("wheeled_biped", tuple(links), tuple(joints), "wheel",
                     tuple(AppendageGroup(n, (n,)) for n in BIPED_JOINTS))

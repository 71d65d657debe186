"""The one MJCF writer: a robot description as a MuJoCo model.

The tree is written as nested bodies named after the links, in the description's
(Pinocchio's) depth-first order, so MuJoCo, which numbers joints in document order, numbers
them as Pinocchio does:

* the root link carries a free joint :data:`ROOT_JOINT`, first in the model; or, for a
  planar robot (all joints about ``z``), ``planar_root = (x, y, theta)``: slides along world
  ``x`` and ``y`` and a hinge about ``z``, so MuJoCo integrates the planar coordinates
  themselves;
* each driven joint becomes a hinge (revolute, continuous) or a slide (prismatic) named after
  it, about or along its axis, with the child body at the full joint origin (``xyz`` and
  ``rpy``, as a quaternion); no damping or armature (the plant has none), and no joint
  limits unless asked for (``stops``, below);
* fixed joints and held joints weld their child on, a held joint at its held value (the
  child body placed at ``origin * motion(value)``);
* each rigid body's mass, CoM and full inertia (its links merged across fixed joints,
  :func:`~reorient.robot.bodies.rigid_bodies`, as Pinocchio merges them) are written at full
  double precision on the body of its moving link; the links welded to it carry none. Wheels and
  rotors are bodies like any other (MuJoCo's armature reacts against the world, so a wheel
  modelled as armature would not turn the body in flight);
* gravity ``g`` along world ``-z``, or a gravity vector (default 0: a uniform field does not
  act on the attitude about the CoM), contact off, RK4 at step ``dt``, and one motor ``tau_<joint>`` (gear 1,
  unbounded) per joint of the plant (a driven joint that mimics none), applying ``tau`` to the
  child and ``-tau`` to the parent.

**Stops** (``stops=True``, or a :class:`~reorient.models.stops.JointStops` to copy): each
driven joint with finite limits gets ``range`` and ``limited="true"``, with a soft limit
that is the plant's stop law (:mod:`reorient.models.stops`). MuJoCo's limit row (MuJoCo
documentation, Computation: soft constraints) with impedance ``d`` and reference
``aref = -b v - k r`` (``r`` the signed distance to the limit, negative past it, ``v`` its
rate), ``b = 2 / (d_max tau)``, ``k = d / (d_max^2 tau^2 zeta^2)`` for
``solref = (tau, zeta)``, solves for the one-sided force

    f = max(0, (aref - a0) / (A + R)),      R = (1 - d) / d * A_hat,

``a0`` the acceleration without it, ``A = (M^-1)_jj`` and ``A_hat`` its value at ``qpos0``
(``dof_invweight0``). With a flat impedance ``d = d_max`` (``solimp = (d, d, ...)``) and
``d -> 0``, ``R >> A`` and ``f -> (-(2 / tau) v - r / (tau zeta)^2) / A_hat - d a0 / A_hat``:
a spring-damper ``k_s = omega_n^2 m``, ``c_s = 2 zeta omega_n m`` with ``m = 1 / A_hat``
(the plant's effective inertia, :func:`~reorient.models.stops.effective_inertia`) and
``omega_n = 1 / (tau zeta)``. So the writer sets ``solreflimit = (1 / (zeta omega_n), zeta)``,
written in MuJoCo's direct form ``(-omega_n^2, -2 zeta omega_n)`` (MuJoCo reads it as
``k = omega_n^2 / d_max^2``, ``b = 2 zeta omega_n / d_max``: the same reference, which its
``refsafe`` does not lengthen when the time constant is under two steps, as a stop that holds
its motor's stall torque often is, :mod:`reorient.models.stops`),
and ``solimplimit = (d, d, width, 0.5, 2)`` with ``d`` = :data:`STOP_IMPEDANCE`, MuJoCo's
least; what is left differs from the plant at order ``d``: a fraction ``d`` of the applied
load leaks through (the static deflection under a torque is ``(1 - d) tau / k``) and the stop
torque is off by a factor ``1 / (1 - d + d A / A_hat)``. A step longer than
:data:`~reorient.models.stops.STOP_STEP_LIMIT` ``/ omega_n`` is refused.

**Mimic joints** (:attr:`RobotSpec.followers <reorient.robot.spec.RobotSpec.followers>`,
URDF ``<mimic>``): a follower is a joint of its own with no motor, held on its leader by a
joint ``<equality>`` ``q_f = offset + multiplier q_l`` (``polycoef``), as hard as MuJoCo
makes a constraint: impedance :data:`MIMIC_IMPEDANCE` and a critically damped reference
``aref = -b v - k r`` given directly (``solref = (-k, -b)``, which ``refsafe`` leaves alone)
with ``omega_n dt`` = :data:`MIMIC_POLE` (``k = omega_n^2``, ``b = 2 omega_n``; the
constraint's double pole ``-omega_n`` stays inside RK4's stability interval). What is left
is MuJoCo's leak ``1 - d = 1e-4`` of the load: measured on the mimic tree of
``tests/test_robot_tree.py`` over 0.5 s, the follower stays within 5e-10 rad of its leader
(8e-9 at the time constant of two steps ``refsafe`` allows); through the flap-and-tail toy's
fall (``tests/test_robot_files.py``) within 1.8e-8 rad at 1 ms, 3.5e-9 at 0.5 ms and 2.6e-10
at 0.125 ms. A higher impedance is clamped to ``mjMAXIMP`` (0.99999 gives the same run), and
``omega_n dt`` = 2 is the best reference measured (1, 1.5, 2.25, 2.5: 4.4e-8, 2.3e-8,
1.8e-8, 2.3e-8 rad at 1 ms): the leak shrinks only with the step. The motors are those of the plant's joints
(:attr:`RobotSpec.plant_joints <reorient.robot.spec.RobotSpec.plant_joints>`).

MuJoCo refuses inertias that Pinocchio takes: ``fullinertia`` needs positive principal
moments that obey ``A + B >= C`` by its own eigen-decomposition, and a moving body needs
mass and principal moments above ``mjMINVAL`` in itself or in a body welded below it. There,
and only there, :data:`INERTIA_FLOOR` is added to the diagonal (and taken as the least mass
of a massless moving body), far below any physical term.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from reorient._validate import nonnegative, positive
from reorient.errors import InvalidParameterError
from reorient.models.stops import STOP_STEP_LIMIT, JointStops
from reorient.robot.bodies import rigid_bodies
from reorient.robot.parts import Joint, Link, check_spec, principal_moments, rpy_matrix, vector3
from reorient.robot.stops import joint_stops
from reorient.robot.urdf import format_number, format_vector
from reorient.rotations import matrix_to_quat

if TYPE_CHECKING:
    from reorient.robot.spec import RobotSpec

#: name of the free joint on the root body
ROOT_JOINT = "root"
#: kg m^2 added to the diagonal of an inertia MuJoCo would refuse, and the least mass (kg)
#: of a moving body with nothing massive welded to it (MuJoCo's own bound is 1e-15)
INERTIA_FLOOR = 1e-13
#: a diagonal inertia on the triangle's edge (a thin disc: I_xx + I_zz = I_yy) may miss it by
#: this much of its largest moment in round-off; MuJoCo accepts it as written
DIAGONAL_MARGIN_RTOL = 1e-12
#: impedance ``d`` of a stop (MuJoCo's least, ``mjMINIMP``): the limit is then a penalty
#: spring-damper (module docstring, "Stops")
STOP_IMPEDANCE = 1e-4
#: ``solimp`` width of a stop (MuJoCo's default); a flat impedance does not use it
STOP_IMPEDANCE_WIDTH = 1e-3
#: impedance of a mimic coupling's joint equality (MuJoCo's greatest, ``mjMAXIMP``): as hard
#: as MuJoCo's soft constraints get (module docstring, "Mimic joints")
MIMIC_IMPEDANCE = 0.9999
#: ``omega_n dt`` of a mimic equality's critically damped reference (module docstring)
MIMIC_POLE = 2.0
#: MuJoCo steps per step of our engine when a fall validates a robot with mimic joints (the
#: MJCF written at ``dt / MIMIC_SUBSTEPS``): the equality's leak shrinks with MuJoCo's step,
#: 1.8e-8 rad at 1 ms, 2.6e-10 at 0.125 ms on the flap-and-tail toy (module docstring)
MIMIC_SUBSTEPS = 8
#: MuJoCo joint type of each moving URDF joint type
MJCF_JOINTS = {"revolute": "hinge", "continuous": "hinge", "prismatic": "slide"}


def _mujoco_inertia(link: Link) -> tuple[float, np.ndarray] | None:
    """``(mass, inertia)`` as MuJoCo will take it, or None for a massless frame: an inertia
    with a principal moment below :data:`INERTIA_FLOOR`, or with a triangle margin
    ``I_1 + I_2 - I_3`` that MuJoCo's own eigen-decomposition could see negative (below the
    floor; below round-off for a diagonal inertia, whose moments it reads exactly), gets the floor on
    its diagonal, plus the margin's deficit if any (a link breaks the triangle inequality
    by round-off at most)."""
    I = link.inertia_matrix
    if link.mass == 0.0 and not np.any(I):
        return None
    diagonal = not np.any(I - np.diag(np.diag(I)))
    w = np.sort(np.diag(I)) if diagonal else principal_moments(I)
    margin = w[0] + w[1] - w[2]
    if w[0] < INERTIA_FLOOR or margin < (-DIAGONAL_MARGIN_RTOL * w[2] if diagonal else INERTIA_FLOOR):
        # adding c to the diagonal adds c to every moment and to the margin
        I = I + (INERTIA_FLOOR + max(0.0, -margin)) * np.eye(3)
    return link.mass, I


def _placement(joint: Joint, value: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Child body ``(pos, quat)`` in the parent: the joint origin, moved by ``value`` along
    or about the axis when the joint is held there."""
    R = rpy_matrix(joint.rpy)
    pos = np.array(joint.xyz)
    if value is not None and joint.type == "prismatic":
        pos = pos + R @ (np.array(joint.axis) * value)
    elif value is not None:
        R = R @ Rotation.from_rotvec(np.array(joint.axis) * value).as_matrix()
    return pos, matrix_to_quat(R)


def limit_parameters(timeconst: float, zeta: float) -> tuple[list[float], list[float]]:
    """``(solreflimit, solimplimit)`` of a stop of time constant ``1 / (zeta omega_n)`` and
    damping ratio ``zeta`` (module docstring, "Stops"): ``solref`` in MuJoCo's direct form
    ``(-omega_n^2, -2 zeta omega_n)``, the same reference as ``(timeconst, zeta)`` without the
    ``refsafe`` clamp."""
    timeconst, zeta = positive("timeconst", timeconst), positive("zeta", zeta)
    omega = 1.0 / (zeta * timeconst)
    if not math.isfinite(omega * omega):
        raise InvalidParameterError("zeta", zeta, f"large enough that omega_n = 1 / (zeta "
                                    f"timeconst) squared is finite (timeconst {timeconst:g} s)")
    return ([-omega * omega, -2.0 * zeta * omega],
            [STOP_IMPEDANCE, STOP_IMPEDANCE, STOP_IMPEDANCE_WIDTH, 0.5, 2.0])


def mimic_parameters(dt: float) -> tuple[list[float], list[float]]:
    """``(solref, solimp)`` of a mimic joint equality at step ``dt`` (module docstring,
    "Mimic joints")."""
    omega = MIMIC_POLE / positive("dt", dt)
    return [-omega**2, -2.0 * omega], [MIMIC_IMPEDANCE, MIMIC_IMPEDANCE, STOP_IMPEDANCE_WIDTH,
                                       0.5, 2.0]


def _gravity(gravity: float | Sequence[float]) -> tuple[float, float, float]:
    """World gravity: ``g >= 0`` along ``-z``, or a vector (m/s^2)."""
    if np.ndim(gravity) == 0:
        return (0.0, 0.0, -nonnegative("gravity", gravity))  # type: ignore[arg-type]
    return vector3("gravity", gravity)  # type: ignore[arg-type]


def stop_laws(spec: RobotSpec, stops: bool | JointStops, dt: float
               ) -> dict[str, tuple[float, float, float, float]]:
    """``{joint: (lower, upper, timeconst, dampratio)}`` of the limits to write (module
    docstring, "Stops"): the spec's limits at the default frequency and damping ratio, or
    those of ``stops``."""
    check_spec(spec)
    dt = positive("dt", dt)
    if isinstance(stops, JointStops):
        laws = {s.joint: (s.lower, s.upper, s.frequency, s.damping_ratio) for s in stops.stops}
    elif stops is True:  # the plant's own stops (plant(stops=True))
        laws = {s.joint: (s.lower, s.upper, s.frequency, s.damping_ratio)
                for s in joint_stops(spec).stops}
    elif stops is False:
        return {}
    else:
        raise InvalidParameterError("stops", stops, "True, False or a JointStops")
    out = {}
    for name, (lo, hi, omega, zeta) in laws.items():
        if name not in spec.driven_joints or not (np.isfinite(lo) and np.isfinite(hi)):
            raise InvalidParameterError("stops", name, f"a driven joint of {spec.name!r} with "
                                        "finite limits")
        if not zeta > 0.0:
            raise InvalidParameterError(f"stop damping ratio of {name!r}", zeta,
                                        "> 0 (MuJoCo's dampratio)")
        timeconst = 1.0 / (zeta * omega)
        if omega * dt > STOP_STEP_LIMIT:
            raise InvalidParameterError(
                "dt", dt, f"<= {STOP_STEP_LIMIT / omega:.3g} s for the stop of joint {name!r} "
                f"(omega_n = {omega:.4g} rad/s; models.stops.STOP_STEP_LIMIT)")
        out[name] = (lo, hi, timeconst, zeta)
    return out


def write_mjcf(spec: RobotSpec, dt: float = 1e-3, gravity: float | Sequence[float] = 0.0,
               planar_root: Sequence[str] | None = None, stops: bool | JointStops = False) -> str:
    """MJCF text of ``spec`` (module docstring); ``dt`` (s) > 0; ``gravity`` (m/s^2) >= 0
    along ``-z`` or a vector; ``planar_root`` names the root's ``x``, ``y`` slides and ``z``
    hinge in place of the free joint; ``stops`` writes the driven joints' limits as soft
    limits (module docstring, "Stops")."""
    check_spec(spec)
    dt = positive("dt", dt)
    g = _gravity(gravity)
    limits = stop_laws(spec, stops, dt)
    if planar_root is not None and (not isinstance(planar_root, list | tuple) or len(planar_root) != 3
                                    or not all(isinstance(n, str) and n for n in planar_root)):
        raise InvalidParameterError("planar_root", planar_root, "three joint names (x, y, theta)")
    driven = set(spec.driven_joints)
    below: dict[str, list[Joint]] = {}
    for j in spec.joints:  # Pinocchio order: each link's children in order
        below.setdefault(j.parent, []).append(j)
    # one inertial per rigid body (links merged across fixed joints, as Pinocchio merges them),
    # on the body of the link its joint moves; the links welded to it carry none
    bodies = {b.name: b for b in rigid_bodies(spec.root, spec.links, spec.joints)}  # type: ignore[arg-type]
    inertias = {x.name: None for x in spec.links}
    inertias.update({name: _mujoco_inertia(Link(name, b.mass, b.com, b.inertia))
                     for name, b in bodies.items()})

    def massive(link: str) -> bool:
        """MuJoCo's test of a moving body: it, or a body welded below it, has mass and
        inertia (above the floor)."""
        if inertias[link] is not None and inertias[link][0] >= INERTIA_FLOOR:  # type: ignore[index]
            return True
        return any(massive(j.child) for j in below.get(link, ()) if j.name not in driven)

    def body(parent: ET.Element, link: str, joint: Joint | None) -> None:
        element = ET.SubElement(parent, "body", name=link)
        if joint is None and planar_root is None:
            ET.SubElement(element, "freejoint", name=ROOT_JOINT)
        elif joint is None:
            for name, kind, axis in zip(planar_root, ("slide", "slide", "hinge"), np.eye(3),
                                        strict=True):
                ET.SubElement(element, "joint", name=name, type=kind, axis=format_vector(axis))
        else:
            pos, quat = _placement(joint, None if joint.name in driven else
                                   spec.held.get(joint.name))  # type: ignore[union-attr]
            element.set("pos", format_vector(pos))
            element.set("quat", format_vector(quat))
            if joint.name in driven:
                hinge = ET.SubElement(element, "joint", name=joint.name,
                                      type=MJCF_JOINTS[joint.type], axis=format_vector(joint.axis))
                if joint.name in limits:
                    lo, hi, timeconst, zeta = limits[joint.name]
                    solref, solimp = limit_parameters(timeconst, zeta)
                    hinge.set("range", format_vector([lo, hi]))
                    hinge.set("limited", "true")
                    hinge.set("solreflimit", format_vector(solref))
                    hinge.set("solimplimit", format_vector(solimp))
        inertia = inertias[link]
        moving = joint is None or joint.name in driven
        if moving and not massive(link):
            mass, I = (0.0, INERTIA_FLOOR * np.eye(3)) if inertia is None else inertia
            inertia = max(mass, INERTIA_FLOOR), I
        if inertia is not None:
            mass, I = inertia
            ET.SubElement(element, "inertial", pos=format_vector(bodies[link].com), mass=format_number(mass),
                          fullinertia=format_vector([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]))
        for j in below.get(link, ()):
            body(element, j.child, j)

    root = ET.Element("mujoco", model=spec.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    option = ET.SubElement(root, "option", timestep=format_number(dt), integrator="RK4",
                           gravity=format_vector(g))
    ET.SubElement(option, "flag", contact="disable")
    body(ET.SubElement(root, "worldbody"), spec.root, None)  # type: ignore[arg-type]
    followers = spec.followers
    if followers:
        equality = ET.SubElement(root, "equality")
        solref, solimp = mimic_parameters(dt)
        for f, (leader, m, o) in followers.items():
            ET.SubElement(equality, "joint", name=f"mimic_{f}", joint1=f, joint2=leader,
                          polycoef=format_vector([o, m, 0.0, 0.0, 0.0]),
                          solref=format_vector(solref), solimp=format_vector(solimp))
    actuators = ET.SubElement(root, "actuator")
    for name in spec.plant_joints:
        ET.SubElement(actuators, "motor", name=f"tau_{name}", joint=name, gear="1")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"

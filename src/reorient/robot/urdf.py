"""URDF in and out: the one reader and the one writer of robot descriptions.

:func:`read_urdf` takes the ``<link>`` and ``<joint>`` children of ``<robot>`` and nothing else
(``<transmission>``, ``<gazebo>``, ``<material>`` and any other tag are ignored, with the
``<joint>`` elements nested in them; so are ``<visual>``, ``<collision>``, ``<dynamics>``,
``<calibration>`` and ``<safety_controller>``), as Pinocchio reads them:

* a link's ``<inertial>`` at ``origin = (c, rpy)`` with inertia ``I'`` in the rotated frame
  gives ``com = c`` and ``I = R(rpy) I' R(rpy)^T`` in link axes; a link without one is a
  massless frame (zero mass and inertia);
* a joint's axis is normalised (URDF does not require a unit axis; Pinocchio normalises it);
  a continuous or fixed joint has no position limits, whatever its ``<limit>`` says;
* URDF's placeholders read as the URDF world reads them: ``lower == upper`` is no position
  limit (urdfdom, MuJoCo), and an ``effort`` or ``velocity`` of 0 or absent is unknown
  (``inf``; a group with such a joint needs a motor from the user); :func:`write_urdf` writes
  them back the same way;
* an ``effort`` and ``velocity`` whose product (a motor's stall torque times its no-load speed,
  four times its peak mechanical power) is at least :data:`PLACEHOLDER_POWER` are an
  exporter's placeholders (``effort="1000" velocity="1000"`` of ODRI's Solo, Bolt and
  finger_edu; ``1000, 100`` of Alex), read as unknown too, with one
  :class:`~reorient.robot.bodies.DescriptionWarning` naming the joints and the keys to set: of
  the 69 example-robot-data files the real joints stay below 2.5e4 W, the placeholders are
  1e5 W and above;
* ``<mimic joint multiplier offset>`` is kept (multiplier 1 and offset 0 by default); on a
  fixed joint it is ignored with a :class:`~reorient.robot.bodies.DescriptionWarning`, as
  urdfdom, Pinocchio and MuJoCo ignore it;
* a file without a ``<link>`` (an unexpanded xacro stub) is refused;
* a robot whose root link is ``world`` is bolted to the world (URDF's convention for a fixed
  base) and refused with :class:`FixedBaseError`: it cannot reorient in flight.

:func:`write_urdf` writes every number as the shortest text that reads back as the same
double, so ``read_urdf(write_urdf(spec))`` gives back the same links and joints.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from reorient._validate import finite, finite_array, flag, instance, mapping, sequence_of
from reorient.errors import InvalidParameterError
from reorient.files import urdf_text
from reorient.motor import Motor
from reorient.robot.bodies import DescriptionWarning
from reorient.robot.parts import (
    JOINT_TYPES,
    LIMITED_TYPES,
    UNIT_AXIS_TOL,
    AppendageGroup,
    Joint,
    Link,
    Mimic,
    check_spec,
    rpy_matrix,
)

if TYPE_CHECKING:
    from reorient.robot.spec import RobotSpec

#: the root link name URDF uses for the world a fixed-base robot is bolted to
WORLD_LINK = "world"
#: the six entries of a URDF ``<inertia>`` and their places in the matrix
_INERTIA_KEYS = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2),
                 ("izz", 2, 2))


class FixedBaseError(InvalidParameterError):
    """The robot is attached to the world: it cannot reorient in flight."""


@dataclass(frozen=True)
class UrdfTree:
    """What a URDF says about the tree: robot name, links, joints and the root link, and the
    text it was read from."""

    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    root: str
    text: str = ""


def format_number(x: float) -> str:
    """Shortest text that reads back as the same double (URDF and MJCF attributes); ``x`` a
    finite real number."""
    return repr(finite("x", x))


def format_vector(v: Sequence[float]) -> str:
    """Numbers of :func:`format_number`, space-separated; ``v`` a 1-D array of finite reals."""
    return " ".join(repr(x) for x in finite_array("v", v, (None,)).tolist())


#: the text of a URDF given as text or a path (every reader of URDF refuses alike)
_text = urdf_text


def _floats(element: ET.Element | None, attribute: str, default: str, n: int, where: str) -> np.ndarray:
    text = default if element is None else element.get(attribute, default)
    try:
        values = np.array(text.split(), dtype=float)
    except ValueError:
        values = np.array([])
    if values.shape != (n,):
        raise InvalidParameterError(f"urdf {where} {attribute}", text, f"{n} numbers")
    return values


def _required(element: ET.Element, attribute: str, where: str) -> str:
    value = element.get(attribute)
    if value is None:
        raise InvalidParameterError(f"urdf {where}", ET.tostring(element, "unicode").strip(),
                                    f"an element with a {attribute!r} attribute")
    return value


def _number(element: ET.Element, attribute: str, where: str, default: float | None = None) -> float:
    text = element.get(attribute) if default is not None else _required(element, attribute, where)
    if text is None:
        return float(default)  # type: ignore[arg-type]
    try:
        return float(text)
    except ValueError:
        raise InvalidParameterError(f"urdf {where} {attribute}", text, "a number") from None


#: an ``effort * velocity`` (W: stall torque times no-load speed, four times the motor's peak
#: power) at or above which a joint's limits are read as placeholders (module docstring): a
#: 25 kW joint
PLACEHOLDER_POWER = 1e5


def _unknown_placeholders(joints: tuple[Joint, ...]) -> tuple[Joint, ...]:
    """``joints`` with the efforts and velocities of :data:`PLACEHOLDER_POWER` and above read
    as unknown (``inf``), one :class:`DescriptionWarning` naming them (module docstring)."""
    fake = [j.name for j in joints if j.type != "fixed"
            and math.isfinite(j.effort * j.velocity) and j.effort * j.velocity >= PLACEHOLDER_POWER]
    if not fake:
        return joints
    shown = ", ".join(repr(n) for n in fake[:4]) + (f" and {len(fake) - 4} more" if len(fake) > 4 else "")
    warnings.warn(f"urdf joints {shown}: effort x velocity >= {PLACEHOLDER_POWER:g} W (a "
                  f"{PLACEHOLDER_POWER / 4e3:g} kW joint) read as placeholders, unknown: give "
                  "their groups a motor ([motors.<group>] stall_torque and no_load_speed, or "
                  "AppendageGroup.motor)", DescriptionWarning, stacklevel=4)
    return tuple(dataclasses.replace(j, effort=math.inf, velocity=math.inf) if j.name in fake
                 else j for j in joints)


def _read_link(element: ET.Element) -> Link:
    name = _required(element, "name", "link")
    inertial = element.find("inertial")
    if inertial is None:
        return Link(name)
    where = f"link {name!r} inertial"
    origin = inertial.find("origin")
    com = _floats(origin, "xyz", "0 0 0", 3, f"{where} origin")
    rpy = _floats(origin, "rpy", "0 0 0", 3, f"{where} origin")
    mass_el = inertial.find("mass")
    mass = 0.0 if mass_el is None else _number(mass_el, "value", f"{where} mass", 0.0)
    I = np.zeros((3, 3))
    inertia = inertial.find("inertia")
    if inertia is not None:
        for key, i, j in _INERTIA_KEYS:
            I[i, j] = I[j, i] = _number(inertia, key, f"{where} inertia", 0.0)
    if np.any(rpy != 0.0):
        R = rpy_matrix(rpy)
        I = R @ I @ R.T
    return Link(name, mass, com, I)


def _unit_axis(element: ET.Element | None, where: str, moving: bool) -> np.ndarray:
    axis = _floats(element, "xyz", "1 0 0", 3, where)
    norm = float(np.linalg.norm(axis))
    if norm == 0.0:
        if moving:
            raise InvalidParameterError(f"urdf {where} xyz", element.get("xyz") if element is not None
                                        else None, "a nonzero axis")
        return np.array([1.0, 0.0, 0.0])  # a fixed joint's axis means nothing
    return axis if abs(norm - 1.0) <= UNIT_AXIS_TOL else axis / norm


def _read_joint(element: ET.Element) -> Joint:
    name = _required(element, "name", "joint")
    where = f"joint {name!r}"
    kind = _required(element, "type", where)
    if kind not in JOINT_TYPES:
        raise InvalidParameterError(f"urdf {where} type", kind, f"one of {JOINT_TYPES}")
    ends = []
    for tag in ("parent", "child"):
        end = element.find(tag)
        if end is None:
            raise InvalidParameterError(f"urdf {where}", f"no <{tag}>", f"a <{tag} link=...>")
        ends.append(_required(end, "link", f"{where} {tag}"))
    origin = element.find("origin")
    xyz = _floats(origin, "xyz", "0 0 0", 3, f"{where} origin")
    rpy = _floats(origin, "rpy", "0 0 0", 3, f"{where} origin")
    axis = _unit_axis(element.find("axis"), f"{where} axis", kind != "fixed")
    limit = element.find("limit")
    lower, upper, effort, velocity = -math.inf, math.inf, math.inf, math.inf
    if kind in LIMITED_TYPES and limit is None:
        raise InvalidParameterError(f"urdf {where}", "no <limit>",
                                    f"a <limit> (URDF requires one on a {kind} joint)")
    if limit is not None:
        # 0 is URDF's placeholder for an unknown effort or velocity: inf (unknown) here
        effort = _number(limit, "effort", f"{where} limit", 0.0) or math.inf
        velocity = _number(limit, "velocity", f"{where} limit", 0.0) or math.inf
        if kind in LIMITED_TYPES:
            lower = _number(limit, "lower", f"{where} limit", 0.0)
            upper = _number(limit, "upper", f"{where} limit", 0.0)
            if lower == upper:  # urdfdom's and MuJoCo's reading: no limit
                lower, upper = -math.inf, math.inf
    mimic_el = element.find("mimic")
    if mimic_el is not None and kind == "fixed":
        warnings.warn(f"urdf {where}: <mimic> on a fixed joint ignored (as urdfdom, Pinocchio and "
                      "MuJoCo ignore it)", DescriptionWarning, stacklevel=4)
        mimic_el = None
    mimic = None if mimic_el is None else Mimic(
        _required(mimic_el, "joint", f"{where} mimic"),
        _number(mimic_el, "multiplier", f"{where} mimic", 1.0),
        _number(mimic_el, "offset", f"{where} mimic", 0.0))
    return Joint(name, kind, ends[0], ends[1], xyz, rpy, axis, lower, upper, effort, velocity, mimic)


def read_urdf(path_or_text: str | Path) -> UrdfTree:
    """Links, joints and root of a URDF (text or file path); see the module docstring."""
    text = _text(path_or_text)
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as e:
        raise InvalidParameterError("urdf", str(e), "well-formed XML") from None
    if robot.tag != "robot":
        raise InvalidParameterError("urdf root element", robot.tag, "<robot>")
    links = tuple(_read_link(e) for e in robot.findall("link"))
    if not links:
        xacro = ": a xacro stub, expand the xacro first" if "xacro" in text else ""
        raise InvalidParameterError("urdf links", "none", f"at least one <link>{xacro}")
    joints = _unknown_placeholders(tuple(_read_joint(e) for e in robot.findall("joint")))
    children = {j.child for j in joints}
    roots = [x.name for x in links if x.name not in children]
    if WORLD_LINK in roots:
        bolted = [j.child for j in joints if j.parent == WORLD_LINK]
        raise FixedBaseError("urdf root link", WORLD_LINK,
                             f"a free-floating root, not the world (links {bolted} are attached "
                             "to it): a robot fixed to the world cannot reorient in flight")
    if len(roots) != 1:
        raise InvalidParameterError("urdf links", roots, "exactly one root link (one tree)")
    return UrdfTree(robot.get("name", "robot"), links, joints, roots[0], text)


def appendage_groups(joints: Sequence[Joint], appendages: Sequence[str | Sequence[str]],
                     motors: Mapping[str, Motor] | None = None) -> tuple[AppendageGroup, ...]:
    """Groups from ``appendages``: each item a joint name or a tuple of names driven together
    (ratio +1; a mimic joint beside its leader gets its multiplier and offset). A group is
    named by its joint, or its joints joined with ``+``; ``motors`` maps names to motors."""
    joints = sequence_of("joints", joints, Joint)
    if motors is not None:
        for k, m in mapping("motors", motors).items():
            instance(f"motors.{k}", m, Motor)
    if isinstance(appendages, str) or not isinstance(appendages, Sequence):
        raise InvalidParameterError("appendages", appendages, "a list whose items are a joint name "
                                    "or a tuple of joint names (not a bare string)")
    mimic = {j.name: j.mimic for j in joints if j.mimic is not None}
    groups = []
    for item in appendages:
        names = (item,) if isinstance(item, str) else tuple(item) if isinstance(item, Sequence) else ()
        if not names or not all(isinstance(n, str) for n in names):
            raise InvalidParameterError("appendages item", item,
                                        "a joint name or a non-empty tuple of joint names")
        ratios, offsets = [], []
        for n in names:
            m = mimic.get(n)
            beside = m is not None and m.joint in names
            ratios.append(m.multiplier if beside else 1.0)  # type: ignore[union-attr]
            offsets.append(m.offset if beside else 0.0)  # type: ignore[union-attr]
        groups.append(AppendageGroup("+".join(names), names, tuple(ratios), tuple(offsets)))
    motors = dict(motors or {})
    unknown = sorted(set(motors) - {g.name for g in groups})
    if unknown:
        raise InvalidParameterError("motors", unknown,
                                    f"keys among the group names {[g.name for g in groups]}")
    return tuple(AppendageGroup(g.name, g.joints, g.ratios, g.offsets, motors.get(g.name))
                 for g in groups)


def _link_element(link: Link) -> ET.Element:
    element = ET.Element("link", name=link.name)
    if link.mass == 0.0 and not any(link.com) and not np.any(link.inertia_matrix):
        return element  # a massless frame
    inertial = ET.SubElement(element, "inertial")
    ET.SubElement(inertial, "origin", xyz=format_vector(link.com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=format_number(link.mass))
    ET.SubElement(inertial, "inertia", {k: format_number(link.inertia[i][j]) for k, i, j in _INERTIA_KEYS})
    return element


def _joint_element(joint: Joint) -> ET.Element:
    element = ET.Element("joint", name=joint.name, type=joint.type)
    ET.SubElement(element, "origin", xyz=format_vector(joint.xyz), rpy=format_vector(joint.rpy))
    ET.SubElement(element, "parent", link=joint.parent)
    ET.SubElement(element, "child", link=joint.child)
    ET.SubElement(element, "axis", xyz=format_vector(joint.axis))
    # URDF's placeholders: lower == upper for no position limit, 0 for an unknown effort or
    # velocity (read back as such)
    known = {k: format_number(v) if math.isfinite(v) else "0"
             for k, v in (("effort", joint.effort), ("velocity", joint.velocity))}
    if joint.type in LIMITED_TYPES:
        bounds = ((joint.lower, joint.upper) if math.isfinite(joint.lower) else (0.0, 0.0))
        ET.SubElement(element, "limit", lower=format_number(bounds[0]), upper=format_number(bounds[1]),
                      **known)
    elif math.isfinite(joint.effort) or math.isfinite(joint.velocity):
        ET.SubElement(element, "limit", **known)
    if joint.mimic is not None:
        ET.SubElement(element, "mimic", joint=joint.mimic.joint,
                      multiplier=format_number(joint.mimic.multiplier),
                      offset=format_number(joint.mimic.offset))
    return element


#: frame names Pinocchio gives itself: the world and a free-flyer root joint
PINOCCHIO_FRAMES = ("universe", "root_joint")


def pinocchio_link_names(spec: RobotSpec) -> dict[str, str]:
    """``{link: name in the description written for Pinocchio}``: a link named like a joint
    (ANYmal C's ``LF_HAA``, SO-100's ``gripper``) or like one of Pinocchio's own frames
    (:data:`PINOCCHIO_FRAMES`) gets the suffix ``__link`` (repeated until the name is free),
    since Pinocchio looks frames up by name alone and refuses a name two frames share."""
    check_spec(spec)
    taken = {j.name for j in spec.joints} | set(PINOCCHIO_FRAMES)
    names = {x.name for x in spec.links}
    out = {}
    for x in spec.links:
        new = x.name
        while new in taken:
            new += "__link"
        if new != x.name and new in names:  # keep clear of another link's own name
            while new in taken or new in names:
                new += "__link"
        taken.add(new)
        out[x.name] = new
    return out


def write_urdf(spec: RobotSpec, pinocchio: bool = False) -> str:
    """URDF text of ``spec``'s tree, links and joints in its (Pinocchio's) order; with
    ``pinocchio``, the links renamed apart from the joints (:func:`pinocchio_link_names`)."""
    check_spec(spec)
    flag("pinocchio", pinocchio)
    rename = pinocchio_link_names(spec) if pinocchio else {x.name: x.name for x in spec.links}
    robot = ET.Element("robot", name=spec.name)
    robot.extend(_link_element(x if rename[x.name] == x.name else dataclasses.replace(x, name=rename[x.name]))
                 for x in spec.links)
    robot.extend(_joint_element(j if (rename[j.parent], rename[j.child]) == (j.parent, j.child) else
                                dataclasses.replace(j, parent=rename[j.parent], child=rename[j.child]))
                 for j in spec.joints)
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode") + "\n"

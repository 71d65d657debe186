"""The parts of a robot description: links, joints, mimic couplings and appendage groups.

Each part is a frozen dataclass validated on construction, in SI units, with vectors and
matrices stored as tuples of floats (so two descriptions compare equal field by field):

* :class:`Link`: mass ``m >= 0``, CoM ``c`` in the link frame, and the full inertia ``I_c``
  about the CoM in link axes, a finite symmetric matrix. It is the *rigid body* that must be
  physical (principal moments ``I_1 <= I_2 <= I_3`` obeying the triangle inequality
  ``I_1 + I_2 >= I_3``, which also makes them non-negative, up to
  :data:`reorient._validate.INERTIA_RTOL` of ``I_3``), not each link: links welded by fixed
  joints are one body (:mod:`reorient.robot.bodies`, checked by every
  :class:`~reorient.robot.RobotSpec`; :meth:`Link.check_physical` checks a link alone).
* :class:`Joint`: one URDF joint, ``revolute``, ``continuous``, ``prismatic`` or ``fixed``,
  placed at ``origin = (xyz, rpy)`` in the parent link frame with
  ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF's ``rpy``, :func:`rpy_matrix`), moving along or
  about the unit ``axis`` of its own (child link) frame; position limits and the effort and
  velocity limits of URDF's ``<limit>``; an optional :class:`Mimic`.
* :class:`AppendageGroup`: joints driven as one coordinate ``phi``, each joint at
  ``q_k = ratio_k phi + offset_k`` (coupled wheels, URDF ``<mimic>`` joints), with one
  :class:`~reorient.motor.Motor` acting on ``phi`` (the motor at the joint side of its gearbox).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from reorient._validate import finite, inertia_matrix, label, nonnegative, real, real_array
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.motor import Motor
from reorient.rotations import euler_to_matrix

#: URDF joint types a description can hold (URDF's ``floating`` and ``planar`` cannot: the
#: root of a description is always free, and a planar joint has more than one DOF)
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
#: joint types whose position limits URDF requires (``<limit lower upper>``)
LIMITED_TYPES = ("revolute", "prismatic")
#: a joint axis is unit when its norm is within this of 1
UNIT_AXIS_TOL = 1e-12


#: what a :class:`~reorient.robot.spec.RobotSpec` has (the modules it is built from check an
#: argument by its interface: they sit below it)
SPEC_INTERFACE = ("name", "links", "joints", "root", "appendages", "held", "driven_joints")


def check_spec(value: object, field: str = "spec") -> None:
    """Refuse anything but a :class:`~reorient.robot.spec.RobotSpec`, naming ``field``."""
    if not all(hasattr(value, a) for a in SPEC_INTERFACE):
        raise InvalidTypeError(field, value, f"a RobotSpec, not {type(value).__name__}")


def vector3(name: str, value: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """``value`` as a tuple of three finite floats (``name`` the field to name)."""
    a = real_array(label("name", name), value)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InvalidParameterError(name, value, "three finite numbers")
    return (float(a[0]), float(a[1]), float(a[2]))


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """URDF ``rpy = (roll, pitch, yaw)``: ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (ZYX angles)."""
    roll, pitch, yaw = vector3("rpy", rpy)
    return euler_to_matrix(np.array([yaw, pitch, roll]))


def principal_moments(inertia: np.ndarray) -> np.ndarray:
    """Eigenvalues of a symmetric inertia, ascending (a finite symmetric 3x3 matrix)."""
    a = real_array("inertia", inertia, (3, 3))
    if not np.all(np.isfinite(a)) or not np.allclose(a, a.T, rtol=1e-12, atol=0.0):
        raise InvalidParameterError("inertia", inertia, "a finite symmetric 3x3 matrix")
    return np.linalg.eigvalsh(a)


@dataclass(frozen=True)
class Link:
    """A rigid link: ``mass`` (kg), ``com`` (m, link frame), ``inertia`` (kg m^2, 3x3 about the
    CoM in link axes). Zero mass and inertia is a massless frame (a URDF link without
    ``<inertial>``)."""

    name: str
    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[tuple[float, ...], ...] = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidParameterError("link name", self.name, "a non-empty string")
        where = f"link {self.name!r}"
        object.__setattr__(self, "mass", nonnegative(f"{where} mass", self.mass))
        object.__setattr__(self, "com", vector3(f"{where} com", self.com))
        I = real_array(f"{where} inertia", self.inertia)
        if I.shape != (3, 3) or not np.all(np.isfinite(I)) or not np.allclose(I, I.T, rtol=1e-12,
                                                                              atol=1e-15):
            raise InvalidParameterError(f"{where} inertia", self.inertia, "a finite symmetric 3x3 matrix")
        I = (I + I.T) / 2.0  # exactly symmetric, as URDF's six entries are
        object.__setattr__(self, "inertia", tuple(tuple(float(x) for x in row) for row in I))

    @property
    def inertia_matrix(self) -> np.ndarray:
        """The inertia about the CoM as a 3x3 array (kg m^2)."""
        return np.array(self.inertia)

    def check_physical(self) -> Link:
        """This link as a rigid body on its own: its inertia physical (module docstring), else
        :class:`~reorient.errors.InvalidParameterError` naming the link."""
        inertia_matrix(f"link {self.name!r} inertia", self.inertia_matrix)
        return self


@dataclass(frozen=True)
class Mimic:
    """URDF ``<mimic>``: this joint's position is ``multiplier * q_joint + offset``."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.joint, str) or not self.joint:
            raise InvalidParameterError("mimic joint", self.joint, "a joint name")
        object.__setattr__(self, "multiplier", finite("mimic multiplier", self.multiplier))
        object.__setattr__(self, "offset", finite("mimic offset", self.offset))


def _limit(name: str, value: float) -> float:
    """An effort or velocity limit: >= 0, possibly infinite (no limit)."""
    v = real(name, value)
    if not v >= 0.0:  # NaN fails too
        raise InvalidParameterError(name, value, ">= 0 (inf for none)")
    return v


@dataclass(frozen=True)
class Joint:
    """One joint of the tree (module docstring).

    ``lower``/``upper`` are position limits (rad or m): for revolute and prismatic joints
    finite with ``lower <= upper``, or ``-inf``/``inf`` for none (URDF's placeholder
    ``lower == upper``, which urdfdom and MuJoCo read as no limit); ``-inf``/``inf`` for
    continuous and fixed ones. ``effort`` (N m or N) and ``velocity`` (rad/s or m/s) are
    ``>= 0``, ``inf`` where unknown (URDF's placeholder 0, or no ``<limit>``): a group with
    such a joint needs a motor from the user (:meth:`AppendageGroup.urdf_limits`).
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float = -math.inf
    upper: float = math.inf
    effort: float = math.inf
    velocity: float = math.inf
    mimic: Mimic | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidParameterError("joint name", self.name, "a non-empty string")
        where = f"joint {self.name!r}"
        if not isinstance(self.type, str) or self.type not in JOINT_TYPES:
            raise InvalidParameterError(f"{where} type", self.type, f"one of {JOINT_TYPES}")
        for attr in ("parent", "child"):
            if not isinstance(getattr(self, attr), str) or not getattr(self, attr):
                raise InvalidParameterError(f"{where} {attr}", getattr(self, attr), "a link name")
        if self.parent == self.child:
            raise InvalidParameterError(f"{where} child", self.child, "a link other than its parent")
        object.__setattr__(self, "xyz", vector3(f"{where} origin xyz", self.xyz))
        object.__setattr__(self, "rpy", vector3(f"{where} origin rpy", self.rpy))
        axis = vector3(f"{where} axis", self.axis)
        if abs(math.hypot(*axis) - 1.0) > UNIT_AXIS_TOL:
            raise InvalidParameterError(f"{where} axis", self.axis, "a unit vector")
        object.__setattr__(self, "axis", axis)
        lo, hi = real(f"{where} lower", self.lower), real(f"{where} upper", self.upper)
        effort = _limit(f"{where} effort", self.effort)
        velocity = _limit(f"{where} velocity", self.velocity)
        if self.type in LIMITED_TYPES:
            if not ((math.isfinite(lo) and math.isfinite(hi) and lo <= hi)
                    or (lo, hi) == (-math.inf, math.inf)):
                raise InvalidParameterError(f"{where} limits", (self.lower, self.upper),
                                            "finite with lower <= upper, or (-inf, inf) for none")
        elif (lo, hi) != (-math.inf, math.inf):
            raise InvalidParameterError(f"{where} limits", (self.lower, self.upper),
                                        f"(-inf, inf) for a {self.type} joint")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        object.__setattr__(self, "effort", effort)
        object.__setattr__(self, "velocity", velocity)
        if self.mimic is not None:
            if not isinstance(self.mimic, Mimic):
                raise InvalidParameterError(f"{where} mimic", self.mimic, "a Mimic or None")
            if self.type == "fixed":
                raise InvalidParameterError(f"{where} mimic", self.mimic, "None for a fixed joint")
            if self.mimic.joint == self.name:
                raise InvalidParameterError(f"{where} mimic", self.mimic, "another joint")

    @property
    def moving(self) -> bool:
        """True unless the joint is fixed."""
        return self.type != "fixed"

    def admits(self, value: float) -> bool:
        """``lower <= value <= upper``."""
        return self.lower <= value <= self.upper


@dataclass(frozen=True)
class AppendageGroup:
    """Joints driven as one coordinate ``phi``: joint ``k`` sits at ``ratios[k] * phi +
    offsets[k]`` (ratios signed and nonzero, default 1; offsets default 0). ``motor`` drives
    ``phi`` (torque and speed at the joint side of its gearbox), or None."""

    name: str
    joints: tuple[str, ...]
    ratios: tuple[float, ...] = ()
    offsets: tuple[float, ...] = ()
    motor: Motor | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidParameterError("appendage group name", self.name, "a non-empty string")
        where = f"appendage group {self.name!r}"
        if isinstance(self.joints, str) or not hasattr(self.joints, "__len__") or len(self.joints) == 0:
            raise InvalidParameterError(f"{where} joints", self.joints,
                                        "a non-empty tuple of joint names")
        joints = tuple(self.joints)
        if not all(isinstance(j, str) and j for j in joints) or len(set(joints)) != len(joints):
            raise InvalidParameterError(f"{where} joints", self.joints, "distinct joint names")
        for attr in ("ratios", "offsets"):
            if isinstance(getattr(self, attr), str) or not hasattr(getattr(self, attr), "__iter__"):
                raise InvalidTypeError(f"{where} {attr}", getattr(self, attr), "a sequence of numbers")
        ratios = tuple(finite(f"{where} ratios[{i}]", r) for i, r in enumerate(self.ratios)
                       ) or (1.0,) * len(joints)
        offsets = tuple(finite(f"{where} offsets[{i}]", o) for i, o in enumerate(self.offsets)
                        ) or (0.0,) * len(joints)
        if len(ratios) != len(joints) or any(r == 0.0 for r in ratios):
            raise InvalidParameterError(f"{where} ratios", self.ratios,
                                        f"{len(joints)} nonzero numbers, one per joint")
        if len(offsets) != len(joints):
            raise InvalidParameterError(f"{where} offsets", self.offsets,
                                        f"{len(joints)} numbers, one per joint")
        if self.motor is not None and not isinstance(self.motor, Motor):
            raise InvalidParameterError(f"{where} motor", self.motor, "a reorient.Motor or None")
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "ratios", ratios)
        object.__setattr__(self, "offsets", offsets)

    def coordinate_range(self, joints: Mapping[str, Joint]) -> tuple[float, float]:
        """``(lower, upper)`` of ``phi`` that keeps every joint of the group within its limits,
        ``lower_k <= ratio_k phi + offset_k <= upper_k`` (``joints`` maps names to joints)."""
        lo, hi = -math.inf, math.inf
        for name, r, o in zip(self.joints, self.ratios, self.offsets, strict=True):
            j = joints[name]
            a, b = sorted(((j.lower - o) / r, (j.upper - o) / r))
            lo, hi = max(lo, a), min(hi, b)
        return lo, hi

    def urdf_limits(self, joints: Mapping[str, Joint]) -> GroupLimits:
        """The group's motor as its joints' ``<limit>`` give it: stall torque on ``phi`` the sum
        of its actuated joints' efforts along the ratios, ``sum_k |ratio_k| effort_k`` (the
        coordinate's generalised force is ``sum_k ratio_k tau_k``) over the joints that mimic
        none in the group (a ``<mimic>`` follower is moved by its leader's actuator, as MuJoCo's
        URDF import has it: its effort adds nothing), and no-load speed
        :meth:`coordinate_speed` (every joint's velocity bounds it). A joint whose effort or
        velocity is unknown (``inf``: URDF's placeholder 0, or no ``<limit>``) raises, naming
        the joint and the key."""
        actuated = [(n, r) for n, r in zip(self.joints, self.ratios, strict=True)
                    if joints[n].mimic is None or joints[n].mimic.joint not in self.joints]
        for name in self.joints:
            keys = ("effort", "velocity") if any(n == name for n, _ in actuated) else ("velocity",)
            for key in keys:
                if not math.isfinite(getattr(joints[name], key)):
                    raise InvalidParameterError(
                        f"appendage group {self.name!r} motor from the URDF", f"joint {name!r}",
                        f"a joint with a known <limit {key}> (it is 0 or missing: a placeholder); "
                        "give the group's motor instead")
        effort = math.fsum(abs(r) * joints[n].effort for n, r in actuated)
        return GroupLimits(effort, self.coordinate_speed(joints))

    def coordinate_speed(self, joints: Mapping[str, Joint]) -> float:
        """Largest ``|phi_dot|`` within every joint's velocity limit, ``velocity_k / |ratio_k|``."""
        return min(joints[n].velocity / abs(r) for n, r in zip(self.joints, self.ratios, strict=True))


@dataclass(frozen=True)
class GroupLimits:
    """A group's output limits from its joints' URDF ``<limit>``: ``effort`` (N m or N, on
    ``phi``) and ``velocity`` (rad/s or m/s, of ``phi``); :meth:`AppendageGroup.urdf_limits`."""

    effort: float
    velocity: float

    def __post_init__(self) -> None:
        for name in ("effort", "velocity"):
            object.__setattr__(self, name, _limit(name, getattr(self, name)))

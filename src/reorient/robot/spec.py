"""One robot description: a free-floating tree of links and joints with its appendage groups.

A :class:`RobotSpec` is what every stage reads: Pinocchio and MuJoCo models are written from
it (:meth:`~RobotSpec.to_urdf`, :meth:`~RobotSpec.to_mjcf`), and the reduced attitude model
and the plant are built from it (:meth:`~RobotSpec.reduced`, :meth:`~RobotSpec.plant`).

The root link is free (a six-DOF joint the description does not list). Every moving joint is
either *driven*, in exactly one :class:`~reorient.robot.parts.AppendageGroup`, or *held* at a
value within its limits (default: the admissible value nearest 0). A joint that mimics
another (URDF ``<mimic>``, ``q = multiplier * q_leader + offset``) follows its leader: it
joins the leader's group with ratio ``multiplier * ratio_leader`` and offset
``multiplier * offset_leader + offset``, or is held at ``multiplier * held_leader + offset``.

**Joint order.** The joints are stored in Pinocchio's order: a depth-first walk of the tree
from the root in which the children of each link are taken in the byte order of their
*joint names* (urdfdom keeps the joints in a ``std::map`` keyed by name, so document order
plays no part), fixed joints walked through in place. So :attr:`RobotSpec.moving_joints` is
``pinocchio.buildModelFromUrdf(...).names[2:]``, and the MJCF writer, which emits the bodies
in the same walk, gives MuJoCo (which numbers joints in document order) the same order.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Literal, overload

from reorient._validate import flag, label, mapping, sequence_of
from reorient.errors import InvalidParameterError
from reorient.models.contracts import nearest_admissible
from reorient.models.multibody import MissingJointError, ReducedMultibody
from reorient.models.stops import JointStops
from reorient.motor import Motor
from reorient.robot import dynamics, mjcf, urdf
from reorient.robot.bodies import balance_inertia as balanced_links
from reorient.robot.bodies import check_bodies
from reorient.robot.parts import AppendageGroup, Joint, Link

if TYPE_CHECKING:
    import pinocchio as pin

    from reorient.models.multibody import FloatingBaseDynamics

#: a held value, ratio or offset given for a mimic joint may differ from the one its leader
#: implies by this much (relative to 1 + |value|); the implied one is stored
MIMIC_TOL = 1e-12


def pinocchio_order(root: str, joints: Sequence[Joint]) -> tuple[Joint, ...]:
    """Joints in Pinocchio's order: depth-first from ``root``, the child joints of each link
    in the byte order of their names (module docstring). Joints not below ``root`` are left
    out."""
    root, joints = label("root", root), sequence_of("joints", joints, Joint)
    named = {j.parent for j in joints} | {j.child for j in joints}
    if joints and root not in named:
        raise InvalidParameterError("root", root, f"a link the joints name, one of {sorted(named)}")
    children: dict[str, list[Joint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)

    def below(link: str) -> list[Joint]:  # reversed, so the first pops first
        return sorted(children.get(link, ()), key=lambda j: j.name.encode(), reverse=True)

    out: list[Joint] = []
    stack = below(root)
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(below(j.child))
    return tuple(out)


def _close(given: float, implied: float) -> bool:
    return abs(given - implied) <= MIMIC_TOL * (1.0 + abs(implied))


@dataclass(frozen=True)
class RobotSpec:
    """A free-floating robot (module docstring).

    Attributes
    ----------
    name
        Robot name (URDF ``<robot name>``, MJCF ``model``).
    links, joints
        The tree; stored in Pinocchio's order (root link first).
    root
        Name of the free-floating root link; None finds it (the link no joint moves).
    appendages
        The appendage groups, in the order of the reduced coordinates ``phi``; completed with
        the joints that mimic their members.
    held
        Value (rad or m) of every moving joint outside the groups; those not given are held
        at the admissible value nearest 0 (mimic joints: at their leader's image).
    source
        The URDF text the tree was read from (:meth:`from_urdf`), or None: what the
        independent validation route gives MuJoCo's own URDF import
        (:func:`reorient.sim.mujoco.raw_urdf_engine`); not compared.
    """

    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    root: str | None = None
    appendages: tuple[AppendageGroup, ...] = ()
    held: Mapping[str, float] | None = None
    source: str | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidParameterError("robot name", self.name, "a non-empty string")
        # the kinds first (a wrong one is an InvalidTypeError naming the field)
        sequence_of("links", self.links, Link)
        sequence_of("joints", self.joints, Joint)
        sequence_of("appendages", self.appendages, AppendageGroup)
        if self.root is not None:
            label("root", self.root)
        if self.held is not None:
            mapping("held", self.held)
        if self.source is not None:
            label("source", self.source)
        links, joints, root = self._tree()
        object.__setattr__(self, "root", root)
        object.__setattr__(self, "links", links)
        object.__setattr__(self, "joints", joints)
        by_name = {j.name: j for j in joints}
        self._check_mimics(by_name)
        groups = self._complete_groups(by_name)
        object.__setattr__(self, "appendages", groups)
        object.__setattr__(self, "held", MappingProxyType(self._held_values(by_name, groups)))

    # -- validation -------------------------------------------------------------------------

    def __hash__(self) -> int:
        return hash((self.name, self.links, self.joints, self.root, self.appendages,
                     tuple(self.held.items())))  # type: ignore[union-attr]

    def _tree(self) -> tuple[tuple[Link, ...], tuple[Joint, ...], str]:
        """Links and joints validated as one tree, in Pinocchio's order, and its root."""
        links, joints = tuple(self.links), tuple(self.joints)
        if not all(isinstance(x, Link) for x in links) or not links:
            raise InvalidParameterError("links", self.links, "a non-empty sequence of Link")
        if not all(isinstance(x, Joint) for x in joints):
            raise InvalidParameterError("joints", self.joints, "a sequence of Joint")
        names = [x.name for x in links]
        if len(set(names)) != len(names):
            raise InvalidParameterError("links", sorted(n for n, k in Counter(names).items() if k > 1),
                                        "distinct link names")
        jnames = [j.name for j in joints]
        if len(set(jnames)) != len(jnames):
            raise InvalidParameterError("joints", sorted(n for n, k in Counter(jnames).items() if k > 1),
                                        "distinct joint names")
        link_names = set(names)
        for j in joints:
            for end in (j.parent, j.child):
                if end not in link_names:
                    raise InvalidParameterError(f"joint {j.name!r} link", end,
                                                f"one of the links {sorted(link_names)}")
        children = Counter(j.child for j in joints)
        twice = sorted(c for c, k in children.items() if k > 1)
        if twice:
            raise InvalidParameterError("joints", twice, "a tree: each link the child of one joint")
        roots = [n for n in names if n not in children]
        if len(roots) != 1:
            raise InvalidParameterError("links", roots, "exactly one root link (one tree)")
        if self.root is not None and self.root != roots[0]:
            raise InvalidParameterError("root", self.root, f"the tree's root link {roots[0]!r}")
        ordered = pinocchio_order(roots[0], joints)
        if len(ordered) != len(joints):
            lost = sorted(set(jnames) - {j.name for j in ordered})
            raise InvalidParameterError("joints", lost, f"joints of the tree below {roots[0]!r}")
        link_by_name = {x.name: x for x in links}
        links = (link_by_name[roots[0]], *(link_by_name[j.child] for j in ordered))
        check_bodies(roots[0], links, ordered)
        return links, ordered, roots[0]

    def _missing(self, field: str, name: str, by_name: Mapping[str, Joint]) -> MissingJointError:
        moving = [j.name for j in by_name.values() if j.moving]
        return MissingJointError(field, name, f"a moving joint of robot {self.name!r} "
                                 f"(has: {', '.join(moving)})")

    def _check_mimics(self, by_name: Mapping[str, Joint]) -> None:
        for j in by_name.values():
            if j.mimic is None:
                continue
            leader = by_name.get(j.mimic.joint)
            if leader is None or not leader.moving:
                raise self._missing(f"joint {j.name!r} mimic", j.mimic.joint, by_name)
            if leader.mimic is not None:
                raise InvalidParameterError(f"joint {j.name!r} mimic", j.mimic.joint,
                                            "a joint that mimics no other (no mimic chains)")

    def _complete_groups(self, by_name: Mapping[str, Joint]) -> tuple[AppendageGroup, ...]:
        """The groups checked (joints exist, move, belong to one group, mimic their leaders)
        and completed with the mimic joints of their members."""
        groups = tuple(self.appendages)
        if not all(isinstance(g, AppendageGroup) for g in groups):
            raise InvalidParameterError("appendages", self.appendages,
                                        "a sequence of AppendageGroup")
        owner: dict[str, str] = {}
        for g in groups:
            for n in g.joints:
                if n not in by_name or not by_name[n].moving:
                    raise self._missing(f"appendage group {g.name!r}", n, by_name)
                if n in owner:
                    raise InvalidParameterError("appendages", n, f"in one group only (it is in "
                                                f"{owner[n]!r} and {g.name!r})")
                owner[n] = g.name
        gnames = [g.name for g in groups]
        if len(set(gnames)) != len(gnames):
            raise InvalidParameterError("appendages", gnames, "distinct group names")
        followers: dict[str, list[Joint]] = {}
        for j in by_name.values():  # Pinocchio order
            if j.mimic is not None:
                followers.setdefault(j.mimic.joint, []).append(j)
        done = []
        for g in groups:
            slot = {n: (r, o) for n, r, o in zip(g.joints, g.ratios, g.offsets, strict=True)}
            order = list(g.joints)
            for n in g.joints:
                if by_name[n].mimic is not None and by_name[n].mimic.joint not in slot:
                    raise InvalidParameterError(
                        f"appendage group {g.name!r}", n,
                        f"a joint that mimics none: {n!r} follows {by_name[n].mimic.joint!r} "
                        "(drive that joint instead)")
            for n in g.joints:
                for f in followers.get(n, ()):
                    r, o = slot[n]
                    implied = (f.mimic.multiplier * r, f.mimic.multiplier * o + f.mimic.offset)
                    if f.name in slot:
                        if not (_close(slot[f.name][0], implied[0])
                                and _close(slot[f.name][1], implied[1])):
                            raise InvalidParameterError(
                                f"appendage group {g.name!r} ratio and offset of {f.name!r}",
                                slot[f.name], f"{implied} (it mimics {n!r})")
                    elif f.name in owner:
                        raise InvalidParameterError(
                            "appendages", f.name, f"in group {g.name!r}: it mimics {n!r}")
                    else:
                        order.append(f.name)
                    slot[f.name] = implied
            done.append(AppendageGroup(g.name, tuple(order), tuple(slot[n][0] for n in order),
                                       tuple(slot[n][1] for n in order), g.motor))
        return tuple(done)

    def _held_values(self, by_name: Mapping[str, Joint],
                     groups: Sequence[AppendageGroup]) -> dict[str, float]:
        """Held value of every moving joint outside the groups, in Pinocchio order."""
        given = dict(self.held or {})
        driven = {n for g in groups for n in g.joints}
        for n in given:
            if n in driven:
                raise InvalidParameterError("held", n, "a joint outside the appendage groups")
            if n not in by_name or not by_name[n].moving:
                raise self._missing("held", n, by_name)
        out: dict[str, float] = {}
        # leaders first: a mimic joint may come before its leader in Pinocchio's order
        for mimics in (False, True):
            for j in by_name.values():
                if j.moving and j.name not in driven and (j.mimic is not None) == mimics:
                    out[j.name] = self._held_value(j, given, out)
        return {j.name: out[j.name] for j in by_name.values() if j.name in out}

    @staticmethod
    def _held_value(j: Joint, given: Mapping[str, float], leaders: Mapping[str, float]) -> float:
        if j.mimic is not None:
            value = j.mimic.multiplier * leaders[j.mimic.joint] + j.mimic.offset
            if j.name in given and not _close(float(given[j.name]), value):
                raise InvalidParameterError(f"held {j.name!r}", given[j.name],
                                            f"{value!r} (it mimics {j.mimic.joint!r})")
        elif j.name in given:
            value = float(given[j.name])
            if not math.isfinite(value):
                raise InvalidParameterError(f"held {j.name!r}", given[j.name], "finite")
        else:
            value = float(nearest_admissible(j.lower, j.upper))
        if not j.admits(value):
            raise InvalidParameterError(f"held {j.name!r}", value,
                                        f"within its limits [{j.lower}, {j.upper}]")
        return value

    # -- the tree ---------------------------------------------------------------------------

    @property
    def moving_joints(self) -> tuple[str, ...]:
        """Every non-fixed joint in Pinocchio's order (the full model's ``names[2:]``)."""
        return tuple(j.name for j in self.joints if j.moving)

    @property
    def driven_joints(self) -> tuple[str, ...]:
        """The joints of the appendage groups in Pinocchio's order: the joint DOFs of
        :meth:`pinocchio_model`, :meth:`plant` and :meth:`to_mjcf`."""
        driven = {n for g in self.appendages for n in g.joints}
        return tuple(j.name for j in self.joints if j.name in driven)

    @property
    def followers(self) -> dict[str, tuple[str, float, float]]:
        """``{joint: (leader, multiplier, offset)}`` of the driven joints that mimic another
        (URDF ``<mimic>``, ``q = multiplier * q_leader + offset``; the leader is driven in the
        same group): the couplings every engine holds (:attr:`plant_joints`)."""
        driven = set(self.driven_joints)
        return {j.name: (j.mimic.joint, j.mimic.multiplier, j.mimic.offset)
                for j in self.joints if j.name in driven and j.mimic is not None}

    @property
    def plant_joints(self) -> tuple[str, ...]:
        """The driven joints that mimic none, in Pinocchio's order: the coordinates (state,
        motor torque inputs) of :meth:`plant` and of the MuJoCo twin, each carrying its
        :attr:`followers` along (``q_f = multiplier q + offset``, ``q_f_dot = multiplier
        q_dot``)."""
        followers = self.followers
        return tuple(n for n in self.driven_joints if n not in followers)

    @property
    def plant_groups(self) -> tuple[AppendageGroup, ...]:
        """The groups over :attr:`plant_joints` (their followers dropped, which move with
        their leaders): what a servo on the plant's joints drives."""
        followers = self.followers
        out = []
        for g in self.appendages:
            keep = [k for k, n in enumerate(g.joints) if n not in followers]
            out.append(AppendageGroup(g.name, tuple(g.joints[k] for k in keep),
                                      tuple(g.ratios[k] for k in keep),
                                      tuple(g.offsets[k] for k in keep), g.motor))
        return tuple(out)

    def plant_limits(self) -> dict[str, tuple[float, float]]:
        """``{joint: (lower, upper)}`` of each of :attr:`plant_joints`: the range that keeps it
        and its followers within their limits
        (:meth:`~reorient.robot.parts.AppendageGroup.coordinate_range` of the joint with its
        followers at their multipliers and offsets)."""
        joints = {j.name: j for j in self.joints}
        followers = self.followers
        out = {}
        for n in self.plant_joints:
            mine = [(f, m, o) for f, (leader, m, o) in followers.items() if leader == n]
            coupled = AppendageGroup(n, (n, *(f for f, _, _ in mine)), (1.0, *(m for _, m, _ in mine)),
                                     (0.0, *(o for _, _, o in mine)))
            out[n] = coupled.coordinate_range(joints)
        return out

    @property
    def appendage_names(self) -> tuple[str, ...]:
        """Names of the groups: the reduced coordinates ``phi``, in order."""
        return tuple(g.name for g in self.appendages)

    @property
    def total_mass(self) -> float:
        """Sum of the link masses (kg)."""
        return math.fsum(x.mass for x in self.links)

    def link(self, name: str) -> Link:
        """The link called ``name``."""
        for x in self.links:
            if x.name == name:
                return x
        raise InvalidParameterError("link", name, f"one of {[x.name for x in self.links]}")

    def joint(self, name: str) -> Joint:
        """The joint called ``name``."""
        for j in self.joints:
            if j.name == name:
                return j
        raise MissingJointError("joint", name, f"a joint of robot {self.name!r} "
                                f"(has: {', '.join(j.name for j in self.joints)})")

    # -- readers and writers ----------------------------------------------------------------

    @classmethod
    def from_urdf(cls, path_or_text: str | Path,
                  appendages: Sequence[str | Sequence[str]] = (),
                  held: Mapping[str, float] | None = None,
                  motors: Mapping[str, Motor] | None = None,
                  balance_inertia: bool = False) -> RobotSpec:
        """A description from URDF text or a file (:func:`reorient.robot.urdf.read_urdf`).

        ``appendages`` lists the groups: a joint name, or a tuple of joint names driven
        together (ratio +1 each; a mimic joint named beside its leader gets its multiplier).
        A group is named by its joint, or its joints joined with ``+``. ``motors`` maps group
        names to motors; ``held`` gives values of joints outside the groups.
        ``balance_inertia`` (opt-in, for a broken file) balances each link whose inertia is
        unphysical alone as MuJoCo's ``balanceinertia`` does
        (:func:`reorient.robot.bodies.balance_inertia`), with a warning per link.
        """
        flag("balance_inertia", balance_inertia)
        tree = urdf.read_urdf(path_or_text)
        links = balanced_links(tree.links) if balance_inertia else tree.links
        groups = urdf.appendage_groups(tree.joints, appendages, motors)
        return cls(tree.name, links, tree.joints, tree.root, groups, held, tree.text)

    def to_urdf(self) -> str:
        """URDF text of the tree (:func:`reorient.robot.urdf.write_urdf`); the groups and held
        values are not part of URDF."""
        return urdf.write_urdf(self)

    def to_mjcf(self, dt: float = 1e-3, gravity: float | Sequence[float] = 0.0,
                planar_root: Sequence[str] | None = None,
                stops: bool | JointStops = False) -> str:
        """MJCF text (:func:`reorient.robot.mjcf.write_mjcf`): free joint ``root`` (or the
        ``planar_root`` slides and hinge), then one joint per driven joint, in
        :attr:`driven_joints` order, and one motor ``tau_<joint>`` per joint of
        :attr:`plant_joints` (a mimic follower is held on its leader by a joint equality).
        ``stops`` (True, or the
        :class:`~reorient.models.stops.JointStops` of a plant) writes the limits as soft
        limits equal to the plant's stops (``plant(stops=True)`` for True)."""
        return mjcf.write_mjcf(self, dt, gravity, planar_root, stops)

    def pinocchio_model(self) -> pin.Model:
        """Pinocchio model with a free-flyer root and the held joints locked
        (:func:`reorient.robot.dynamics.pinocchio_model`)."""
        return dynamics.pinocchio_model(self)

    def reduced(self) -> ReducedMultibody:
        """The reduced attitude model ``H^B = A(phi) omega + B(phi) phi_dot`` over the groups
        (:func:`reorient.robot.dynamics.reduced`)."""
        return dynamics.reduced(self)

    @overload
    def plant(self, stops: Literal[False] = False) -> FloatingBaseDynamics: ...

    @overload
    def plant(self, stops: Literal[True]) -> JointStops: ...

    def plant(self, stops: bool = False) -> FloatingBaseDynamics | JointStops:
        """Forward dynamics about the CoM (Pinocchio) with one DOF per driven joint that mimics
        none (:attr:`plant_joints`, its followers held on it); with
        ``stops``, inside :class:`~reorient.models.stops.JointStops` at the limits of the
        revolute and prismatic joints (default stiffness and damping, holding the motors)."""
        if stops:
            from reorient.robot.stops import joint_stops

            return joint_stops(self)
        return dynamics.plant(self)

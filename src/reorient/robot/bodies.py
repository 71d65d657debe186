"""The rigid bodies of a description: links merged across fixed joints, as Pinocchio merges them.

A fixed joint welds its child link to its parent: the two move as one rigid body, and it is the
body, not each link, that must have a physical inertia (symmetric, positive semi-definite, with
principal moments obeying ``I_1 + I_2 >= I_3``; :func:`reorient._validate.inertia_matrix`). A
body is named by the link a moving joint moves (or the root link) and holds every link welded
below it. Its mass, CoM and inertia about its CoM, in that link's axes, are the sums

    m = sum m_k,     c = sum m_k c_k / m,
    I = sum R_k I_k R_k^T + m_k (|d_k|^2 1 - d_k d_k^T),     d_k = c_k - c,

with ``(R_k, p_k)`` the placement of link ``k`` in the body's link frame and
``c_k = p_k + R_k com_k`` (the parallel-axis theorem; Pinocchio's ``appendBodyToJoint`` does the
same). URDF files commonly carry placeholder links (KDL's 1 mg root "base" link welded to the real
trunk, sensor and cover links with sloppy inertias): unphysical alone, they are harmless once
merged. :func:`check_bodies` takes them with a :class:`DescriptionWarning` giving the change each
makes to its body's inertia, and refuses the bodies that are unphysical as a whole in one
:class:`UnphysicalBodyError` that lists every one of them.

For a broken file, :func:`balance_inertia` (opt-in: ``RobotSpec.from_urdf(...,
balance_inertia=True)``, ``[robot] balance_inertia = true``) does what MuJoCo's
``balanceinertia`` does to a body: a link whose positive principal moments break the triangle
inequality gets all three set to their mean, ``I = tr(I) / 3 * 1`` (the trace kept), with a
warning naming the link and the change; a negative moment is still refused.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from reorient._validate import finite_array, inertia_matrix, label, nonnegative, sequence_of
from reorient.errors import InvalidParameterError
from reorient.robot.parts import Joint, Link, principal_moments, rpy_matrix


class DescriptionWarning(UserWarning):
    """A robot file says something the description reads in a way the file may not mean (a
    placeholder link merged into its body, a ``<mimic>`` on a fixed joint)."""


class UnphysicalBodyError(InvalidParameterError):
    """One or more rigid bodies (links merged across fixed joints) have no physical inertia."""


@dataclass(frozen=True)
class RigidBody:
    """Links welded together: ``name`` the link a moving joint (or nothing: the root) moves,
    ``links`` every link of the body (``name`` first), ``mass`` (kg), ``com`` (m) and
    ``inertia`` (kg m^2, about the CoM) in the frame of link ``name``."""

    name: str
    links: tuple[str, ...]
    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self) -> None:
        label("name", self.name)
        links = sequence_of("links", self.links, str)
        if not links or links[0] != self.name:
            raise InvalidParameterError("links", self.links, f"the body's links, {self.name!r} first")
        object.__setattr__(self, "links", links)
        object.__setattr__(self, "mass", nonnegative("mass", self.mass))
        object.__setattr__(self, "com", finite_array("com", self.com, (3,)))
        object.__setattr__(self, "inertia", finite_array("inertia", self.inertia, (3, 3)))


def _parts(link: str, links: Mapping[str, Link], below: Mapping[str, Sequence[Joint]]
           ) -> list[tuple[str, float, np.ndarray, np.ndarray]]:
    """``(name, m_k, c_k, R_k I_k R_k^T)`` of every link welded to ``link``, in its frame."""
    out = []
    stack = [(link, np.eye(3), np.zeros(3))]
    while stack:
        name, R, p = stack.pop()
        x = links[name]
        out.append((name, x.mass, p + R @ np.array(x.com), R @ x.inertia_matrix @ R.T))
        for j in reversed(below.get(name, ())):
            if j.type == "fixed":
                stack.append((j.child, R @ rpy_matrix(j.rpy), p + R @ np.array(j.xyz)))
    return out


def _composite(parts: Sequence[tuple[str, float, np.ndarray, np.ndarray]]
               ) -> tuple[float, np.ndarray, np.ndarray]:
    """``(m, c, I about c)`` of ``parts`` (module docstring)."""
    m = float(sum(k[1] for k in parts))
    c = sum(k[1] * k[2] for k in parts) / m if m > 0.0 else np.zeros(3)
    I = np.zeros((3, 3))
    for _, mk, ck, Ik in parts:
        d = ck - c
        I += Ik + mk * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return m, np.asarray(c, dtype=float), (I + I.T) / 2.0


def _tree_parts(root: object, links: object, joints: object
                ) -> tuple[str, tuple[Link, ...], tuple[Joint, ...]]:
    """The kinds of a tree's parts checked: ``root`` one of the links' names."""
    links, joints = sequence_of("links", links, Link), sequence_of("joints", joints, Joint)
    names = {x.name for x in links}
    if label("root", root) not in names:
        raise InvalidParameterError("root", root, f"one of the links {sorted(names)}")
    for i, j in enumerate(joints):
        for end in ("parent", "child"):
            if getattr(j, end) not in names:
                raise InvalidParameterError(f"joints[{i}].{end}", getattr(j, end),
                                            f"one of the links {sorted(names)}")
    return root, links, joints  # type: ignore[return-value]


def rigid_bodies(root: str, links: Sequence[Link], joints: Sequence[Joint]) -> tuple[RigidBody, ...]:
    """The rigid bodies of the tree (module docstring), the root's first, then one per moving
    joint in the order of ``joints``."""
    root, links, joints = _tree_parts(root, links, joints)
    by_name = {x.name: x for x in links}
    below: dict[str, list[Joint]] = {}
    for j in joints:
        below.setdefault(j.parent, []).append(j)
    out = []
    for name in (root, *(j.child for j in joints if j.moving)):
        parts = _parts(name, by_name, below)
        m, c, I = _composite(parts)
        out.append(RigidBody(name, tuple(p[0] for p in parts), m, c, I))
    return tuple(out)


def balance_inertia(links: Sequence[Link]) -> tuple[Link, ...]:
    """``links`` with each link whose inertia is unphysical alone balanced as MuJoCo's
    ``balanceinertia`` balances a body (module docstring): its principal moments set to their
    mean ``tr(I) / 3``, one :class:`DescriptionWarning` per link giving its moments before and
    after. As in MuJoCo, only positive moments that break the triangle inequality are balanced:
    a link with a moment <= 0 stays as it is (and its body is refused as before; MuJoCo refuses
    it too, "inertia must have positive eigenvalues")."""
    out = []
    for x in links:
        I = x.inertia_matrix
        mean = float(np.trace(I)) / 3.0
        w = principal_moments(I)
        if _physical(f"link {x.name!r}", I) is None or not w[0] > 0.0:
            out.append(x)
            continue
        warnings.warn(f"link {x.name!r}: principal moments [{', '.join(f'{v:.3g}' for v in w)}] "
                      f"kg m^2 are no rigid body's; balanced to their mean {mean:.3g} kg m^2 "
                      "(balance_inertia, as MuJoCo's balanceinertia)", DescriptionWarning,
                      stacklevel=4)
        out.append(Link(x.name, x.mass, x.com, mean * np.eye(3)))
    return tuple(out)


def _physical(field: str, I: np.ndarray) -> str | None:
    """None if ``I`` is a physical inertia, else why not."""
    try:
        inertia_matrix(field, I)
    except InvalidParameterError as exc:
        return exc.bound
    return None


def check_bodies(root: str, links: Sequence[Link], joints: Sequence[Joint]) -> tuple[RigidBody, ...]:
    """The rigid bodies, each checked (module docstring): a link unphysical alone inside a
    physical body gives a :class:`DescriptionWarning` with its change to the body's inertia,
    ``|I - I_without| / |I|`` (spectral norms) and its mass; unphysical bodies raise one
    :class:`UnphysicalBodyError` naming every one, its links and its principal moments."""
    root, links, joints = _tree_parts(root, links, joints)
    by_name = {x.name: x for x in links}
    below: dict[str, list[Joint]] = {}
    for j in joints:
        below.setdefault(j.parent, []).append(j)
    bad, bodies = [], []
    for name in (root, *(j.child for j in joints if j.moving)):
        parts = _parts(name, by_name, below)
        m, c, I = _composite(parts)
        body = RigidBody(name, tuple(p[0] for p in parts), m, c, I)
        bodies.append(body)
        why = _physical(f"rigid body {body.name!r}", body.inertia)
        if why is not None:
            merged = f" (links {', '.join(body.links)})" if len(body.links) > 1 else ""
            w = principal_moments(body.inertia)
            what = ("a negative moment" if "semi-definite" in why
                    else "breaking the triangle inequality I_1 + I_2 >= I_3")
            bad.append(f"body {body.name!r}{merged}: principal moments "
                       f"[{', '.join(f'{x:.6g}' for x in w)}] kg m^2, {what}")
            continue
        if len(parts) == 1:  # the link is the body
            continue
        for k, (name, mk, _, _) in enumerate(parts):
            if _physical(f"link {name!r}", by_name[name].inertia_matrix) is None:
                continue
            _, _, I_without = _composite(parts[:k] + parts[k + 1:])
            change = float(np.linalg.norm(body.inertia - I_without, 2)
                           / max(np.linalg.norm(body.inertia, 2), np.finfo(float).tiny))
            rest = [repr(n) for n in body.links if n != name]
            others = ", ".join(rest[:3]) + (f" and {len(rest) - 3} more" if len(rest) > 3 else "")
            w = principal_moments(by_name[name].inertia_matrix)
            warnings.warn(
                f"link {name!r}: its inertia (principal moments "
                f"[{', '.join(f'{x:.3g}' for x in w)}] kg m^2) is no rigid body's alone; merged "
                f"with {others} (welded by fixed joints) into the rigid body {body.name!r}, which "
                f"is physical; the link changes the body's inertia by {change:.3g} of its norm "
                f"and its mass by {mk:.3g} kg", DescriptionWarning, stacklevel=4)
    if bad:
        raise UnphysicalBodyError("rigid bodies", [b.split("'")[1] for b in bad],
                                  "physical inertias (links merged across fixed joints); not so: "
                                  + "; ".join(bad))
    return tuple(bodies)

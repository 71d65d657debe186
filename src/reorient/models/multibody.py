"""The reduced model ``theta_dot = J phi_dot`` for any floating-base rigid-body tree.

Given a Pinocchio model (or a URDF) whose root joint is a free flyer, and a chosen set of
*appendage* joints, the angular rows of the centroidal momentum map ``A_G(q)``
(``pinocchio.computeCentroidalMap``; Orin & Goswami's ``h_G = A_G(q) v``) give the same
matrices as the hybrid robot appendix, eq. (11): with the base at the identity orientation, the free flyer's
velocity is ``v = [v_base (local), omega^B, joint rates]`` and

    A = A_G[3:6, 3:6],      B = A_G[3:6, joints] S,      J = -(A Q)^-1 B   (eq. 13),

where ``S`` couples joints driven together: an entry of ``appendage_joints`` may be a joint
name or a tuple of names that share one coordinate (e.g. the hybrid robot's four wheels).
Joints not named are held rigid at ``q_reference`` (the model's neutral configuration by
default). Linear base velocity does not enter ``A_G``'s angular rows about the CoM, so it is
irrelevant here. The whole locked inertia ``[[A, B], [B^T, C]]`` is computed by the compiled
kernel :func:`reorient.models.tree_kernel.locked_inertia` on the tree flattened once
(``ReducedMultibody.tree``); ``tests/test_tree_kernel.py`` checks it against the centroidal
map and Pinocchio's CRBA.

:class:`FloatingBaseDynamics` is the full forward dynamics of the same tree in the CoM frame
(no gravity: a uniform field does not act on the attitude about the CoM), with the attitude
as a quaternion; it is the simulation plant of the falling scenario.

Stable API (used by the hybrid robot and meant for the biped):
``ReducedMultibody.from_urdf(urdf, appendage_joints, q_reference=None)``,
``ReducedMultibody.from_model(model, appendage_joints, q_reference=None)``,
``.momentum_matrices(phi) -> (A, B)``, ``.jacobian(theta, phi) -> J``, ``.appendage_names``.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from reorient._validate import finite
from reorient.errors import InvalidParameterError
from reorient.files import urdf_text
from reorient.models.contracts import ReducedModel, StateLayout
from reorient.models.tree_kernel import TreeArrays, locked_inertia, tree_arrays
from reorient.motor import Motor
from reorient.rotations import quat_rate, quat_to_matrix

_FREE_FLYER = "JointModelFreeFlyer"


class MissingJointError(InvalidParameterError):
    """A joint named as an appendage is not in the model."""


def _load_urdf(urdf: str | Path) -> pin.Model:
    """Pinocchio's free-flyer model of ``urdf`` (text or a path, read as
    :func:`reorient.robot.urdf.read_urdf` reads it); Pinocchio's refusal of the text is an
    :class:`InvalidParameterError` naming ``urdf``."""
    text = urdf_text(urdf)
    try:
        return pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    except (ValueError, RuntimeError) as exc:
        shown = str(urdf) if isinstance(urdf, Path) or "<robot" not in str(urdf) else "the URDF text"
        raise InvalidParameterError("urdf", shown, f"a URDF model Pinocchio reads (it says: "
                                    f"{' '.join(str(exc).split())})") from None


def _check_free_flyer(model: pin.Model) -> None:
    if model.njoints < 2 or model.joints[1].shortname() != _FREE_FLYER:
        raise InvalidParameterError("model", model.name, "a model whose root joint is a free "
                                    "flyer (pinocchio.JointModelFreeFlyer)")


def _joint_index(model: pin.Model, name: str) -> tuple[int, int, int]:
    """``(idx_q, nq, idx_v)`` of a one-DOF joint called ``name``."""
    if not model.existJointName(name):
        raise MissingJointError("appendage_joints", name,
                                f"a joint of model {model.name!r} (has: "
                                f"{', '.join(list(model.names)[2:])})")
    j = model.joints[model.getJointId(name)]
    if j.nv != 1:
        raise InvalidParameterError(f"joint {name!r}", j.shortname(), "a one-DOF joint")
    return j.idx_q, j.nq, j.idx_v


def _set_joint(q: np.ndarray, idx_q: int, nq: int, angle: float) -> None:
    """Write a one-DOF joint angle; unbounded revolute joints store ``(cos, sin)``."""
    if nq == 1:
        q[idx_q] = angle
    else:
        q[idx_q], q[idx_q + 1] = np.cos(angle), np.sin(angle)


def _per_joint(field: str, values: Sequence[Sequence[float]] | None,
               groups: Sequence[tuple[str, ...]], default: float) -> list[tuple[float, ...]]:
    """One finite number per joint of each group (``default`` for all when None)."""
    if values is None:
        return [(default,) * len(g) for g in groups]
    if len(values) != len(groups) or any(len(v) != len(g) for v, g in zip(values, groups,
                                                                            strict=True)):
        raise InvalidParameterError(field, values, f"one {field[:-1]} per joint of each group")
    return [tuple(finite(field, x) for x in v) for v in values]


class ReducedMultibody(ReducedModel):
    """Reduced attitude model of a floating-base tree from Pinocchio's centroidal map, on the
    :class:`~reorient.models.contracts.ReducedModel` contract.

    ``ratios`` and ``offsets`` (optional, one sequence per group) place joint ``k`` of a group
    at ``ratio_k phi + offset_k`` (defaults 1 and 0), as URDF ``<mimic>`` joints follow their
    leader; ``names`` names the groups (default: their joints joined with ``+``).
    """

    def __init__(self, model: pin.Model, appendage_joints: Sequence[str | Sequence[str]],
                 q_reference: np.ndarray | None = None,
                 ratios: Sequence[Sequence[float]] | None = None,
                 offsets: Sequence[Sequence[float]] | None = None,
                 names: Sequence[str] | None = None,
                 motors: Sequence[Motor | None] | None = None,
                 coordinate_limits: Sequence[tuple[float, float]] | None = None,
                 rate_limits: Sequence[float] | None = None) -> None:
        _check_free_flyer(model)
        if isinstance(appendage_joints, str) or len(appendage_joints) == 0:
            raise InvalidParameterError("appendage_joints", appendage_joints,
                                        "a non-empty list of joint names or tuples of names")
        self.model = model
        self.data = model.createData()
        groups = [(g,) if isinstance(g, str) else tuple(g) for g in appendage_joints]
        self._ratios = _per_joint("ratios", ratios, groups, 1.0)
        self._offsets = _per_joint("offsets", offsets, groups, 0.0)
        self.appendage_names = (tuple("+".join(g) for g in groups) if names is None
                                else tuple(names))
        if len(self.appendage_names) != len(groups):
            raise InvalidParameterError("names", names, f"{len(groups)} group names")
        self._joints = [[_joint_index(model, n) for n in g] for g in groups]
        q0 = pin.neutral(model) if q_reference is None else np.array(q_reference, dtype=float)
        if q0.shape != (model.nq,):
            raise InvalidParameterError("q_reference", q_reference, f"shape ({model.nq},)")
        q0[:7] = [0, 0, 0, 0, 0, 0, 1]  # base at the origin, identity orientation
        self._q0 = q0
        #: the tree flattened for the compiled kernel (:func:`~reorient.models.tree_kernel.tree_arrays`)
        self.tree: TreeArrays = tree_arrays(model, groups, self._ratios, self._offsets, q0)
        n = len(groups)
        self._motors = (None,) * n if motors is None else tuple(motors)
        self._limits = (((-np.inf, np.inf),) * n if coordinate_limits is None
                        else tuple((float(lo), float(hi)) for lo, hi in coordinate_limits))
        self._rates = (np.inf,) * n if rate_limits is None else tuple(float(r) for r in rate_limits)
        for field, v in (("motors", self._motors), ("coordinate_limits", self._limits),
                         ("rate_limits", self._rates)):
            if len(v) != n:
                raise InvalidParameterError(field, v, f"{n} entries, one per group")

    @property
    def motors(self) -> tuple[Motor | None, ...]:
        """The motor on each group's coordinate (from the robot description), or None."""
        return self._motors

    @property
    def coordinate_limits(self) -> tuple[tuple[float, float], ...]:
        """``(lower, upper)`` of each group's coordinate within its joints' limits."""
        return self._limits

    @property
    def rate_limits(self) -> tuple[float, ...]:
        """Largest ``|phi_dot|`` of each group within its joints' velocity limits."""
        return self._rates

    @classmethod
    def from_urdf(cls, urdf: str | Path, appendage_joints: Sequence[str | Sequence[str]],
                  q_reference: np.ndarray | None = None) -> ReducedMultibody:
        """From URDF text or a file path; the root link gets a free-flyer joint."""
        return cls(_load_urdf(urdf), appendage_joints, q_reference)

    @classmethod
    def from_model(cls, model: pin.Model, appendage_joints: Sequence[str | Sequence[str]],
                   q_reference: np.ndarray | None = None) -> ReducedMultibody:
        """From a Pinocchio model whose first joint is a free flyer."""
        return cls(model, appendage_joints, q_reference)

    def configuration(self, phi: np.ndarray) -> np.ndarray:
        """Pinocchio ``q`` with the base at identity and the appendages at ``phi`` (joint ``k``
        of a group at ``ratio_k phi + offset_k``)."""
        phi = self._check_phi(phi)
        q = self._q0.copy()
        for angle, g, r, o in zip(phi, self._joints, self._ratios, self._offsets, strict=True):
            for (iq, nq, _), ratio, offset in zip(g, r, o, strict=True):
                _set_joint(q, iq, nq, ratio * angle + offset)
        return q

    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        """Locked inertia ``[[A, B], [B^T, C]]`` in ``[omega^B, phi_dot]`` with zero linear
        momentum, ``sum_k m_k Jv_k^T Jv_k + Jw_k^T I_k Jw_k`` from the compiled kernel
        :func:`~reorient.models.tree_kernel.locked_inertia` (equal to Pinocchio's CRBA restricted
        to zero linear momentum; ``tests/test_tree_kernel.py``). Its ``A``, ``B`` blocks are the
        centroidal map's angular rows, ``(A, B)`` of :meth:`momentum_matrices`."""
        return locked_inertia(self.tree, np.ascontiguousarray(self._check_phi(phi)))


class FloatingBaseDynamics:
    """Forward dynamics of a free-flying tree about its CoM (Pinocchio), attitude as quaternion.

    State ``[q_w, q_x, q_y, q_z, joints..., omega_x, omega_y, omega_z, joint rates...]`` with
    the body-frame angular velocity ``omega^B``; inputs are the joint torques. The base linear
    velocity is not a state: total linear momentum is zero in the CoM frame, which fixes it.
    Every non-root joint must have one DOF (revolute or prismatic).

    ``couplings`` ``{follower: (leader, multiplier, offset)}`` holds joints on others (URDF
    ``<mimic>``): a follower is no coordinate of the state, it sits at ``q_f = multiplier q_l
    + offset`` with ``q_f_dot = multiplier q_l_dot``, so the model's velocity is ``v = S
    [v_base; q_dot]`` with ``S`` the identity plus ``multiplier`` in the follower's row of its
    leader's column, and the dynamics are ``S^T M S a = S^T (tau - b)`` (Pinocchio's CRBA
    ``M`` and bias ``b``; without couplings, Pinocchio's ABA). The leader's input is the
    generalized force on its coordinate (its motor's torque, and the follower's through the
    coupling).
    """

    def __init__(self, model: pin.Model,
                 couplings: Mapping[str, tuple[str, float, float]] | None = None) -> None:
        _check_free_flyer(model)
        self.model = pin.Model(model)
        self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        couplings = dict(couplings or {})
        everything = list(self.model.names)[2:]
        for f, (leader, _, _) in couplings.items():
            if f not in everything or leader not in everything or leader in couplings:
                raise MissingJointError("couplings", (f, leader), "a joint of the model following "
                                        "a joint of the model that follows none")
        names = [n for n in everything if n not in couplings]
        self.joint_names = tuple(names)
        self.couplings = couplings
        self._idx = [_joint_index(self.model, n) for n in names]
        #: ``(follower index (idx_q, nq, idx_v), coordinate, multiplier, offset)``
        self._followers = [(_joint_index(self.model, f), names.index(leader), float(m), float(o))
                           for f, (leader, m, o) in couplings.items()]
        #: each coordinate's joints with their ratios and offsets (the joint, then its followers)
        self.coupled = tuple((n, *(f for f, c in couplings.items() if c[0] == n)) for n in names)
        ratios = [(1.0, *(couplings[f][1] for f in g[1:])) for g in self.coupled]
        offsets = [(0.0, *(couplings[f][2] for f in g[1:])) for g in self.coupled]
        self.coupled_ratios, self.coupled_offsets = tuple(ratios), tuple(offsets)
        self.reduced = ReducedMultibody(self.model, self.coupled, ratios=ratios, offsets=offsets,
                                        names=names)
        if couplings:
            S = np.zeros((self.model.nv, 6 + len(names)))
            S[:6, :6] = np.eye(6)
            for k, (_, _, iv) in enumerate(self._idx):
                S[iv, 6 + k] = 1.0
            for (_, _, iv), k, m, _ in self._followers:
                S[iv, 6 + k] = m
            self._S: np.ndarray | None = S
        else:
            self._S = None
        #: ``[quat, joints, omega, rates]`` (:meth:`StateLayout.floating`)
        self.layout = StateLayout.floating(names)
        self.input_names = tuple(f"tau_{n}" for n in names)

    @functools.cached_property
    def tree(self) -> TreeArrays:
        """The plant flattened for the compiled kernels, one coordinate per joint
        (:func:`reorient.models.floating_kernel.plant_arrays`), built on first use."""
        from reorient.models.floating_kernel import plant_arrays

        return plant_arrays(self)

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.layout.names

    @classmethod
    def from_urdf(cls, urdf: str | Path) -> FloatingBaseDynamics:
        return cls(_load_urdf(urdf))

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(quaternion [w, x, y, z], joint angles, omega^B, joint rates)`` of a state."""
        quat, angles, omega, rates = self.layout.split(x)
        return quat, angles, omega, rates

    def _qv(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        quat, angles, omega, rates = self.split(np.asarray(x, dtype=float))
        q = np.zeros(self.model.nq)
        q[3:7] = np.array([quat[1], quat[2], quat[3], quat[0]]) / np.linalg.norm(quat)
        for angle, (iq, nq, _) in zip(angles, self._idx, strict=True):
            _set_joint(q, iq, nq, angle)
        v = np.zeros(self.model.nv)
        v[3:6] = omega
        for rate, (_, _, iv) in zip(rates, self._idx, strict=True):
            v[iv] = rate
        for (iq, nq, iv), k, m, o in self._followers:
            _set_joint(q, iq, nq, m * angles[k] + o)
            v[iv] = m * rates[k]
        # zero linear momentum: A_G[:3, :3] v_base = -A_G[:3, 3:] v[3:]
        Ag = pin.computeCentroidalMap(self.model, self.data, q)
        v[:3] = np.linalg.solve(Ag[:3, :3], -Ag[:3, 3:] @ v[3:])
        return q, v

    def initial_state(self, quat: np.ndarray, angles: np.ndarray, rates: np.ndarray,
                      h_world: np.ndarray | None = None) -> np.ndarray:
        """State with body rate ``omega^B = A^-1 (R^T h^O - B phi_dot)`` (the hybrid robot appendix, eq.
        12)."""
        quat = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
        omega = self.reduced.body_rate(quat_to_matrix(quat), angles, rates, h_world)
        return np.concatenate([quat, angles, omega, rates])

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``x_dot``: quaternion kinematics ``q_dot = q ⊗ [0, omega]/2`` and ABA accelerations."""
        q, v = self._qv(x)
        tau = np.zeros(self.model.nv)
        for t, (_, _, iv) in zip(np.asarray(u, dtype=float), self._idx, strict=True):
            tau[iv] = t
        quat, _, omega, rates = self.split(np.asarray(x, dtype=float))
        if self._S is None:
            a = pin.aba(self.model, self.data, q, v, tau)
            acc = np.array([a[iv] for _, _, iv in self._idx])
            return np.concatenate([quat_rate(quat, omega), rates, a[3:6], acc])
        # constrained to the couplings: S^T M S a_c = S^T (tau - b) (class docstring)
        S = self._S
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        b = pin.nonLinearEffects(self.model, self.data, q, v)
        a = np.linalg.solve(S.T @ M @ S, S.T @ (tau - b))
        return np.concatenate([quat_rate(quat, omega), rates, a[3:6], a[6:]])

    def momentum(self, x: np.ndarray) -> np.ndarray:
        """Angular momentum about the CoM in world axes, ``h^O`` (kg m^2/s)."""
        q, v = self._qv(x)
        return np.array(pin.computeCentroidalMomentum(self.model, self.data, q, v).angular)

    def normalize_state(self, x: np.ndarray) -> np.ndarray:
        """Project the quaternion back onto the unit sphere."""
        y = np.array(x, dtype=float)
        quat = self.layout.slice("quat")
        y[quat] /= np.linalg.norm(y[quat])
        return y

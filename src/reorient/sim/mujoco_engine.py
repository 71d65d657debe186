"""MuJoCo models as engines of the drive loop (:func:`reorient.sim.loop.drive`).

A :class:`MujocoEngine` is an MJCF model whose state is read and written in one of this
package's :class:`~reorient.models.contracts.StateLayout` s: each block of the layout is a
set of ``qpos`` or ``qvel`` entries found by joint name, so no offset is written by hand.
A step applies the input once at the step start and holds it (``data.ctrl``) over one
``mj_step`` of length ``h`` (MuJoCo's own integrator, the MJCF's, RK4 in this package's
writers), or over ``ceil(h / timestep)`` equal ones when ``h`` is longer than the MJCF's own
timestep (a fall validates a robot with mimic joints at a finer MuJoCo step than its control
step: :data:`reorient.robot.mjcf.MIMIC_SUBSTEPS`); a crossed event is located by restoring the step's start
(``mj_getState``/``mj_setState``) and stepping a shorter length, as the native RK4 does.
MuJoCo resetting an unstable step (its bad ``qpos``/``qvel``/``qacc`` warnings) or zeroing a
huge input (bad ``ctrl``) is a failed step, not a silent restart.

* :class:`FloatingTree`: a free joint ``root`` and one-DOF joints, in
  :meth:`StateLayout.floating <reorient.models.contracts.StateLayout.floating>`
  (``FloatingBaseDynamics``' layout); built from MJCF text and the joint names, e.g. the
  output of :func:`reorient.sim.mujoco.floating_urdf_mjcf` or a robot description's MJCF
  (free joint ``root``, motors ``tau_<joint>``).
* :class:`PlanarChain`: a chain in the ``x-y`` plane in
  :meth:`StateLayout.coordinates <reorient.models.contracts.StateLayout.coordinates>`;
  translation slides left out of the state are set so that the system CoM is at rest at the
  origin (the planar two-body), as the free joint's translation is for a floating tree.

:meth:`MujocoEngine.momentum` is MuJoCo's own angular momentum of the tree about its CoM
(``subtree_angmom`` after ``mj_subtreeVel``), so a run also checks conservation in MuJoCo.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from reorient.errors import InvalidParameterError
from reorient.events import Event, crossings
from reorient.models.biped import FLOATING_COORDINATES, FlightModel
from reorient.models.contracts import StateLayout
from reorient.robot.mjcf import ROOT_JOINT
from reorient.sim.engine import Step
from reorient.sim.hold import InputFunction

if TYPE_CHECKING:
    from reorient.robot.spec import RobotSpec

#: joint types a layout coordinate may be
_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
#: MuJoCo's warnings of an unstable step: it resets the simulation (bad qpos, qvel, qacc) or
#: zeroes the input (bad ctrl) and carries on
_INSTABILITY = tuple(int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS,
                                      mujoco.mjtWarning.mjWARN_BADQVEL,
                                      mujoco.mjtWarning.mjWARN_BADQACC,
                                      mujoco.mjtWarning.mjWARN_BADCTRL))
#: what a step's snapshot holds (everything ``mj_step`` reads)
_SNAPSHOT = mujoco.mjtState.mjSTATE_INTEGRATION
#: ``mjSTATE_FULLPHYSICS`` vectors start with the time, then ``qpos``, then ``qvel``
_FULLPHYSICS_QPOS = 1


class MujocoEngine:
    """An MJCF model as an engine (module docstring).

    ``blocks`` maps each block of ``layout`` to ``("qpos" | "qvel", addresses)``;
    ``translations`` are ``(qpos address, dof address)`` pairs of world-axis translations
    outside the state, shifted after every :meth:`set_state` so that the system CoM is at rest
    at the origin; ``root`` is the body whose subtree is the system; ``actuators`` names the
    MJCF motors of the inputs, in order (default: ``input_names``).
    """

    def __init__(self, model: mujoco.MjModel, layout: StateLayout, input_names: Sequence[str],
                 blocks: dict[str, tuple[str, np.ndarray]], root: int,
                 translations: Sequence[tuple[int, int]] = (),
                 actuators: Sequence[str] | None = None) -> None:
        if set(blocks) != {name for name, _ in layout.blocks}:
            raise InvalidParameterError("blocks", sorted(blocks),
                                        f"the layout's blocks {[b for b, _ in layout.blocks]}")
        self.model = model
        self.data = mujoco.MjData(model)
        self.layout = layout
        self.input_names = tuple(input_names)
        self._blocks = blocks
        self._root = root
        self._translations = tuple(translations)
        actuators = self.input_names if actuators is None else tuple(actuators)
        if len(actuators) != len(self.input_names):
            raise InvalidParameterError("actuators", actuators, f"one per input {self.input_names}")
        self._act = np.array([_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n, "actuator")
                              for n in actuators], dtype=int)
        self._timestep = float(model.opt.timestep)
        # the layout's elements as one gather from qpos and one from qvel
        pos = [(layout.slice(b), adr) for b, (array, adr) in blocks.items() if array == "qpos"]
        vel = [(layout.slice(b), adr) for b, (array, adr) in blocks.items() if array == "qvel"]
        index = np.arange(layout.size)
        self._pos = (np.concatenate([index[sl] for sl, _ in pos]).astype(int),
                     np.concatenate([adr for _, adr in pos]).astype(int))
        self._vel = (np.concatenate([index[sl] for sl, _ in vel]).astype(int),
                     np.concatenate([adr for _, adr in vel]).astype(int))
        self._warnings = self.data.warning.number  # a live view of MuJoCo's warning counters
        self._current: np.ndarray | None = None  # the state last returned by start or step

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.layout.names

    @property
    def default_dt(self) -> float:
        """The MJCF's timestep (s)."""
        return self._timestep

    # --- state in the layout ------------------------------------------------------------

    def state(self) -> np.ndarray:
        """The current state in :attr:`layout`."""
        x = np.empty(self.layout.size)
        x[self._pos[0]] = self.data.qpos[self._pos[1]]
        x[self._vel[0]] = self.data.qvel[self._vel[1]]
        return x

    def set_state(self, x: np.ndarray) -> None:
        """Write ``x`` (in :attr:`layout`) into ``qpos``/``qvel`` (all else zero), then place the
        system CoM at rest at the origin through the free translations, if any."""
        x = np.asarray(x, dtype=float)
        self._current = None
        d = self.data
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qpos[self._pos[1]] = x[self._pos[0]]
        d.qvel[self._vel[1]] = x[self._vel[0]]
        self._normalize()
        mujoco.mj_forward(self.model, d)
        if self._translations:
            mujoco.mj_subtreeVel(self.model, d)
            com, vel = d.subtree_com[self._root].copy(), d.subtree_linvel[self._root].copy()
            for qadr, vadr in self._translations:
                axis = self._axis(vadr)
                d.qpos[qadr] -= axis @ com
                d.qvel[vadr] -= axis @ vel
            mujoco.mj_forward(self.model, d)

    #: joints held on a joint of the state by a joint equality: (follower qpos and dof
    #: addresses, leader qpos and dof addresses, offset, multiplier) (:func:`_followers`)
    _followers: tuple[tuple[int, int, int, int, float, float], ...] = ()

    def _normalize(self) -> None:
        """Project written coordinates back onto their manifold (a quaternion, in a subclass)
        and every follower of a joint equality onto its leader (``q_f = a0 + a1 q_l``,
        ``q_f_dot = a1 q_l_dot``; qpos0 is 0 for the writers' hinges and slides)."""
        for fq, fv, lq, lv, a0, a1 in self._followers:
            self.data.qpos[fq] = a0 + a1 * self.data.qpos[lq]
            self.data.qvel[fv] = a1 * self.data.qvel[lv]

    def _axis(self, dof: int) -> np.ndarray:
        """World axis of a translation DOF: a free joint's x, y or z, or a slide's axis
        (``xaxis`` after ``mj_forward``)."""
        joint = int(self.model.dof_jntid[dof])
        if int(self.model.jnt_type[joint]) == int(mujoco.mjtJoint.mjJNT_FREE):
            return np.eye(3)[dof - int(self.model.jnt_dofadr[joint])]
        return self.data.xaxis[joint].copy()

    def set_input(self, u: np.ndarray) -> None:
        self.data.ctrl[self._act] = u

    # --- the engine contract -------------------------------------------------------------

    def start(self, x0: np.ndarray) -> np.ndarray:
        self.set_state(x0)
        self._current = self.state()
        return self._current

    def step(self, t: float, x: np.ndarray, h: float, inputs: InputFunction,
             events: Sequence[Event]) -> Step:
        """Hold ``inputs(t, x)`` over one ``mj_step`` of length ``h`` (module docstring)."""
        self.set_input(inputs(t, x))
        if events:
            snapshot = np.empty(mujoco.mj_stateSize(self.model, _SNAPSHOT))
            mujoco.mj_getState(self.model, self.data, snapshot, _SNAPSHOT)
        warnings = self._instabilities()
        x1 = self._advance(h)
        if self._instabilities() != warnings:
            return Step(x1, failure=f"MuJoCo found the step from t = {t:.6g} s unstable (a "
                                    "non-finite or huge ctrl, qpos, qvel or qacc) and reset it")
        if not events:
            self._current = x1
            return Step(x1)

        def advance(c: float) -> np.ndarray:
            mujoco.mj_setState(self.model, self.data, snapshot, _SNAPSHOT)
            return self._advance(c)

        records, stop = crossings(events, advance, t, x, h, x1)
        if records:  # leave the data at the step's end, not at the root finder's last trial
            x1 = advance(h if stop is None else stop)
        self._current = x1
        return Step(x1, records, stopped=stop is not None)

    def _advance(self, h: float) -> np.ndarray:
        """The state after ``h`` (s) of ``mj_step``: one step, or ``n = ceil(h / timestep)``
        equal ones when ``h`` is longer than the MJCF's timestep (module docstring)."""
        n = max(1, math.ceil(h / self._timestep * (1.0 - 1e-12)))
        self.model.opt.timestep = h / n
        try:
            for _ in range(n):
                mujoco.mj_step(self.model, self.data)
        finally:
            self.model.opt.timestep = self._timestep
        return self.state()

    def _instabilities(self) -> int:
        w = self._warnings
        return int(sum(w[i] for i in _INSTABILITY))

    def _subtree(self) -> None:
        mujoco.mj_forward(self.model, self.data)
        mujoco.mj_subtreeVel(self.model, self.data)

    def momentum(self, x: np.ndarray | None = None) -> np.ndarray | float:
        """``h^O`` (kg m^2/s, world axes): ``subtree_angmom`` of the root body after
        ``mj_forward`` at the current state, or at ``x`` (set first, unless it is the current
        state: the drive loop asks at the state a step has just reached)."""
        if x is not None and x is not self._current and not np.array_equal(x, self.state()):
            self.set_state(x)
        self._subtree()
        return self.data.subtree_angmom[self._root].copy()

    def linear_momentum(self) -> np.ndarray:
        """Total linear momentum (kg m/s), zero in the CoM frame."""
        self._subtree()
        return self.model.body_subtreemass[self._root] * self.data.subtree_linvel[self._root]

    def center_of_mass(self) -> np.ndarray:
        """System CoM (m, world) at the current state."""
        mujoco.mj_forward(self.model, self.data)
        return self.data.subtree_com[self._root].copy()

    def fullphysics_columns(self) -> np.ndarray:
        """Positions of the layout's elements in a ``mjSTATE_FULLPHYSICS`` vector (what
        MuJoCo's ``rollout`` returns)."""
        cols = np.empty(self.layout.size, dtype=int)
        cols[self._pos[0]] = _FULLPHYSICS_QPOS + self._pos[1]
        cols[self._vel[0]] = _FULLPHYSICS_QPOS + self.model.nq + self._vel[1]
        return cols


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, what: str) -> int:
    """Id of the ``what`` (joint, actuator) called ``name``."""
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise InvalidParameterError(f"mjcf {what}", name, f"the name of a {what} of the model")
    return i


def _joints(model: mujoco.MjModel, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(qpos addresses, dof addresses)`` of one-DOF joints found by name."""
    ids = [_id(model, mujoco.mjtObj.mjOBJ_JOINT, n, "joint") for n in names]
    for n, j in zip(names, ids, strict=True):
        if int(model.jnt_type[j]) not in _ONE_DOF:
            raise InvalidParameterError(f"mjcf joint {n!r}", int(model.jnt_type[j]), "a hinge or a slide")
    return (np.array([model.jnt_qposadr[j] for j in ids], dtype=int),
            np.array([model.jnt_dofadr[j] for j in ids], dtype=int))


class FloatingTree(MujocoEngine):
    """A free-floating MuJoCo tree in :class:`~reorient.models.multibody.FloatingBaseDynamics`'
    layout, :meth:`StateLayout.floating(joint_names)
    <reorient.models.contracts.StateLayout.floating>`: the free joint ``root`` carries the
    quaternion and ``omega^B``, the named joints the rest; motor ``tau_<joint>`` drives each.

    :meth:`set_state` also places the system CoM at the origin at rest (the base linear
    velocity is not a state of the plant: zero linear momentum fixes it). :meth:`momentum` is
    MuJoCo's angular momentum of the whole tree about its CoM in world axes.
    """

    def __init__(self, mjcf: str, joint_names: Sequence[str]) -> None:
        model = mujoco.MjModel.from_xml_string(mjcf)
        root = _id(model, mujoco.mjtObj.mjOBJ_JOINT, ROOT_JOINT, "joint")
        if int(model.jnt_type[root]) != int(mujoco.mjtJoint.mjJNT_FREE):
            raise InvalidParameterError("mjcf", ROOT_JOINT, "a free joint")
        q0, v0 = int(model.jnt_qposadr[root]), int(model.jnt_dofadr[root])
        names = tuple(joint_names)
        qadr, vadr = _joints(model, names)
        blocks = {"quat": ("qpos", np.arange(q0 + 3, q0 + 7)), "joints": ("qpos", qadr),
                  "omega": ("qvel", np.arange(v0 + 3, v0 + 6)), "rates": ("qvel", vadr)}
        super().__init__(model, StateLayout.floating(names), [f"tau_{n}" for n in names],
                         blocks, int(model.jnt_bodyid[root]),
                         [(q0 + i, v0 + i) for i in range(3)])
        self._followers = _followers(model, names)

    @classmethod
    def from_spec(cls, spec: RobotSpec, dt: float = 1e-3, gravity: float = 0.0) -> FloatingTree:
        """The engine of a robot description: :meth:`RobotSpec.to_mjcf
        <reorient.robot.spec.RobotSpec.to_mjcf>` in the layout of :meth:`RobotSpec.plant
        <reorient.robot.spec.RobotSpec.plant>` (its joints that mimic none, in order)."""
        return cls(spec.to_mjcf(dt, gravity), spec.plant_joints)

    def _normalize(self) -> None:
        """The quaternion onto the unit sphere, and every follower of a joint equality onto its
        leader (``q_f = a0 + a1 q_l``, ``q_f_dot = a1 q_l_dot``; qpos0 is 0 for the writers'
        hinges and slides)."""
        quat = self._blocks["quat"][1]
        self.data.qpos[quat] /= np.linalg.norm(self.data.qpos[quat])
        super()._normalize()


def _followers(model: mujoco.MjModel, names: Sequence[str]
               ) -> tuple[tuple[int, int, int, int, float, float], ...]:
    """The joints of ``model`` outside ``names`` held on a joint of ``names`` by a joint
    equality (``polycoef`` linear): (follower qpos and dof addresses, leader qpos and dof
    addresses, offset, multiplier)."""
    out = []
    for e in range(model.neq):
        if int(model.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT) or model.eq_obj2id[e] < 0:
            continue
        f, leader = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        if model.joint(leader).name in names and model.joint(f).name not in names:
            out.append((int(model.jnt_qposadr[f]), int(model.jnt_dofadr[f]),
                        int(model.jnt_qposadr[leader]), int(model.jnt_dofadr[leader]),
                        float(model.eq_data[e][0]), float(model.eq_data[e][1])))
    return tuple(out)


class PlanarChain(MujocoEngine):
    """A MuJoCo chain in the ``x-y`` plane in :meth:`StateLayout.coordinates(coordinates)
    <reorient.models.contracts.StateLayout.coordinates>` (``qpos``, ``qvel`` of the named
    joints as they are), whose inputs ``input_names`` drive the motors ``actuators`` (default:
    all of the model's, in order). Slides named in ``centred``
    (world-axis translations outside the state) are set so that the system CoM is at rest at
    the origin. :meth:`momentum` is MuJoCo's angular momentum about the system CoM (``z``).

    The defaults are the wheeled biped appendix's flying biped (:func:`reorient.sim.mujoco.biped_flight_mjcf`,
    ``FlightModel``'s layout).
    """

    def __init__(self, mjcf: str, coordinates: Sequence[str] | None = None,
                 input_names: Sequence[str] | None = None, centred: Sequence[str] = (),
                 actuators: Sequence[str] | None = None) -> None:
        coordinates = FLOATING_COORDINATES if coordinates is None else tuple(coordinates)
        input_names = FlightModel.input_names if input_names is None else tuple(input_names)
        model = mujoco.MjModel.from_xml_string(mjcf)
        if actuators is None:  # every motor, in the model's order (the driven joints')
            actuators = tuple(model.actuator(i).name for i in range(model.nu))
        qadr, vadr = _joints(model, coordinates)
        slides = list(zip(*_joints(model, centred), strict=True)) if centred else []
        first = _id(model, mujoco.mjtObj.mjOBJ_JOINT, coordinates[0], "joint")
        root = int(model.body_rootid[model.jnt_bodyid[first]])
        super().__init__(model, StateLayout.coordinates(coordinates), input_names,
                         {"q": ("qpos", qadr), "v": ("qvel", vadr)}, root, slides, actuators)
        self._followers = _followers(model, coordinates)

    def momentum(self, x: np.ndarray | None = None) -> float:
        """``L_z`` (kg m^2/s) about the system CoM."""
        return float(super().momentum(x)[2])

    def center_of_mass(self) -> np.ndarray:
        """System CoM ``(x, y)`` (m) at the current state."""
        return super().center_of_mass()[:2]

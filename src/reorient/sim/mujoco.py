"""Full-physics validation in MuJoCo: the same robot built as an MJCF multibody.

Every MJCF here is the robot description's one writer
(:meth:`reorient.robot.spec.RobotSpec.to_mjcf`): one hinge (or slide) per joint at its full
origin and about its axis, every link's inertial (mass, CoM, full inertia) at full double
precision, contact off, RK4, one motor (gear 1) per joint, wheels as real bodies.

* :func:`planar_mjcf`: the planar tail paper's body + appendage (:func:`reorient.robot.builders.planar`)
  on a planar root (slides ``x``, ``y``, hinge ``theta``), gravity off (a uniform field does
  not act on the attitude about the CoM); the motor applies ``tau`` to the appendage and
  ``-tau`` to the body, as the planar tail paper's torque.
* :func:`hybrid_mjcf`, :func:`floating_urdf_mjcf`: 3-D trees on a free joint.
  :func:`floating_rollout` / :func:`hybrid_rollout` run them closed loop with the same
  zero-order hold as :func:`reorient.simulate`, :func:`floating_replay` replays a recorded
  :class:`~reorient.sim.core.Trajectory` open loop; both read and write states in
  :class:`~reorient.models.multibody.FloatingBaseDynamics`' layout and record the angular
  momentum about the system CoM that MuJoCo itself computes (``mj_subtreeVel``).
* :func:`raw_urdf_mjcf` / :func:`raw_urdf_engine`: the independent route, a robot's own URDF
  file through MuJoCo's own URDF import (not the writer), so a flaw the plant and the writer
  share cannot pass unnoticed.
* :func:`biped_flight_mjcf`: the wheeled biped appendix's free-flying wheeled biped
  (:func:`reorient.robot.builders.biped`) as a planar chain with gravity ``(0, -g, 0)``:
  slides ``x0``, ``y0`` and hinge ``theta0`` (the wheel), then the shank, thigh and torso
  hinges ``theta1..3``; :func:`biped_flight_rollout` runs it closed loop.

Every run here is the drive loop of :func:`reorient.simulate` (:func:`reorient.sim.loop.drive`)
on an engine of :mod:`reorient.sim.mujoco_engine` (:func:`planar_engine`, :func:`hybrid_engine`,
:class:`FloatingTree`, :class:`PlanarChain`): the same schedule (a run ends at ``t_final``), the
same sample-and-hold, the same events, and a :class:`~reorient.trajectory.Trajectory` back.

MuJoCo's RK4 advances a free joint's quaternion by the exponential map of the stage-weighted
body rate rather than by RK4 on ``q_dot = q ⊗ [0, omega] / 2``; the two schemes differ in
the attitude by a high-order term in ``dt`` (the tests measure it) and agree on joint angles
and all rates to round-off. The planar chains integrate identical coordinates, so they agree
to round-off everywhere.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from reorient._validate import typed_args
from reorient.errors import InvalidParameterError
from reorient.models.biped import FLOATING_COORDINATES, FlightModel
from reorient.models.hybrid import HybridParams
from reorient.models.planar import PlanarTwoBody
from reorient.models.stops import JointStops
from reorient.robot import INERTIA_FLOOR, RobotSpec, builders
from reorient.sim.hold import AppliedInput, Controller, RecordedInput
from reorient.sim.loop import drive, run
from reorient.sim.mujoco_engine import ROOT_JOINT, FloatingTree, MujocoEngine, PlanarChain
from reorient.sim.schedule import Schedule
from reorient.trajectory import Trajectory

__all__ = [
    "INERTIA_FLOOR",
    "ROOT_JOINT",
    "FloatingTree",
    "MujocoEngine",
    "PlanarChain",
    "biped_flight_mjcf",
    "biped_flight_rollout",
    "floating_replay",
    "floating_rollout",
    "floating_urdf_mjcf",
    "hybrid_engine",
    "hybrid_mjcf",
    "hybrid_replay",
    "hybrid_rollout",
    "planar_engine",
    "planar_mjcf",
    "planar_open_loop_batch",
    "planar_rollout",
    "raw_urdf_engine",
    "raw_urdf_mjcf",
    "urdf_joint_names",
]

#: the planar body's root joints in MuJoCo: slides along x and y, hinge about z
PLANAR_ROOT = ("x", "y", "theta")



@typed_args
def planar_mjcf(model: PlanarTwoBody, dt: float = 1e-3) -> str:
    """MJCF text of the planar system (:func:`reorient.robot.builders.planar` written with a
    planar root: slides ``x``, ``y`` and hinge ``theta``), RK4 at step ``dt``; the model's stops
    as MuJoCo soft limits of the same law (:mod:`reorient.robot.mjcf`, "Stops")."""
    return builders.planar(model).to_mjcf(dt, planar_root=PLANAR_ROOT, stops=model.limits is not None)


@typed_args
def planar_engine(model: PlanarTwoBody, dt: float = 1e-3) -> PlanarChain:
    """:func:`planar_mjcf` as an engine in ``PlanarTwoBody``'s layout ``[theta, q, theta_dot,
    q_dot]``; the slides ``x``, ``y`` put the system CoM at rest at the origin."""
    return PlanarChain(planar_mjcf(model, dt), (*PLANAR_ROOT[2:], builders.PLANAR_JOINT),
                       PlanarTwoBody.input_names, centred=PLANAR_ROOT[:2])


@typed_args
def planar_rollout(model: PlanarTwoBody, controller: Controller, x0: np.ndarray,
                   t_final: float, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop MuJoCo run; ``controller(t, x)`` (an array or a number) is sampled once per
    step and held, on :func:`reorient.simulate`'s schedule (the run ends at ``t_final``).

    Returns ``(t, x)`` with ``x = [theta, q, theta_dot, q_dot]`` per sample;
    ``drive(planar_engine(model, dt), ...)`` gives the whole :class:`Trajectory`.
    """
    traj = drive(planar_engine(model, dt), controller, x0, t_final, dt)
    return traj.t, traj.x


@typed_args
def planar_open_loop_batch(model: PlanarTwoBody, x0: np.ndarray, controls: np.ndarray,
                           dt: float = 1e-3, nthread: int = 1) -> np.ndarray:
    """Open-loop batch in MuJoCo's threaded ``rollout``: ``x0`` (N, 4), ``controls`` (N, n_steps).

    Returns states ``(N, n_steps, 4)`` after each step. The initial states are placed, and the
    results read, by :func:`planar_engine`'s layout.
    """
    engine = planar_engine(model, dt)
    mj = engine.model
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    init = np.zeros((len(x0), mujoco.mj_stateSize(mj, spec)))
    for i, row in enumerate(np.asarray(x0, dtype=float)):
        engine.set_state(row)
        mujoco.mj_getState(mj, engine.data, init[i], spec)
    datas = [mujoco.MjData(mj) for _ in range(nthread)]
    state, _ = mj_rollout.rollout(mj, datas, init, np.asarray(controls, dtype=float)[..., None])
    return state[..., engine.fullphysics_columns()]


# ---------------------------------------------------------------------------------------
# 3-D floating-base trees from URDF (the hybrid robot of the hybrid robot appendix)

@typed_args
def urdf_joint_names(urdf: str) -> tuple[str, ...]:
    """The moving joints of a URDF in Pinocchio's order (:attr:`RobotSpec.moving_joints`)."""
    return RobotSpec.from_urdf(urdf).moving_joints


@typed_args
def floating_urdf_mjcf(urdf: str, dt: float = 1e-3, gravity: float = 0.0,
                       name: str | None = None) -> str:
    """MJCF of a URDF tree with a free joint on its root link and every joint moving: the one
    writer of :meth:`RobotSpec.to_mjcf <reorient.robot.spec.RobotSpec.to_mjcf>` (full origins,
    joints in Pinocchio's order, one motor ``tau_<joint>`` each), RK4 at ``dt``, ``gravity``
    (m/s^2) along world ``-z``."""
    joints = urdf_joint_names(urdf)
    spec = RobotSpec.from_urdf(urdf, appendages=list(joints))
    if name is not None:
        spec = replace(spec, name=name)
    return spec.to_mjcf(dt, gravity)


#: URDF elements MuJoCo's import would load meshes for and a contact-free fall never uses
_GEOMETRY = ("visual", "collision")


class RawImportError(InvalidParameterError):
    """MuJoCo's own URDF import refuses the robot's file (the independent route is not
    available for it)."""


@typed_args
def raw_urdf_mjcf(spec: RobotSpec, dt: float = 1e-3, stops: bool | JointStops = False) -> str:
    """MJCF of ``spec``'s own URDF file (:attr:`RobotSpec.source`) through MuJoCo's **own URDF
    import** (``mujoco.MjSpec.from_string``), not this package's writer: the independent
    validation route. Only what the description reads differently is set on the imported
    model: ``<visual>`` and ``<collision>`` are dropped (no meshes to find; contact is off);
    a free joint :data:`ROOT_JOINT` on the root body; the held joints removed and their child
    bodies placed at the held values (with the mimic equalities that name them); motors
    ``tau_<joint>`` on :attr:`RobotSpec.plant_joints`; the URDF's ``<dynamics>`` damping and
    friction zeroed (the description ignores them); each mimic equality MuJoCo made from a
    ``<mimic>`` given the writer's stiffness (:func:`~reorient.robot.mjcf.mimic_parameters`);
    the joint limits: none, or with ``stops`` those of the plant (on its joints, softness of
    :func:`~reorient.robot.mjcf.limit_parameters`; a follower's limits are its leader's stop);
    MuJoCo's own ``boundmass``/``boundinertia`` at the writer's
    :data:`~reorient.robot.mjcf.INERTIA_FLOOR` (a point-mass link MuJoCo would refuse) and its
    ``balanceinertia`` (MuJoCo checks each link, not each rigid body: a placeholder link such as
    Go1's 1 mg base is balanced, by far less than it weighs in its body; a genuinely
    unphysical body is refused before, by :class:`~reorient.robot.UnphysicalBodyError`).
    RK4 at ``dt``, no gravity, contact off. Raises :class:`RawImportError` when there is no
    file or MuJoCo refuses it (its message)."""
    import xml.etree.ElementTree as ET

    from reorient.robot.mjcf import limit_parameters, mimic_parameters, stop_laws

    if spec.source is None:
        raise RawImportError("robot", spec.name, "a description read from a URDF file "
                             "(RobotSpec.from_urdf): it has no raw file")
    robot = ET.fromstring(spec.source)
    for parent in list(robot.iter()):
        for child in [c for c in parent if c.tag in _GEOMETRY]:
            parent.remove(child)
    try:
        ms = mujoco.MjSpec.from_string(ET.tostring(robot, encoding="unicode"))
    except ValueError as exc:
        raise RawImportError("urdf", spec.name, f"a file MuJoCo imports ({_one_line(exc)})") from None
    ms.option.timestep = dt
    ms.compiler.boundmass = ms.compiler.boundinertia = INERTIA_FLOOR  # the writer's floor
    # a placeholder link (unphysical alone, merged into a physical body by the description)
    # is balanced by MuJoCo's own remedy; a genuinely unphysical body never gets here
    ms.compiler.balanceinertia = True
    ms.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    ms.option.gravity = [0.0, 0.0, 0.0]
    ms.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    root = ms.body(spec.root)
    if root is None:
        raise RawImportError("urdf root link", spec.root, "a body of MuJoCo's import")
    root.add_freejoint(name=ROOT_JOINT)
    held = dict(spec.held or {})
    for eq in list(ms.equalities):
        if eq.name1 in held or eq.name2 in held:
            ms.delete(eq)
        elif eq.type == mujoco.mjtEq.mjEQ_JOINT:
            eq.solref, eq.solimp = mimic_parameters(dt)
    for name, value in held.items():
        joint = ms.joint(name)
        body = joint.parent
        axis, p = np.array(joint.axis, dtype=float), np.array(joint.pos, dtype=float)
        axis /= np.linalg.norm(axis)
        q_body = np.array(body.quat, dtype=float)
        R_body = np.empty(9)
        mujoco.mju_quat2Mat(R_body, q_body / np.linalg.norm(q_body))
        R_body = R_body.reshape(3, 3)
        if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
            body.pos = np.array(body.pos) + R_body @ (axis * value)
        else:  # turn the child about the joint axis through the joint's position
            turn = np.empty(4)
            mujoco.mju_axisAngle2Quat(turn, axis, value)
            R_turn = np.empty(9)
            mujoco.mju_quat2Mat(R_turn, turn)
            body.pos = np.array(body.pos) + R_body @ (p - R_turn.reshape(3, 3) @ p)
            out = np.empty(4)
            mujoco.mju_mulQuat(out, q_body, turn)
            body.quat = out
        ms.delete(joint)
    laws = stop_laws(spec, stops, dt)
    for joint in ms.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        joint.damping = np.zeros_like(joint.damping)
        joint.frictionloss, joint.armature = 0.0, 0.0
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        if joint.name in laws:
            lo, hi, timeconst, zeta = laws[joint.name]
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            joint.range = [lo, hi]
            joint.solref_limit, joint.solimp_limit = limit_parameters(timeconst, zeta)
    for name in spec.plant_joints:
        ms.add_actuator(name=f"tau_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                        gear=[1, 0, 0, 0, 0, 0])
    try:
        ms.compile()
    except ValueError as exc:
        raise RawImportError("urdf", spec.name, f"a file MuJoCo imports ({_one_line(exc)})") from None
    return ms.to_xml()


def _one_line(exc: Exception) -> str:
    return "; ".join(part.strip() for part in str(exc).splitlines() if part.strip())


@typed_args
def raw_urdf_engine(spec: RobotSpec, dt: float = 1e-3,
                    stops: bool | JointStops = False) -> FloatingTree:
    """:class:`FloatingTree` of :func:`raw_urdf_mjcf` in the layout of :meth:`RobotSpec.plant`."""
    return FloatingTree(raw_urdf_mjcf(spec, dt, stops), spec.plant_joints)


@typed_args
def hybrid_mjcf(params: HybridParams, dt: float = 1e-3, gravity: float = 0.0) -> str:
    """MJCF of the hybrid tail + wheel robot (the hybrid robot appendix) from its description
    (:func:`reorient.robot.builders.hybrid`): the geometry and inertias Pinocchio reads from
    the same description's URDF, by construction."""
    if not isinstance(params, HybridParams):
        raise InvalidParameterError("params", params, "a HybridParams")
    return builders.hybrid(params).to_mjcf(dt, gravity)


@typed_args
def floating_rollout(engine: FloatingTree, controller: Controller, x0: np.ndarray,
                     t_final: float, dt: float | None = None,
                     control_period: float | None = None) -> Trajectory:
    """Closed-loop MuJoCo run of a floating tree: ``u = controller(t, x)`` with ``x`` in the
    plant layout, sampled every ``control_period`` (every step if None) and held, on the
    schedule of :func:`reorient.simulate` (``dt`` defaults to the model's timestep): this is
    :func:`reorient.sim.loop.drive` on the engine."""
    return drive(engine, controller, x0, t_final, dt, control_period)


@typed_args
def floating_replay(engine: FloatingTree, trajectory: Trajectory) -> Trajectory:
    """Open-loop replay of a recorded run: from ``trajectory.x[0]``, step ``k`` of length
    ``t[k+1] - t[k]`` applies the recorded ``trajectory.u[k]`` (the held input of that step,
    as :func:`reorient.simulate` records it). Inputs are matched by name."""
    missing = set(engine.input_names) - set(trajectory.input_names)
    if missing:
        raise InvalidParameterError("trajectory.input_names", trajectory.input_names,
                                    f"to contain {sorted(missing)}")
    recorded = RecordedInput(trajectory.t, trajectory.u,
                             [trajectory.input_names.index(n) for n in engine.input_names])
    x0 = np.asarray(trajectory.x[0], dtype=float)
    if tuple(trajectory.state_names) != engine.state_names:  # reorder into the engine's layout
        x0 = np.array([x0[trajectory.state_names.index(n)] for n in engine.state_names])
    inputs = AppliedInput(recorded, (len(engine.input_names),))
    return run(engine, inputs, x0, Schedule(trajectory.t)).trajectory(engine)


@typed_args
def hybrid_engine(params: HybridParams, dt: float = 1e-3, gravity: float = 0.0) -> FloatingTree:
    """:class:`FloatingTree` of :func:`hybrid_mjcf`, joints in the description's order
    (``tail, wheel_1..4``, those of its plant)."""
    return FloatingTree.from_spec(builders.hybrid(params), dt, gravity)


@typed_args
def hybrid_rollout(params: HybridParams, controller: Controller, x0: np.ndarray, t_final: float,
                   dt: float = 1e-3, control_period: float | None = None) -> Trajectory:
    """Closed-loop MuJoCo run of the hybrid robot (see :func:`floating_rollout`)."""
    return floating_rollout(hybrid_engine(params, dt), controller, x0, t_final, dt, control_period)


@typed_args
def hybrid_replay(params: HybridParams, trajectory: Trajectory) -> Trajectory:
    """Open-loop MuJoCo replay of a hybrid-robot run, e.g. ``falling(...).run("hybrid")
    .trajectory`` (see :func:`floating_replay`); the step is the run's first step."""
    return floating_replay(hybrid_engine(params, float(trajectory.t[1] - trajectory.t[0])),
                           trajectory)


# ---------------------------------------------------------------------------------------
# the wheeled biped in flight (the wheeled biped appendix)

@typed_args
def biped_flight_mjcf(model: FlightModel, dt: float = 1e-3) -> str:
    """MJCF of :class:`~reorient.models.biped.FlightModel`: its description
    (:func:`reorient.robot.builders.biped`) as a planar chain in ``x-y`` with the wheel on
    slides ``x0``, ``y0`` and hinge ``theta0``, the shank, thigh and torso on hinges
    ``theta1..3`` about ``z``, gravity ``(0, -g, 0)``, motors ``tau_theta1..3``."""
    if not isinstance(model, FlightModel):
        raise InvalidParameterError("model", model, "a FlightModel")
    return builders.biped(model.params, model.wheel).to_mjcf(
        dt, gravity=(0.0, -model.gravity, 0.0), planar_root=FLOATING_COORDINATES[:3])


@typed_args
def biped_flight_rollout(model: FlightModel, controller: Controller, x0: np.ndarray,
                         t_final: float, dt: float = 1e-3,
                         control_period: float | None = None) -> Trajectory:
    """Closed-loop MuJoCo flight of the biped with :func:`reorient.simulate`'s hold and steps."""
    return drive(PlanarChain(biped_flight_mjcf(model, dt)), controller, x0, t_final, dt,
                 control_period)

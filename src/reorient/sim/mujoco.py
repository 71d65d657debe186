"""Full-physics validation in MuJoCo: the same robot built as an MJCF multibody.

:func:`planar_mjcf` writes the planar body + appendage (:class:`PlanarTwoBody`) as a body
free to slide in ``x, y`` and turn about ``z``, with the appendage on a hinge about ``z`` at
``r`` along the body axis and its CoM at ``l`` along its own axis, gravity off (a uniform
field does not act on the attitude about the CoM). A motor on the hinge applies ``tau`` to the
appendage and ``-tau`` to the body, as seed 001's torque.

:func:`hybrid_mjcf` and :func:`floating_urdf_mjcf` are the robot description's one MJCF
writer (:meth:`reorient.robot.spec.RobotSpec.to_mjcf`): a free joint on the root body, one
hinge (or slide) per joint at its full origin and about its axis, every link's inertial (mass,
CoM, full inertia) at full double precision, gravity off by default, contact off, RK4, and one
motor (gear 1) per joint. :func:`floating_rollout` / :func:`hybrid_rollout` run it closed
loop with the same zero-order hold as :func:`reorient.simulate`, :func:`floating_replay`
replays a recorded :class:`~reorient.sim.core.Trajectory` open loop; both read and write
states in :class:`~reorient.models.multibody.FloatingBaseDynamics`' layout and record the
angular momentum about the system CoM that MuJoCo itself computes (``mj_subtreeVel``).

:func:`biped_flight_mjcf` writes seed 003's free-flying wheeled biped
(:class:`~reorient.models.biped.FlightModel`) as a planar chain with gravity on:
slide ``x0``, slide ``y0`` and hinge ``theta0`` (the wheel) on the base, then the shank,
thigh and torso hinges ``theta1..3``; :func:`biped_flight_rollout` runs it closed loop.

Every run here is the drive loop of :func:`reorient.simulate` (:func:`reorient.sim.loop.drive`)
on an engine of :mod:`reorient.sim.mujoco_engine` (:func:`planar_engine`, :func:`hybrid_engine`,
:class:`FloatingTree`, :class:`PlanarChain`): the same schedule (a run ends at ``t_final``), the
same sample-and-hold, the same events, and a :class:`~reorient.sim.trajectory.Trajectory` back.

MuJoCo's RK4 advances a free joint's quaternion by the exponential map of the stage-weighted
body rate rather than by RK4 on ``q_dot = q ⊗ [0, omega] / 2``; the two schemes differ in
the attitude by a high-order term in ``dt`` (the tests measure it) and agree on joint angles
and all rates to round-off. The planar chains integrate identical coordinates, so they agree
to round-off everywhere.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from reorient.errors import InvalidParameterError
from reorient.models.biped import FLOATING_COORDINATES, FlightModel
from reorient.models.hybrid import HybridParams
from reorient.models.planar import PlanarTwoBody
from reorient.robot import INERTIA_FLOOR, RobotSpec, builders
from reorient.sim.hold import AppliedInput, Controller, RecordedInput
from reorient.sim.loop import drive, run
from reorient.sim.mujoco_engine import ROOT_JOINT, FloatingTree, MujocoEngine, PlanarChain
from reorient.sim.schedule import Schedule
from reorient.sim.trajectory import Trajectory

__all__ = ["INERTIA_FLOOR", "ROOT_JOINT", "FloatingTree", "MujocoEngine", "PlanarChain",
           "biped_flight_mjcf", "biped_flight_rollout", "floating_replay", "floating_rollout",
           "floating_urdf_mjcf", "hybrid_engine", "hybrid_mjcf", "hybrid_replay", "hybrid_rollout",
           "planar_engine", "planar_mjcf", "planar_open_loop_batch", "planar_rollout",
           "urdf_joint_names"]



def planar_mjcf(model: PlanarTwoBody, dt: float = 1e-3) -> str:
    """MJCF text of the planar system, RK4 integrator at step ``dt``."""
    i0 = model.body_inertia
    i1 = max(model.appendage_inertia, INERTIA_FLOOR)
    tree = f"""    <body name="body">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="theta" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{_num(model.body_mass)}" diaginertia="{_vec([i0] * 3)}"/>
      <body name="appendage" pos="{_num(model.hinge_offset)} 0 0">
        <joint name="q" type="hinge" axis="0 0 1"/>
        <inertial pos="{_num(model.appendage_length)} 0 0" mass="{_num(model.appendage_mass)}"
                  diaginertia="{_vec([i1] * 3)}"/>
      </body>
    </body>"""
    return _mjcf_document("planar_two_body", dt, (0.0, 0.0, 0.0), tree, [("tau", "q")])


def planar_engine(model: PlanarTwoBody, dt: float = 1e-3) -> PlanarChain:
    """:func:`planar_mjcf` as an engine in ``PlanarTwoBody``'s layout ``[theta, q, theta_dot,
    q_dot]``; the slides ``x``, ``y`` put the system CoM at rest at the origin."""
    return PlanarChain(planar_mjcf(model, dt), ("theta", "q"), PlanarTwoBody.input_names,
                       centred=("x", "y"))


def planar_rollout(model: PlanarTwoBody, controller: Controller, x0: np.ndarray,
                   t_final: float, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop MuJoCo run; ``controller(t, x)`` (an array or a number) is sampled once per
    step and held, on :func:`reorient.simulate`'s schedule (the run ends at ``t_final``).

    Returns ``(t, x)`` with ``x = [theta, q, theta_dot, q_dot]`` per sample;
    ``drive(planar_engine(model, dt), ...)`` gives the whole :class:`Trajectory`.
    """
    traj = drive(planar_engine(model, dt), controller, x0, t_final, dt)
    return traj.t, traj.x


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
# 3-D floating-base trees from URDF (the hybrid robot of seed 000)

def _num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


def _vec(v: Sequence[float] | np.ndarray) -> str:
    return " ".join(_num(x) for x in v)


def _mjcf_document(name: str, dt: float, gravity: Sequence[float], tree: str,
                   motors: Sequence[tuple[str, str]]) -> str:
    """The MJCF shell every writer here shares: RK4 at ``dt``, contacts off, the body ``tree``
    (indented XML) in the world body, and one unit-gear motor per ``(motor, joint)`` pair."""
    motor_lines = "\n".join(f'    <motor name="{m}" joint="{j}" gear="1"/>' for m, j in motors)
    return f"""<mujoco model="{name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_num(dt)}" integrator="RK4" gravity="{_vec(gravity)}">
    <flag contact="disable"/>
  </option>
  <worldbody>
{tree}
  </worldbody>
  <actuator>
{motor_lines}
  </actuator>
</mujoco>
"""


def urdf_joint_names(urdf: str) -> tuple[str, ...]:
    """The moving joints of a URDF in Pinocchio's order (:attr:`RobotSpec.moving_joints`)."""
    return RobotSpec.from_urdf(urdf).moving_joints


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


def hybrid_mjcf(params: HybridParams, dt: float = 1e-3, gravity: float = 0.0) -> str:
    """MJCF of the hybrid tail + wheel robot (seed 000) from its description
    (:func:`reorient.robot.builders.hybrid`): the geometry and inertias Pinocchio reads from
    the same description's URDF, by construction."""
    if not isinstance(params, HybridParams):
        raise InvalidParameterError("params", params, "a HybridParams")
    return builders.hybrid(params).to_mjcf(dt, gravity)


def floating_rollout(engine: FloatingTree, controller: Controller, x0: np.ndarray,
                     t_final: float, dt: float | None = None,
                     control_period: float | None = None) -> Trajectory:
    """Closed-loop MuJoCo run of a floating tree: ``u = controller(t, x)`` with ``x`` in the
    plant layout, sampled every ``control_period`` (every step if None) and held, on the
    schedule of :func:`reorient.simulate` (``dt`` defaults to the model's timestep): this is
    :func:`reorient.sim.loop.drive` on the engine."""
    return drive(engine, controller, x0, t_final, dt, control_period)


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


def hybrid_engine(params: HybridParams, dt: float = 1e-3, gravity: float = 0.0) -> FloatingTree:
    """:class:`FloatingTree` of :func:`hybrid_mjcf`, joints in the description's order
    (``tail, wheel_1..4``, those of its plant)."""
    return FloatingTree(hybrid_mjcf(params, dt, gravity), builders.hybrid(params).driven_joints)


def hybrid_rollout(params: HybridParams, controller: Controller, x0: np.ndarray, t_final: float,
                   dt: float = 1e-3, control_period: float | None = None) -> Trajectory:
    """Closed-loop MuJoCo run of the hybrid robot (see :func:`floating_rollout`)."""
    return floating_rollout(hybrid_engine(params, dt), controller, x0, t_final, dt, control_period)


def hybrid_replay(params: HybridParams, trajectory: Trajectory) -> Trajectory:
    """Open-loop MuJoCo replay of a hybrid-robot run, e.g. ``falling(...).run("hybrid")
    .trajectory`` (see :func:`floating_replay`); the step is the run's first step."""
    return floating_replay(hybrid_engine(params, float(trajectory.t[1] - trajectory.t[0])),
                           trajectory)


# ---------------------------------------------------------------------------------------
# the wheeled biped in flight (seed 003)

def biped_flight_mjcf(model: FlightModel, dt: float = 1e-3) -> str:
    """MJCF of :class:`~reorient.models.biped.FlightModel`: a planar chain in ``x-y``.

    Base body ``wheel`` (mass ``m0``, inertia ``I0`` at the axle ``p0``) on slide ``x0``,
    slide ``y0`` and hinge ``theta0`` about ``z``; then ``shank``, ``thigh``, ``torso`` on
    hinges ``theta1..3`` about ``z``. Each link points along its own ``+y`` (``e(phi) =
    (-sin phi, cos phi)`` after a turn ``phi`` about ``z``); with the lever table
    ``Lambda = BipedParams.levers`` (rows and columns 0, 1, 2 = shank, thigh, torso) link
    ``a``'s CoM is ``Lambda[a, a]`` along it and the next link's joint ``Lambda[2, a]`` (link
    ``a``'s full length, ``l1`` or ``l2``) along it. Gravity
    ``(0, -g)``; contact off; RK4; motors ``tau1..3`` on ``theta1..3``. The out-of-plane
    inertias copy the pitch inertia (they never act).
    """
    if not isinstance(model, FlightModel):
        raise InvalidParameterError("model", model, "a FlightModel")
    p, w = model.params, model.wheel
    lam = p.levers
    links = (("shank", p.m1, p.I1), ("thigh", p.m2, p.I2), ("torso", p.m3, p.I3))
    base_x, base_y, base_theta, *joints = FLOATING_COORDINATES

    def inertial(mass: float, inertia: float, along: float) -> str:
        return (f'<inertial pos="0 {_num(along)} 0" mass="{_num(mass)}" '
                f'diaginertia="{_vec([inertia] * 3)}"/>')

    lines = ['    <body name="wheel">',
             f'      <joint name="{base_x}" type="slide" axis="1 0 0"/>',
             f'      <joint name="{base_y}" type="slide" axis="0 1 0"/>',
             f'      <joint name="{base_theta}" type="hinge" axis="0 0 1"/>',
             f"      {inertial(w.mass, w.inertia, 0.0)}"]
    indent = "      "
    for k, ((name, mass, inertia), joint) in enumerate(zip(links, joints, strict=True)):
        offset = 0.0 if k == 0 else lam[2, k - 1]
        lines += [f'{indent}<body name="{name}" pos="0 {_num(offset)} 0">',
                  f'{indent}  <joint name="{joint}" type="hinge" axis="0 0 1"/>',
                  f"{indent}  {inertial(mass, inertia, lam[k, k])}"]
        indent += "  "
    for _ in range(len(links) + 1):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    return _mjcf_document("wheeled_biped_flight", dt, (0.0, -model.gravity, 0.0), "\n".join(lines),
                          list(zip(FlightModel.input_names, joints, strict=True)))


def biped_flight_rollout(model: FlightModel, controller: Controller, x0: np.ndarray,
                         t_final: float, dt: float = 1e-3,
                         control_period: float | None = None) -> Trajectory:
    """Closed-loop MuJoCo flight of the biped with :func:`reorient.simulate`'s hold and steps."""
    return drive(PlanarChain(biped_flight_mjcf(model, dt)), controller, x0, t_final, dt,
                 control_period)

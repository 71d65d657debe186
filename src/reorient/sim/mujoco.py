"""Full-physics validation in MuJoCo: the same robot built as an MJCF multibody.

:func:`planar_mjcf` writes the planar body + appendage (:class:`PlanarTwoBody`) as a body
free to slide in ``x, y`` and turn about ``z``, with the appendage on a hinge about ``z`` at
``r`` along the body axis and its CoM at ``l`` along its own axis, gravity off (a uniform
field does not act on the attitude about the CoM). A motor on the hinge applies ``tau`` to the
appendage and ``-tau`` to the body, as seed 001's torque.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from reorient.models.planar import PlanarTwoBody

#: MuJoCo refuses zero principal inertia on a moving body; a point-mass appendage gets this
#: much (kg m^2), far below any physical term here. The in-plane axes copy the ``z`` inertia
#: (they cannot turn, and MuJoCo asks for the triangle inequality ``A + B >= C``).
INERTIA_FLOOR = 1e-13


def planar_mjcf(model: PlanarTwoBody, dt: float = 1e-3) -> str:
    """MJCF text of the planar system, RK4 integrator at step ``dt``."""
    i0 = model.body_inertia
    i1 = max(model.appendage_inertia, INERTIA_FLOOR)
    return f"""
<mujoco model="planar_two_body">
  <option timestep="{dt!r}" integrator="RK4" gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="body">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="theta" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{model.body_mass!r}" diaginertia="{i0!r} {i0!r} {i0!r}"/>
      <body name="appendage" pos="{model.hinge_offset!r} 0 0">
        <joint name="q" type="hinge" axis="0 0 1"/>
        <inertial pos="{model.appendage_length!r} 0 0" mass="{model.appendage_mass!r}"
                  diaginertia="{i1!r} {i1!r} {i1!r}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau" joint="q" gear="1"/>
  </actuator>
</mujoco>
"""


def _initial_qpos_qvel(model: PlanarTwoBody, x0: np.ndarray) -> np.ndarray:
    """MuJoCo ``[qpos, qvel]`` with the system CoM at rest at the origin."""
    theta, q, wb, wq = x0
    pb = model.positions(theta, q)["body"]
    # body CoM velocity: d/dt of -m1/M (r e(theta) + l e(theta + q))
    e_perp = lambda a: np.array([-np.sin(a), np.cos(a)])  # noqa: E731
    vb = -model.appendage_mass / model.total_mass * (
        model.hinge_offset * wb * e_perp(theta) + model.appendage_length * (wb + wq) * e_perp(theta + q))
    return np.array([pb[0], pb[1], theta, q, vb[0], vb[1], wb, wq])


def planar_rollout(model: PlanarTwoBody, controller: Callable[[float, np.ndarray], float],
                   x0: np.ndarray, t_final: float, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop MuJoCo run; ``controller(t, x)`` is sampled once per step (zero-order hold).

    Returns ``(t, x)`` with ``x = [theta, q, theta_dot, q_dot]`` per sample.
    """
    mj = mujoco.MjModel.from_xml_string(planar_mjcf(model, dt))
    data = mujoco.MjData(mj)
    s = _initial_qpos_qvel(model, np.asarray(x0, dtype=float))
    data.qpos[:] = s[:4]
    data.qvel[:] = s[4:]
    n = int(np.ceil(t_final / dt - 1e-9))
    xs = np.empty((n + 1, 4))
    for k in range(n + 1):
        xs[k] = data.qpos[2], data.qpos[3], data.qvel[2], data.qvel[3]
        if k == n:
            break
        data.ctrl[0] = controller(data.time, xs[k])
        mujoco.mj_step(mj, data)
    return np.arange(n + 1) * dt, xs


def planar_open_loop_batch(model: PlanarTwoBody, x0: np.ndarray, controls: np.ndarray,
                           dt: float = 1e-3, nthread: int = 1) -> np.ndarray:
    """Open-loop batch in MuJoCo's threaded ``rollout``: ``x0`` (N, 4), ``controls`` (N, n_steps).

    Returns states ``(N, n_steps, 4)`` after each step.
    """
    mj = mujoco.MjModel.from_xml_string(planar_mjcf(model, dt))
    datas = [mujoco.MjData(mj) for _ in range(nthread)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    nstate = mujoco.mj_stateSize(mj, spec)
    init = np.zeros((len(x0), nstate))
    scratch = datas[0]
    for i, row in enumerate(np.asarray(x0, dtype=float)):
        s = _initial_qpos_qvel(model, row)
        scratch.qpos[:] = s[:4]
        scratch.qvel[:] = s[4:]
        scratch.time = 0.0
        mujoco.mj_getState(mj, scratch, init[i], spec)
    state, _ = mj_rollout.rollout(mj, datas, init, np.asarray(controls, dtype=float)[..., None])
    # FULLPHYSICS layout: time, qpos (4), qvel (4), ...
    return np.stack([state[..., 3], state[..., 4], state[..., 7], state[..., 8]], axis=-1)

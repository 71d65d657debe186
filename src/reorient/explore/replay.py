"""A 3-D replay of any robot's run in the browser: every link of a
:class:`~reorient.robot.RobotSpec` drawn at its pose at each sample of a trajectory, as one
self-contained HTML file (Plotly, pinned in constraints.txt; its WebGL scene, play button and
time slider) -- ``reorient replay``, or :func:`show` from Python.

The poses are the description's forward kinematics (Pinocchio, :meth:`RobotSpec.pinocchio_model`
with the held joints locked) at each sample's attitude and joint angles: a floating robot's
state ``[quaternion, joints, ...]`` (:class:`~reorient.models.contracts.StateLayout.floating`),
or a planar robot's ``[theta, q, ...]`` (a turn ``theta`` about ``z``). The system CoM is kept
at the origin (the runs are about the CoM), dropped by ``g t^2 / 2`` below ``height`` for a
fall. The file's meshes are not read: each link is its inertia-equivalent box (the uniform box
with the link's mass and principal moments, ``a_i^2 = 6 (I_j + I_k - I_i) / m``, at its CoM in
its principal axes; a point mass or a massless frame is a small cube) and a line joins each
link's frame to its parent's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reorient.constants import G_EARTH
from reorient.errors import InvalidParameterError
from reorient.files import atomic_path

#: edge of the cube drawn for a point mass or a massless frame, and the least edge of a box (m)
MIN_EDGE = 0.01
#: samples drawn at most (evenly spaced, the last one included)
FRAMES = 80
#: a box's 12 triangles over its 8 corners (corner k has bits (x, y, z) = k's bits 0, 1, 2)
_TRIANGLES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


@dataclass(frozen=True)
class Poses:
    """Every link's frame over a run: ``t`` (F,), ``position`` (F, L, 3) and ``rotation``
    (F, L, 3, 3) in the world, link ``names`` (L,) in the description's order."""

    t: np.ndarray
    names: tuple[str, ...]
    position: np.ndarray
    rotation: np.ndarray


def _samples(n: int, frames: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, frames)).round().astype(int))


def _configurations(spec: Any, names: tuple[str, ...], x: np.ndarray
                    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Attitude quaternions ``[w, x, y, z]`` (N, 4) and joint angles by joint name of states
    ``x`` whose columns are ``names``."""
    col = {n: i for i, n in enumerate(names)}
    if {"q_w", "q_x", "q_y", "q_z"} <= set(col):
        quat = x[:, [col["q_w"], col["q_x"], col["q_y"], col["q_z"]]]
        return quat, {j: x[:, col[j]] for j in spec.driven_joints if j in col}
    if "theta" in col:  # a planar robot: a turn about z, then its joints
        half = x[:, col["theta"]] / 2.0
        quat = np.stack([np.cos(half), 0 * half, 0 * half, np.sin(half)], axis=1)
        return quat, {j: x[:, col[j]] for j in spec.driven_joints if j in col}
    raise InvalidParameterError("trajectory.state_names", names, "a floating robot's (q_w, q_x, q_y, "
                                "q_z, joints) or a planar robot's (theta, joints)")


def link_poses(spec: Any, trajectory: Any, height: float | None = None, frames: int = FRAMES) -> Poses:
    """The links' world frames at up to ``frames`` samples of ``trajectory`` (module docstring)."""
    import pinocchio as pin

    from reorient.models.multibody import _set_joint

    x = np.asarray(trajectory.x, dtype=float)
    t = np.asarray(trajectory.t, dtype=float)
    quat, angles = _configurations(spec, tuple(trajectory.state_names), x)
    missing = [j for j in spec.driven_joints if j not in angles]
    if missing:
        raise InvalidParameterError("trajectory", trajectory.state_names, f"the angles of joints {missing}")
    model = spec.pinocchio_model()
    data = model.createData()
    frame_ids = [model.getFrameId(link.name) for link in spec.links]
    joints = [(model.joints[model.getJointId(j)].idx_q, model.joints[model.getJointId(j)].nq, j)
              for j in spec.driven_joints]
    keep = _samples(len(t), frames)
    pos = np.empty((len(keep), len(spec.links), 3))
    rot = np.empty((len(keep), len(spec.links), 3, 3))
    for k, i in enumerate(keep):
        q = pin.neutral(model)
        w, qx, qy, qz = quat[i] / np.linalg.norm(quat[i])
        q[3:7] = [qx, qy, qz, w]  # Pinocchio's free flyer: [x, y, z, w]
        for iq, nq, name in joints:
            _set_joint(q, iq, nq, float(angles[name][i]))
        pin.framesForwardKinematics(model, data, q)
        com = pin.centerOfMass(model, data, q)
        drop = np.zeros(3) if height is None else np.array([0.0, 0.0, height - G_EARTH * t[i] ** 2 / 2])
        for j, fid in enumerate(frame_ids):
            pos[k, j] = data.oMf[fid].translation - com + drop
            rot[k, j] = data.oMf[fid].rotation
    return Poses(t[keep], tuple(link.name for link in spec.links), pos, rot)


def inertia_box(mass: float, inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges (3,) and principal axes (3x3, columns) of the uniform box with ``mass`` and the
    principal moments of ``inertia`` (module docstring); a cube of :data:`MIN_EDGE` for a point
    mass or a massless frame."""
    moments, axes = np.linalg.eigh(np.asarray(inertia, dtype=float))
    if mass <= 0.0 or moments.max() <= 0.0:
        return np.full(3, MIN_EDGE), np.eye(3)
    i, j, k = moments
    squares = 6.0 / mass * np.array([j + k - i, i + k - j, i + j - k])
    return np.maximum(np.sqrt(np.clip(squares, 0.0, None)), MIN_EDGE), axes


def _box_corners(spec: Any) -> list[np.ndarray]:
    """Each link's box corners (8, 3) in its link frame."""
    bits = np.array([[(c >> b) & 1 for b in range(3)] for c in range(8)], dtype=float) - 0.5
    out = []
    for link in spec.links:
        edges, axes = inertia_box(link.mass, link.inertia_matrix)
        out.append(np.asarray(link.com) + (bits * edges) @ axes.T)
    return out


def replay_figure(spec: Any, trajectory: Any, height: float | None = None, frames: int = FRAMES,
                  title: str = "") -> Any:
    """The replay as a Plotly figure: one mesh per link (named after it), the skeleton, a play
    button and a time slider."""
    import plotly.graph_objects as go

    poses = link_poses(spec, trajectory, height, frames)
    corners = _box_corners(spec)
    parent = {j.child: j.parent for j in spec.joints}
    index = {n: i for i, n in enumerate(poses.names)}
    colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"]

    def traces(k: int) -> list[Any]:
        out = []
        for j, name in enumerate(poses.names):
            world = corners[j] @ poses.rotation[k, j].T + poses.position[k, j]
            out.append(go.Mesh3d(x=world[:, 0], y=world[:, 1], z=world[:, 2], i=_TRIANGLES[:, 0],
                                 j=_TRIANGLES[:, 1], k=_TRIANGLES[:, 2], name=name, showlegend=True,
                                 color=colours[j % len(colours)], opacity=0.85, flatshading=True,
                                 hovertext=name, hoverinfo="text"))
        xs, ys, zs = [], [], []
        for child, par in parent.items():
            if child in index and par in index:
                for p in (poses.position[k, index[par]], poses.position[k, index[child]]):
                    xs.append(p[0])
                    ys.append(p[1])
                    zs.append(p[2])
                xs.append(None)
                ys.append(None)
                zs.append(None)
        out.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", name="joints",
                                line={"color": "black", "width": 4}))
        return out

    everything = poses.position.reshape(-1, 3)
    span = float(np.ptp(everything, axis=0).max()) / 2.0 + 0.1
    mid = (everything.max(axis=0) + everything.min(axis=0)) / 2.0
    axes = {f"{a}axis": {"range": [mid[i] - span, mid[i] + span], "title": f"{a} (m)"}
            for i, a in enumerate("xyz")}
    labels = [f"{v:.3f}" for v in poses.t]
    fig = go.Figure(
        data=traces(0),
        frames=[go.Frame(data=traces(k), name=labels[k]) for k in range(len(poses.t))],
        layout=go.Layout(
            title=title or f"{spec.name}: replay", scene={**axes, "aspectmode": "cube"},
            updatemenus=[{"type": "buttons", "buttons": [
                {"label": "play", "method": "animate",
                 "args": [None, {"frame": {"duration": 40, "redraw": True}, "fromcurrent": True}]},
                {"label": "pause", "method": "animate",
                 "args": [[None], {"frame": {"duration": 0}, "mode": "immediate"}]}]}],
            sliders=[{"currentvalue": {"prefix": "t = ", "suffix": " s"}, "steps": [
                {"label": lab, "method": "animate",
                 "args": [[lab], {"frame": {"duration": 0, "redraw": True}, "mode": "immediate"}]}
                for lab in labels]}]))
    return fig


def write_replay(spec: Any, trajectory: Any, path: str | Path, height: float | None = None,
                 frames: int = FRAMES, title: str = "") -> Path:
    """:func:`replay_figure` as one self-contained HTML file (plotly.js inlined), written whole
    or not at all."""
    fig = replay_figure(spec, trajectory, height, frames, title)
    with atomic_path(path) as tmp:
        fig.write_html(tmp, include_plotlyjs=True, full_html=True, div_id="reorient-replay")
    return Path(path)


def result_run(result: Any, run: str | None = None) -> tuple[Any, Any, float | None, str]:
    """``(spec, trajectory, height, title)`` of a scenario result: a fall (its primary run, or
    ``run``) or a planar manoeuvre."""
    from reorient.robot import builders

    if hasattr(result, "runs") and hasattr(result, "robot"):  # a FallResult
        r = result.run(run or result.primary)
        return result.robot, r.trajectory, result.height, f"{result.robot.name}: {r.name} fall"
    if hasattr(result, "trajectory") and hasattr(result, "options") and hasattr(result.options, "model"):
        model = result.options.model.with_rotor(None)  # the rotor spins inside the body: not drawn
        return builders.planar(model, result.options.motor), result.trajectory, None, "planar manoeuvre"
    raise InvalidParameterError("result", type(result).__name__, "a fall or a planar manoeuvre's result")


def show(result: Any, run: str | None = None) -> Any:
    """Open the replay of a scenario result (:func:`result_run`) in the browser; returns the
    figure."""
    spec, traj, height, title = result_run(result, run)
    fig = replay_figure(spec, traj, height, title=title)
    fig.show()
    return fig


__all__ = ["FRAMES", "MIN_EDGE", "Poses", "inertia_box", "link_poses", "replay_figure", "result_run",
           "show", "write_replay"]

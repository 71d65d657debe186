"""Animations of maneuvers: the robot drawn to scale over time, its attitude beside it (GIF).

Each animation is first built as a :class:`Movie` (the figure, the artists and the function
that draws frame ``k``) and then written by :func:`save_movie` through matplotlib's
:class:`~matplotlib.animation.PillowWriter`, atomically (:func:`reorient.files.atomic_path`).
At most :data:`MAX_FRAMES` frames are drawn, at sample times spread evenly over the run
(:func:`frame_samples`), so a GIF takes a few seconds whatever the run's length.

* :func:`animate_planar`: a planar body + appendage (:class:`~reorient.models.planar.PlanarTwoBody`)
  from :meth:`PlanarTwoBody.positions`: the body a uniform rectangle of its mass and inertia
  (:func:`planar_body_size`) centred on its CoM along ``e(theta)``, the tail a rod from the
  hinge to its CoM (a wheel: a disc of its inertia, :func:`wheel_radius`), theta(t) beside it.
* :func:`animate_biped`: the wheeled biped (:mod:`reorient.models.biped`) from
  :func:`~reorient.models.biped.link_points` (axle, knee, hip, torso top), the wheel a circle
  of its radius with a spoke at ``theta0`` rolling on the floor ``y = 0``, the phase of each
  frame written on it and the torso pitch beside it.
* :func:`animate_fall`: a falling robot's body as the uniform box of its root rigid body's
  mass and inertia (:func:`box_size`; a massless one as its axes alone), turned by the run's
  quaternion and projected on the side (``x-z``) and front (``y-z``) planes, the appendage
  CoMs on the root's joints with it (a mimic follower on its leader), roll and pitch beside it.

:func:`animate` draws any result of :data:`ANIMATIONS` (by class name, as
:data:`reorient.plot.FIGURES`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon
from PIL import Image
from scipy.spatial.transform import Rotation

from reorient.errors import InvalidParameterError
from reorient.files import atomic_path
from reorient.models.biped import BipedParams, WheelParams, link_points
from reorient.models.planar import PlanarTwoBody
from reorient.plot.biped_ground import PHASE_COLORS
from reorient.robot.bodies import rigid_bodies
from reorient.robot.parts import rpy_matrix
from reorient.rotations import matrix_to_euler, quat_to_matrix

#: most frames an animation draws (the run is sampled evenly in time down to this)
MAX_FRAMES = 120
#: frames per second of the GIF (a maneuver of a few tenths of a second plays in slow motion)
FPS = 20
#: size (inches) and resolution (dots per inch) of every frame: 640 x 280 pixels
FIGSIZE = (8.0, 3.5)
DPI = 80
#: width-to-length ratio of a planar body whose hinge does not fix its length (r = 0, or a
#: hinge too far out for a rectangle of that inertia)
BODY_ASPECT = 0.5
#: narrowest body drawn, as a fraction of its length, when its length is 2 r
MIN_ASPECT = 0.1
#: radius (m) of a point mass's dot, as a fraction of the drawing's extent
DOT_FRACTION = 0.025
#: margin around the drawn robot, as a fraction of its extent
MARGIN = 0.15


@dataclass(frozen=True)
class Movie:
    """An animation before it is written: ``figure``, ``update(k)`` that draws frame ``k``
    (the trajectory sample ``samples[k]``) and returns the artists it changed, and those
    ``artists`` by name (their data after ``update(k)`` is what frame ``k`` shows)."""

    figure: Any
    update: Callable[[int], tuple[Any, ...]]
    samples: np.ndarray
    artists: Mapping[str, Any]
    fps: int = FPS

    @property
    def n_frames(self) -> int:
        return len(self.samples)


def frame_samples(t: np.ndarray, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Indices of the samples of ``t`` nearest to ``min(len(t), max_frames)`` times spread
    evenly from ``t[0]`` to ``t[-1]`` (both included, none repeated)."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) == 0:
        raise InvalidParameterError("t", np.shape(t), "a non-empty 1-D array of sample times")
    if int(max_frames) < 2:
        raise InvalidParameterError("max_frames", max_frames, ">= 2")
    if len(t) == 1:
        return np.zeros(1, dtype=int)
    grid = np.linspace(t[0], t[-1], min(len(t), int(max_frames)))
    right = np.clip(np.searchsorted(t, grid), 1, len(t) - 1)
    nearest = np.where(np.abs(t[right - 1] - grid) <= np.abs(t[right] - grid), right - 1, right)
    return np.unique(nearest)


class _CanvasWriter(PillowWriter):
    """:class:`~matplotlib.animation.PillowWriter` taking each frame from the canvas as it
    stands (blitted by :func:`save_movie`) instead of drawing the whole figure again."""

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        self._frames.append(Image.fromarray(np.array(self.fig.canvas.buffer_rgba())))


def save_movie(movie: Movie, path: str | Path) -> Path:
    """Write ``movie`` as a GIF at ``path`` (atomically, through :func:`atomic_path`).

    The figure is drawn once without its :attr:`Movie.artists` (the background); each frame
    then restores the background and draws only the artists ``update(k)`` returns (blitting).
    """
    path = Path(path)
    fig = movie.figure
    canvas = FigureCanvasAgg(fig) if not isinstance(fig.canvas, FigureCanvasAgg) else fig.canvas
    for artist in movie.artists.values():
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    writer = _CanvasWriter(fps=movie.fps)
    with atomic_path(path) as tmp, writer.saving(fig, tmp, dpi=fig.dpi):
        for k in range(movie.n_frames):
            canvas.restore_region(background)
            for artist in movie.update(k):
                fig.draw_artist(artist)
            writer.grab_frame()
    return path


def _figure() -> Any:
    """A figure of :data:`FIGSIZE` at :data:`DPI` on its own Agg canvas (no pyplot state)."""
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _layout(title: str) -> tuple[Any, Any, Any]:
    """A figure with the drawing on the left and a time history on the right."""
    fig = _figure()
    grid = fig.add_gridspec(1, 2, width_ratios=(1.3, 1.0), wspace=0.3)
    draw, history = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    draw.set_aspect("equal")
    draw.set_xlabel("x (m)")
    draw.set_ylabel("y (m)")
    fig.suptitle(title, fontsize="medium")
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.15, top=0.85)
    return fig, draw, history


def _limits(ax: Any, points: np.ndarray, pad: float = 0.0) -> float:
    """Fit ``ax`` to ``points`` (..., 2) with :data:`MARGIN` and ``pad`` (m); returns the extent."""
    pts = np.asarray(points).reshape(-1, 2)
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    extent = float(max(np.max(hi - lo), 1e-6))
    centre = (lo + hi) / 2.0
    half = (hi - lo) / 2.0 + MARGIN * extent
    ax.set_xlim(centre[0] - half[0], centre[0] + half[0])
    ax.set_ylim(centre[1] - half[1], centre[1] + half[1])
    return extent


def _history(ax: Any, t: np.ndarray, series: Mapping[str, np.ndarray], ylabel: str) -> Any:
    """Plot ``series`` (rad, shown in degrees) against ``t``; returns the moving cursor line."""
    for label, values in series.items():
        ax.plot(t, np.degrees(values), label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if len(series) > 1:
        ax.legend(fontsize="small", loc="best")
    return ax.axvline(t[0], color="k", lw=0.8)


# -- planar body + appendage ------------------------------------------------------------


def planar_body_size(model: PlanarTwoBody) -> tuple[float, float]:
    """Length and width (m) of the uniform rectangle of the body's mass and inertia,
    ``I0 = m0 (L^2 + W^2) / 12``: ``L = 2 r`` (the hinge on its end) when that leaves
    ``W >= MIN_ASPECT L``, else ``W = BODY_ASPECT L``."""
    area = 12.0 * model.body_inertia / model.body_mass  # L^2 + W^2
    length = 2.0 * model.hinge_offset
    if length > 0.0 and area - length**2 >= (MIN_ASPECT * length) ** 2:
        return length, float(np.sqrt(area - length**2))
    length = float(np.sqrt(area / (1.0 + BODY_ASPECT**2)))
    return length, BODY_ASPECT * length


def wheel_radius(mass: float, inertia: float) -> float:
    """Radius (m) of the uniform disc of ``mass`` and ``inertia``: ``I = m R^2 / 2``."""
    return float(np.sqrt(2.0 * inertia / mass))


def _rectangle(centre: np.ndarray, angle: float, length: float, width: float) -> np.ndarray:
    """Corners (4, 2) of a rectangle of ``length`` along ``e(angle) = (cos, sin)``."""
    e = np.array([np.cos(angle), np.sin(angle)])
    n = np.array([-e[1], e[0]])
    return centre + np.array([s * length / 2.0 * e + u * width / 2.0 * n
                              for s, u in ((1, 1), (-1, 1), (-1, -1), (1, -1))])


def planar_movie(model: PlanarTwoBody, trajectory: Any, target: float | None = None,
                 max_frames: int = MAX_FRAMES, title: str = "") -> Movie:
    """The :class:`Movie` of :func:`animate_planar`. Artists: ``body`` (a polygon),
    ``tail`` (a line from the hinge to the appendage CoM), ``mass`` (the appendage: a dot at
    its CoM, or the wheel's disc), ``cursor`` (the time line beside it), ``time`` (text)."""
    traj = trajectory
    theta, q = traj.state("theta"), traj.state("q")
    samples = frame_samples(traj.t, max_frames)
    pos = model.positions(theta[samples], q[samples])
    length, width = planar_body_size(model)
    corners = np.array([_rectangle(b, th, length, width)
                        for b, th in zip(pos["body"], theta[samples], strict=True)])
    wheel = model.appendage_length == 0.0
    mass_radius = (wheel_radius(model.appendage_mass, model.appendage_inertia) if wheel else 0.0)
    fig, ax, hist = _layout(title or "planar body + appendage (to scale)")
    extent = _limits(ax, np.concatenate([corners.reshape(-1, 2), pos["appendage"]]), mass_radius)
    dot = DOT_FRACTION * extent
    body = ax.add_patch(Polygon(corners[0], closed=True, fc="tab:blue", alpha=0.45, ec="tab:blue"))
    (tail,) = ax.plot([], [], "-", color="tab:red", lw=2.5, solid_capstyle="round")
    mass = ax.add_patch(Circle((0.0, 0.0), mass_radius if wheel else dot, fc="tab:red",
                               alpha=0.35 if wheel else 0.9, ec="tab:red"))
    ax.plot([0.0], [0.0], "k+", ms=8, label="system CoM")
    text = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", fontsize="small")
    series = {"theta (body)": theta}
    cursor = _history(hist, traj.t, series, "body angle θ (deg)")
    if target is not None:
        hist.axhline(np.degrees(target), color="0.4", ls="--", lw=0.8)

    def update(k: int) -> tuple[Any, ...]:
        i = samples[k]
        body.set_xy(corners[k])
        hinge, tip = pos["hinge"][k], pos["appendage"][k]
        if wheel:  # a spoke of the wheel at its absolute angle theta + q
            angle = theta[i] + q[i]
            tip = hinge + mass_radius * np.array([np.cos(angle), np.sin(angle)])
            mass.center = tuple(hinge)
        else:
            mass.center = tuple(tip)
        tail.set_data([hinge[0], tip[0]], [hinge[1], tip[1]])
        cursor.set_xdata([traj.t[i], traj.t[i]])
        text.set_text(f"t = {traj.t[i]:.3f} s, θ = {np.degrees(theta[i]):+.1f} deg")
        return body, tail, mass, cursor, text

    update(0)
    return Movie(fig, update, samples, {"body": body, "tail": tail, "mass": mass,
                                        "cursor": cursor, "time": text})


def animate_planar(model: PlanarTwoBody, trajectory: Any, path: str | Path,
                   target: float | None = None, max_frames: int = MAX_FRAMES) -> Path:
    """GIF of a planar body + appendage run (``trajectory`` of states ``theta, q, ...``) at
    ``path``, the target body angle ``target`` (rad) dashed beside it (module docstring)."""
    return save_movie(planar_movie(model, trajectory, target, max_frames), path)


# -- wheeled biped ----------------------------------------------------------------------


def phase_at(phases: Mapping[str, float], t: float) -> str:
    """The phase running at ``t``: the one with the latest start ``<= t`` ("" if none)."""
    started = [(start, name) for name, start in phases.items() if start <= t]
    return max(started)[1] if started else ""


def biped_movie(params: BipedParams, wheel: WheelParams, trajectory: Any,
                phases: Mapping[str, float] | None = None, max_frames: int = MAX_FRAMES,
                title: str = "") -> Movie:
    """The :class:`Movie` of :func:`animate_biped`. Artists: ``chain`` (axle, knee, hip,
    torso top), ``wheel`` (its circle), ``spoke``, ``cursor``, ``phase`` (text)."""
    traj = trajectory
    names = traj.state_names
    x = traj.x
    samples = frame_samples(traj.t, max_frames)
    base = x[:, [names.index("x0"), names.index("y0")]]
    theta0 = x[:, names.index("theta0")]
    q = x[:, [names.index(f"theta{k}") for k in (1, 2, 3)]]
    chains = np.array([link_points(params, q[i], theta0[i], base[i]) for i in samples])
    r = wheel.radius
    phases = dict(phases or {})
    fig, ax, hist = _layout(title or "wheeled biped (to scale)")
    _limits(ax, np.concatenate([chains.reshape(-1, 2), [[chains[:, 0, 0].min(), 0.0]]]), r)
    ax.axhline(0.0, color="0.3", lw=1.5)
    (chain,) = ax.plot([], [], "-o", color="tab:blue", lw=3, ms=4)
    circle = ax.add_patch(Circle((0.0, 0.0), r, fill=False, ec="k", lw=1.5))
    (spoke,) = ax.plot([], [], "k-", lw=1)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", fontsize="small")
    pitch = np.cumsum(q, axis=1)[:, 2] + theta0  # phi_3 = theta0 + theta1 + theta2 + theta3
    cursor = _history(hist, traj.t, {"torso pitch": pitch}, "torso pitch φ3 (deg)")
    starts = sorted(phases.items(), key=lambda kv: kv[1])
    for j, (name, start) in enumerate(starts):
        end = starts[j + 1][1] if j + 1 < len(starts) else traj.t[-1]
        hist.axvspan(start, end, color=PHASE_COLORS.get(name, "0.8"), alpha=0.2, lw=0)
        hist.text(start, 1.0, name, transform=hist.get_xaxis_transform(), fontsize="x-small",
                  va="bottom", rotation=30)

    def update(k: int) -> tuple[Any, ...]:
        i = samples[k]
        pts = chains[k]
        chain.set_data(pts[:, 0], pts[:, 1])
        circle.center = tuple(pts[0])
        tip = pts[0] + r * np.array([-np.sin(theta0[i]), np.cos(theta0[i])])
        spoke.set_data([pts[0, 0], tip[0]], [pts[0, 1], tip[1]])
        cursor.set_xdata([traj.t[i], traj.t[i]])
        now = phase_at(phases, float(traj.t[i]))
        label.set_text(f"t = {traj.t[i]:.3f} s" + (f", {now}" if now else ""))
        return chain, circle, spoke, cursor, label

    update(0)
    return Movie(fig, update, samples, {"chain": chain, "wheel": circle, "spoke": spoke,
                                        "cursor": cursor, "phase": label})


def animate_biped(params: BipedParams, wheel: WheelParams, trajectory: Any, path: str | Path,
                  phases: Mapping[str, float] | None = None, max_frames: int = MAX_FRAMES) -> Path:
    """GIF of a wheeled-biped run (``trajectory`` in the floating layout ``x0, y0, theta0,
    theta1..3, rates``) at ``path``; ``phases`` (name -> start time, s) are written on each
    frame and shaded beside it (module docstring)."""
    return save_movie(biped_movie(params, wheel, trajectory, phases, max_frames), path)


def _biped_parts(options: Any) -> tuple[BipedParams, WheelParams]:
    params = getattr(options, "params", None)
    wheel = getattr(options, "wheel", None)
    return params or BipedParams.default(), wheel or WheelParams.default()


def animate_jump(result: Any, path: str | Path) -> Path:
    """:func:`animate_biped` of a :class:`~reorient.scenarios.biped_ground.JumpResult`
    (stance, flight, landing, balance)."""
    params, wheel = _biped_parts(result.options)
    return animate_biped(params, wheel, result.trajectory, path, result.phases)


def animate_balance(result: Any, path: str | Path, params: BipedParams | None = None,
                    wheel: WheelParams | None = None) -> Path:
    """:func:`animate_biped` of a :class:`~reorient.scenarios.biped_ground.BalanceResult`'s
    MuJoCo run. The result does not record the robot: ``params`` and ``wheel`` (default the
    defaults, as :class:`BalanceOptions`) must be the ones it ran with."""
    return animate_biped(params or BipedParams.default(), wheel or WheelParams.default(),
                         result.trajectory, path)


# -- 3-D fall ---------------------------------------------------------------------------


def box_size(mass: float, inertia: np.ndarray) -> np.ndarray:
    """Edges ``(a, b, c)`` (m) of the uniform box of ``mass`` and the diagonal of ``inertia``
    (its axes): ``I_xx = m (b^2 + c^2) / 12`` etc., so ``a^2 = 6 (I_yy + I_zz - I_xx) / m``
    (an edge the inertia makes negative is drawn flat; a massless body is a point, all edges
    0)."""
    d = np.diag(np.asarray(inertia, dtype=float))
    if not mass > 0.0:
        return np.zeros(3)
    return np.sqrt(np.maximum(6.0 * (d.sum() - 2.0 * d) / mass, 0.0))


#: the 12 edges of a box by corner index (corner ``k`` has signs from the bits of ``k``)
_BOX_EDGES = tuple((i, i ^ (1 << b)) for i in range(8) for b in range(3) if not i & (1 << b))
_BOX_CORNERS = np.array([[1.0 if k & (1 << b) else -1.0 for b in range(3)] for k in range(8)])
#: the two views of a fall: (name, world axes on the drawing's horizontal and vertical)
VIEWS = (("side (x-z)", (0, 2)), ("front (y-z)", (1, 2)))


def _appendage_points(spec: Any, layout_names: Sequence[str], x: np.ndarray) -> np.ndarray:
    """Hinge and CoM (body frame, relative to the body CoM) of each link on a joint of the
    root, at each state of ``x``: shape (n, joints, 2, 3). A joint not in the state is at
    its held value, or on its leader (a mimic follower). Positions are relative to the root
    rigid body's CoM (:func:`~reorient.robot.bodies.rigid_bodies`)."""
    root_com = rigid_bodies(spec.root, spec.links, spec.joints)[0].com
    held = dict(spec.held or {})
    followers = spec.followers
    out = []
    for j in (j for j in spec.joints if j.parent == spec.root and j.type != "fixed"):
        if j.name in layout_names:
            values = x[:, layout_names.index(j.name)]
        elif j.name in followers and followers[j.name][0] in layout_names:
            leader, m, o = followers[j.name]
            values = m * x[:, layout_names.index(leader)] + o
        else:
            values = np.full(len(x), held.get(j.name, 0.0))
        child = np.array(spec.link(j.child).com)
        turn = rpy_matrix(j.rpy)
        hinge = np.array(j.xyz) - root_com
        if j.type == "prismatic":  # the child slides along the axis: hinge + R (axis value + com)
            com = hinge + (np.outer(values, j.axis) + child) @ turn.T
        else:  # the child turns about the axis: hinge + R_rpy R(axis, value) com
            com = hinge + (turn @ Rotation.from_rotvec(np.outer(values, j.axis)).as_matrix()) @ child
        out.append(np.stack([np.broadcast_to(hinge, com.shape), com], axis=1))
    return np.stack(out, axis=1) if out else np.zeros((len(x), 0, 2, 3))


def fall_movie(result: Any, run: str | None = None, max_frames: int = MAX_FRAMES) -> Movie:
    """The :class:`Movie` of :func:`animate_fall`. Artists: ``box 0`` and ``box 1`` (the
    box's projected edges in :data:`VIEWS`), ``appendages 0`` and ``appendages 1`` (hinge to
    CoM of each link on the root), ``cursor``, ``time``. The body frame is turned by
    ``R(quat)`` about the body CoM (the CoM's fall is not drawn)."""
    fall_run = result.run(run or result.primary)
    traj = fall_run.trajectory
    names = traj.state_names
    samples = frame_samples(traj.t, max_frames)
    quat = traj.x[:, [names.index(n) for n in ("q_w", "q_x", "q_y", "q_z")]]
    R = quat_to_matrix(quat[samples])
    spec = result.robot
    body = rigid_bodies(spec.root, spec.links, spec.joints)[0]
    # a massless root body (every link welded to it a frame) is drawn as its axes alone
    half = box_size(body.mass, body.inertia) / 2.0 if body.mass > 0.0 else np.zeros(3)
    corners = np.einsum("nij,kj->nki", R, _BOX_CORNERS * half)
    links = np.einsum("nij,nakj->naki", R, _appendage_points(spec, names, traj.x[samples]))
    reach = float(max(np.max(np.abs(corners)), np.max(np.abs(links), initial=0.0))) or 1.0
    nose_length = 1.5 * half[0] if half[0] > 0.0 else 0.5 * reach
    fig = _figure()
    grid = fig.add_gridspec(1, 3, width_ratios=(1.0, 1.0, 1.3), wspace=0.45)
    fig.suptitle(f"{result.robot.name} falling from {result.height:g} m: {fall_run.name} "
                 "(attitude about the CoM)", fontsize="medium")
    fig.subplots_adjust(left=0.09, right=0.97, bottom=0.17, top=0.85)
    artists: dict[str, Any] = {}
    for v, (name, _) in enumerate(VIEWS):
        ax = fig.add_subplot(grid[v])
        ax.set_aspect("equal")
        lim = (1.0 + MARGIN) * reach
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_title(name, fontsize="small")
        ax.set_xlabel("x (m)" if v == 0 else "y (m)")
        ax.set_ylabel("z (m)")
        ax.axhline(0.0, color="0.85", lw=0.8, zorder=0)
        artists[f"box {v}"] = ax.add_collection(LineCollection([], colors="tab:blue", lw=1.5))
        artists[f"appendages {v}"] = ax.add_collection(LineCollection([], colors="tab:red", lw=2.5))
        artists[f"nose {v}"] = ax.plot([], [], "-", color="tab:green", lw=1.5)[0]
    hist = fig.add_subplot(grid[2])
    theta = matrix_to_euler(quat_to_matrix(quat))
    cursor = _history(hist, traj.t, {"roll": theta[:, 2], "pitch": theta[:, 1]}, "angle (deg)")
    artists["cursor"] = cursor
    artists["time"] = fig.text(0.01, 0.02, "", fontsize="small")

    def update(k: int) -> tuple[Any, ...]:
        i = samples[k]
        changed = []
        for v, (_, (h, u)) in enumerate(VIEWS):
            artists[f"box {v}"].set_segments([corners[k][[a, b]][:, [h, u]] for a, b in _BOX_EDGES])
            artists[f"appendages {v}"].set_segments([seg[:, [h, u]] for seg in links[k]])
            nose = R[k][:, 0] * nose_length  # the body x axis from the CoM
            artists[f"nose {v}"].set_data([0.0, nose[h]], [0.0, nose[u]])
            changed += [artists[f"box {v}"], artists[f"appendages {v}"], artists[f"nose {v}"]]
        cursor.set_xdata([traj.t[i], traj.t[i]])
        artists["time"].set_text(f"t = {traj.t[i]:.3f} s, roll {np.degrees(theta[i, 2]):+.1f} deg, "
                                 f"pitch {np.degrees(theta[i, 1]):+.1f} deg")
        return (*changed, cursor, artists["time"])

    update(0)
    return Movie(fig, update, samples, artists)


def animate_fall(result: Any, path: str | Path, run: str | None = None,
                 max_frames: int = MAX_FRAMES) -> Path:
    """GIF of one run (default the primary one) of a
    :class:`~reorient.scenarios.fall.FallResult` at ``path`` (module docstring)."""
    return save_movie(fall_movie(result, run, max_frames), path)


# -- by result type -----------------------------------------------------------------------


def _planar_result(result: Any, path: str | Path) -> Path:
    return animate_planar(result.options.model, result.trajectory, path, result.options.rotation)


#: the animation of each result class that has one, by class name
ANIMATIONS: dict[str, Callable[[Any, str | Path], Path]] = {
    "PlanarManeuver": _planar_result,
    "JumpResult": animate_jump,
    "BalanceResult": animate_balance,
    "FallResult": animate_fall,
}


def can_animate(result: Any) -> bool:
    """Whether :func:`animate` has an animation for ``result``'s class."""
    return type(result).__name__ in ANIMATIONS


def animate(result: Any, path: str | Path) -> Path:
    """Write the GIF of ``result`` (a class of :data:`ANIMATIONS`) at ``path``; returns it."""
    try:
        draw = ANIMATIONS[type(result).__name__]
    except KeyError:
        raise TypeError(f"no animation for {type(result).__name__}; animations exist for "
                        f"{sorted(ANIMATIONS)}") from None
    return draw(result, path)


__all__ = ["ANIMATIONS", "DPI", "FIGSIZE", "FPS", "MAX_FRAMES", "Movie", "animate",
           "animate_balance", "animate_biped", "animate_fall", "animate_jump", "animate_planar",
           "biped_movie", "box_size", "can_animate", "fall_movie", "frame_samples", "phase_at",
           "planar_body_size", "planar_movie", "save_movie", "wheel_radius"]

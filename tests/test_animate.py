"""Animations (reorient.plot.animate): the GIF on disk and what its frames draw.

Oracles: the GIF read back by Pillow (frame count, pixel size, first and last frames apart);
the drawn geometry of the last frame (the artists' data after the movie's own ``update``)
against the final state through raw kinematics written out here: the planar tail's length,
direction and the system CoM at the origin (the planar tail paper, sec. 2.1), the biped's chain
``p0 + sum l_a e(phi_a)`` with ``e(phi) = (-sin phi, cos phi)`` (the wheeled biped appendix),
the falling body's box turned by SciPy's rotation of the quaternion; the biped's phase label
against :meth:`JumpResult.to_pandas`'s own phase column.
"""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest
from PIL import Image
from scipy.spatial.transform import Rotation

from reorient.plot.animate import (
    DPI,
    FIGSIZE,
    MAX_FRAMES,
    Movie,
    animate,
    biped_movie,
    box_size,
    can_animate,
    fall_movie,
    frame_samples,
    phase_at,
    planar_body_size,
    planar_movie,
    save_movie,
)
from reorient.report import RunRecord, write_report
from reorient.scenarios.biped_ground import biped_balance, biped_jump
from reorient.scenarios.fall import falling
from reorient.scenarios.files import load
from reorient.scenarios.planar import PlanarOptions, run_planar

#: pixel size of every frame
SIZE = (round(FIGSIZE[0] * DPI), round(FIGSIZE[1] * DPI))


@pytest.fixture(scope="module")
def planar():
    return run_planar(PlanarOptions(duration=0.2, settle=0.02, dt=1e-3))


@pytest.fixture(scope="module")
def fall():
    return falling(configurations=("hybrid",), height=0.5)


def _frames(path) -> tuple[int, tuple[int, int], np.ndarray, np.ndarray]:
    with Image.open(path) as im:
        n, size = im.n_frames, im.size
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=int)
        im.seek(n - 1)
        last = np.asarray(im.convert("RGB"), dtype=int)
    return n, size, first, last


def _check_gif(path, n_frames: int) -> None:
    n, size, first, last = _frames(path)
    assert n == n_frames and size == SIZE
    assert np.mean(np.any(first != last, axis=-1)) > 1e-3  # the robot moved between them


def test_frame_samples_spread_evenly_from_first_to_last():
    t = np.linspace(0.0, 1.0, 1001)
    idx = frame_samples(t, 120)
    assert len(idx) == 120 and idx[0] == 0 and idx[-1] == 1000
    assert np.all(np.diff(idx) > 0) and np.ptp(np.diff(t[idx])) <= 1.5e-3  # one sample of jitter
    assert np.array_equal(frame_samples(t[:50], 120), np.arange(50))  # fewer samples: all of them
    uneven = np.concatenate([np.linspace(0.0, 0.1, 500), [0.5, 1.0]])
    assert list(frame_samples(uneven, 3)) == [0, 500, 501]
    assert list(frame_samples(np.array([0.0]), 10)) == [0]


def test_planar_last_frame_is_the_kinematics_of_the_final_state(planar):
    model, traj = planar.options.model, planar.trajectory
    movie = planar_movie(model, traj)
    assert movie.n_frames == min(len(traj.t), MAX_FRAMES) and movie.samples[-1] == len(traj.t) - 1
    movie.update(movie.n_frames - 1)
    theta, q = traj.x[-1, :2]
    hinge, tip = np.array(movie.artists["tail"].get_data(), dtype=float).T
    corners = np.asarray(movie.artists["body"].get_xy())[:4]
    body = corners.mean(axis=0)
    # the rod is the tail: length l, along theta + q, its CoM where the mass is drawn
    assert np.linalg.norm(tip - hinge) == pytest.approx(model.appendage_length, rel=1e-12)
    assert np.arctan2(*(tip - hinge)[::-1]) == pytest.approx(theta + q, abs=1e-12)
    assert np.allclose(movie.artists["mass"].center, tip, atol=1e-15)
    # the system CoM at the origin: m0 r_body + m1 r_tail = 0
    assert np.allclose(model.body_mass * body + model.appendage_mass * tip, 0.0, atol=1e-12)
    # the body: a rectangle along e(theta), the hinge r out on its front edge, of inertia I0
    front = (corners[0] + corners[3]) / 2.0
    assert np.allclose(front - body, model.hinge_offset * np.array([np.cos(theta), np.sin(theta)]),
                       atol=1e-12)
    length, width = np.linalg.norm(corners[0] - corners[1]), np.linalg.norm(corners[0] - corners[3])
    assert (length, width) == pytest.approx(planar_body_size(model), rel=1e-12)
    assert model.body_mass * (length**2 + width**2) / 12.0 == pytest.approx(model.body_inertia, rel=1e-12)
    assert movie.artists["cursor"].get_xdata()[0] == pytest.approx(traj.t[-1])


def test_a_wheel_is_a_disc_of_its_inertia_with_a_spoke():
    """The offset wheel (l = 0, the planar tail paper Table 1, eq. (5)) on a synthetic run."""
    from reorient.models.planar import PlanarTwoBody
    from reorient.trajectory import Trajectory

    model = PlanarTwoBody.offset_wheel(10.0, 0.5, 1.0, 0.02, 0.1)
    t = np.linspace(0.0, 1.0, 30)
    x = np.column_stack([0.1 * t, 3.0 * t, np.full_like(t, 0.1), np.full_like(t, 3.0)])
    traj = Trajectory(t, x, np.zeros((30, 1)), np.zeros(30), model.state_names, model.input_names)
    movie = planar_movie(model, traj)
    movie.update(movie.n_frames - 1)
    hinge, spoke = np.array(movie.artists["tail"].get_data(), dtype=float).T
    radius = movie.artists["mass"].radius
    assert 0.5 * model.appendage_mass * radius**2 == pytest.approx(model.appendage_inertia, rel=1e-12)
    assert np.allclose(movie.artists["mass"].center, hinge)
    assert np.allclose(spoke - hinge, radius * np.array([np.cos(0.1 + 3.0), np.sin(0.1 + 3.0)]))


def _chain(params, x):
    """Axle, knee, hip, torso top by raw kinematics: ``phi_k = theta0 + ... + theta_k``."""
    phi = x[2] + np.cumsum(x[3:6])
    e = np.column_stack([-np.sin(phi), np.cos(phi)])
    lengths = (params.l1, params.l2, 2.0 * params.l3)
    pts = [x[:2]]
    for length, direction in zip(lengths, e, strict=True):
        pts.append(pts[-1] + length * direction)
    return np.array(pts)


def test_biped_balance_last_frame_is_the_chain_of_the_final_state(tmp_path):
    from reorient.models.biped import BipedParams, WheelParams

    result = biped_balance(push=2.0, duration=0.4)
    params, wheel = BipedParams.default(), WheelParams.default()
    movie = biped_movie(params, wheel, result.trajectory, max_frames=60)
    movie.update(movie.n_frames - 1)
    x = result.trajectory.x[-1]
    drawn = np.array(movie.artists["chain"].get_data(), dtype=float).T
    assert np.allclose(drawn, _chain(params, x), atol=1e-12)
    assert np.allclose(movie.artists["wheel"].center, x[:2]) and movie.artists["wheel"].radius == wheel.radius
    axle, spoke = np.array(movie.artists["spoke"].get_data(), dtype=float).T
    assert np.allclose(spoke - axle, wheel.radius * np.array([-np.sin(x[2]), np.cos(x[2])]))
    assert abs(x[1] - wheel.radius) < 5e-3  # the wheel drawn on the floor line y = 0
    _check_gif(save_movie(movie, tmp_path / "balance.gif"), movie.n_frames)


def test_the_jump_is_animated_with_its_phases(tmp_path):
    from reorient.models.biped import BipedParams, WheelParams

    result = biped_jump(settle=0.2, max_flight=0.7)
    assert set(result.phases) == {"takeoff", "flight", "landing", "balance"}
    wheel = WheelParams.default()
    movie = biped_movie(BipedParams.default(), wheel, result.trajectory, result.phases, max_frames=60)
    table = result.to_pandas()
    seen = set()
    for k in range(movie.n_frames):
        movie.update(k)
        word = movie.artists["phase"].get_text().split(", ")[-1]
        assert word == table["phase"].iloc[movie.samples[k]]
        seen.add(word)
    assert {"takeoff", "flight", "landing"} <= seen
    apex = int(np.argmax(result.trajectory.x[:, 1]))  # in flight the wheel is off the floor
    assert result.trajectory.x[apex, 1] - wheel.radius > 0.1
    assert phase_at(result.phases, float(result.trajectory.t[apex])) == "flight"
    assert movie.n_frames == 60
    _check_gif(save_movie(movie, tmp_path / "jump.gif"), 60)


def test_fall_box_is_the_body_turned_by_the_quaternion(fall, tmp_path):
    run = fall.run(fall.primary)
    traj = run.trajectory
    movie = fall_movie(fall, max_frames=60)
    movie.update(movie.n_frames - 1)
    root = fall.robot.link(fall.robot.root)
    edges = box_size(root.mass, root.inertia_matrix)
    a, b, c = edges  # the uniform box of the body's mass has the body's inertia
    assert root.mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b]) == pytest.approx(
        np.diag(root.inertia_matrix), rel=1e-9)
    w, x, y, z = traj.x[-1, :4]
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    world = Rotation.from_quat([x, y, z, w]).apply(signs * edges / 2.0)
    for view, (h, v) in enumerate(((0, 2), (1, 2))):
        segments = np.array(movie.artists[f"box {view}"].get_segments())
        assert segments.shape == (12, 2, 2)
        drawn = {tuple(np.round(p, 12)) for p in segments.reshape(-1, 2)}
        assert drawn == {tuple(np.round(p, 12)) for p in world[:, [h, v]]}
        pairs = set()
        for seg in segments:  # each segment joins two corners that differ along one edge
            i, j = (int(np.argmin(np.linalg.norm(world[:, [h, v]] - p, axis=1))) for p in seg)
            assert np.count_nonzero(signs[i] != signs[j]) == 1
            pairs.add(frozenset((i, j)))
        assert len(pairs) == 12
    # the roll and pitch written on the last frame are the run's
    text = movie.artists["time"].get_text()
    roll, pitch = (float(s) for s in re.findall(r"([+-]\d+\.\d) deg", text))
    assert roll == pytest.approx(np.degrees(run.theta[-1, 2]), abs=0.06)
    assert pitch == pytest.approx(np.degrees(run.theta[-1, 1]), abs=0.06)
    _check_gif(save_movie(movie, tmp_path / "fall.gif"), movie.n_frames)


def test_a_failed_animation_leaves_no_file(planar, tmp_path):
    movie = planar_movie(planar.options.model, planar.trajectory, max_frames=10)

    def broken(k: int):
        if k == 5:
            raise RuntimeError("boom")
        return movie.update(k)

    with pytest.raises(RuntimeError, match="boom"):
        save_movie(Movie(movie.figure, broken, movie.samples, movie.artists), tmp_path / "x.gif")
    assert list(tmp_path.iterdir()) == []


def test_animate_dispatches_on_the_result_type(planar, tmp_path):
    """The planar maneuver's GIF, written through the dispatch."""
    assert can_animate(planar) and not can_animate(planar.trajectory)
    with pytest.raises(TypeError, match="no animation for Trajectory; animations exist for"):
        animate(planar.trajectory, tmp_path / "t.gif")
    path = animate(planar, tmp_path / "p.gif")
    _check_gif(path, min(len(planar.trajectory.t), MAX_FRAMES))


def test_a_report_with_animation_holds_the_gif_and_embeds_it(tmp_path):
    sf = load("quadruped-tail")
    record = RunRecord(sf, sf.run(), "reorient run quadruped-tail", "0", "2026-01-01T00:00:00Z", 0.0)
    out = tmp_path / "report"
    write_report(record, out, animation=True)
    gif = out / "quadruped-tail.gif"
    assert gif.exists()
    page = (out / "report.html").read_text(encoding="utf-8")
    embedded = re.findall(r'src="data:image/gif;base64,([^"]+)"', page)
    assert len(embedded) == 1 and base64.b64decode(embedded[0]) == gif.read_bytes()
    assert "quadruped-tail.gif" in page  # listed among the folder's files
    write_report(record, tmp_path / "plain")  # the default: no animation
    assert not (tmp_path / "plain" / "quadruped-tail.gif").exists()
    assert "data:image/gif" not in (tmp_path / "plain" / "report.html").read_text(encoding="utf-8")

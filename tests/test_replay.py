"""The 3-D replay (``reorient replay``, :mod:`reorient.explore.replay`): link poses against
MuJoCo's forward kinematics of the same description, the attitude against the trajectory's
quaternion, the drawn boxes against the uniform-box inertia formula, and the HTML opened in
headless Chromium holding every link of the URDF (names read by Pinocchio's own URDF parser).
"""

from __future__ import annotations

import shutil

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from reorient.cli import main
from reorient.constants import G_EARTH
from reorient.explore.replay import inertia_box, link_poses, result_run
from reorient.rotations import quat_to_matrix
from reorient.scenarios.files import BUILTIN_DIR, load


@pytest.fixture(scope="module")
def urdf_fall():
    return result_run(load("urdf-fall").run())


def test_link_poses_are_mujocos_forward_kinematics(urdf_fall):
    spec, traj, height, _ = urdf_fall
    poses = link_poses(spec, traj, height, frames=7)
    m = mujoco.MjModel.from_xml_string(spec.to_mjcf())
    d = mujoco.MjData(m)
    names = list(traj.state_names)
    root = poses.names.index(spec.root)
    for k, t in enumerate(poses.t):
        x = traj.x[np.searchsorted(traj.t, t)]
        quat = x[[names.index(n) for n in ("q_w", "q_x", "q_y", "q_z")]]
        d.qpos[:] = 0.0
        d.qpos[3:7] = quat / np.linalg.norm(quat)
        for j in spec.driven_joints:
            d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]] = x[names.index(j)]
        mujoco.mj_kinematics(m, d)
        base = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, spec.root)]
        for j, name in enumerate(poses.names):
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            assert b >= 0, name
            assert np.allclose(poses.position[k, j] - poses.position[k, root], d.xpos[b] - base, atol=1e-12)
            assert np.allclose(poses.rotation[k, j], d.xmat[b].reshape(3, 3), atol=1e-12)
        assert np.allclose(poses.rotation[k, root], quat_to_matrix(quat / np.linalg.norm(quat)), atol=1e-12)
        # the system CoM falls from the release height
        com = sum(link.mass * (poses.position[k, j] + poses.rotation[k, j] @ np.asarray(link.com))
                  for j, link in enumerate(spec.links)) / sum(link.mass for link in spec.links)
        assert np.allclose(com, [0.0, 0.0, height - G_EARTH * t**2 / 2], atol=1e-12)


@pytest.mark.parametrize("edges", [(0.2, 0.15, 0.06), (0.3, 0.01, 0.01), (0.1, 0.1, 0.1)])
def test_inertia_box_inverts_the_uniform_box(edges, rng):
    a, b, c = edges
    mass = 1.7
    moments = mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    got, axes = inertia_box(mass, R @ np.diag(moments) @ R.T)
    # the same box: edges along the principal axes (in the eigen-decomposition's order)
    rebuilt = axes @ np.diag(mass / 12.0 * np.array([got[1] ** 2 + got[2] ** 2, got[0] ** 2 + got[2] ** 2,
                                                     got[0] ** 2 + got[1] ** 2])) @ axes.T
    assert np.allclose(rebuilt, R @ np.diag(moments) @ R.T, atol=1e-14)
    assert sorted(got) == pytest.approx(sorted(edges), rel=1e-9)


def test_replay_of_a_urdf_fall_opens_in_chromium_with_every_link(tmp_path, capsys):
    out = tmp_path / "replay.html"
    assert main(["replay", "urdf-fall", "--out", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    urdf = pin.buildModelFromUrdf(str(BUILTIN_DIR / "hybrid_robot.urdf"))
    links = {f.name for f in urdf.frames if f.type == pin.FrameType.BODY}
    sync_api = pytest.importorskip("playwright.sync_api", reason="the test extra installs playwright")
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("no Chromium found (tools/install_browser.sh installs Debian's chromium as root)")
    with sync_api.sync_playwright() as pw:
        try:
            b = pw.chromium.launch(executable_path=browser, headless=True,
                                   args=["--no-sandbox", "--disable-dev-shm-usage"])
        except Exception as exc:
            pytest.skip(f"Chromium could not start: {str(exc)[:300]}")
        try:
            page = b.new_page(viewport={"width": 1000, "height": 800})
            page.goto(out.as_uri())
            page.wait_for_function("() => { const e = document.getElementById('reorient-replay');"
                                   " return e && e.data && e._fullLayout; }", timeout=30_000)
            names = page.evaluate("() => document.getElementById('reorient-replay').data.map(t => t.name)")
            frames = page.evaluate("() => document.getElementById('reorient-replay')._transitionData"
                                   "._frames.length")
            page.screenshot(path=str(tmp_path / "replay.png"))
        finally:
            b.close()
    assert links <= set(names) and frames > 10


def test_replay_refuses_a_scenario_without_a_robot_before_running(tmp_path, capsys):
    assert main(["replay", "biped-flight-pitch", "--out", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err
    assert "a scenario with a robot to export" in err and err.count("\n") == 1
    assert not (tmp_path / "r.html").exists()

"""``reorient export``: the robot of a scenario file as MJCF that MuJoCo loads with the
robot's bodies and joints, and as URDF that Pinocchio loads with the robot's mass.

Oracles: the masses written in the scenario file (read here with ``tomllib``), the shipped
URDF read by Pinocchio, and the two writers read back by two independent parsers (MuJoCo's
compiler, Pinocchio's URDF reader) agreeing on the mass and the joint order.
"""

from __future__ import annotations

import tomllib

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from reorient.cli import main
from reorient.scenarios.files import BUILTIN_DIR, builtin

FILES = ("quadruped-tail", "hybrid-fall", "tail2-fall", "urdf-fall")


def _export(name: str, fmt: str, out, capsys) -> str:
    assert main(["export", name, f"--{fmt}", str(out)]) == 0
    printed = capsys.readouterr().out
    if fmt == "mjcf":
        assert f"python -m mujoco.viewer --mjcf {out}" in printed
    return out.read_text()


def _pinocchio(text: str) -> pin.Model:
    """A URDF text in Pinocchio on a free-flyer root (the root link's mass then counts)."""
    return pin.buildModelFromXML(text, pin.JointModelFreeFlyer())


def _mujoco_joints(m: mujoco.MjModel) -> list[str]:
    return [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]


@pytest.mark.parametrize("name", FILES)
def test_mjcf_and_urdf_agree_on_mass_and_joints(name, tmp_path, capsys):
    m = mujoco.MjModel.from_xml_string(_export(name, "mjcf", tmp_path / "robot.xml", capsys))
    model = _pinocchio(_export(name, "urdf", tmp_path / "robot.urdf", capsys))
    assert float(np.sum(m.body_mass)) == pytest.approx(pin.computeTotalMass(model), rel=1e-12)
    # MuJoCo's joints after the root are Pinocchio's moving joints, in its order
    moving = [n for n, j in zip(model.names[2:], model.joints[2:], strict=True) if j.nq > 0]
    assert _mujoco_joints(m)[-len(moving):] == moving
    assert m.nu == len(moving)  # one motor per driven joint


def test_planar_robot_has_the_files_masses_and_a_planar_root(tmp_path, capsys):
    data = tomllib.loads(builtin()["quadruped-tail"].read_text())
    mass = data["robot"]["body"]["mass"] + data["robot"]["tail"]["mass"]
    m = mujoco.MjModel.from_xml_string(_export("quadruped-tail", "mjcf", tmp_path / "q.xml", capsys))
    assert float(np.sum(m.body_mass)) == pytest.approx(mass, rel=1e-12)
    assert _mujoco_joints(m) == ["x", "y", "theta", "q"]
    assert m.opt.timestep == data["simulation"]["dt"]
    model = _pinocchio(_export("quadruped-tail", "urdf", tmp_path / "q.urdf", capsys))
    assert pin.computeTotalMass(model) == pytest.approx(mass, rel=1e-12)


def test_urdf_robot_exports_the_mass_of_its_own_urdf(tmp_path, capsys):
    shipped = pin.buildModelFromUrdf(str(BUILTIN_DIR / "hybrid_robot.urdf"), pin.JointModelFreeFlyer())
    model = _pinocchio(_export("urdf-fall", "urdf", tmp_path / "r.urdf", capsys))
    assert pin.computeTotalMass(model) == pytest.approx(pin.computeTotalMass(shipped), rel=1e-12)
    m = mujoco.MjModel.from_xml_string(_export("urdf-fall", "mjcf", tmp_path / "r.xml", capsys))
    bodies = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody)}
    assert {f.name for f in shipped.frames if f.type == pin.FrameType.BODY} <= bodies


@pytest.mark.parametrize(("argv", "match"), [
    (["export", "quadruped-tail", "OUT"], "error: give --urdf or --mjcf"),
    (["export", "biped-flight-pitch", "--mjcf", "OUT"], "a scenario with a robot to export"),
    (["export", "nope.toml", "--urdf", "OUT"], "an existing file"),
])
def test_export_bad_input_is_one_line(argv, match, tmp_path, capsys):
    argv = [str(tmp_path / a) if a == "OUT" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1
    assert not (tmp_path / "OUT").exists()

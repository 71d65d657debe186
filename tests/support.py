"""Helpers the tests share (robots, models, references), so no test module imports another."""

from __future__ import annotations

import math
from collections.abc import Callable
from importlib.metadata import distribution
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from reorient.models.biped import (
    BipedParams,
    WheelParams,
)
from reorient.models.hybrid import (
    HybridParams,
    HybridTailWheel,
)
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor
from reorient.robot import RobotSpec, builders
from reorient.robot.parts import AppendageGroup, Joint, Link, rpy_matrix
from reorient.robot.tail2 import TwoAxisTail, TwoAxisTailParams, two_axis_tail

# --- from test_hybrid.py

def physical_moments(rng: np.random.Generator, lo: float, hi: float) -> np.ndarray:
    """Principal moments of a real body: two in [lo, hi], the third obeying the triangle
    inequality ``|a - b| <= c <= a + b``."""
    a, b = rng.uniform(lo, hi, 2)
    return rng.permutation([a, b, rng.uniform(abs(a - b), a + b)])


# --- from test_qp.py

def random_qp(rng):
    L = rng.normal(size=(2, 2))
    H = L @ L.T + 0.05 * np.eye(2)
    f = rng.normal(size=2) * rng.choice([0.1, 3.0, 30.0])
    z = rng.normal(size=2)
    ang = rng.uniform(0, np.pi, 2)
    normals = np.array([[1.0, 0.0], [0.0, 1.0], *np.column_stack([np.cos(ang), np.sin(ang)])])
    x = normals @ z
    width = rng.uniform(0.01, 2.0, 4) * rng.choice([1.0, 30.0])
    lo, hi = x - width * rng.uniform(0, 1, 4), x + width * rng.uniform(0, 1, 4)
    if rng.uniform() < 0.3:  # symmetric bounds (rate limits): lo = -hi
        hi = np.abs(x) + width * rng.uniform(0, 1, 4)
        lo = -hi
    rows = tuple((float(n[0]), float(n[1]), float(a), float(b))
                 for n, a, b in zip(normals, lo, hi, strict=True))
    G = np.vstack([normals, -normals])
    return H, f, G, np.concatenate([hi, -lo]), rows


# --- from test_biped.py

def pinocchio_model(p: BipedParams, wheel: WheelParams | None, g: float) -> pin.Model:
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, -g, 0.0]), np.zeros(3))
    parent = 0
    for k, joint in enumerate((pin.JointModelPX(), pin.JointModelPY(), pin.JointModelRZ())):
        parent = model.addJoint(parent, joint, pin.SE3.Identity(), f"base_{k}")
    if wheel is not None:
        model.appendBodyToJoint(parent, pin.Inertia(wheel.mass, np.zeros(3),
                                                    np.diag([1.0, 1.0, wheel.inertia])),
                                pin.SE3.Identity())
    offset = 0.0
    for k, (m, c, inertia, length) in enumerate([(p.m1, p.x1c, p.I1, p.l1),
                                                 (p.m2, p.x2c, p.I2, p.l2),
                                                 (p.m3, p.l3, p.I3, 0.0)]):
        parent = model.addJoint(parent, pin.JointModelRZ(),
                                pin.SE3(np.eye(3), np.array([0.0, offset, 0.0])), f"j{k + 1}")
        model.appendBodyToJoint(parent, pin.Inertia(m, np.array([0.0, c, 0.0]),
                                                    np.diag([1.0, 1.0, inertia])),
                                pin.SE3.Identity())
        offset = length
    return model


# --- from test_plan_spatial.py

#: the cat's bend motors (N m, rad/s at the joint)
CAT_MOTOR = Motor.from_output(2.0, 10.0)
def falling_cat(mass: float = 2.0, length: float = 0.3, radius: float = 0.05) -> RobotSpec:
    """Two equal cylinders (axis x) joined at their ends by a 2-DOF bend joint (about y, then z;
    no twist about the cylinders' axis), the classical falling-cat model."""
    ia, it = 0.5 * mass * radius**2, mass * (3 * radius**2 + length**2) / 12
    inertia = ((ia, 0, 0), (0, it, 0), (0, 0, it))
    tiny = ((1e-9, 0, 0), (0, 1e-9, 0), (0, 0, 1e-9))
    links = (Link("front", mass, (-length / 2, 0, 0), inertia), Link("mid", 1e-6, (0, 0, 0), tiny),
             Link("rear", mass, (length / 2, 0, 0), inertia))
    joints = (Joint("bend_y", "revolute", "front", "mid", axis=(0, 1, 0), lower=-1.2, upper=1.2,
                    velocity=8.0, effort=5.0),
              Joint("bend_z", "revolute", "mid", "rear", axis=(0, 0, 1), lower=-1.2, upper=1.2,
                    velocity=8.0, effort=5.0))
    return RobotSpec("cat", links, joints, "front",
                     (AppendageGroup("bend_y", ("bend_y",), motor=CAT_MOTOR),
                      AppendageGroup("bend_z", ("bend_z",), motor=CAT_MOTOR)))


# --- from test_robot_tree.py

def urdf_inertial(mass: float, xyz: str, rpy: str, moments: tuple[float, ...]) -> str:
    """``<inertial>`` with ``moments = (ixx, ixy, ixz, iyy, iyz, izz)`` in the frame ``rpy``."""
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    entries = " ".join(f'{k}="{v}"' for k, v in zip(keys, moments, strict=True))
    return (f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>'
            f"<inertia {entries}/></inertial>")
def urdf_joint(name: str, kind: str, parent: str, child: str, xyz: str, rpy: str, axis: str,
           extra: str = "") -> str:
    limit = ('<limit lower="-2.5" upper="2.5" effort="7" velocity="30"/>'
             if kind in ("revolute", "prismatic") else "")
    return (f'<joint name="{name}" type="{kind}"><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<parent link="{parent}"/><child link="{child}"/><axis xyz="{axis}"/>{limit}{extra}'
            "</joint>")
def tree_urdf(l2_inertial: bool = True) -> str:
    """Chain zeta -> eta -> theta and branch alpha -> beta; document order is not Pinocchio's.
    Without ``l2_inertial`` the link ``l2`` (between ``eta`` and ``theta``) is massless."""
    l2 = urdf_inertial(0.3, "0 0.05 0.02", "0 0 0", (0.001, 0, 0, 0.0012, 0, 0.0015)) if l2_inertial else ""
    return "\n".join([
        '<robot name="tree">',
        '<link name="torso">' + urdf_inertial(2.0, "0.01 -0.02 0.03", "0 0 0",
                                          (0.05, 0.002, -0.001, 0.04, 0.003, 0.03)) + "</link>",
        '<link name="l1">' + urdf_inertial(0.4, "0.1 0 0", "0.3 -0.2 0.5", (0.002, 0, 0, 0.003, 0, 0.004))
        + "</link>",
        f'<link name="l2">{l2}</link>',
        '<link name="l3">' + urdf_inertial(0.2, "0.02 0 0", "0 0 0", (0.0004, 0.0001, 0, 0.0005, 0, 0.0006))
        + "</link>",
        '<link name="b1">' + urdf_inertial(0.5, "0 0 -0.1", "0.1 0.2 0.3", (0.003, 0, 0, 0.0035, 0, 0.002))
        + "</link>",
        '<link name="b2">' + urdf_inertial(0.25, "0 0 -0.08", "0 0 0", (0.001, 0, 0, 0.001, 0, 0.0005))
        + "</link>",
        '<link name="sensor">' + urdf_inertial(0.1, "0.01 0.01 0", "0 0 0", (1e-4, 0, 0, 1e-4, 0, 1e-4))
        + "</link>",
        '<link name="frame"/>',
        urdf_joint("zeta", "revolute", "torso", "l1", "0.2 0.1 0", "0.1 0.2 -0.3", "0 0 1"),
        urdf_joint("eta", "continuous", "l1", "l2", "0.15 0 0.02", "-0.4 0.1 0.2", "0 1 0"),
        urdf_joint("theta", "prismatic", "l2", "l3", "0 0.1 0", "0.2 0 0.1", "1 1 0"),
        urdf_joint("alpha", "revolute", "torso", "b1", "-0.2 0 0.05", "0 0.3 0", "1 0 0"),
        urdf_joint("mount", "fixed", "torso", "sensor", "0 0 0.2", "0.5 0.5 0.5", "0 0 0"),
        urdf_joint("beta", "revolute", "b1", "b2", "0 0 -0.2", "0.2 0 0", "0 1 0",
               '<mimic joint="alpha" multiplier="-0.5" offset="0.1"/>'),
        urdf_joint("frame_joint", "fixed", "sensor", "frame", "0.1 0 0", "0 0 1", "0 0 1"),
        '<transmission name="t1"><type>SimpleTransmission</type><joint name="zeta">'
        "<hardwareInterface>EffortJointInterface</hardwareInterface></joint>"
        '<actuator name="m1"><mechanicalReduction>50</mechanicalReduction></actuator></transmission>',
        '<gazebo reference="l1"><joint name="ghost"/><material>Gazebo/Red</material></gazebo>',
        "</robot>",
    ])
TREE = tree_urdf()
APPENDAGES = ["alpha", "eta", "theta"]
HELD = {"zeta": 0.4}
def welded_inertia(spec: RobotSpec, link: str) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, CoM and inertia about the CoM (link axes) of ``link`` and everything welded to
    it by fixed joints: ``I_O = sum R I_k R^T + m_k (|p_k|^2 1 - p_k p_k^T)``."""
    parts = []

    def walk(name: str, R: np.ndarray, p: np.ndarray) -> None:
        x = spec.link(name)
        parts.append((x.mass, p + R @ np.array(x.com), R @ x.inertia_matrix @ R.T))
        for j in spec.joints:
            if j.parent == name and j.type == "fixed":
                walk(j.child, R @ rpy_matrix(j.rpy), p + R @ np.array(j.xyz))

    walk(link, np.eye(3), np.zeros(3))
    m = sum(k[0] for k in parts)
    c = sum(k[0] * k[1] for k in parts) / m
    I = sum(k[2] + k[0] * (np.dot(k[1] - c, k[1] - c) * np.eye(3)
                           - np.outer(k[1] - c, k[1] - c)) for k in parts)
    return m, c, I
def group_angles(spec: RobotSpec, phi: np.ndarray) -> dict[str, float]:
    """Every moving joint's value: ``ratio * phi + offset`` in the groups, held otherwise."""
    out = dict(spec.held)
    for g, p in zip(spec.appendages, phi, strict=True):
        for n, r, o in zip(g.joints, g.ratios, g.offsets, strict=True):
            out[n] = r * p + o
    return out
def pinocchio_matrices(model: pin.Model, spec: RobotSpec, phi: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` from the centroidal map of the *full* model (no joint locked): the angular
    rows, group columns summed with their ratios."""
    q = pin.neutral(model)
    for n, value in group_angles(spec, phi).items():
        j = model.joints[model.getJointId(n)]
        q[j.idx_q:j.idx_q + j.nq] = [value] if j.nq == 1 else [math.cos(value), math.sin(value)]
    Ag = pin.computeCentroidalMap(model, model.createData(), q)
    B = np.column_stack([sum(r * Ag[3:6, model.joints[model.getJointId(n)].idx_v]
                             for n, r in zip(g.joints, g.ratios, strict=True))
                         for g in spec.appendages])
    return Ag[3:6, 3:6], B
def mujoco_matrices(mj: mujoco.MjModel, spec: RobotSpec, phi: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` from MuJoCo's ``mj_angmomMat`` (about the subtree CoM, world axes = body axes
    at the identity attitude), group columns summed with their ratios."""
    data = mujoco.MjData(mj)
    data.qpos[3] = 1.0
    angles = group_angles(spec, phi)
    for n in spec.driven_joints:
        data.qpos[mj.joint(n).qposadr[0]] = angles[n]
    mujoco.mj_forward(mj, data)
    H = np.zeros((3, mj.nv))
    mujoco.mj_angmomMat(mj, data, H, mj.body(spec.root).id)
    B = np.column_stack([sum(r * H[:, mj.joint(n).dofadr[0]]
                             for n, r in zip(g.joints, g.ratios, strict=True))
                         for g in spec.appendages])
    return H[:, 3:6], B


# --- from test_robot_real.py

ROBOTS = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")))
#: (URDF, appendage groups): legs, a mimic-jointed gripper, joints driven in pairs
CASES = {
    "solo12": ("solo_description/robots/solo12.urdf", ["FL_HAA", ("FL_HFE", "FR_HFE"), "HR_KFE"]),
    "talos": ("talos_data/robots/talos_full_v2.urdf",
              ["gripper_left_joint", "arm_left_4_joint", ("leg_left_4_joint", "leg_right_4_joint")]),
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf",
           ["left_shoulder_pitch_joint", ("left_knee_joint", "right_knee_joint"), "waist_yaw_joint"]),
}


# --- from test_builders.py

PLANAR = {
    "point_mass_tail": PlanarTwoBody.point_mass_tail(30.0, 2.0, 1.5, 0.4, 0.4),
    "tail_at_com": PlanarTwoBody.tail_at_com(30.0, 2.0, 1.5, 0.4),
    "offset_wheel": PlanarTwoBody.offset_wheel(30.0, 2.0, 1.5, 0.24, 0.4),
    "beanie": PlanarTwoBody.beanie(30.0, 2.0, 1.5, 0.24),
    "general": PlanarTwoBody(5.0, 0.3, 0.8, 0.02, 0.15, 0.35),
}
def _analytic_planar(m: PlanarTwoBody) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    def terms(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        M = m.mass_matrix(phi[0])  # seed 001 eq. (1): H = M00 theta_dot + M01 q_dot
        return np.array([M[0, 0]]), np.array([M[0, 1]])
    return terms
PLANAR_CASES = [(f"planar-{k}", builders.planar(m), _analytic_planar(m)) for k, m in PLANAR.items()]
THREE_D = [
    ("hybrid", builders.hybrid(HybridParams.default()), HybridTailWheel(HybridParams.default())),
    ("hybrid-independent", builders.hybrid(HybridParams.default(), independent_wheels=True),
     HybridTailWheel(HybridParams.default(), independent_wheels=True)),
    ("two-axis-tail", two_axis_tail(TwoAxisTailParams()), TwoAxisTail(TwoAxisTailParams())),
]
ALL = [(c[0], c[1]) for c in PLANAR_CASES] + [(c[0], c[1]) for c in THREE_D]

"""The Kane-Scher falling cat (issue 23): two identical axisymmetric halves joined at a point
without twist, axial to transverse inertia 1/4, zero momentum. Bent by a constant half-angle
``theta`` with the bend direction swept once around, it turns over (180 deg about the spine)
when ``theta`` is the lap's closed-form half-bend, 29.713 deg (Kane & Scher 1969).

The half-bend is derived here from raw rigid-body kinematics (the momentum of the two halves,
set to zero and integrated over the lap, :func:`_lap_roll`), independently of the planner; the
planner's own kinematic model (its CasADi dynamics of the tree, :mod:`reorient.plan.spatial`)
of the same cat, built as a :class:`RobotSpec`, must turn it over along that lap."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from reorient.plan.spatial import _dynamics, _space, shape_change
from reorient.robot.parts import AppendageGroup, Joint, Link
from reorient.robot.spec import RobotSpec
from reorient.rotations import quat_to_matrix, rot_x, rotation_log

#: the lap's half-bend of the literature (Kane & Scher 1969), deg
KANE_SCHER_DEG = 29.713
MASS, HALF, TRANSVERSE = 1.0, 0.15, 4e-3  # kg, joint to a half's CoM (m), kg m^2 about its CoM
AXIAL = TRANSVERSE / 4


def _hat(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    K = _hat(np.asarray(axis, dtype=float))
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def _halves(psi: float, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """The halves' rotations in the frame ``F`` of their bisector (x): bent by ``-+theta``
    about ``n(psi)``, normal to x (a relative rotation about an axis normal to both spines:
    no twist)."""
    n = np.array([0.0, -np.sin(psi), np.cos(psi)])
    return _rot(n, -theta), _rot(n, theta)


def _rate(psi: float, theta: float, psi_dot: float = 1.0, theta_dot: float = 0.0) -> np.ndarray:
    """``F``'s body rate at zero momentum for the shape rates ``(psi_dot, theta_dot)``:
    ``L = A w + b = 0`` with ``L = sum m r x (w x c + c') + I (w + Omega)`` about the CoM (``c``
    a half's CoM from the joint, ``r`` from the system's CoM, ``c'`` and ``Omega`` its velocity
    and spin in ``F`` by the shape's motion, central differences along it)."""
    eps = 1e-6
    now = _halves(psi, theta)
    ahead = _halves(psi + eps * psi_dot, theta + eps * theta_dot)
    behind = _halves(psi - eps * psi_dot, theta - eps * theta_dot)
    sign = (-1.0, 1.0)  # front half on -x, rear on +x
    c = [s * HALF * R[:, 0] for s, R in zip(sign, now, strict=True)]
    cg = 0.5 * (c[0] + c[1])
    A, b = np.zeros((3, 3)), np.zeros(3)
    for k, R in enumerate(now):
        dR = (ahead[k] - behind[k]) / (2 * eps)
        spin = np.array([(dR @ R.T)[2, 1], (dR @ R.T)[0, 2], (dR @ R.T)[1, 0]])
        inertia = R @ np.diag([AXIAL, TRANSVERSE, TRANSVERSE]) @ R.T
        r = c[k] - cg
        A += -MASS * _hat(r) @ _hat(c[k]) + inertia
        b += MASS * np.cross(r, sign[k] * HALF * dR[:, 0]) + inertia @ spin
    return -np.linalg.solve(A, b)


def _lap_roll(theta: float) -> np.ndarray:
    """``F`` after one lap of the bend direction, ``psi: 0 -> 2 pi`` (``F' = F [w x]``)."""
    sol = solve_ivp(lambda psi, y: (y.reshape(3, 3) @ _hat(_rate(psi, theta))).ravel(),
                    (0.0, 2 * np.pi), np.eye(3).ravel(), rtol=1e-11, atol=1e-12)
    return sol.y[:, -1].reshape(3, 3)


def _roll_deg(F: np.ndarray) -> float:
    return float(np.degrees(np.arctan2(F[2, 1], F[1, 1])))


@pytest.fixture(scope="module")
def half_bend() -> float:
    """The half-bend (rad) whose lap rolls ``F`` by 180 deg: the root of ``sin(roll)`` between
    25 deg (a roll short of 180) and 35 deg (past it)."""
    return brentq(lambda th: _lap_roll(th)[2, 1], np.radians(25.0), np.radians(35.0), xtol=1e-12)


def test_the_lap_from_raw_kinematics_has_the_closed_form_half_bend(half_bend) -> None:
    F = _lap_roll(half_bend)
    assert np.allclose(F[:, 0], [1.0, 0.0, 0.0], atol=1e-8)  # a pure roll about the spine
    assert F[1, 1] == pytest.approx(-1.0, abs=1e-9)  # by 180 deg, not 0
    assert np.degrees(half_bend) == pytest.approx(KANE_SCHER_DEG, abs=1e-3)
    assert abs(_roll_deg(_lap_roll(np.radians(25.0)))) < 170.0  # another bend: no turnover


def kane_scher() -> RobotSpec:
    """The cat as a tree: front half (base) -- twist about x -- bend about y -- untwist about x
    -- rear half; the two twists one group at ratios +1, -1, so the rear's rotation relative to
    the front is ``Rot_x(psi) Rot_y(beta) Rot_x(-psi)``, a bend about an axis normal to the
    spine: no twist. Groups ``psi`` (the bend direction) and ``beta`` (the full bend)."""
    inertia = ((AXIAL, 0, 0), (0, TRANSVERSE, 0), (0, 0, TRANSVERSE))
    tiny = ((1e-12, 0, 0), (0, 1e-12, 0), (0, 0, 1e-12))
    links = (Link("front", MASS, (-HALF, 0, 0), inertia), Link("a", 1e-9, (0, 0, 0), tiny),
             Link("b", 1e-9, (0, 0, 0), tiny), Link("rear", MASS, (HALF, 0, 0), inertia))
    joints = (Joint("twist", "revolute", "front", "a", axis=(1, 0, 0), lower=-10.0, upper=10.0,
                    velocity=50.0, effort=5.0),
              Joint("bend", "revolute", "a", "b", axis=(0, 1, 0), lower=-1.5, upper=1.5,
                    velocity=50.0, effort=5.0),
              Joint("untwist", "revolute", "b", "rear", axis=(1, 0, 0), lower=-10.0, upper=10.0,
                    velocity=50.0, effort=5.0))
    return RobotSpec("kane_scher", links, joints, "front",
                     (AppendageGroup("psi", ("twist", "untwist"), ratios=(1.0, -1.0)),
                      AppendageGroup("beta", ("bend",))))


def test_the_planners_model_turns_the_cat_over_along_the_lap(half_bend) -> None:
    # straight -> bent by 2 theta at psi = 0 -> psi swept once around -> straight: the bend and
    # the unbend retrace each other, so the front's net rotation is the lap's, about its spine
    f = _dynamics(_space(kane_scher()), False)

    def front_roll(theta: float) -> float:
        def phi(s: float) -> tuple[np.ndarray, np.ndarray]:
            """Shape and its rate along the loop, s in [0, 3]."""
            if s < 1.0:
                return np.array([0.0, 2 * theta * s]), np.array([0.0, 2 * theta])
            if s < 2.0:
                return np.array([2 * np.pi * (s - 1.0), 2 * theta]), np.array([2 * np.pi, 0.0])
            return np.array([2 * np.pi, 2 * theta * (3.0 - s)]), np.array([0.0, -2 * theta])

        def rhs(s: float, q: np.ndarray) -> np.ndarray:
            p, r = phi(s)
            return np.asarray(f(np.concatenate([q, p, r]), np.zeros(2))).ravel()[:4]

        q = np.array([1.0, 0.0, 0.0, 0.0])
        for a, b in ((0.0, 1.0), (1.0, 2.0), (2.0, 3.0)):  # piecewise smooth
            q = solve_ivp(rhs, (a, b), q, rtol=1e-11, atol=1e-12).y[:, -1]
        R = quat_to_matrix(q / np.linalg.norm(q))
        assert np.allclose(R[:, 0], [1.0, 0.0, 0.0], atol=1e-6)  # about the spine
        return float(np.degrees(np.linalg.norm(rotation_log(R))))

    assert front_roll(half_bend) == pytest.approx(180.0, abs=1e-3)
    assert abs(front_roll(np.radians(25.0)) - 180.0) > 10.0


def test_the_planner_turns_the_cat_over_in_one_lap() -> None:
    # minimum time, free final shape: the plan sweeps the bend direction once around, and its
    # shape, replayed through the raw two-body kinematics (_rate with both shape rates),
    # turns the front half over as the plan says
    spec = kane_scher()
    plan = shape_change(spec, rot_x(np.pi), cycles=1, amplitude=0.8, nodes=20, closed=False)
    assert plan.feasible, plan.reason
    psi, beta = plan.state("phi_0"), plan.state("phi_1")
    assert abs(psi[-1] - psi[0]) == pytest.approx(2 * np.pi, abs=0.05)  # one lap
    assert abs(beta[-1]) < np.radians(1.0)  # straight again

    def shape(t: float) -> tuple[np.ndarray, np.ndarray]:
        x, _ = plan.sample(t)
        return x[0, 4:6], x[0, 6:8]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        (p, b), (pd, bd) = shape(t)  # the planner's psi is the raw model's psi + pi / 2
        return (y.reshape(3, 3) @ _hat(_rate(p - np.pi / 2, b / 2, pd, bd / 2))).ravel()

    (p0, b0), _ = shape(0.0)
    F0 = _halves(p0 - np.pi / 2, b0 / 2)[0].T  # F from the front (identity at the start)
    sol = solve_ivp(rhs, (0.0, plan.duration), F0.ravel(), rtol=1e-10, atol=1e-12,
                    max_step=plan.duration / 200)
    (p1, b1), _ = shape(plan.duration)
    front = sol.y[:, -1].reshape(3, 3) @ _halves(p1 - np.pi / 2, b1 / 2)[0]
    planned = quat_to_matrix(plan.x[-1, :4] / np.linalg.norm(plan.x[-1, :4]))
    assert np.degrees(np.linalg.norm(rotation_log(front.T @ planned))) < 0.1
    assert np.degrees(np.linalg.norm(rotation_log(rot_x(np.pi).T @ front))) < 0.1  # turned over

"""General reduced model from Pinocchio: API, joint groups and bad input.

The exactness check against the hand-derived hybrid model (1e-12, random robots) is
``tests/test_hybrid.py::test_matches_pinocchio_centroidal_map``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from reorient.errors import InvalidParameterError, SingularityError
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.models.multibody import FloatingBaseDynamics, MissingJointError, ReducedMultibody
from reorient.robot import builders

WHEELS = ("wheel_1", "wheel_2", "wheel_3", "wheel_4")


def test_from_path_and_from_model_agree(tmp_path):
    urdf = builders.hybrid(HybridParams.default()).to_urdf()
    path = tmp_path / "robot.urdf"
    path.write_text(urdf)
    a = ReducedMultibody.from_urdf(path, [WHEELS, "tail"])
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    b = ReducedMultibody.from_model(model, [WHEELS, "tail"])
    phi = np.array([0.3, -1.1])
    for x, y in zip(a.momentum_matrices(phi), b.momentum_matrices(phi), strict=True):
        assert np.array_equal(x, y)
    assert a.appendage_names == ("wheel_1+wheel_2+wheel_3+wheel_4", "tail")


def test_group_is_sum_of_member_columns():
    red_i = ReducedMultibody.from_urdf(builders.hybrid(HybridParams.default()).to_urdf(), [*WHEELS, "tail"])
    red_c = ReducedMultibody.from_urdf(builders.hybrid(HybridParams.default()).to_urdf(), [WHEELS, "tail"])
    _, Bi = red_i.momentum_matrices(np.array([0.2, 0.2, 0.2, 0.2, 0.5]))
    _, Bc = red_c.momentum_matrices(np.array([0.2, 0.5]))
    assert np.allclose(Bc[:, 0], Bi[:, :4].sum(axis=1), atol=1e-16)


def test_locked_joint_is_held_at_reference():
    # locking the tail at 0.7 rad: A equals the hybrid model's at phi_T = 0.7
    p = HybridParams.default()
    model = pin.buildModelFromXML(builders.hybrid(p).to_urdf(), pin.JointModelFreeFlyer())
    q_ref = pin.neutral(model)
    q_ref[model.joints[model.getJointId("tail")].idx_q] = 0.7
    red = ReducedMultibody.from_model(model, [WHEELS], q_reference=q_ref)
    A, B = red.momentum_matrices(np.array([0.0]))
    A_h, B_h = HybridTailWheel(p).momentum_matrices([0.0, 0.7])
    assert np.allclose(A, A_h, atol=1e-15) and np.allclose(B[:, 0], B_h[:, 0], atol=1e-15)


def test_missing_joint_is_named():
    with pytest.raises(MissingJointError, match="'wheel_9' is invalid: must be a joint of model"):
        ReducedMultibody.from_urdf(builders.hybrid(HybridParams.default()).to_urdf(), ["tail", "wheel_9"])


def test_model_without_free_flyer_is_rejected():
    model = pin.buildModelFromXML(builders.hybrid(HybridParams.default()).to_urdf())
    with pytest.raises(InvalidParameterError, match="free flyer"):
        ReducedMultibody.from_model(model, ["tail"])
    with pytest.raises(InvalidParameterError, match="free flyer"):
        FloatingBaseDynamics(model)


def test_bad_urdf_path_and_phi_shape():
    with pytest.raises(InvalidParameterError, match="URDF text or the path"):
        ReducedMultibody.from_urdf("/nonexistent/robot.urdf", ["tail"])
    red = ReducedMultibody.from_urdf(builders.hybrid(HybridParams.default()).to_urdf(), ["tail"])
    with pytest.raises(InvalidParameterError, match=r"shape \(1,\): tail"):
        red.momentum_matrices(np.zeros(2))
    with pytest.raises(SingularityError, match="pitch"):
        red.jacobian([0.0, np.pi / 2, 0.0], [0.0])


def _random_params(rng: np.random.Generator) -> HybridParams:
    p = HybridParams.default()
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    return HybridParams(body_mass=rng.uniform(0.5, 3.0),
                        body_inertia=R @ np.diag(rng.uniform(0.01, 0.02, 3)) @ R.T,
                        tail_mass=rng.uniform(0.05, 0.4), wheel_mass=rng.uniform(0.02, 0.2),
                        wheel_inertia=p.wheel_inertia * rng.uniform(0.5, 2.0),
                        l_B=rng.uniform(0.0, 0.2), l_T=rng.uniform(0.1, 0.4),
                        a=rng.uniform(0.05, 0.2), b=rng.uniform(0.05, 0.2),
                        c=rng.uniform(0.0, 0.05), d=rng.uniform(-0.05, 0.05),
                        tail_inertia=np.diag(rng.uniform(5e-4, 1e-3, 3)))


@pytest.mark.parametrize("independent", [False, True])
def test_locked_inertia_from_crba_equals_hand_derived(independent):
    # the whole locked inertia [[A, B], [B^T, C]] (CRBA restricted to zero linear momentum)
    # and M_red = C - B^T A^-1 B equal the hand-derived hybrid model (seed 000, eq. 11)
    rng = np.random.default_rng(7)
    groups = [*WHEELS, "tail"] if independent else [WHEELS, "tail"]
    for _ in range(10):
        p = _random_params(rng)
        hand = HybridTailWheel(p, independent_wheels=independent)
        red = ReducedMultibody.from_urdf(builders.hybrid(p).to_urdf(), groups)
        phi = rng.uniform(-2.0, 2.0, hand.n_appendages)
        M_h, M_p = hand.mass_matrix(phi), red.mass_matrix(phi)
        assert np.allclose(M_p, M_h, rtol=0, atol=1e-12 * np.abs(M_h).max())
        A_p, B_p = red.momentum_matrices(phi)
        assert np.allclose(M_p[:3, :3], A_p, atol=1e-14) and np.allclose(M_p[:3, 3:], B_p, atol=1e-14)
        assert np.allclose(red.joint_inertia(phi), hand.joint_inertia(phi), atol=1e-13)


def test_joint_inertia_is_what_the_motors_accelerate():
    # independent route for M_red: from rest, ABA's joint accelerations under joint torques tau
    # (body free, momentum zero) are M_red^-1 tau
    rng = np.random.default_rng(3)
    p = _random_params(rng)
    plant = FloatingBaseDynamics.from_urdf(builders.hybrid(p).to_urdf())
    red = plant.reduced
    phi = rng.uniform(-1.0, 1.0, len(plant.joint_names))
    x = plant.initial_state(np.array([1.0, 0, 0, 0]), phi, np.zeros_like(phi))
    tau = rng.normal(size=len(phi))
    qdd = plant.layout.block(plant.forward_dynamics(x, tau), "rates")
    assert np.allclose(red.joint_inertia(phi) @ qdd, tau, rtol=1e-11, atol=1e-12)


def test_signed_ratio_scales_the_group_column():
    # a joint driven at ratio -2 of its coordinate contributes -2 times its own column
    urdf = builders.hybrid(HybridParams.default()).to_urdf()
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    plain = ReducedMultibody(model, ["tail"])
    signed = ReducedMultibody(model, ["tail"], ratios=[(-2.0,)])
    _, B1 = plain.momentum_matrices(np.array([-0.6]))
    _, B2 = signed.momentum_matrices(np.array([0.3]))
    assert np.allclose(B2, -2.0 * B1, atol=1e-15)
    with pytest.raises(InvalidParameterError, match="one ratio per joint"):
        ReducedMultibody(model, [WHEELS], ratios=[(1.0,)])
    with pytest.raises(InvalidParameterError, match="appendage_joints"):
        ReducedMultibody(model, "tail")

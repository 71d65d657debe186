"""General reduced model from Pinocchio: API, joint groups and bad input.

The exactness check against the hand-derived hybrid model (1e-12, random robots) is
``tests/test_hybrid.py::test_matches_pinocchio_centroidal_map``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from reorient.errors import InvalidParameterError, SingularityError
from reorient.models.hybrid import HybridParams, HybridTailWheel, hybrid_urdf
from reorient.models.multibody import FloatingBaseDynamics, MissingJointError, ReducedMultibody

WHEELS = ("wheel_1", "wheel_2", "wheel_3", "wheel_4")


def test_from_path_and_from_model_agree(tmp_path):
    urdf = hybrid_urdf(HybridParams.default())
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
    red_i = ReducedMultibody.from_urdf(hybrid_urdf(HybridParams.default()), [*WHEELS, "tail"])
    red_c = ReducedMultibody.from_urdf(hybrid_urdf(HybridParams.default()), [WHEELS, "tail"])
    _, Bi = red_i.momentum_matrices(np.array([0.2, 0.2, 0.2, 0.2, 0.5]))
    _, Bc = red_c.momentum_matrices(np.array([0.2, 0.5]))
    assert np.allclose(Bc[:, 0], Bi[:, :4].sum(axis=1), atol=1e-16)


def test_locked_joint_is_held_at_reference():
    # locking the tail at 0.7 rad: A equals the hybrid model's at phi_T = 0.7
    p = HybridParams.default()
    model = pin.buildModelFromXML(hybrid_urdf(p), pin.JointModelFreeFlyer())
    q_ref = pin.neutral(model)
    q_ref[model.joints[model.getJointId("tail")].idx_q] = 0.7
    red = ReducedMultibody.from_model(model, [WHEELS], q_reference=q_ref)
    A, B = red.momentum_matrices(np.array([0.0]))
    A_h, B_h = HybridTailWheel(p).momentum_matrices([0.0, 0.7])
    assert np.allclose(A, A_h, atol=1e-15) and np.allclose(B[:, 0], B_h[:, 0], atol=1e-15)


def test_missing_joint_is_named():
    with pytest.raises(MissingJointError, match="'wheel_9' is invalid: must be a joint of model"):
        ReducedMultibody.from_urdf(hybrid_urdf(HybridParams.default()), ["tail", "wheel_9"])


def test_model_without_free_flyer_is_rejected():
    model = pin.buildModelFromXML(hybrid_urdf(HybridParams.default()))
    with pytest.raises(InvalidParameterError, match="free flyer"):
        ReducedMultibody.from_model(model, ["tail"])
    with pytest.raises(InvalidParameterError, match="free flyer"):
        FloatingBaseDynamics(model)


def test_bad_urdf_path_and_phi_shape():
    with pytest.raises(InvalidParameterError, match="URDF text or the path"):
        ReducedMultibody.from_urdf("/nonexistent/robot.urdf", ["tail"])
    red = ReducedMultibody.from_urdf(hybrid_urdf(HybridParams.default()), ["tail"])
    with pytest.raises(InvalidParameterError, match=r"shape \(1,\): tail"):
        red.momentum_matrices(np.zeros(2))
    with pytest.raises(SingularityError, match="pitch"):
        red.jacobian([0.0, np.pi / 2, 0.0], [0.0])

"""Models from extreme but valid parameters either work or raise (issue 26): never a NaN
matrix. Oracle: every entry of the locked inertia and of the Jacobian, checked finite, over
each length, mass and inertia of the hybrid robot scaled by 1e-300, 1e150 and 1e300."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reorient.errors import InvalidParameterError, ReorientError, SingularityError
from reorient.models.contracts import condense
from reorient.models.hybrid import HybridParams, HybridTailWheel


def test_a_length_whose_inertia_overflows_is_refused_naming_it():
    with pytest.raises(InvalidParameterError, match=r"^l_B = 1e\+300 is invalid: must be small enough"):
        HybridParams(**{**{f.name: getattr(HybridParams.default(), f.name)
                           for f in dataclasses.fields(HybridParams)}, "l_B": 1e300})


@pytest.mark.parametrize("scale", [1e-300, 1e150, 1e300])
def test_every_extreme_parameter_gives_a_finite_model_or_a_typed_error(scale):
    d = HybridParams.default()
    theta = np.array([0.1, 0.2, 0.3])
    outcomes = {"finite": 0, "typed": 0}
    for f in dataclasses.fields(d):
        value = getattr(d, f.name)
        if isinstance(value, float):
            new = scale
        elif isinstance(value, np.ndarray) and value.shape == (3, 3):
            new = value * scale
        else:
            continue
        try:
            model = HybridTailWheel(dataclasses.replace(d, **{f.name: new}))
            for phi in (np.zeros(model.n_appendages), np.full(model.n_appendages, 0.7)):
                M = model.mass_matrix(phi)
                J = model.jacobian(theta, phi)
                assert np.all(np.isfinite(M)) and np.all(np.isfinite(J)), (f.name, scale)
            outcomes["finite"] += 1
        except ReorientError:
            outcomes["typed"] += 1
    assert outcomes["finite"] and sum(outcomes.values()) == 11  # 9 numbers, 2 inertias


def test_a_singular_free_block_is_a_singularity_error():
    with pytest.raises(SingularityError, match="free block"):
        condense(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 1.0, 2.0]]), 2)
    with pytest.raises(InvalidParameterError, match=r"^k = "):
        condense(np.eye(3), 3)

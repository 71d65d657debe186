"""The Go2 quadruped (example-robot-data URDF, 12 single-joint leg groups in their URDF ranges)
rolls its body at zero angular momentum by leg motion alone (reorient.plan.spatial), checked
through the reduced model's momentum map built by Pinocchio (the numba kernel), not the
planner's CasADi kinematics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reorient.plan.spatial import FEASIBILITY_TOL, shape_change
from reorient.rotations import quat_rate, quat_to_matrix, rot_x, rotation_log


@pytest.mark.slow
def test_go2_rolls_by_its_legs() -> None:
    from tests.test_fall_any_robot import go2

    spec = go2()
    p = shape_change(spec, rot_x(np.radians(45.0)), cycles=1, amplitude=0.5, nodes=30,
                     motors=False)
    assert p.feasible, p.reason
    red = spec.reduced()
    phi = p.x[:, 4:16]
    lims = np.asarray(red.coordinate_limits)
    assert np.all(phi >= lims[:, 0] - FEASIBILITY_TOL) and np.all(phi <= lims[:, 1] + FEASIBILITY_TOL)
    assert np.all(np.abs(p.x[:, 16:]) <= np.asarray(red.rate_limits) + FEASIBILITY_TOL)
    np.testing.assert_allclose(phi[-1], phi[0], atol=1e-8)  # legs back where they started
    R = quat_to_matrix(p.x[-1, :4])
    np.testing.assert_allclose(rotation_log(R), [np.radians(45.0), 0, 0], atol=1e-6)

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        x, _ = p.sample(t)
        return quat_rate(q, red.body_rate(quat_to_matrix(q), x[0, 4:16], x[0, 16:]))

    run = solve_ivp(rhs, (0, p.duration), [1.0, 0, 0, 0], rtol=1e-10, atol=1e-12,
                    max_step=p.duration / 300)
    assert np.linalg.norm(rotation_log(quat_to_matrix(run.y[:, -1]).T @ R)) < 1e-2

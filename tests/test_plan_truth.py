"""The spatial planner tells the truth (issue 23): a closest approach is the best point found,
nearer the goal than the start, with its binding limit named."""

from __future__ import annotations

import re

import numpy as np
import pytest

from reorient.plan.spatial import shape_change
from reorient.rotations import quat_to_matrix, rot_x
from support import falling_cat

KW = dict(closed=False, nodes=12, cycles=1, amplitude=0.6)


def _tilt_deg(plan, axis=(0.0, 0.0, 1.0)) -> float:
    """Angle (deg) of the plan's final body z from ``axis``, from its quaternion."""
    z = quat_to_matrix(plan.x[-1, :4] / np.linalg.norm(plan.x[-1, :4]))[:, 2]
    return float(np.degrees(np.arccos(np.clip(z @ np.asarray(axis), -1.0, 1.0))))


@pytest.fixture(scope="module")
def fastest():
    plan = shape_change(falling_cat(), rot_x(0.4), free_yaw=True, **KW)
    assert plan.feasible
    return plan


def test_closest_approach_is_the_best_point_with_its_binding_limit(fastest) -> None:
    short = shape_change(falling_cat(), rot_x(0.4), free_yaw=True, max_duration=0.5 * fastest.duration,
                         **KW)
    assert not short.feasible
    assert any(b.startswith("max_duration") for b in short.binding), short.reason
    # it turned the body: nearer the goal than the start (0.4 rad = 22.9 deg), not motionless
    reached = _tilt_deg(short)
    assert reached > 1.0
    assert short.duration == pytest.approx(0.5 * fastest.duration, rel=1e-6)
    # the angle the reason quotes is the plan's own
    quoted = float(re.search(r", ([0-9.eE+-]+) deg from the goal", short.reason).group(1))
    assert quoted == pytest.approx(_tilt_deg(short, rot_x(0.4)[:, 2]), abs=0.01)
    assert quoted < np.degrees(0.4) - 1.0


def test_an_opposite_goal_out_of_reach_is_not_answered_by_the_motionless_start(fastest) -> None:
    # upside down in too short a time: the start (180 deg away) is a stationary point of the
    # attitude error; the closest approach must still move the body towards the goal
    short = shape_change(falling_cat(), rot_x(np.pi), free_yaw=True, max_duration=fastest.duration, **KW)
    assert not short.feasible
    assert short.duration > 0.5 * fastest.duration
    assert _tilt_deg(short) > 1.0  # turned over by more than a degree
    assert "binding: none" not in short.reason and short.binding

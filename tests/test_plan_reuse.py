"""The spatial planner's NLP is built once per robot content, goal kind and node count and
reused across calls and across separately built but equal robots (issue 23)."""

from __future__ import annotations

import dataclasses

import numpy as np

from reorient.plan.spatial import ShapeSpace, shape_change, shape_torque
from reorient.robot.spec import Link
from reorient.rotations import rot_x
from support import falling_cat


def test_equal_robots_share_one_space_by_content() -> None:
    a, b = ShapeSpace.of(falling_cat()), ShapeSpace.of(falling_cat().reduced())
    assert a is not b and a == b and hash(a) == hash(b)
    assert shape_torque(a) is shape_torque(b)  # the cached function, not a rebuilt one
    heavier = falling_cat(mass=2.5)
    assert ShapeSpace.of(heavier) != a
    # one link's inertia changed (same masses and geometry): another robot, another key
    spec = falling_cat()
    links = tuple(dataclasses.replace(k, inertia=((0.01, 0, 0), (0, 0.02, 0), (0, 0, 0.02)))
                  if k.name == "rear" else k for k in spec.links)
    assert isinstance(links[0], Link) and ShapeSpace.of(dataclasses.replace(spec, links=links)) != a


def test_a_replan_of_a_fresh_equal_robot_builds_nothing() -> None:
    kwargs = dict(closed=False, nodes=12, cycles=1, amplitude=0.6)
    first = shape_change(falling_cat(), rot_x(0.4), **kwargs)
    again = shape_change(falling_cat(), rot_x(0.4), **kwargs)  # a new RobotSpec object
    assert first.feasible and again.feasible
    assert again.stats.build_time == 0.0
    np.testing.assert_allclose(again.duration, first.duration, rtol=1e-9)
    # warm from the previous plan, from a start 1 mrad away: the first warm re-plan builds the
    # warm solver once, the next ones nothing; and they take a fraction of the iterations
    shape_change(falling_cat(), rot_x(0.4), start=rot_x(2e-3), warm_start=first, **kwargs)
    warm = shape_change(falling_cat(), rot_x(0.4), start=rot_x(1e-3), warm_start=first, **kwargs)
    assert warm.feasible and warm.stats.build_time == 0.0
    assert warm.stats.iterations <= first.stats.iterations / 4

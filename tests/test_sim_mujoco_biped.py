"""MuJoCo as an independent engine for the wheeled biped in flight (seed 003, FlightModel).

The MJCF is a planar chain in the very coordinates of :class:`FlightModel` (slides ``x0``,
``y0``, hinges ``theta0..3``), gravity on, so both engines run classical RK4 on the same ODE:
they agree to round-off.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from reorient import simulate
from reorient.control.computed_torque import FlightController
from reorient.control.quintic import Quintic
from reorient.models.biped import (
    BipedParams,
    FlightModel,
    WheelParams,
    center_of_mass,
    centroidal_momentum_map,
)
from reorient.scenarios.biped import default_motors
from reorient.sim.mujoco import PlanarChain, biped_flight_mjcf, biped_flight_rollout

DT = 1e-3
T_FINAL = 0.4
#: same ODE, same coordinates, same RK4: round-off only (measured ~1e-13)
STATE_TOL = 1e-11


def random_model(rng: np.random.Generator) -> FlightModel:
    m = rng.uniform([0.3, 0.5, 3.0], [1.5, 2.0, 10.0])
    length = rng.uniform(0.1, 0.35, 3)
    p = BipedParams(m1=m[0], m2=m[1], m3=m[2], l1=length[0], l2=length[1], l3=length[2] / 2,
                    x1c=rng.uniform(0.0, length[0]), x2c=rng.uniform(0.0, length[1]),
                    I1=m[0] * length[0] ** 2 / 12, I2=m[1] * length[1] ** 2 / 12,
                    I3=m[2] * rng.uniform(0.01, 0.05))
    r = rng.uniform(0.05, 0.15)
    wheel = WheelParams(mass=rng.uniform(0.3, 1.0), inertia=rng.uniform(0.4, 0.8) * r**2, radius=r)
    return FlightModel(p, wheel)


def random_state(rng: np.random.Generator) -> np.ndarray:
    q = np.concatenate([rng.uniform(-0.5, 0.5, 2), rng.uniform(-np.pi, np.pi, 1),
                        [rng.uniform(-1, 0), rng.uniform(0.3, 2.0), rng.uniform(-1, 1)]])
    return np.concatenate([q, rng.uniform(-2, 2, 6)])


@pytest.fixture(scope="module")
def case():
    rng = np.random.default_rng(20261213)  # the conftest seed; module scope for reuse
    return random_model(rng), random_state(rng)


def test_mass_matrix_and_bias_match_mujoco(case, rng):
    """MuJoCo's ``M`` (``mj_fullM``) and ``qfrc_bias`` are the floating-base terms, entry by
    entry: ``M6`` and ``h6 + g M6[:, y0]`` (gravity as an upward base acceleration)."""
    model, _ = case
    engine = PlanarChain(biped_flight_mjcf(model))
    for _ in range(5):
        x = random_state(rng)
        engine.set_state(x)
        mm, h = model.terms(x)
        full = np.zeros((6, 6))
        mujoco.mj_fullM(engine.model, engine.data, full)
        np.testing.assert_allclose(full, mm, rtol=0, atol=1e-14)
        np.testing.assert_allclose(engine.data.qfrc_bias, h + model.gravity * mm[:, 1], rtol=0,
                                   atol=1e-12)
        assert abs(engine.momentum() - model.momentum(x)) < 1e-14
        base = x[:2]
        np.testing.assert_allclose(engine.center_of_mass(),
                                   center_of_mass(model.params, model.wheel, x[3:6], x[2], base),
                                   rtol=0, atol=1e-15)


@pytest.fixture(scope="module")
def flights(case):
    """The flight controller tracking rest-to-rest strokes, sampled every step in both."""
    model, x0 = case
    strokes = [Quintic.rest_to_rest(T_FINAL, x0[3 + j], x0[3 + j] + a)
               for j, a in enumerate((2.0, -0.4, 0.6))]

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos, vel, acc = zip(*(s(t) for s in strokes), strict=True)
        return np.array(pos, float), np.array(vel, float), np.array(acc, float)

    ctrl = FlightController(model, reference, default_motors())
    ours = simulate(model, ctrl, x0, T_FINAL, dt=DT, control_period=DT)
    theirs = biped_flight_rollout(model, ctrl, x0, T_FINAL, dt=DT, control_period=DT)
    return ours, theirs


def test_flight_agrees_with_mujoco(flights):
    ours, theirs = flights
    np.testing.assert_array_equal(ours.t, theirs.t)
    np.testing.assert_allclose(theirs.x, ours.x, rtol=0, atol=STATE_TOL)
    np.testing.assert_allclose(theirs.u, ours.u, rtol=0, atol=1e-9)
    assert np.abs(ours.u).max() > 0.1  # the motors worked
    assert np.ptp(ours.x[:, 1]) > 0.1  # and the robot flew (it falls under gravity)


def test_mujoco_conserves_momentum_about_the_com_in_gravity(case, flights):
    model, x0 = case
    _, theirs = flights
    L0 = model.momentum(x0)
    assert abs(L0) > 0.05
    # RK4 truncation, the same in both engines (measured 4.3e-12 of L0 = 0.6)
    assert theirs.momentum_drift() < 5e-11
    np.testing.assert_allclose(theirs.momentum, L0, rtol=0, atol=5e-11)


def test_mujoco_com_follows_the_free_fall_parabola(case, flights):
    """``c(t) = c0 + v0 t - (0, g t^2 / 2)``: only gravity acts on the CoM."""
    model, x0 = case
    _, theirs = flights
    p, w = model.params, model.wheel
    amap = centroidal_momentum_map(p, w, x0[3:6], x0[2])
    v0 = amap[:2] @ x0[6:] / (p.m1 + p.m2 + p.m3 + w.mass)
    c0 = center_of_mass(p, w, x0[3:6], x0[2], x0[:2])
    t = theirs.t
    com = np.array([center_of_mass(p, w, x[3:6], x[2], x[:2]) for x in theirs.x])
    expect = c0 + np.outer(t, v0) - np.outer(0.5 * model.gravity * t**2, [0.0, 1.0])
    np.testing.assert_allclose(com, expect, rtol=0, atol=1e-10)

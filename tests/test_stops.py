"""Joint stops in the plant and in MuJoCo: the law, momentum through a slam, the static
deflection, MuJoCo's soft limit as the same stop, and nothing changed without stops.

Independent routes: the effective inertia against MuJoCo's own ``dof_invweight0``; the
static deflection against the closed form ``tau / k`` and against MuJoCo's soft limit
(``(1 - d) tau / k``, :mod:`reorient.robot.mjcf`); the slam against MuJoCo's constraint
solver on the MJCF the spec writes.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.errors import InvalidParameterError
from reorient.models.contracts import Plant
from reorient.models.hybrid import HybridParams
from reorient.models.planar import PlanarTwoBody
from reorient.models.stops import (
    STOP_DAMPING_RATIO,
    STOP_FREQUENCY,
    JointStops,
    effective_inertia,
    stop_torque,
)
from reorient.robot import builders
from reorient.robot.mjcf import STOP_IMPEDANCE
from reorient.robot.stops import joint_stops
from reorient.robot.tail2 import TwoAxisTailParams, two_axis_tail
from reorient.rotations import quat_to_matrix
from reorient.sim.core import joint_limit, simulate
from reorient.sim.loop import drive
from reorient.sim.mujoco_engine import FloatingTree

HYBRID = builders.hybrid(HybridParams.default())
LIMITED = [("hybrid", HYBRID), ("two-axis-tail", two_axis_tail(TwoAxisTailParams()))]
FREE = [("planar", builders.planar(PlanarTwoBody(5.0, 0.3, 0.8, 0.02, 0.15, 0.35))),
        ("biped", builders.biped())]
DT = 1e-3
#: tail motor stall torque of the default hybrid robot (N m)
TAU = HybridParams.default().tail_motor.torque_limit
#: MuJoCo vs Pinocchio ABA on the same RK4 schedule, before any stop acts (tests/test_builders.py)
ENGINE = 1e-10
#: momentum through a slam, relative to the momentum the run carries (adaptive integrator)
MOMENTUM = 1e-10
#: a settled stop: penetration vs its closed form (relative; the brief asks 1 %)
STATIC = 1e-6


def attitude_gap(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Angle (rad) of the rotation between two attitude histories (quaternions [w, x, y, z])."""
    rel = [quat_to_matrix(a).T @ quat_to_matrix(b) for a, b in zip(qa, qb, strict=True)]
    return Rotation.from_matrix(np.array(rel)).magnitude()


def mujoco_engine(spec, stops=True) -> FloatingTree:
    return FloatingTree(spec.to_mjcf(DT, stops=stops), spec.driven_joints)


def test_stop_law_closed_form():
    k, c, lo, hi = 200.0, 3.0, -1.0, 2.0
    q = np.array([0.0, -1.1, -1.1, -1.1, 2.05, 2.05, 2.05, -1.0, 2.0])
    q_dot = np.array([5.0, -2.0, 0.5, 10.0, 1.0, -0.2, -5.0, -9.0, 9.0])
    want = [0.0,
            k * 0.1 + c * 2.0,         # entering the lower stop: spring and damper push up
            k * 0.1 - c * 0.5,         # leaving it: the damper eases the spring
            0.0,                       # leaving fast: the damper would pull in, clipped to 0
            -(k * 0.05 + c * 1.0),     # entering the upper stop
            -(k * 0.05 - c * 0.2),
            0.0,                       # leaving the upper stop fast
            0.0, 0.0]                  # on the stop itself: not past it
    assert np.allclose(stop_torque(q, q_dot, lo, hi, k, c), want, rtol=1e-13, atol=0)


@pytest.mark.parametrize(("name", "spec"), LIMITED, ids=[c[0] for c in LIMITED])
def test_default_stops_use_mujocos_inertia_weight(name, spec):
    # m_j = 1 / (M_red^-1)_jj at phi = 0 is MuJoCo's 1 / dof_invweight0 (its own CRBA at qpos0)
    plant = spec.plant(stops=True)
    assert isinstance(plant, Plant) and callable(plant.normalize_state)
    engine = mujoco_engine(spec)
    assert [s.joint for s in plant.stops] == [j for j in spec.driven_joints
                                              if math.isfinite(spec.joint(j).lower)]
    for s in plant.stops:
        dof = engine.model.jnt_dofadr[engine.model.joint(s.joint).id]
        assert s.inertia == pytest.approx(1.0 / engine.model.dof_invweight0[dof], rel=1e-9)
        assert (s.lower, s.upper) == (spec.joint(s.joint).lower, spec.joint(s.joint).upper)
        assert s.frequency == pytest.approx(STOP_FREQUENCY, rel=1e-14)
        assert s.damping_ratio == pytest.approx(STOP_DAMPING_RATIO, rel=1e-14)
        assert tuple(engine.model.jnt_range[engine.model.joint(s.joint).id]) == (s.lower, s.upper)
    # and the reduced model's: the joint-space inertia with the body and the other joints free
    red = plant.plant.reduced
    inverse = np.linalg.inv(red.joint_inertia(np.zeros(red.n_appendages)))
    m = effective_inertia(red)
    for s in plant.stops:
        j = red.appendage_names.index(s.joint)
        assert s.inertia == m[j] == pytest.approx(1.0 / inverse[j, j], rel=1e-14)


def test_momentum_is_conserved_through_a_slam():
    # a tumbling robot swings its tail into the upper stop at 20 rad/s, no motor torque;
    # the adaptive integrator steps through the contact's onset (RK4 at 1 ms does not:
    # module docstring of reorient.models.stops)
    plant = HYBRID.plant(stops=True)
    stop = plant.stops[0]
    inner = plant.plant
    n = len(inner.joint_names)
    angles = np.zeros(n)
    angles[0] = stop.upper - 0.2
    rates = np.zeros(n)
    rates[0] = 20.0
    x0 = inner.initial_state(np.array([0.9, 0.1, -0.3, 0.2]), angles, rates,
                             h_world=np.array([0.01, -0.02, 0.03]))
    iq, iv = inner.layout.index("tail"), inner.layout.index("tail_dot")
    run = simulate(plant, lambda t, x: np.zeros(n), x0, 0.1, dt=DT, integrator="adaptive",
                   events=[joint_limit(iq, stop.lower, stop.upper, terminal=False)])
    assert run.events and run.events[0].t < 0.02
    pen = run.x[:, iq] - stop.upper
    assert pen.max() > 0.02  # a real slam: the spring took the tail's momentum
    assert run.x[-1, iv] < 0.0  # and threw it back
    h0 = np.linalg.norm(run.momentum[0])
    assert run.momentum_drift() <= MOMENTUM * h0, run.momentum_drift() / h0


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["upper", "lower"])
def test_a_held_torque_rests_at_tau_over_k(sign):
    # the motor pushes the tail into its stop from rest on it: it settles at pen = tau / k,
    # in the plant exactly and in MuJoCo at (1 - d) tau / k (the load leaking through d)
    plant = HYBRID.plant(stops=True)
    stop = plant.stops[0]
    inner = plant.plant
    n = len(inner.joint_names)
    angles = np.zeros(n)
    angles[0] = stop.upper if sign > 0 else stop.lower
    x0 = inner.initial_state(np.array([1.0, 0.0, 0.0, 0.0]), angles, np.zeros(n))
    u = np.zeros(n)
    u[0] = sign * TAU
    iq = inner.layout.index("tail")
    native = simulate(plant, lambda t, x: u, x0, 0.25, dt=DT, control_period=DT)
    mj = drive(mujoco_engine(HYBRID), lambda t, x: u, x0, 0.25, DT, DT)
    bound = stop.upper if sign > 0 else stop.lower
    want = TAU / stop.stiffness
    assert abs(sign * (native.x[-1, iq] - bound) - want) <= STATIC * want
    assert abs(sign * (mj.x[-1, iq] - bound) - (1.0 - STOP_IMPEDANCE) * want) <= STATIC * want
    assert np.abs(native.x[-1, inner.layout.slice("rates")]).max() < 1e-6


def test_custom_stops_are_copied_to_mujoco():
    # a softer, underdamped stop given to the writer as the plant's JointStops
    plant = joint_stops(HYBRID, frequency=2 * math.pi * 20.0, damping_ratio=0.7)
    s = plant.stops[0]
    assert s.frequency == pytest.approx(2 * math.pi * 20.0) and s.damping_ratio == pytest.approx(0.7)
    engine = FloatingTree(HYBRID.to_mjcf(DT, stops=plant), HYBRID.driven_joints)
    inner = plant.plant
    n = len(inner.joint_names)
    angles = np.zeros(n)
    angles[0] = s.upper
    x0 = inner.initial_state(np.array([1.0, 0.0, 0.0, 0.0]), angles, np.zeros(n))
    u = np.zeros(n)
    u[0] = TAU
    iq = inner.layout.index("tail")
    mj = drive(engine, lambda t, x: u, x0, 0.6, DT, DT)
    want = (1.0 - STOP_IMPEDANCE) * TAU / s.stiffness
    assert abs(mj.x[-1, iq] - s.upper - want) <= STATIC * want


def _slam_inputs(plant):
    """The slam's torques (the tail at stall, the wheels torqued) and its initial state."""
    inner = plant.plant
    n = len(inner.joint_names)
    rng = np.random.default_rng(7)
    wheel_amp = 0.02 * rng.uniform(-1.0, 1.0, n - 1)

    def torque(t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([[TAU], wheel_amp * np.sin(30.0 * t)])

    x0 = inner.initial_state(np.array([0.9, 0.1, -0.3, 0.2]), np.zeros(n), np.zeros(n),
                             h_world=np.array([0.01, -0.02, 0.03]))
    return torque, x0


@pytest.fixture(scope="module")
def slam():
    """The hybrid robot tumbling, the tail motor at stall from 0 rad (it hits the upper stop
    at ~27 rad/s after ~0.14 s and is held there), the wheels torqued: plant and MuJoCo."""
    plant = HYBRID.plant(stops=True)
    inner = plant.plant
    torque, x0 = _slam_inputs(plant)
    stop = plant.stops[0]
    events = [joint_limit(inner.layout.index("tail"), stop.lower, stop.upper, terminal=False)]
    native = simulate(plant, torque, x0, 0.4, dt=DT, control_period=DT, events=events)
    mj = drive(mujoco_engine(HYBRID), torque, x0, 0.4, DT, DT, events)
    return plant, native, mj


def test_mujoco_hits_the_stop_when_the_plant_does(slam):
    _, native, mj = slam
    assert len(native.events) >= 1 and len(mj.events) == len(native.events)
    assert abs(native.events[0].t - mj.events[0].t) <= 1e-9


def test_steps_cut_at_contact_follow_the_adaptive_oracle_through_the_slam(slam):
    """Our RK4 cuts its steps where the stop's contact changes (models/stops.py, "Steps cut at
    contact"); scipy's DOP853 with error control (1e-11), no cuts, is the oracle. The tail's
    way out of its stop (the second crossing) is within 1e-4 s of it (measured 2.8e-5 s) and
    the tail angle within 1e-4 rad (5.4e-5): an uncut fixed step, ours before and MuJoCo's,
    put the crossing 8.6 ms early. MuJoCo converges to the same motion as its own step
    shrinks: its gap at DT / 16 is under a tenth of that at DT (0.0093 -> 5.6e-4 rad)."""
    plant, native, mj = slam
    inner, stop = plant.plant, plant.stops[0]
    iq = inner.layout.index("tail")
    torque, x0 = _slam_inputs(plant)
    events = [joint_limit(iq, stop.lower, stop.upper, terminal=False)]
    oracle = simulate(JointStopsUncut(plant), torque, x0, 0.4, dt=DT, control_period=DT,
                      events=events, integrator="adaptive")
    assert len(oracle.events) == len(native.events) >= 2
    for a, b in zip(native.events, oracle.events, strict=True):
        assert abs(a.t - b.t) <= 1e-4
    assert np.abs(native.x[:, iq] - oracle.x[:, iq]).max() <= 1e-4
    assert attitude_gap(native.x[:, :4], oracle.x[:, :4]).max() <= 2e-4
    hit = int(np.searchsorted(native.t, native.events[0].t))
    scale = np.maximum(1.0, np.abs(native.x).max(axis=0))
    assert np.all(np.abs(mj.x[:hit] - native.x[:hit]) <= ENGINE * scale)  # before the stop
    coarse = np.abs(mj.x[:, iq] - oracle.x[:, iq]).max()
    fine_engine = FloatingTree(HYBRID.to_mjcf(DT / 16, stops=True), HYBRID.driven_joints)
    fine = drive(fine_engine, torque, x0, 0.4, DT / 16, DT, events).x[::16]
    assert np.abs(fine[:, iq] - oracle.x[:, iq]).max() < 0.1 * coarse


class JointStopsUncut:
    """A plant with stops seen through its plain law only (no ``contact_modes``): what an
    engine integrates without cutting its steps."""

    def __init__(self, stops: Plant) -> None:
        self._stops = stops
        self.state_names, self.input_names = stops.state_names, stops.input_names
        self.normalize_state = stops.normalize_state

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self._stops.forward_dynamics(x, u)

    def momentum(self, x: np.ndarray) -> np.ndarray:
        return self._stops.momentum(x)



@pytest.mark.parametrize(("name", "spec"), LIMITED, ids=[c[0] for c in LIMITED])
def test_inside_the_limits_nothing_changes(name, spec, rng):
    plant, stops = spec.plant(), spec.plant(stops=True)
    n = len(plant.joint_names)
    lo = np.array([spec.joint(j).lower for j in plant.joint_names])
    hi = np.array([spec.joint(j).upper for j in plant.joint_names])
    for _ in range(20):
        angles = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0))
        x = plant.initial_state(rng.normal(size=4), angles, rng.normal(size=n) * 5,
                                h_world=rng.normal(size=3) * 0.05)
        u = rng.normal(size=n)
        assert np.array_equal(stops.forward_dynamics(x, u), plant.forward_dynamics(x, u))
        assert np.array_equal(stops.momentum(x), plant.momentum(x))
        assert not stops.stop_torques(x).any()
    # MuJoCo: with the limits written but never reached the run is the run without them
    x0 = plant.initial_state(np.array([0.9, 0.1, -0.3, 0.2]), np.zeros(n), rng.uniform(-1, 1, n))

    def torque(t: float, x: np.ndarray) -> np.ndarray:
        return 0.05 * np.sin(5.0 * t) * np.ones(n)

    a = drive(mujoco_engine(spec, stops=False), torque, x0, 0.2, DT, DT)
    b = drive(mujoco_engine(spec), torque, x0, 0.2, DT, DT)
    assert np.array_equal(a.x, b.x)


def test_the_default_mjcf_is_unchanged():
    for _, spec in LIMITED + FREE:
        text = spec.to_mjcf()
        assert text == spec.to_mjcf(stops=False) and "range=" not in text
    for _, spec in FREE:  # continuous joints only: no stops anywhere
        assert spec.to_mjcf(stops=True) == spec.to_mjcf()
        assert spec.plant(stops=True).stops == ()


def test_bad_stops_are_refused():
    plant = HYBRID.plant()
    with pytest.raises(InvalidParameterError, match="lower < upper"):
        JointStops(plant, {"tail": (1.0, 1.0)})
    with pytest.raises(InvalidParameterError, match="a joint of the plant"):
        JointStops(plant, {"elbow": (-1.0, 1.0)})
    with pytest.raises(InvalidParameterError, match="joints with limits"):
        JointStops(plant, {"tail": (-1.0, 1.0)}, stiffness={"wheel_1": 10.0})
    with pytest.raises(InvalidParameterError, match="frequency"):
        JointStops(plant, {"tail": (-1.0, 1.0)}, frequency=0.0)
    with pytest.raises(InvalidParameterError, match="ReducedModel"):
        JointStops(object(), {"tail": (-1.0, 1.0)})  # type: ignore[arg-type]
    # a 50 Hz stop (omega_n = 314 rad/s) takes no step over STOP_STEP_LIMIT / omega_n = 6.4 ms
    with pytest.raises(InvalidParameterError, match=r"dt = 0.007 is invalid: must be <= 0.00637 s "
                       r"for the stop of joint 'tail'"):
        HYBRID.to_mjcf(7e-3, stops=True)
    with pytest.raises(InvalidParameterError, match="dampratio"):
        HYBRID.to_mjcf(stops=JointStops(plant, {"tail": (-1.0, 1.0)}, damping_ratio=0.0))
    # an explicit stiffness keeps the reference inertia, so the writer can still match it
    stiff = JointStops(plant, {"tail": (-1.0, 1.0)}, stiffness=50.0)
    assert stiff.stops[0].stiffness == 50.0
    assert stiff.stops[0].frequency == pytest.approx(math.sqrt(50.0 / stiff.stops[0].inertia))
    model = mujoco.MjModel.from_xml_string(HYBRID.to_mjcf(stops=stiff))
    assert tuple(model.jnt_range[model.joint("tail").id]) == (-1.0, 1.0)

"""A motor's rotor and joint stops on the planar body + appendage.

Oracles independent of :mod:`reorient.models.planar`: a sympy Lagrangian of three bodies (body,
appendage, rotor spinning at ``theta_dot + G q_dot``) from raw positions, the angular momentum
summed body by body from positions and velocities, and a quadrature of that momentum's
zero-momentum connection along the simulated path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from reorient import InvalidParameterError, simulate
from reorient.analysis.holonomy import body_rotation
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor

_th, _q, _wb, _wq, _ab, _aq, _tau = sp.symbols("theta q wb wq ab aq tau", real=True)
_m0, _I0, _m1, _I1, _r, _l, _J, _G = sp.symbols("m0 I0 m1 I1 r l J G", positive=True)


def _three_body_eom() -> tuple[sp.Matrix, sp.Matrix]:
    """(M, rhs) of body + appendage + rotor: ``I0`` counts the rotor locked, so the rotor adds
    its spin energy ``J ((th' + G q')^2 - th'^2) / 2``; the motor's output torque ``tau`` does
    the virtual work ``tau dq`` (``tau_m G dq`` on the rotor's relative angle ``G q``)."""
    t = sp.symbols("t")
    th, q = sp.Function("th")(t), sp.Function("qq")(t)
    d = sp.Matrix([_r * sp.cos(th) + _l * sp.cos(th + q), _r * sp.sin(th) + _l * sp.sin(th + q)])
    pb = -_m1 / (_m0 + _m1) * d
    pt = pb + d
    vb, vt = pb.diff(t), pt.diff(t)
    wb, wq = th.diff(t), q.diff(t)
    T = (_m0 * vb.dot(vb) + _m1 * vt.dot(vt)) / 2 + (_I0 - _J) * wb**2 / 2 \
        + _I1 * (wb + wq) ** 2 / 2 + _J * (wb + _G * wq) ** 2 / 2
    eqs = [sp.diff(sp.diff(T, c.diff(t)), t) - sp.diff(T, c) - f for c, f in ((th, 0), (q, _tau))]
    eqs = [e.subs({th.diff(t, 2): _ab, q.diff(t, 2): _aq}).subs({wb: _wb, wq: _wq})
           .subs({th: _th, q: _q}) for e in eqs]
    M = sp.Matrix([[sp.diff(e, a) for a in (_ab, _aq)] for e in eqs])
    return M, -sp.Matrix([e.subs({_ab: 0, _aq: 0}) for e in eqs])


_M_SYM, _RHS_SYM = _three_body_eom()
_ARGS = (_m0, _I0, _m1, _I1, _r, _l, _J, _G, _th, _q, _wb, _wq, _tau)
_M_NUM = sp.lambdify(_ARGS, _M_SYM, "numpy")
_RHS_NUM = sp.lambdify(_ARGS, _RHS_SYM, "numpy")


def three_body_momentum(m: PlanarTwoBody, x: np.ndarray) -> float:
    """Angular momentum about the system CoM, summed body by body from raw kinematics."""
    th, q, wb, wq = x
    e_b, e_t = np.array([math.cos(th), math.sin(th)]), np.array([math.cos(th + q), math.sin(th + q)])
    de_b, de_t = wb * np.array([-e_b[1], e_b[0]]), (wb + wq) * np.array([-e_t[1], e_t[0]])
    d = m.hinge_offset * e_b + m.appendage_length * e_t
    dd = m.hinge_offset * de_b + m.appendage_length * de_t
    f = m.appendage_mass / m.total_mass
    pb, vb, pt, vt = -f * d, -f * dd, (1 - f) * d, (1 - f) * dd

    def cross(a: np.ndarray, b: np.ndarray) -> float:
        return float(a[0] * b[1] - a[1] * b[0])

    J, G = m.rotor_inertia, m.rotor_ratio
    return (m.body_mass * cross(pb, vb) + m.appendage_mass * cross(pt, vt)
            + (m.body_inertia - J) * wb + m.appendage_inertia * (wb + wq) + J * (wb + G * wq))


def lizard(rotor: float = 4e-7, **kw: object) -> PlanarTwoBody:
    """A 1.5 kg lizard-like body with a 0.12 kg, 0.2 m tail and a 36:1 geared rotor."""
    fields: dict[str, object] = {"rotor_inertia": rotor, "rotor_ratio": 36.0, **kw}
    return PlanarTwoBody(1.5, 0.004, 0.12, 2e-5, 0.06, 0.2, **fields)  # type: ignore[arg-type]


def test_rotorless_model_is_unchanged_to_the_bit(rng: np.random.Generator) -> None:
    a = PlanarTwoBody(2.0, 0.02, 0.2, 1e-4, 0.1, 0.25)
    b = PlanarTwoBody(2.0, 0.02, 0.2, 1e-4, 0.1, 0.25, rotor_inertia=0.0, rotor_ratio=50.0)
    x = rng.normal(size=(20, 4))
    assert np.array_equal(a.forward_dynamics(x, 0.3), b.forward_dynamics(x, 0.3))
    assert np.array_equal(a.momentum(x), b.momentum(x))
    assert a.with_rotor(Motor(1.0, 100.0, 30.0)) == a  # a rotorless motor adds nothing


def test_rotor_dynamics_match_a_three_body_lagrangian(rng: np.random.Generator) -> None:
    for _ in range(6):
        m = PlanarTwoBody(rng.uniform(1, 5), rng.uniform(0.01, 0.1), rng.uniform(0.05, 0.5),
                          rng.uniform(0, 1e-3), rng.uniform(0, 0.2), rng.uniform(0.05, 0.4),
                          rotor_inertia=rng.uniform(1e-7, 1e-5), rotor_ratio=rng.uniform(5, 100))
        x, tau = rng.normal(size=4) * [1, 2, 3, 5], rng.normal()
        args = (m.body_mass, m.body_inertia, m.appendage_mass, m.appendage_inertia, m.hinge_offset,
                m.appendage_length, m.rotor_inertia, m.rotor_ratio, *x, tau)
        M = np.array(_M_NUM(*args), dtype=float)
        np.testing.assert_allclose(m.mass_matrix(x[1]), M, rtol=1e-12)
        acc = np.linalg.solve(M, np.array(_RHS_NUM(*args), dtype=float).ravel())
        np.testing.assert_allclose(m.forward_dynamics(x, tau)[2:], acc, rtol=1e-9, atol=1e-9)
        assert float(m.momentum(x)) == pytest.approx(three_body_momentum(m, x), rel=1e-12)


def test_simulated_stroke_turns_the_body_as_the_three_body_momentum_integral() -> None:
    """Issue 22: with a rotor, the body rotation of a simulated stroke equals an independent
    body + tail + rotor momentum integral to 1e-9 rad."""
    m = lizard()
    traj = simulate(m, lambda t, x: 0.3 * math.cos(math.pi * t / 0.3), [0, 0, 0, 0], 0.3,
                    dt=1e-4)
    q_end = float(traj.x[-1, 1])
    assert abs(q_end) > 1.0  # a real stroke

    def connection(q: float) -> float:
        # at zero momentum th' = -H_q / H_th, both read off the raw-kinematics momentum sum
        h_th = three_body_momentum(m, np.array([0.0, q, 1.0, 0.0]))
        h_q = three_body_momentum(m, np.array([0.0, q, 0.0, 1.0]))
        return -h_q / h_th

    integral = quad(connection, 0.0, q_end, epsabs=1e-13, epsrel=1e-13)[0]
    assert float(traj.x[-1, 0]) == pytest.approx(integral, abs=1e-9)
    assert float(body_rotation(m, 0.0, q_end)) == pytest.approx(integral, abs=1e-12)
    assert np.max(np.abs([three_body_momentum(m, x) for x in traj.x])) < 1e-12
    # the rotor's momentum G J_r q_dot turns the body further for the same stroke (0.3 % here:
    # its first-order effect is on the joint's inertia, G^2 J_r = 12 % of d11, not the kinematics)
    rotorless = float(body_rotation(lizard(rotor=0.0), 0.0, q_end))
    assert abs(integral) > abs(rotorless) + 1e-3
    assert lizard().m11 > 1.1 * lizard().d11


def test_stop_holds_the_tail_and_keeps_the_momentum() -> None:
    m = lizard(limits=(-math.pi / 2, math.pi / 2))
    traj = simulate(m, lambda t, x: -0.05, [0, 0, 0, 0], 0.4, dt=1e-4, integrator="adaptive")
    q = traj.x[:, 1]
    assert q.min() > -math.pi / 2 - math.radians(3)  # the stop holds (within its compliance)
    assert q.min() < -math.pi / 2  # and is reached
    free = simulate(lizard(), lambda t, x: -0.05, [0, 0, 0, 0], 0.4, dt=1e-4)
    assert free.x[:, 1].min() < -math.pi / 2 - 0.2  # without stops it sweeps on
    assert np.max(np.abs([three_body_momentum(m, x) for x in traj.x])) < 1e-10


@pytest.mark.parametrize(("field", "value"), [("limits", (1.0, -1.0)), ("limits", (0.0,)),
                                              ("limits", "ab"), ("rotor_inertia", -1.0),
                                              ("rotor_ratio", 0.0), ("limits", (math.nan, 1.0))])
def test_bad_rotor_and_limits_are_named(field: str, value: object) -> None:
    with pytest.raises(InvalidParameterError, match=rf"^{field}"):
        lizard(**{field: value})


def _connection_integral(m: PlanarTwoBody, q0: float, q1: float) -> float:
    def connection(q: float) -> float:
        h_th = three_body_momentum(m, np.array([0.0, q, 1.0, 0.0]))
        h_q = three_body_momentum(m, np.array([0.0, q, 0.0, 1.0]))
        return -h_q / h_th

    return quad(connection, q0, q1, epsabs=1e-13, epsrel=1e-13)[0]


def test_a_task_the_stops_make_impossible_names_the_best_reachable_rotation() -> None:
    from reorient.errors import InfeasibleError
    from reorient.scenarios.planar import PlanarOptions, reachable_rotation, run_planar

    m = lizard(rotor=0.0, limits=(-math.pi / 2, math.pi / 2))
    motor = Motor.from_datasheet(7.4, 1.1, 0.008, 36.0, max_current=6.0)
    best, q_best, span = reachable_rotation(m, 0.0, math.radians(60))
    # the body turns against the tail: the best stroke runs to the lower stop
    assert q_best == pytest.approx(-math.pi / 2, abs=1e-9)
    assert best == pytest.approx(_connection_integral(m, 0.0, -math.pi / 2), abs=1e-10)
    assert span == pytest.approx(_connection_integral(m, math.pi / 2, -math.pi / 2), abs=1e-10)
    with pytest.raises(InfeasibleError, match=rf"impossible within the tail's stops .* best reachable "
                       rf"from q0 = 0 deg is {math.degrees(best):.4g} deg"):
        run_planar(PlanarOptions(m, motor, math.radians(60), 0.3))
    # a reachable task stays inside the stops and the plant's stop never acts
    run = run_planar(PlanarOptions(m, motor, math.radians(30), 0.3))
    assert -math.pi / 2 <= run.trajectory.x[:, 1].min() and run.trajectory.x[:, 1].max() <= 1e-9
    assert abs(run.final_error) < math.radians(0.5)


def test_stops_agree_with_mujoco_soft_limits() -> None:
    from reorient.sim.mujoco import planar_rollout

    m = lizard(rotor=0.0, limits=(-math.pi / 2, math.pi / 2))
    traj = simulate(m, lambda t, x: -0.05, [0, 0, 0, 0], 0.4, dt=1e-3, control_period=1e-3)
    _, x = planar_rollout(m, lambda t, x: -0.05, np.zeros(4), 0.4, 1e-3)
    assert traj.x[:, 1].min() < -math.pi / 2  # the stop is hit
    # the same stop law (MuJoCo's soft limit, reorient.robot.mjcf): angles to 1e-5 rad, rates to
    # 2e-4 rad/s (measured 1.4e-6 rad and 1.0e-4 rad/s: the law's kink meets both steppers)
    np.testing.assert_allclose(x[:, :2], traj.x[:, :2], atol=1e-5)
    np.testing.assert_allclose(x[:, 2:], traj.x[:, 2:], atol=2e-4)


def test_stops_in_a_scenario_file_are_checked_by_key() -> None:
    from reorient.scenarios.files import ScenarioFileError, loads

    base = ('name = "t"\n[robot]\nbuilder = "planar"\n[robot.tail]\nlimits_deg = {lim}\n'
            '[task]\nscenario = "planar"\nrotation_deg = 10\nduration = 0.3\n{extra}')
    assert loads(base.format(lim="[-90, 90]", extra="")).options.model.limits == \
        pytest.approx((-math.pi / 2, math.pi / 2))
    with pytest.raises(ScenarioFileError, match=r"robot\.tail\.limits_deg: must be finite, lower < upper"):
        loads(base.format(lim="[90, -90]", extra=""))
    with pytest.raises(ScenarioFileError, match=r"task\.q0_deg: must be within the tail's stops"):
        loads(base.format(lim="[-90, 90]", extra="q0_deg = 120\n"))


def test_the_rotor_is_a_real_body_in_pinocchio_and_mujoco() -> None:
    """The planar spec draws the rotor as its own link, a <mimic> follower of q (multiplier G):
    Pinocchio's reduced model of it is the planar model's M(q), and MuJoCo (the rotor a body on a
    joint equality, never armature) follows our plant."""
    from reorient.robot import builders
    from reorient.sim.mujoco import planar_rollout

    m = lizard(rotor=1e-6)
    spec = builders.planar(m)
    assert "rotor" in [link.name for link in spec.links] and spec.plant_joints == ("q",)
    for q in (0.0, 0.3, 2.0):
        A, B = spec.reduced().momentum_matrices(np.array([q]))
        np.testing.assert_allclose([A[2, 2], B[2, 0]], m.mass_matrix(q)[0], rtol=1e-12)
    law = lambda t, x: 0.3 * math.cos(math.pi * t / 0.3)  # noqa: E731
    traj = simulate(m, law, [0, 0, 0, 0], 0.3, dt=1e-3, control_period=1e-3)
    _, x = planar_rollout(m, law, np.zeros(4), 0.3, 1e-3)
    assert abs(traj.x[-1, 0]) > 0.5  # a real turn
    # measured 8.0e-10 rad (MuJoCo's equality holds the rotor on G q to its 1e-4 leak)
    np.testing.assert_allclose(x[:, :2], traj.x[:, :2], atol=1e-8)
    rotorless = simulate(lizard(rotor=0.0), law, [0, 0, 0, 0], 0.3, dt=1e-3, control_period=1e-3)
    assert np.max(np.abs(rotorless.x[:, 0] - traj.x[:, 0])) > 1e-2  # the rotor matters here


def test_a_planar_run_with_a_rotor_is_checked_in_mujoco() -> None:
    from reorient.scenarios.planar import PlanarOptions, run_planar

    motor = Motor.from_datasheet(7.4, 1.1, 0.008, 36.0, max_current=6.0, rotor_inertia=1e-6)
    run = run_planar(PlanarOptions(lizard(rotor=0.0), motor, math.radians(30), 0.3, validate=True))
    assert run.options.model.rotor_inertia == 1e-6  # the plant carries the motor's rotor
    assert run.mujoco_difference is not None and run.mujoco_difference < 1e-7

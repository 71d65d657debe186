"""Guard for the compiled QP assembly (``qp._assemble``): a plain-numpy reference twin.

The twin rebuilds one control step's QP from the documented math of
:mod:`reorient.control.qp` and the model's public numpy methods only
(:meth:`HybridTailWheel.momentum_matrices`, :meth:`~HybridTailWheel.jacobian`,
:meth:`~HybridTailWheel.joint_inertia`, :meth:`Motor.torque_bounds`), never the compiled
helpers (fitted mass table, ``_terms``, ``torque_band``):

* cost ``1/2 ||W^(1/2) (J u + c - theta_dot_ref)||^2 + 1/2 lambda ||u - u_prev||^2``, so
  ``H = J^T W J + lambda I`` and ``f = J^T W (c - theta_dot_ref) - lambda u_prev`` with
  ``J = -(A Q)^-1 B`` and ``c = (A Q)^-1 h^B`` (seed 000, eqs. 12-13);
* constraints, each as its own half-plane ``a . u <= b``: rate limits ``|u_i| <= u_max_i``
  (zero for a joint that is not actuated), the tail stops one period ahead
  ``lo <= phi_T + T u_T <= hi``, the braking bound ``|u_T| <= sqrt(2 alpha_b d)`` toward the
  stop being approached (``alpha_b = BRAKING_FRACTION tau_max / M_red[T, T]``), and the torque
  band ``tau = M_red (u - phi_dot) / T`` within the motors' bands at the current speed (four
  wheel motors on the coupled wheel coordinate).

The compiled rows merge parallel half-planes (rate limit, look-ahead and braking of the tail
are one row) and scale every row to a unit normal, so the comparison is of half-planes: for
every direction, the tightest bound of either side must agree. A second, independent check
identifies the QP objective with the cost evaluated through the model's Euler rates
(:meth:`HybridTailWheel.euler_rates`, world-frame momentum), which also covers the twin's
own ``c``.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from reorient.control import qp as qp_module
from reorient.control.qp import ReorientationQP, reference_rate
from reorient.models.hybrid import N_WHEELS, HybridParams, HybridTailWheel
from reorient.motor import Motor
from reorient.rotations import euler_to_matrix
from support import physical_moments

#: relative agreement of the compiled assembly with the twin (the fitted mass table is exact
#: to ~1e-13; the twin solves with LAPACK)
TWIN_RTOL = 1e-10
#: two unit normals closer than this are one direction (parallel half-planes merge)
SAME_DIRECTION = 1e-12

ACTUATED = ((True, True), (True, False), (False, True))
WEIGHTS = (qp_module.DEFAULT_WEIGHTS, (1.0, 1.0, 1.0), (0.0, 1.0, 1.0), (0.3, 2.0, 0.5))
#: (regularization, horizon, rate_limits, stop_tolerance) cycled over the configurations
SETTINGS = ((qp_module.DEFAULT_REGULARIZATION, qp_module.DEFAULT_HORIZON, None,
             qp_module.DEFAULT_STOP_TOLERANCE),
            (1e-3, 5e-3, (150.0, 8.0), 1e-3),
            (0.1, 1e-3, None, 0.0))


@dataclass(frozen=True)
class _Config:
    """The constructor arguments of :class:`ReorientationQP` (what the twin is built from)."""

    weights: tuple[float, float, float]
    regularization: float
    horizon: float
    rate_limits: tuple[float, float] | None
    stop_tolerance: float
    actuated: tuple[bool, bool]


def _random_params(rng: np.random.Generator) -> HybridParams:
    """A physically valid hybrid robot with anisotropic parts, random stops and motors
    (current-limited, so the torque band has both its flat and its sloped parts)."""
    Rb = Rotation.random(random_state=rng).as_matrix()
    return HybridParams(
        body_mass=rng.uniform(0.5, 3.0), body_inertia=Rb @ np.diag(physical_moments(rng, 5e-3, 5e-2)) @ Rb.T,
        tail_mass=rng.uniform(0.05, 0.5), wheel_mass=rng.uniform(0.02, 0.2),
        wheel_inertia=physical_moments(rng, 1e-5, 3e-4), l_B=rng.uniform(0, 0.2), l_T=rng.uniform(0.1, 0.4),
        a=rng.uniform(-0.2, 0.2), b=rng.uniform(-0.2, 0.2), c=rng.uniform(-0.05, 0.05),
        d=rng.uniform(-0.1, 0.1), tail_inertia=np.diag(physical_moments(rng, 0.0, 1e-3)),
        tail_limits=(-rng.uniform(0.5, 2.5), rng.uniform(0.5, 2.5)),
        tail_motor=Motor(rng.uniform(0.01, 0.1), rng.uniform(200, 2000), rng.uniform(5, 50),
                         rng.uniform(0.3, 1.0)),
        wheel_motor=Motor.from_output(rng.uniform(0.02, 0.3), rng.uniform(200, 1000),
                                      rng.uniform(0.3, 1.0)))


def _cases(rng: np.random.Generator) -> list[tuple[HybridTailWheel, _Config]]:
    """Every actuated configuration with every weight vector on three robots."""
    cases = []
    for model in [HybridTailWheel(HybridParams.default())] + [HybridTailWheel(_random_params(rng))
                                                              for _ in range(2)]:
        for i, (actuated, weights) in enumerate(itertools.product(ACTUATED, WEIGHTS)):
            cases.append((model, _Config(weights, *SETTINGS[i % len(SETTINGS)], actuated)))
    return cases


def _random_state(rng: np.random.Generator, model: HybridTailWheel, cfg: _Config
                  ) -> tuple[np.ndarray, ...]:
    """``(theta, phi, phi_dot, theta_dot_ref, h_body, u_prev)``: pitch away from gimbal lock,
    the tail inside, near or just past (within the tolerance) a stop, rates up to beyond the
    no-load speeds, momentum, a previous command near or far from the current rates."""
    p = model.params
    lo, hi = p.tail_limits
    tol = cfg.stop_tolerance
    theta = rng.uniform([-np.pi, -1.3, -np.pi], [np.pi, 1.3, np.pi])
    phi_t = rng.choice([rng.uniform(lo, hi), hi - rng.uniform(0, 0.02), lo + rng.uniform(0, 0.02),
                        hi + rng.uniform(0, tol), lo - rng.uniform(0, tol)])
    phi = np.array([rng.uniform(-100, 100), phi_t])
    speeds = np.array([p.wheel_motor.output_no_load_speed, p.tail_motor.output_no_load_speed])
    phi_dot = rng.uniform(-1.2, 1.2, 2) * speeds * rng.choice([0.02, 1.0])
    ref = reference_rate(theta, rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3),
                         rng.uniform(0, 20, 3))
    h_body = rng.normal(size=3) * rng.choice([0.0, 0.01, 0.1])
    u_prev = (phi_dot + rng.normal(size=2) * speeds * 0.05 if rng.uniform() < 0.5
              else rng.uniform(-1, 1, 2) * speeds)
    return theta, phi, phi_dot, ref, h_body, u_prev


def _twin(model: HybridTailWheel, cfg: _Config, theta, phi, phi_dot, ref, h_body, u_prev,
          relax_torque: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """``(H, f, scale_f, planes)`` of one step from the module docstring's math.

    ``planes`` lists ``(label, a, b, s)``: the half-plane ``a . u <= b`` of constraint kind
    ``label``, with ``s`` the magnitude of the terms summed into ``b`` (its rounding scale);
    ``scale_f`` is that of ``f``.
    """
    p = model.params
    A, _ = model.momentum_matrices(phi)
    J = model.jacobian(theta, phi)  # -(A Q)^-1 B
    c = np.linalg.solve(A @ model.euler_rate_map(theta), h_body)  # (A Q)^-1 h^B
    W = np.diag(cfg.weights)
    lam, T = cfg.regularization, cfg.horizon
    # gradient of 1/2 |W^1/2 (J u + c - ref)|^2 + 1/2 lam |u - u_prev|^2 is H u + f
    H = J.T @ W @ J + lam * np.eye(2)
    f = J.T @ W @ (c - ref) - lam * u_prev
    scale_f = np.abs(J).T @ W @ (np.abs(c) + np.abs(ref)) + lam * np.abs(u_prev)
    motors = (p.wheel_motor, p.tail_motor)
    planes: list[tuple[str, np.ndarray, float, float]] = []

    def two_sided(label: str, a: np.ndarray, lo: float, hi: float, s: float) -> None:
        planes.extend([(label, a, hi, s), (label, -a, -lo, s)])

    # rate limits |u_i| <= u_max_i: the motors' no-load speeds by default, 0 if not actuated
    limits = cfg.rate_limits or tuple(m.output_no_load_speed for m in motors)
    for k, e in enumerate(np.eye(2)):
        u_max = limits[k] if cfg.actuated[k] else 0.0
        two_sided("rate", e, -u_max, u_max, u_max)
    # tail stops one period ahead: lo <= phi_T + T u_T <= hi
    lo, hi = p.tail_limits
    e_t = np.array([0.0, 1.0])
    two_sided("stop", T * e_t, lo - phi[1], hi - phi[1], abs(phi[1]) + max(-lo, hi))
    # braking before the stop approached: |u_T| <= sqrt(2 alpha_b d), d = distance to it
    M_red = model.joint_inertia(phi)
    alpha_b = qp_module.BRAKING_FRACTION * p.tail_motor.torque_limit / M_red[1, 1]
    for a, d in ((e_t, hi - phi[1]), (-e_t, phi[1] - lo)):
        v = np.sqrt(2.0 * alpha_b * max(d, 0.0))
        planes.append(("brake", a, v, v))
    # a tail whose bounds leave no rate (past a stop, held, or beyond one period at its rate
    # limit) is held at the bound nearest the inside: the upper one past the lower stop
    tail = [(lab, a @ e_t, b) for lab, a, b, _ in planes if lab != "torque" and a[0] == 0.0]
    ub = min(b / a for _, a, b in tail if a > 0)
    lb = max(b / a for _, a, b in tail if a < 0)
    if ub < lb:
        v = lb if phi[1] > hi else ub
        planes = [x for x in planes if not (x[0] != "torque" and x[1][0] == 0.0)]
        two_sided("stop", e_t, v, v, abs(v))
    # torque band: tau = M_red (u - phi_dot) / T within the motors' bands at phi_dot
    if not relax_torque:
        for k, count in enumerate((N_WHEELS, 1)):  # one motor per wheel on the wheel coordinate
            t_lo, t_hi = (count * float(b) for b in motors[k].torque_bounds(phi_dot[k]))
            a = M_red[k] / T
            offset = float(a @ phi_dot)
            two_sided("torque", a, t_lo + offset, t_hi + offset,
                      max(-t_lo, t_hi, 0.0) + float(np.abs(a) @ np.abs(phi_dot)))
    return H, f, scale_f, planes


def _directions(planes: list) -> list[tuple[str, np.ndarray, float, float]]:
    """Half-planes scaled to unit normals, parallel ones merged into the tightest:
    ``(label of the tightest, unit normal, bound, rounding scale)``; infinite bounds dropped."""
    out: list[tuple[str, np.ndarray, float, float]] = []
    for label, a, b, s in planes:
        if b == np.inf:
            continue
        n = float(np.linalg.norm(a))
        item = (label, np.asarray(a) / n, b / n, s / n)
        same = [i for i, o in enumerate(out) if np.abs(o[1] - item[1]).max() < SAME_DIRECTION]
        if not same:
            out.append(item)
        elif item[2] < out[same[0]][2]:
            out[same[0]] = item
    return out


def _compiled_planes(qp: ReorientationQP, args: tuple, relax_torque: bool) -> tuple:
    """``(H, f, planes)`` of the compiled step: :meth:`ReorientationQP.matrices` (``G u <= g``,
    infinite bounds dropped)."""
    M = qp.matrices(*args, relax_torque=relax_torque)
    return M.H, M.f, [("", a, b, 0.0) for a, b in zip(M.G, M.g, strict=True)]


def _assert_same_halfplanes(twin: list, compiled: list) -> list[str]:
    """Both sides bound ``u`` by the same half-planes; returns the twin's winning labels."""
    t, c = _directions(twin), _directions(compiled)
    assert len(t) == len(c), ([(x[0], x[1]) for x in t], [x[1] for x in c])
    for label, n, b, s in t:
        match = [o for o in c if np.abs(o[1] - n).max() < TWIN_RTOL]
        assert len(match) == 1, (label, n, [o[1] for o in c])
        assert abs(match[0][2] - b) <= TWIN_RTOL * max(s, abs(b)), (label, n, match[0][2], b)
    return [x[0] for x in t]


def test_compiled_assembly_equals_numpy_twin(rng):
    # H, f and every constraint of the compiled step equal the twin's, over every actuated
    # configuration, weight vector and setting on three robots, with and without torque rows
    wins = {"rate": 0, "stop": 0, "brake": 0, "torque": 0}
    n_states = 0
    for model, cfg in _cases(rng):
        qp = ReorientationQP(model, **asdict(cfg))
        for _ in range(10):
            args = _random_state(rng, model, cfg)
            for relax in (False, True):
                H, f, scale_f, planes = _twin(model, cfg, *args, relax_torque=relax)
                H_c, f_c, planes_c = _compiled_planes(qp, args, relax)
                assert np.abs(H_c - H).max() <= TWIN_RTOL * np.abs(H).max(), (H_c, H)
                assert np.all(np.abs(f_c - f) <= TWIN_RTOL * scale_f.max()), (f_c, f)
                for label in _assert_same_halfplanes(planes, planes_c):
                    wins[label] += 1
            n_states += 1
    assert n_states >= 300
    # every kind of bound is the binding one of its direction often enough to be compared
    assert min(wins.values()) >= 100, wins


def _cost(model: HybridTailWheel, cfg: _Config, theta, phi, ref, h_body, u_prev, u) -> float:
    """``1/2 |W^1/2 (theta_dot(u) - ref)|^2 + 1/2 lambda |u - u_prev|^2`` with the Euler rates
    of the model's own route, ``theta_dot = Q^-1 A^-1 (R^T h^O - B u)``, ``h^O = R h^B``."""
    e = model.euler_rates(theta, phi, u, euler_to_matrix(theta) @ h_body) - ref
    return 0.5 * e @ np.diag(cfg.weights) @ e + 0.5 * cfg.regularization * (u - u_prev) @ (u - u_prev)


def test_qp_objective_is_the_documented_cost(rng):
    # 1/2 u'Hu + f'u differs from the cost by a constant: an independent route to J and c
    for model, cfg in _cases(rng)[::3]:
        qp = ReorientationQP(model, **asdict(cfg))
        speeds = np.array([model.params.wheel_motor.output_no_load_speed,
                           model.params.tail_motor.output_no_load_speed])
        for _ in range(4):
            theta, phi, _, ref, h_body, u_prev = args = _random_state(rng, model, cfg)
            M = qp.matrices(*args)
            u0, *us = rng.uniform(-1, 1, (6, 2)) * speeds
            c0, q0 = _cost(model, cfg, theta, phi, ref, h_body, u_prev, u0), 0.5 * u0 @ M.H @ u0 + M.f @ u0
            for u in us:
                c, q = _cost(model, cfg, theta, phi, ref, h_body, u_prev, u), 0.5 * u @ M.H @ u + M.f @ u
                assert abs((c - c0) - (q - q0)) <= 1e-10 * (c + c0 + abs(q) + abs(q0))


def test_zero_weights_return_the_previous_command():
    # W = 0 leaves only the pull toward u_prev: H = lambda I, f = -lambda u_prev, u* = u_prev
    model = HybridTailWheel(HybridParams.default())
    qp = ReorientationQP(model, weights=(0.0, 0.0, 0.0), regularization=1e-3)
    u_prev = (3.0, -0.4)  # the current rates: zero torque, far from every rate limit and stop
    u = qp.solve([0.1, -0.2, 0.3], [0.0, 0.1], u_prev, [1.0, -2.0, 0.5], (0.01, 0.0, -0.02), u_prev)
    np.testing.assert_allclose(u, u_prev, rtol=1e-12)

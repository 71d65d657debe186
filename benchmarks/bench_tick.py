"""One control tick of ``ReorientationQP``: the QP command and the rate-servo torque law.

Ours, called from Python: ``u, tau, status = qp.tick(theta, phi, phi_dot, ref, h_body, u_prev)``
(one compiled call: locked inertia, reduced terms, QP assembly and solve) followed by the
servo law ``qp.servo_gain(phi) @ (u - phi_dot)``. Robots: (a) the hybrid tail + wheel robot
(``HybridTailWheel``, n = 2: fitted mass table + exact 2-variable solver), (b) the Go2
quadruped (example_robot_data) with four groups of three joints (one per leg) and (c) the
same with twelve single-joint groups (tree kernel + dense dual active-set solver).

Peer, on the same states in the same run: the locked inertia by Pinocchio's route (CRBA
restricted by the centroidal map to zero linear momentum, the pre-kernel
``ReducedMultibody.mass_matrix``; for the hybrid robot its Pinocchio tree from
``builders.hybrid``), the same QP assembled in numpy from that matrix (the math of
``ReorientationQP.matrices``), solved by ``qpsolvers.solve_qp(..., solver="daqp")``, and the
same servo law. Both commands are checked to agree on every timed state. Medians per tick
over blocks of ``BLOCK`` calls, ``STATES * REPEATS`` calls each.

Run: ``.venv/bin/python -m benchmarks tick``.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from importlib.metadata import distribution
from pathlib import Path

import numpy as np
import pinocchio as pin
from qpsolvers import solve_qp

from reorient.control.qp import STATUS_OK, ReorientationQP
from reorient.models.hybrid import HybridParams, HybridTailWheel
from reorient.motor import Motor
from reorient.robot import RobotSpec, builders
from reorient.robot.parts import AppendageGroup
from reorient.rotations import euler_rate_map

STATES = 200
REPEATS = 10  # calls per state: STATES * REPEATS >= 2000 timed calls per case
BLOCK = 10  # calls per clock reading (one call alone is too short for the clock)
PEER_TOL = 1e-12  # DAQP's primal tolerance, tight enough for the agreement check
GO2 = Path(str(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/go2_description/urdf/go2.urdf")))
LEGS = ("FL", "FR", "RL", "RR")
POSTURE = {"hip": 0.0, "thigh": 0.8, "calf": -1.6}


def _go2(per_leg: bool) -> RobotSpec:
    """Go2 about the crouched posture, motors from the URDF's effort and velocity limits."""
    joints = [f"{leg}_{j}_joint" for leg in LEGS for j in POSTURE]
    spec = RobotSpec.from_urdf(GO2, appendages=joints)

    def motor(name: str) -> Motor:
        j = spec.joint(name)
        return Motor.from_output(j.effort, j.velocity)

    if per_leg:  # one coordinate per leg, driven by the thigh's motor
        groups = tuple(AppendageGroup(leg, tuple(f"{leg}_{j}_joint" for j in POSTURE),
                                      offsets=tuple(POSTURE.values()),
                                      motor=motor(f"{leg}_thigh_joint")) for leg in LEGS)
    else:
        groups = tuple(AppendageGroup(j, (j,), offsets=(POSTURE[j.split("_")[1]],), motor=motor(j))
                       for j in joints)
    return dataclasses.replace(spec, appendages=groups)


def _pinocchio_locked_inertia(spec: RobotSpec):
    """The old ``ReducedMultibody.mass_matrix``: CRBA restricted by the centroidal map."""
    red = spec.reduced()
    model, data = red.model, red.model.createData()
    S = np.zeros((model.nv, len(spec.appendages)))
    for g, group in enumerate(spec.appendages):
        for name, r in zip(group.joints, group.ratios, strict=True):
            S[model.joints[model.getJointId(name)].idx_v, g] = r
    rest = np.zeros((model.nv - 3, 3 + S.shape[1]))
    rest[:3, :3] = np.eye(3)
    rest[3:, 3:] = S[6:]

    def run(phi: np.ndarray) -> np.ndarray:
        q = red.configuration(phi)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        Ag = pin.computeCentroidalMap(model, data, q)
        T = np.vstack([-np.linalg.solve(Ag[:3, :3], Ag[:3, 3:] @ rest), rest])
        return T.T @ M @ T
    return run


def _peer_tick(qp: ReorientationQP, mass_matrix):
    """The tick in numpy + qpsolvers/DAQP, the QP of ``ReorientationQP.matrices`` (Euler mode)."""
    n, T = qp.n, qp.horizon
    W = np.array(qp.weights)
    lam, brake_frac = qp.regularization, qp.braking_fraction
    rate = np.array(qp.rate_limits)
    lo, hi = np.array(qp.limits).T
    has_motor = np.array([m is not None for m in qp.motors])
    stall, no_load, limit = (np.array([getattr(m, a) if m is not None else np.nan for m in qp.motors])
                             for a in ("output_stall_torque", "output_no_load_speed", "torque_limit"))
    eye = np.eye(n)

    def run(theta, phi, phi_dot, ref, h, prev):
        M = mass_matrix(phi)
        A, B, C = M[:3, :3], M[:3, 3:], M[3:, 3:]
        Jw_c = np.linalg.solve(A, np.column_stack([-B, h]))
        Jw, c = Jw_c[:, :n], Jw_c[:, n]
        M_red = C + B.T @ Jw
        Qi = np.linalg.inv(euler_rate_map(theta))
        J, d = Qi @ Jw, Qi @ c - ref
        JW = J.T * W
        H = JW @ J + lam * eye
        f = JW @ d - lam * prev
        ub = np.minimum(rate, (hi - phi) / T)
        lb = np.maximum(-rate, (lo - phi) / T)
        brake = 2.0 * brake_frac * limit / np.diag(M_red)
        ub = np.where(has_motor, np.minimum(ub, np.sqrt(brake * np.maximum(hi - phi, 0.0))), ub)
        lb = np.where(has_motor, np.maximum(lb, -np.sqrt(brake * np.maximum(phi - lo, 0.0))), lb)
        norm = np.linalg.norm(M_red, axis=1)
        G = M_red / norm[:, None]
        b = G @ phi_dot
        w = phi_dot / no_load
        t_lo = np.maximum(-limit, -stall * (1.0 + w))
        t_hi = np.minimum(limit, stall * (1.0 - w))
        rows = np.vstack([eye, -eye, G, -G])
        bound = np.concatenate([ub, -lb, b + t_hi * T / norm, -(b + t_lo * T / norm)])
        keep = np.isfinite(bound)  # no stop, no motor
        u = solve_qp(H, f, rows[keep], bound[keep], solver="daqp", primal_tol=PEER_TOL)
        return u, (M_red / T) @ (u - phi_dot)
    return run


def _our_tick(qp: ReorientationQP):
    def run(theta, phi, phi_dot, ref, h, prev):
        return qp.tick(theta, phi, phi_dot, ref, h, prev)
    return run


def _states(qp: ReorientationQP, rng: np.random.Generator) -> list[tuple[np.ndarray, ...]]:
    """Random states inside the stops, rates up to the limits, demanding references."""
    lo, hi = np.array(qp.limits).T
    rate = np.array(qp.rate_limits)
    span = np.where(np.isfinite(hi - lo), hi - lo, 2 * np.pi)
    lo_, hi_ = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    out = []
    while len(out) < STATES:
        theta = rng.uniform([-np.pi, -1.0, -np.pi], [np.pi, 1.0, np.pi])
        phi = rng.uniform(lo_ + 0.02 * span, hi_ - 0.02 * span)
        phi_dot = rng.uniform(-0.5, 0.5, qp.n) * rate
        ref = rng.normal(0.0, 5.0, 3)
        h = rng.normal(0.0, 0.05, 3)
        prev = rng.uniform(-0.3, 0.3, qp.n) * rate
        if qp.command(theta, phi, phi_dot, ref, h, prev)[1] == STATUS_OK:
            out.append((theta, phi, phi_dot, ref, h, prev))
    return out


def _median_us(fn, states) -> float:
    samples = []
    for _ in range(REPEATS // BLOCK or 1):
        for s in states:
            t0 = time.perf_counter()
            for _ in range(BLOCK):
                fn(*s)
            samples.append((time.perf_counter() - t0) / BLOCK)
    return 1e6 * statistics.median(samples)


def main() -> None:
    hybrid = HybridParams.default()
    cases = [("(a) hybrid, n = 2", ReorientationQP(HybridTailWheel(hybrid)),
              _pinocchio_locked_inertia(builders.hybrid(hybrid)))]
    for label, per_leg in (("(b) Go2, 4 legs of 3", True), ("(c) Go2, 12 joints of 1", False)):
        spec = _go2(per_leg)
        cases.append((label, ReorientationQP(spec.reduced(), horizon=2e-3),
                      _pinocchio_locked_inertia(spec)))
    rng = np.random.default_rng(0)
    print(f"{'case':26s} {'active':>7s} {'max |du|/max|u|':>16s} {'max |dtau|/max|tau|':>20s} "
          f"{'ours (us)':>10s} {'command':>8s} {'peer (us)':>10s} {'ratio':>7s}")
    for label, qp, mass in cases:
        ours, peer = _our_tick(qp), _peer_tick(qp, mass)
        states = _states(qp, rng)
        du = dtau = 0.0
        active = []
        for s in states:  # also the warm-up of both
            u, tau, _ = ours(*s)
            u_p, tau_p = peer(*s)
            du = max(du, np.abs(u - u_p).max() / np.abs(u_p).max())
            dtau = max(dtau, np.abs(tau - tau_p).max() / np.abs(tau_p).max())
            m = qp.matrices(*s)
            active.append(int(np.count_nonzero(m.G @ u >= m.g - 1e-9 * (1.0 + np.abs(m.g)))))
        assert du <= 1e-9, f"{label}: commands differ by {du:.3g} (relative to max |u|)"
        t_ours, t_cmd, t_peer = [], [], []
        for _ in range(2):  # interleaved rounds: all see the same machine load
            t_ours.append(_median_us(ours, states))
            t_cmd.append(_median_us(qp.command, states))
            t_peer.append(_median_us(peer, states))
        mo, mc, mp = min(t_ours), min(t_cmd), min(t_peer)
        print(f"{label:26s} {np.median(active):7.1f} {du:16.1e} {dtau:20.1e} {mo:10.2f} {mc:8.2f} "
              f"{mp:10.2f} {mp / mo:6.1f}x")
    print(f"per tick: median over blocks of {BLOCK} calls, {STATES} states x {REPEATS} calls, best "
          "of 2 interleaved rounds\ncommand: qp.command alone (the tick without the servo law); "
          "active: constraints active at the optimum (median per state)")


if __name__ == "__main__":
    main()

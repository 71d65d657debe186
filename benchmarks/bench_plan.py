"""Planner solve times (reorient.plan): the planar tail of the planar tail paper, minimum time with
its stops (cold, and warm-started from a nearby target), the wheel at the CoM against the
template's closed form (the peer measured in the same run), the hybrid robot levelling from the
default fall release (cold, and re-planned warm from a release 1 deg away; minimum energy in
1.25 and 1.6 x the minimum time; released turning, at nonzero momentum; with a too-short
max_duration, the closest approach), the Kane-Scher cat's
turnover in one lap, the falling cat's 180 deg roll and the Go2 quadruped's roll by its legs.

Reported per case: IPOPT iterations, solve time (median of repeats for the planar cases) and the
one-off NLP build (cached: a re-plan of the same structure builds nothing).
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks._timing import median_time
from reorient.analysis.holonomy import body_rotation
from reorient.analysis.template import plan as template_plan
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.motor import Motor
from reorient.plan import minimum_time
from reorient.plan.spatial import shape_change, shape_cycles, shape_energy
from reorient.rotations import euler_to_matrix, matrix_to_euler, quat_to_matrix, rot_x, rotation_log
from reorient.scenarios.fall import fall_setup


def _line(name: str, plan, seconds: float) -> None:
    print(f"{name}: {plan.duration:.6g} s manoeuvre, {plan.stats.iterations} iterations, solve "
          f"{plan.stats.solve_time * 1e3:.1f} ms (median call {seconds * 1e3:.1f} ms), build "
          f"{plan.stats.build_time * 1e3:.0f} ms, feasible {plan.feasible}")


def main() -> None:
    tail, motor = machairas_quadruped(), Motor.from_output(20.0, 30.0)
    target = 0.98 * float(body_rotation(tail, -2.0, 2.0))
    cold = minimum_time(tail, target, motor, q0=-2.0, q_limits=(-2.0, 2.0))
    _line("planar tail, min time with stops (cold, N = 60)", cold,
          median_time(lambda: minimum_time(tail, target, motor, q0=-2.0, q_limits=(-2.0, 2.0)), 5))
    warm = minimum_time(tail, 0.97 * target, motor, q0=-2.0, q_limits=(-2.0, 2.0), warm_start=cold)
    _line("planar tail, re-plan to a 1 % nearer target (warm)", warm,
          median_time(lambda: minimum_time(tail, 0.97 * target, motor, q0=-2.0,
                                           q_limits=(-2.0, 2.0), warm_start=cold), 5))
    wheel = PlanarTwoBody.beanie(5.0, 0.1, 0.5, 0.01)
    wm = Motor.from_output(0.5, 40.0)
    p = minimum_time(wheel, 1.0, wm, nodes=80)
    closed = median_time(lambda: template_plan(wheel.anchor_inertia, 1.0, wm.rated_power,
                                               wm.output_no_load_speed, wheel.xi), 20)
    solve = median_time(lambda: minimum_time(wheel, 1.0, wm, nodes=80), 5)
    tp = template_plan(wheel.anchor_inertia, 1.0, wm.rated_power, wm.output_no_load_speed, wheel.xi)
    _line("wheel at the CoM (N = 80)", p, solve)
    print(f"  template closed form {closed * 1e6:.0f} us: ratio planner / closed form "
          f"{solve / closed:.0f}x; relative difference {p.duration / tp.t_halt - 1:+.2e}")
    setup = fall_setup()
    R0 = quat_to_matrix(setup.plant.layout.block(setup.x0, "quat"))
    start = time.perf_counter()
    level = shape_change(setup.spec, np.eye(3), start=R0, free_yaw=True, closed=False, nodes=30,
                         acceleration=1e5)
    _line("hybrid robot levelling from roll 60, pitch -40 deg (cold, N = 30)", level,
          time.perf_counter() - start)
    def replan(offset_deg: float):
        near = euler_to_matrix(matrix_to_euler(R0) + np.radians([0.0, offset_deg, -offset_deg]))
        return shape_change(setup.spec, np.eye(3), start=near, free_yaw=True, closed=False,
                            nodes=30, acceleration=1e5, warm_start=level)

    first = replan(0.5)  # builds the warm-start solver once
    print(f"  first warm re-plan builds the warm solver: {first.stats.build_time * 1e3:.0f} ms")
    _line("hybrid robot re-plan from a release 1 deg away (warm)", replan(1.0),
          median_time(lambda: replan(1.0), 3))
    # ~1 ms of flight at the release rates of the fall (about 1 rad/s): 0.05 deg
    cold_call = level.stats.build_time + level.stats.solve_time
    near = median_time(lambda: replan(0.05), 5)
    _line("hybrid robot re-plan from a state ~1 ms later (0.05 deg, warm)", replan(0.05), near)
    print(f"  ratio cold (build + solve) / warm re-plan {cold_call / near:.0f}x")
    # an equal robot built afresh (its reduced model, a new object): the NLP is found by content
    fresh = shape_change(setup.spec.reduced(), np.eye(3), start=R0, free_yaw=True, closed=False,
                         nodes=30, acceleration=1e5, warm_start=level)
    print(f"  re-plan of a freshly built equal robot: build {fresh.stats.build_time * 1e3:.0f} ms "
          f"(before the content key: the cold build, {level.stats.build_time * 1e3:.0f} ms)")
    for k in (1.25, 1.6):
        start = time.perf_counter()
        e = shape_energy(setup.spec, np.eye(3), k * level.duration, start=R0, free_yaw=True,
                         closed=False, nodes=30, acceleration=1e5, warm_start=level)
        _line(f"hybrid robot levelling, minimum energy in {k:g} x the minimum time", e,
              time.perf_counter() - start)
        print(f"  copper losses {e.energy:.4g} J (minimum time: {level.energy:.4g} J)")
    turning = fall_setup(initial_rate=(1.0, -0.5, 0.0))
    R1 = quat_to_matrix(turning.plant.layout.block(turning.x0, "quat"))
    start = time.perf_counter()
    spun = shape_change(turning.spec, np.eye(3), start=R1, free_yaw=True, closed=False, nodes=30,
                        acceleration=1e5, h0=turning.h_world)
    h = np.round(turning.h_world, 4)
    _line(f"hybrid robot levelling released at omega = (1, -0.5, 0) rad/s, h = {h} kg m^2/s "
          "(cold, incl. the zero-momentum continuation)", spun, time.perf_counter() - start)
    start = time.perf_counter()
    short = shape_change(setup.spec, np.eye(3), start=R0, free_yaw=True, closed=False, nodes=30,
                         acceleration=1e5, max_duration=0.8 * level.duration)
    _line("hybrid robot levelling with max_duration 0.8 x the minimum time (closest approach)", short,
          time.perf_counter() - start)
    print(f"  {short.reason}")
    from tests.test_fall_any_robot import go2  # the robots live with their tests
    from tests.test_plan_cat_lap import kane_scher
    from tests.test_plan_spatial import falling_cat

    start = time.perf_counter()
    ks = shape_change(kane_scher(), rot_x(np.pi), cycles=1, nodes=20, closed=False)
    _line("Kane-Scher cat (no twist), turnover at zero momentum, free final shape (N = 20)", ks,
          time.perf_counter() - start)
    print(f"  bend direction swept {np.degrees(ks.state('phi_0')[-1] - ks.state('phi_0')[0]):.2f} deg "
          f"(one lap: 360), largest bend {np.degrees(np.abs(ks.state('phi_1')).max()):.1f} deg")

    start = time.perf_counter()
    cat = shape_change(falling_cat(), rot_x(np.pi), cycles=2, nodes=60)
    _line("falling cat, 180 deg roll at zero momentum (N = 60)", cat, time.perf_counter() - start)
    print(f"  shape cycles {shape_cycles(cat):.2f}")
    _kinematic(go2())
    start = time.perf_counter()
    dog = shape_change(go2(), rot_x(np.pi / 4), cycles=1, amplitude=0.5, nodes=30, motors=False)
    _line("Go2, 45 deg roll by its legs in their URDF ranges (kinematic, N = 30)", dog,
          time.perf_counter() - start)
    print(f"  roll reached {np.degrees(rotation_log(quat_to_matrix(dog.x[-1, :4]))[0]):.2f} deg, "
          f"shape cycles {shape_cycles(dog):.2f}")


def _kinematic(robot) -> None:
    """The kinematic landing planner (reorient.plan.kinematic) on Go2's 90 deg roll: cold with
    the build, minimum time, and the warm re-plans of the plan-and-track controller. The
    collocation planner's Go2 bands plan (N = 30) is not re-run: 490 s measured (eb8b0e2)."""
    from reorient.plan import kinematic

    kinematic._nlp.cache_clear()
    R0 = rot_x(np.pi / 2)
    start = time.perf_counter()
    cold = kinematic.landing_plan(robot, 0.7, start=R0)
    cold_s = time.perf_counter() - start
    print(f"Go2 kinematic landing plan, 90 deg roll levelled in 0.7 s, free yaw (cold incl. build, "
          f"K = {cold.controls}): {cold_s * 1e3:.0f} ms ({cold.stats.iterations} iterations, build "
          f"{cold.stats.build_time * 1e3:.0f} ms), feasible {cold.feasible}, "
          f"{np.degrees(cold.error):.3g} deg from level; ratio against the N = 30 bands plan "
          f"(490 s) {490.0 / cold_s:.0f}x")
    start = time.perf_counter()
    fastest = kinematic.minimum_time(robot, start=R0)
    fastest_s = time.perf_counter() - start
    print(f"  minimum time {fastest.minimum_time:.4g} s in {fastest_s * 1e3:.0f} ms "
          f"({fastest.stats.iterations} iterations)")
    start = time.perf_counter()
    old = shape_change(robot, np.eye(3), start=R0, free_yaw=True, closed=False, nodes=30,
                       motors=False, amplitude=0.5)
    old_s = time.perf_counter() - start
    print(f"  the collocation planner's kinematic minimum time (N = 30, free yaw, free final shape, "
          f"same run): {old.duration:.4g} s in {old_s * 1e3:.0f} ms ({old.stats.iterations} "
          f"iterations), feasible {old.feasible}; ratio {old_s / fastest_s:.0f}x")
    phi, rate, _ = cold.shape(1e-3)
    R1 = cold.attitude(1e-3)

    def warm():
        return kinematic.landing_plan(robot, 0.699, start=R1, phi0=phi[0], phi_dot0=rate[0],
                                      warm_start=cold, elapsed=1e-3)

    w = warm()
    t = median_time(warm, 5)
    print(f"  warm re-plan from the state 1 ms later: {t * 1e3:.0f} ms median ({w.stats.iterations} "
          f"iterations), feasible {w.feasible}")


if __name__ == "__main__":
    main()

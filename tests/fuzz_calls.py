"""Valid calls for the walked fuzz (:mod:`fuzz_walk`) where a callable's signature alone gives
none: values of some of its parameters by its qualified name (:data:`CALLS`, each an
:class:`fuzz_api.Arg` with its kind, or a plain value whose kind the annotation gives), and
instances of classes by class name (:data:`FACTORIES`). Nothing here is a result: only inputs.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

CALLS: dict[str, Callable[[], dict[str, object]]] = {}
FACTORIES: dict[str, Callable[[], object]] = {}


def call(name: str) -> Callable[[Callable[[], dict[str, object]]], Callable[[], dict[str, object]]]:
    """Register the valid values of ``reorient.<name>``'s parameters."""
    def deco(fn: Callable[[], dict[str, object]]) -> Callable[[], dict[str, object]]:
        CALLS[f"reorient.{name}"] = fn
        return fn
    return deco


# -- helpers --------------------------------------------------------------------------------------

def arr(value: object, kind: str | None = None) -> object:
    """An array argument (its bad values those of an array of its shape)."""
    import numpy as np

    import fuzz_api

    a = np.asarray(value, dtype=float)
    key = kind or f"arr{a.shape}"
    if key not in fuzz_api.KINDS:
        fuzz_api.KINDS[key] = fuzz_api.array_of(a.shape)
    return fuzz_api.Arg(a, key)


def obj(value: object, allow: frozenset[str] = frozenset()) -> object:
    """An object argument (a model, a trajectory, a spec)."""
    import fuzz_api

    return fuzz_api.Arg(value, "object", allow)


def kind(value: object, name: str, allow: frozenset[str] = frozenset()) -> object:
    import fuzz_api

    return fuzz_api.Arg(value, name, allow)


def _quadruped():
    from reorient.models.presets import machairas_quadruped
    return machairas_quadruped()


def _motor():
    from reorient.motor import Motor
    return Motor(0.5, 30.0)


def _planar_traj():
    import numpy as np

    from reorient.sim.core import simulate
    return simulate(_quadruped(), lambda t, x: 0.01, np.zeros(4), 0.02)


def _hybrid_spec():
    from reorient.models.hybrid import HybridParams
    from reorient.robot import builders
    return builders.hybrid(HybridParams.default())


def _biped():
    from reorient.models.biped import BipedParams
    return BipedParams.default()


def _wheel():
    from reorient.models.biped import WheelParams
    return WheelParams.default()


FACTORIES.update({"Stop": lambda: __import__("reorient.models.stops", fromlist=["Stop"]).Stop(
    "q", -1.0, 1.0, 100.0, 1.0, 0.01)})


# -- root modules ---------------------------------------------------------------------------------

@call("electrical.mechanical_power")
def _():
    return {"traj": obj(_planar_traj()), "torque": kind("tau", "choice"), "speed": kind("q_dot", "choice")}


@call("electrical.motor_use")
def _():
    return {"traj": obj(_planar_traj()), "motor": obj(_motor()), "torque": kind("tau", "choice"),
            "speed": kind("q_dot", "choice"), "angle": kind("q", "choice")}


@call("motor.check_motor")
def _():
    return {"field": kind("value", "name"), "value": obj(_motor())}


@call("plausible.check")
def _():
    # a NaN or an infinity is not judged (the key's own check bounds it)
    return {"key": kind("rotation_deg", "name"),
            "values": kind(30.0, "broadcast", frozenset({"nan", "inf", "-inf", "nan_entry"})),
            "degrees": True}


@call("plausible.degrees_look_like_radians")
def _():
    return {"key": kind("rotation_deg", "name"), "value": 30.0}


@call("plausible.radians_look_like_degrees")
def _():
    return {"key": kind("rotation", "name"), "value": 0.5}


@call("rotations.quat_rate")
def _():
    import numpy as np
    q = np.array([0.9, 0.1, 0.3, 0.3])
    return {"q": arr(q / np.linalg.norm(q), "vec4"), "omega_body": arr([0.1, 0.2, 0.3], "vec3")}


@call("verdict.attitude_verdict")
def _():
    return {"touchdown_error": arr([0.01, 0.02, 0.0]), "tolerance": 0.1,
            "task": kind("land level", "name", frozenset({"choice"}))}


@call("verdict.planar_verdict")
def _():
    return {"traj": obj(_planar_traj()), "rotation": 0.0, "duration": 0.02, "tolerance": 0.1,
            "motor": obj(_motor(), frozenset({"none"})),
            "stops": kind(np.array([-2.0, 2.0]), "vec2", frozenset({"none"})),
            "task": kind("turn", "name", frozenset({"none"}))}


@call("verdict.saturated_fraction")
def _():
    return {"traj": obj(_planar_traj()), "motor": obj(_motor()), "until": 0.02,
            "torque": kind("tau", "choice"), "speed": kind("q_dot", "choice")}


@call("verdict.saturation")
def _():
    return {"traj": obj(_planar_traj()), "motor": obj(_motor()), "until": 0.02,
            "torque": kind("tau", "choice"), "speed": kind("q_dot", "choice")}


@call("verdict.stop_reason")
def _():
    return {"traj": obj(_planar_traj()), "joint": kind("q", "choice"),
            "stops": kind(np.array([-2.0, 2.0]), "vec2", frozenset({"none"}))}


@call("verdict.Reason")
def _():
    return {"kind": kind("short", "choice"), "text": kind("short by 1 deg", "name")}


@call("verdict.Verdict")
def _():
    # NaN error and tolerance: a verdict with nothing to verify (Verdict.no_task)
    return {"task": kind("turn 10 deg", "name"), "met": kind(True, "flag", frozenset({"none"})),
            "error": kind(0.01, "scalar", frozenset({"nan"})),
            "tolerance": kind(0.02, "scalar", frozenset({"nan"}))}


# -- models ---------------------------------------------------------------------------------------

@call("models.biped.absolute_angles")
def _():
    return {"q": arr([0.3, -0.6, 0.3], "vec3"), "theta0": kind(0.1, "broadcast")}


for _name in ("center_of_mass", "centroidal_momentum_map", "pitch_jacobian", "link_points",
              "floating_terms"):
    def _biped_call(_name=_name):
        out = {"p": obj(_biped()), "q": arr([0.3, -0.6, 0.3], "vec3"), "theta0": 0.1}
        if _name in ("center_of_mass", "centroidal_momentum_map", "pitch_jacobian"):
            out["wheel"] = obj(_wheel())
        if _name in ("center_of_mass", "link_points"):
            out["base"] = arr([0.0, 0.1], "vec2")
        if _name == "floating_terms":
            out.update(q_dot=arr([0.1, 0.2, -0.1], "vec3"), theta0_dot=0.2)
        return out
    CALLS[f"reorient.models.biped.{_name}"] = _biped_call


@call("models.contracts.condense")
def _():
    import numpy as np
    return {"M": arr(np.array([[2.0, 0.1, 0.2], [0.1, 1.0, 0.0], [0.2, 0.0, 1.5]])),
            "k": kind(1, "index")}


@call("models.contracts.nearest_admissible")
def _():
    # the three broadcast together
    # the three broadcast together; an infinite bound is no bound
    return {"lower": kind(np.array([-1.0, -1.0]), "broadcast", frozenset({"-inf"})),
            "upper": kind(np.array([1.0, 1.0]), "broadcast", frozenset({"inf"})),
            "value": kind(0.0, "broadcast")}


@call("models.planar.check_limits")
def _():
    return {"field": kind("value", "name"), "value": arr([-1.0, 1.0])}


@call("models.planar.check_planar")
def _():
    return {"field": kind("value", "name"), "value": obj(_quadruped())}


@call("models.stops.Stop")
def _():
    return {"joint": kind("q", "name"), "lower": -1.0, "upper": 1.0, "stiffness": 100.0,
            "damping": 1.0, "inertia": 0.01}


@call("models.stops.check_step")
def _():
    from reorient.models.stops import Stop
    return {"stops": kind((Stop("q", -1.0, 1.0, 100.0, 1.0, 0.01),), "object"), "dt": 1e-3,
            "field": kind("dt", "name")}


@call("models.stops.stop_torque")
def _():
    # the six broadcast together; an infinite bound is no stop
    allow = {"lower": frozenset({"-inf"}), "upper": frozenset({"inf"})}
    return {k: kind(v, "broadcast", allow.get(k, frozenset()))
            for k, v in (("q", 1.2), ("q_dot", 0.5), ("lower", -1.0), ("upper", 1.0),
                         ("stiffness", 100.0), ("damping", 1.0))}


@call("models.stops.effective_inertia")
def _():
    import numpy as np

    from reorient.models.hybrid import HybridParams, HybridTailWheel
    m = HybridTailWheel(HybridParams.default())
    return {"model": obj(m), "phi": arr(np.zeros(m.n_appendages))}


@call("robot.stops.joint_torques")
def _():
    return {"spec": obj(_hybrid_spec())}


@call("robot.stops.spec_limits")
def _():
    return {"spec": obj(_hybrid_spec())}


@call("models.stops.JointStops")
def _():
    from reorient.robot.dynamics import plant
    return {"plant": obj(plant(_hybrid_spec())), "limits": kind({"tail": (-1.0, 1.0)}, "object"),
            "stiffness": kind(None, "optional", frozenset({"none"})),
            "torques": kind(None, "object", frozenset({"none"}))}


# -- robot ----------------------------------------------------------------------------------------

@call("robot.builders.limbs")
def _():
    from reorient.design.compare import quadruped_appendages
    limbs = next(v for v in quadruped_appendages().values() if hasattr(v, "limb_masses"))
    return {"model": obj(limbs), "motor": obj(_motor(), frozenset({"none"}))}


for _name in ("robot.dynamics.pinocchio_model", "robot.dynamics.plant", "robot.dynamics.reduced",
              "robot.urdf.pinocchio_link_names", "robot.urdf.write_urdf"):
    CALLS[f"reorient.{_name}"] = lambda: {"spec": obj(_hybrid_spec())}


@call("robot.mjcf.write_mjcf")
def _():
    return {"spec": obj(_hybrid_spec()), "dt": kind(1e-3, "scalar"), "gravity": kind(0.0, "broadcast"),
            "planar_root": kind(None, "object", frozenset({"none"})), "stops": kind(False, "flag")}


@call("robot.mjcf.stop_laws")
def _():
    return {"spec": obj(_hybrid_spec()), "stops": kind(True, "flag"), "dt": 1e-3}


@call("robot.urdf.format_vector")
def _():
    return {"v": kind(np.array([0.1, 0.2, 0.3]), "broadcast")}  # any length


@call("robot.parts.vector3")
def _():
    return {"name": kind("value", "name"), "value": arr([0.1, 0.2, 0.3], "vec3")}


@call("robot.urdf.read_urdf")
def _():
    return {"path_or_text": kind(_hybrid_spec().to_urdf(), "object")}


@call("files.urdf_text")
def _():
    return {"path_or_text": kind(_hybrid_spec().to_urdf(), "object")}


@call("robot.spec.RobotSpec")
def _():
    s = _hybrid_spec()
    return {"name": kind("robot", "name"), "links": kind(s.links, "object"),
            "joints": kind(s.joints, "object"), "root": kind("body", "choice", frozenset({"none"}))}


@call("robot.spec.pinocchio_order")
def _():
    s = _hybrid_spec()
    return {"root": kind("body", "choice"), "joints": kind(s.joints, "object")}


@call("robot.bodies.rigid_bodies")
def _():
    s = _hybrid_spec()
    return {"root": kind("body", "choice"), "links": kind(s.links, "object"),
            "joints": kind(s.joints, "object")}


@call("robot.bodies.check_bodies")
def _():
    s = _hybrid_spec()
    return {"root": kind("body", "choice"), "links": kind(s.links, "object"),
            "joints": kind(s.joints, "object")}


@call("robot.urdf.appendage_groups")
def _():
    s = _hybrid_spec()
    # no groups at all is a spec without appendages (RobotSpec's default)
    return {"joints": kind(s.joints, "object"),
            "appendages": kind(("tail", "wheel_1"), "names", frozenset({"choice"}))}


# -- plan -----------------------------------------------------------------------------------------

@call("plan.check.band_excess")
def _():
    return {"motor": obj(_motor()), "tau": arr([0.1, 0.2]), "speed": arr([1.0, 2.0])}


@call("plan.collocation.simpson")
def _():
    import numpy as np
    return {"t": arr(np.linspace(0.0, 1.0, 5)), "y": arr(np.linspace(0.0, 1.0, 5) ** 2)}


@call("plan.planar.minimum_energy")
def _():
    return {"model": obj(_quadruped()), "target": 0.1, "motors": obj(_motor()), "duration": 0.3,
            "nodes": kind(10, "index")}


@call("plan.planar.minimum_time")
def _():
    return {"model": obj(_quadruped()), "target": 0.1, "motors": obj(_motor()),
            "nodes": kind(10, "index")}


@call("plan.planar.motor_band")
def _():
    # any state size is valid (the symbol is sized to it)
    return {"motor": obj(_motor()), "speed_index": kind(3, "index"),
            "nx": kind(4, "index", frozenset({"index"}))}


# -- sim ------------------------------------------------------------------------------------------

@call("sim.trajectory.relative_drift")
def _():
    return {"momentum": arr([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0 + 1e-9]])}


@call("sim.schedule.Schedule")
def _():
    import numpy as np
    return {"times": arr(np.linspace(0.0, 0.1, 5))}


@call("sim.hold.as_input")
def _():
    # a non-finite output is the engine's to refuse (PlantEngine.finite_inputs), not the hold's
    return {"u": kind(0.1, "broadcast", frozenset({"nan", "inf", "-inf", "nan_entry"})),
            "shape": kind((1,), "object")}


@call("sim.hold.sample_times")
def _():
    import numpy as np
    return {"times": arr(np.linspace(0.0, 0.1, 5)), "period": kind(0.05, "optional",
                                                                    frozenset({"none"}))}


@call("sim.hold.AppliedInput")
def _():
    return {"controller": kind(lambda t, x: 0.1, "callable"), "shape": kind((1,), "object")}


@call("sim.integrators.rk4_step")
def _():
    # x of any shape (batch axes) is valid
    return {"rhs": kind(lambda t, x: -x, "callable"), "t": 0.0, "x": kind(np.array([1.0, 0.5]), "broadcast"),
            "h": 1e-3}


@call("sim.loop.drift_action")
def _():
    return {"on_drift": kind("flag", "choice")}


@call("sim.loop.initial_state")
def _():
    return {"x0": arr([0.0, 0.1]), "names": kind(("a", "b"), "object")}


@call("sim.events.Event")
def _():
    return {"name": kind("stop", "name"), "function": kind(lambda t, x: 1.0 - t, "callable")}


@call("sim.engine.Step")
def _():
    # a failed step's x is not a state (Step's docstring); its failure text "" is "none"
    return {"x": kind(np.array([0.0, 0.1]), "broadcast", frozenset({"nan", "inf", "-inf", "nan_entry"})),
            "failure": kind("", "name", frozenset({"choice"}))}


@call("sim.trajectory.EventRecord")
def _():
    return {"name": kind("stop", "name"), "t": 0.1, "x": kind(np.array([0.0, 0.1]), "broadcast")}


@call("sim.batch.rollout_metrics")
def _():
    from reorient.control import BodyPD
    return {"models": obj(_quadruped()), "controller": kind(BodyPD(100.0, 10.0, 0.1), "callable"),
            "x0": arr([[0.0, 0.0, 0.0, 0.0]]), "t_final": 0.05,
            "stops": kind(np.array([-2.0, 2.0]), "vec2", frozenset({"none"}))}


@call("sim.batch.compile_controller")
def _():
    from reorient.control import BodyPD
    # any count of systems is valid (its rows are tiled)
    return {"controller": kind(BodyPD(100.0, 10.0, 0.1), "callable"),
            "n": kind(2, "index", frozenset({"index"}))}


@call("sim.mujoco.planar_rollout")
def _():
    return {"model": obj(_quadruped()), "controller": kind(lambda t, x: 0.01, "callable"),
            "x0": arr([0.0, 0.0, 0.0, 0.0], "vec4"), "t_final": 0.02}


@call("sim.mujoco.planar_open_loop_batch")
def _():
    import numpy as np
    return {"model": obj(_quadruped()), "x0": arr([[0.0, 0.0, 0.0, 0.0]]),
            "controls": arr(np.full((1, 10, 1), 0.01)), "nthread": kind(1, "index")}


@call("sim.mujoco.hybrid_rollout")
def _():
    import numpy as np

    from reorient.models.hybrid import HybridParams
    return {"params": obj(HybridParams.default()),
            "controller": kind(lambda t, x: np.zeros(5), "callable"),
            "x0": kind(None, "object"), "t_final": 0.02}


@call("sim.mujoco.urdf_joint_names")
def _():
    return {"urdf": kind(_hybrid_spec().to_urdf(), "object")}


@call("sim.mujoco.floating_urdf_mjcf")
def _():
    return {"urdf": kind(_hybrid_spec().to_urdf(), "object")}


# -- more core classes and runs -------------------------------------------------------------------

def _traj_arrays() -> dict[str, object]:
    t = _planar_traj()
    return {"t": arr(t.t), "x": kind(t.x, "object"), "u": kind(t.u, "object"),
            "momentum": kind(t.momentum, "object")}


@call("trajectory.Trajectory")
def _():
    return {**_traj_arrays(), "state_names": kind(("theta", "q", "theta_dot", "q_dot"), "object"),
            "input_names": kind(("tau",), "object"), "message": kind("", "name", frozenset({"choice"})),
            "suggested_dt": kind(None, "optional", frozenset({"none"}))}


@call("robot.bodies.RigidBody")
def _():
    return {"name": kind("body", "name"), "links": kind(("body",), "names"), "mass": 1.0,
            "com": arr([0.0, 0.1, 0.0], "vec3"), "inertia": arr(np.diag([0.01, 0.02, 0.025]), "mat3")}


@call("plan.result.SolverStats")
def _():
    return {"iterations": kind(10, "index", frozenset({"index"})), "solve_time": 0.1,
            "build_time": 0.2, "status": kind("Solve_Succeeded", "name"), "violation": 1e-9}


@call("models.contracts.StateLayout")
def _():
    return {"blocks": kind((("q", ("a", "b")), ("v", ("a_dot", "b_dot"))), "object")}


@call("sim.loop.drive")
def _():
    from reorient.sim.loop import PlantEngine
    return {"engine": obj(PlantEngine(_quadruped())), "controller": kind(lambda t, x: 0.01, "callable"),
            "x0": arr([0.0, 0.0, 0.0, 0.0], "vec4"), "t_final": 0.02,
            "dt": kind(1e-3, "optional", frozenset({"none"})),
            "control_period": kind(None, "optional", frozenset({"none"})),
            "events": kind((), "object"), "on_drift": kind("flag", "choice")}


@call("sim.loop.PlantEngine")
def _():
    return {"model": obj(_quadruped()), "integrator": kind(None, "object", frozenset({"none"})),
            "finite_inputs": kind(True, "flag")}


@call("sim.batch.rollout_batch")
def _():
    return {"model": obj(_quadruped()), "controller": kind(lambda t, X: 0.01, "callable"),
            "x0": arr([[0.0, 0.0, 0.0, 0.0]]), "t_final": 0.02,
            "control_period": kind(None, "optional", frozenset({"none"}))}


# -- records and small reports ---------------------------------------------------------------------

def _folder():
    from pathlib import Path

    import fuzz_walk
    return Path(fuzz_walk._scratch())


def _compile_report():
    from reorient.scenarios.warm import CompileReport
    return CompileReport((("planar", 0.5),), 1.0, 1.5, 1, 0, _folder())


@call("sweep.runner.SweepReport")
def _():
    return {"out": _folder(), "n_points": 4, "n_chunks": 2, "computed": (0, 1), "skipped": (),
            "corrupted": (), "seconds": 0.5, "points_per_second": 8.0,
            "first_failure": kind("", "name", frozenset({"choice"}))}


@call("scenarios.warm.CompileReport")
def _():
    return {"jobs": (("planar", 0.5),), "wall": 1.0, "cpu": 1.5, "processes": 1, "new_files": 0,
            "folder": _folder()}


@call("scenarios.warm.describe")
def _():
    return {"report": obj(_compile_report())}


@call("scenarios.registry.step_count")
def _():
    # value is only quoted in the error (the option as given, a NaN too)
    return {"option": kind("duration", "name"), "value": kind(1.0, "scalar", frozenset({"nan"})),
            "seconds": 1.0, "dt": 0.01}


@call("sweep.executors.check_executor")
def _():
    return {"field": kind("executor", "name"), "name": kind("inprocess", "choice")}


@call("trajectory.velocity_columns")
def _():
    return {"state_names": kind(("theta", "phi", "theta_dot", "phi_dot"), "names")}


@call("control.qp.solve_qp2")
def _():
    rows = [[1.0, 0.0, -1.0, 1.0], [0.0, 1.0, -1.0, 1.0], [0.6, 0.8, -1.0, 1.0],
            [0.8, -0.6, -1.0, 1.0]]
    return {"h11": 2.0, "h12": 0.1, "h22": 1.0, "f1": 0.3, "f2": -0.2, "rows": arr(rows)}


_RUN: list[object] = []


def _scenario_run() -> tuple[object, object]:
    """The built-in quadruped-tail scenario file and its result (run once, 1.3 s)."""
    if not _RUN:
        from reorient.scenarios.files import BUILTIN_DIR, loads
        sf = loads((BUILTIN_DIR / "quadruped-tail.toml").read_text())
        _RUN.extend([sf, sf.scenario.runner(sf.options)])
    return _RUN[0], _RUN[1]


def _record():
    from reorient.report.record import RunRecord
    sf, result = _scenario_run()
    return RunRecord(sf, result, "reorient run quadruped-tail", "0.0", "2026-01-01T00:00:00Z", 1.5)


#: an empty string is a valid command, version or date (a record made only to compare runs)
_EMPTY = frozenset({"choice"})


@call("report.record.RunRecord")
def _():
    sf, result = _scenario_run()
    return {"scenario": obj(sf), "result": obj(result), "command": kind("reorient run x", "name", _EMPTY),
            "version": kind("0.0", "name", _EMPTY), "date": kind("2026-01-01T00:00:00Z", "name", _EMPTY),
            "elapsed": 1.5}


@call("report.html.render")
def _():
    return {"record": obj(_record()), "figures": {}, "files": ()}


@call("report.write_report")
def _():
    return {"record": obj(_record()), "out": kind(f"{_folder()}/out", "path")}


def _scenario():
    from reorient.scenarios.files import BUILTIN_DIR, loads
    return loads((BUILTIN_DIR / "quadruped-tail.toml").read_text()).scenario


FACTORIES["Scenario"] = _scenario


@call("scenarios.files.defaults_text")
def _():
    return {"sc": obj(_scenario())}


@call("scenarios.files.option_path")
def _():
    return {"sc": obj(_scenario()), "key": kind("task.duration", "name")}


@call("sweep.spec.option_path")
def _():
    return {"sc": obj(_scenario()), "path": kind("task.duration", "name")}


@call("trajectory.EventRecord")
def _():
    # a state of any length is one
    return {"name": kind("touchdown", "name"), "t": 0.1,
            "x": kind(arr([0.1, 0.2]).value, "arr(2,)", frozenset({"shape"}))}


@call("scenarios.studies.StudySpec")
def _():
    return {"number": 1, "parameter": kind("appendage_mass", "name"), "values": (0.5, 1.0),
            "delta_theta": 0.05, "maneuver_time": 0.15, "caption": kind("Fig. 1", "name"),
            "unit": kind("kg", "name")}


@call("sim.hold.RecordedInput")
def _():
    return {"times": arr([0.0, 0.1, 0.2]), "inputs": arr([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]),
            "columns": kind((1, 0), "object")}


@call("scenarios.files.unknown_key")
def _():
    return {"path": kind("task.heigth", "name"), "known": kind(("height", "duration"), "names",
                                                              frozenset({"choice"}))}


@call("sweep.runner.metrics_of")
def _():
    return {"result": obj(_scenario_run()[1])}


@call("explore.session.toml_text")
def _():
    # any text is a header, an empty one too
    return {"data": kind({"name": "x", "task": {"height": 1.0}}, "object"),
            "header": kind("a note", "name", frozenset({"choice"}))}

"""Scenario files: a robot, its motors, a task and a controller in TOML, validated into the
library's dataclasses (:func:`load`, :func:`loads`), and the built-in files (:func:`builtin`).

A file names the scenario it runs in ``[task] scenario`` (``fall``, ``planar``, or any
registered scenario of :mod:`.registry`) and fills its options dataclass from these tables:

* ``[robot]``: ``builder = "hybrid" | "planar" | "two_axis_tail" | "biped"`` with the parts'
  parameters in sub-tables (``[robot.body]``, ``[robot.tail]``, ``[robot.wheels]``,
  ``[robot.yoke]``; keys in :data:`BUILDERS`, omitted keys keep the builder's defaults), or
  ``builder = "urdf"``, ``urdf = "path"`` (relative to the file) and ``[[robot.appendages]]``
  groups (``name``, ``joints``, optional ``ratios`` and ``offsets_deg``);
* ``[motors.GROUP]``: ``stall_torque`` (N m) and ``no_load_speed`` (rad/s) at the output
  (:meth:`Motor.from_output`), or ``voltage`` (V), ``resistance`` (ohm), ``torque_constant``
  (N m/A), ``gear_ratio`` and ``max_current`` (A) (:meth:`Motor.from_datasheet`) with
  optionally ``rotor_inertia`` (kg m², the rotor's spin inertia at the motor shaft; it turns at
  ``gear_ratio`` times the joint rate relative to the body) and ``gear_efficiency`` (in (0, 1]),
  or ``from_urdf = true`` (the URDF joint's effort and velocity); ``current_limit`` (fraction);
  ``voltage`` (V) beside the output values gives the electrical side;
* ``[task]``, ``[controller]``, ``[simulation]``, ``[validation]``: the options (SI units;
  ``[task] tolerance_deg`` the error the task accepts, :mod:`reorient.verdict`;
  ``mujoco = true`` replays the run in MuJoCo, ``bound_deg`` the agreement ``reorient validate``
  asks for, ``max_steps`` the largest run accepted).

Angles are radians except in keys that end in ``_deg`` (degrees) or ``_deg_s`` (deg/s); a
value that looks given in the other unit is a :class:`~reorient.plausible.PlausibilityWarning`
(:mod:`reorient.plausible`), not an error.
``reorient run FILE --set key.path=VALUE`` replaces or adds a key (:func:`apply_settings`;
``robot.tail.mass=0.3``, ``controller.kind=bang-bang``, ``robot.appendages[0].ratios=[1, -1]``).
Unknown keys are errors; every error names the key path and the bound, quoting the value as
written (:class:`ScenarioFileError`: ``robot.tail.mass: must be > 0, got -1.5``).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import tomllib
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reorient import plausible
from reorient._validate import instance, integer
from reorient.constants import G_EARTH
from reorient.errors import InfeasibleError, InvalidParameterError, InvalidTypeError, UnknownNameError
from reorient.files import file_stem
from reorient.motor import Motor
from reorient.results import Result
from reorient.scenarios.registry import SCENARIOS, Scenario, scenario

#: the folder of the built-in scenario files (package data)
BUILTIN_DIR = Path(__file__).with_name("files")
#: MuJoCo agreement ``reorient validate`` asks for when a file gives no ``bound_deg`` (deg)
DEFAULT_BOUND_DEG = 0.01
#: largest number of integrator steps a run may take unless ``simulation.max_steps`` says (a
#: step of the fall or the flight costs about 1-2 ms: some minutes)
DEFAULT_MAX_STEPS = 200_000
#: the scenarios that take a robot from ``[robot]`` (the rest have a fixed robot)
ROBOT_SCENARIOS = ("fall", "planar")

_MISSING = object()


class ScenarioFileError(InvalidParameterError):
    """A scenario file's value is missing, unknown, of the wrong kind or out of bounds:
    ``FILE: key.path: must be BOUND, got VALUE`` (the value as written in the file)."""

    def __init__(self, key: str, value: object, bound: str, file: str = "") -> None:
        self.field, self.value, self.bound, self.file = key, value, bound, file
        got = "" if value is _MISSING else f", got {written(value)}"
        prefix = f"{file}: " if file else ""
        Exception.__init__(self, f"{prefix}{key}: must be {bound}{got}")


def written(value: object) -> str:
    """``value`` as TOML writes it: ``-1.5``, ``[10, 120]``, ``"tail"``, ``true``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, list | tuple):
        return "[" + ", ".join(written(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {written(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


class _Table:
    """One TOML table being read: typed reads by key, every key used once, unknown keys are
    errors (:meth:`done`). ``origin`` records ``dataclass field -> (key path, value as
    written)`` so a dataclass's own error can be reported at the key it came from."""

    def __init__(self, data: Mapping[str, Any], path: str, origin: dict[str, tuple[str, Any]]):
        if not isinstance(data, Mapping):
            raise ScenarioFileError(path, data, "a table")
        self.data, self.path, self.origin, self.used = data, path, origin, set()

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        if key not in self.data:
            if default is _MISSING:
                raise ScenarioFileError(_join(self.path, key), _MISSING, "given")
            return default
        self.used.add(key)
        return self.data[key]

    def value(self, key: str, kind: str, field: str | None = None, default: Any = _MISSING) -> Any:
        """``key`` as ``kind`` (``float``, ``int``, ``str``, ``bool``, ``floats``, ``strs``, or
        ``deg``/``degs`` read in degrees and returned in radians); ``field`` records its
        origin."""
        if key not in self.data:
            return self.raw(key, default)
        raw = self.raw(key)
        out = _convert(raw, kind, _join(self.path, key))
        if field is not None:
            self.origin[field] = (_join(self.path, key), raw)
        return out

    def table(self, key: str) -> _Table | None:
        if key not in self.data:
            return None
        return _Table(self.raw(key), _join(self.path, key), self.origin)

    def done(self, known: Sequence[str] = ()) -> None:
        """Refuse the keys not read, naming the ``known`` keys of the table."""
        extra = [k for k in self.data if k not in self.used]
        if extra:
            names = ", ".join(sorted(set(known) | self.used)) or "no keys"
            raise ScenarioFileError(_join(self.path, extra[0]), _MISSING,
                                    f"one of the table's keys (unknown key; it takes {names})")


def _number(raw: Any, key: str, kind: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise ScenarioFileError(key, raw, f"a number ({kind})")
    if not math.isfinite(raw):
        raise ScenarioFileError(key, raw, "a finite number")
    return float(raw)


def _convert(raw: Any, kind: str, key: str) -> Any:
    if kind in ("float", "deg"):
        v = _number(raw, key, "degrees" if kind == "deg" else "SI units")
        if kind == "deg":
            plausible.check(key, v, degrees=True)
        return math.radians(v) if kind == "deg" else v
    if kind == "int":
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise ScenarioFileError(key, raw, "an integer")
        return raw
    if kind == "bool":
        if not isinstance(raw, bool):
            raise ScenarioFileError(key, raw, "true or false")
        return raw
    if kind == "str":
        if not isinstance(raw, str):
            raise ScenarioFileError(key, raw, "a string")
        return raw
    if kind == "strs":
        if not (isinstance(raw, list) and all(isinstance(v, str) for v in raw)):
            raise ScenarioFileError(key, raw, "a list of strings")
        return tuple(raw)
    if kind in ("floats", "degs"):
        if not isinstance(raw, list):
            raise ScenarioFileError(key, raw, "a list of numbers")
        values = [_number(v, key, kind) for v in raw]
        if kind == "degs":
            plausible.check(key, values, degrees=True)
        return tuple(math.radians(v) for v in values) if kind == "degs" else tuple(values)
    if kind == "inertia":  # three principal moments, or a 3x3 matrix
        if isinstance(raw, list) and len(raw) == 3 and all(isinstance(r, list) for r in raw):
            return np.array([_convert(r, "floats", key) for r in raw])
        values = _convert(raw, "floats", key)
        if len(values) != 3:
            raise ScenarioFileError(key, raw, "3 principal moments [Ixx, Iyy, Izz] or a 3x3 matrix "
                                    "(kg m^2)")
        return np.diag(values)
    raise ValueError(kind)


#: per builder: sub-table -> {key: (dataclass field, kind)}; angles in degrees where the key says
BUILDERS: dict[str, dict[str, dict[str, tuple[str, str]]]] = {
    "hybrid": {
        "body": {"mass": ("body_mass", "float"), "inertia": ("body_inertia", "inertia")},
        "tail": {"mass": ("tail_mass", "float"), "length": ("l_T", "float"),
                 "hinge_offset": ("l_B", "float"), "inertia": ("tail_inertia", "inertia"),
                 "limits_deg": ("tail_limits", "degs")},
        "wheels": {"mass": ("wheel_mass", "float"), "inertia": ("wheel_inertia", "floats"),
                   "spacing_x": ("a", "float"), "spacing_y": ("b", "float"),
                   "outboard": ("c", "float"), "depth": ("d", "float")},
    },
    "planar": {
        "body": {"mass": ("body_mass", "float"), "inertia": ("body_inertia", "float")},
        "tail": {"mass": ("appendage_mass", "float"), "inertia": ("appendage_inertia", "float"),
                 "length": ("appendage_length", "float"), "hinge_offset": ("hinge_offset", "float"),
                 "limits_deg": ("limits", "degs")},
    },
    "two_axis_tail": {
        "body": {"mass": ("body_mass", "float"), "inertia": ("body_inertia", "inertia")},
        "yoke": {"mass": ("yoke_mass", "float"), "inertia": ("yoke_inertia", "inertia")},
        "tail": {"mass": ("tail_mass", "float"), "inertia": ("tail_inertia", "inertia"),
                 "length": ("l_T", "float"), "hinge_offset": ("l_B", "float"),
                 "yaw_limits_deg": ("yaw_limits", "degs"),
                 "pitch_limits_deg": ("pitch_limits", "degs")},
    },
    "biped": {},
    "urdf": {},
}
#: per builder: motor group name -> the parameters' motor field
BUILDER_MOTORS = {"hybrid": {"tail": "tail_motor", "wheel": "wheel_motor"},
                  "planar": {"tail": "motor"},
                  "two_axis_tail": {"tail_yaw": "yaw_motor", "tail_pitch": "pitch_motor"},
                  "biped": {}}

_OUTPUT_KEYS = ("stall_torque", "no_load_speed")
_DATASHEET_KEYS = ("voltage", "resistance", "torque_constant")
#: a real actuator's keys beside the datasheet's (:class:`reorient.motor.Motor`)
_ACTUATOR_KEYS = ("rotor_inertia", "gear_efficiency")
_MOTOR_KEYS = (*_OUTPUT_KEYS, *_DATASHEET_KEYS, "gear_ratio", "max_current", "current_limit",
               "from_urdf", *_ACTUATOR_KEYS)


def _build(factory: Callable[..., Any], fields: Mapping[str, Any], t: _Table, file: str) -> Any:
    """``factory(**fields)``, its :class:`InvalidParameterError` reported at the key the field
    came from (:attr:`_Table.origin`)."""
    try:
        return factory(**fields)
    except ScenarioFileError:
        raise
    except InvalidParameterError as exc:
        raise _located(exc, t.origin, file) from None


def _located(exc: InvalidParameterError, origin: Mapping[str, tuple[str, Any]],
             file: str) -> ScenarioFileError:
    name = exc.field
    for field, (key, raw) in origin.items():
        if name == field or name.startswith((f"{field}.", f"{field} ", f"{field}[")):
            return ScenarioFileError(key, raw, exc.bound, file)
    return ScenarioFileError(name, exc.value, exc.bound, file)


def _motor(t: _Table, file: str, urdf_limits: Any = None) -> Motor:
    beta = t.value("current_limit", "float", "current_limit", default=None)
    keys = set(t.data)
    datasheet = bool(keys & {"resistance", "torque_constant"})
    if keys & set(_OUTPUT_KEYS) and datasheet:
        raise ScenarioFileError(t.path, sorted(keys), f"either {list(_OUTPUT_KEYS)} at the output or "
                                f"{list(_DATASHEET_KEYS)} (+ gear_ratio, max_current), not both", file)
    actuator = {k: t.value(k, "float", k) for k in _ACTUATOR_KEYS if t.has(k)}
    if t.has("from_urdf"):
        if not t.value("from_urdf", "bool") or urdf_limits is None:
            raise ScenarioFileError(_join(t.path, "from_urdf"), t.data["from_urdf"],
                                    "true, on a URDF robot's group")
        try:  # the group's joints' efforts summed along its ratios (AppendageGroup.urdf_limits)
            limits = urdf_limits()
        except InvalidParameterError as exc:
            raise ScenarioFileError(_join(t.path, "from_urdf"), True, f"false: {exc}", file) from None
        fields = {"stall_torque": limits.effort, "no_load_speed": limits.velocity}
        t.origin.update({"stall_torque": (t.path, t.data), "no_load_speed": (t.path, t.data)})
        factory: Callable[..., Motor] = Motor.from_output
    elif datasheet:
        fields = {k: t.value(k, "float", k) for k in _DATASHEET_KEYS}
        fields["gear_ratio"] = t.value("gear_ratio", "float", "gear_ratio", default=1.0)
        fields["max_current"] = t.value("max_current", "float", "max_current", default=None)
        fields.update(actuator)
        factory = Motor.from_datasheet
        # the output line is derived from every datasheet value: its errors name the table
        t.origin.update({k: (t.path, t.data) for k in ("stall_torque", "no_load_speed")})
        if beta is not None:
            raise ScenarioFileError(_join(t.path, "current_limit"), beta,
                                    "absent with datasheet values (give max_current in A)", file)
    else:
        fields = {k: t.value(k, "float", k) for k in _OUTPUT_KEYS}
        if t.has("voltage"):
            fields["voltage"] = t.value("voltage", "float", "voltage")
        factory = Motor.from_output
    if actuator and not datasheet:
        key = sorted(actuator)[0]
        raise ScenarioFileError(_join(t.path, key), t.data[key], "given with the datasheet values "
                                "(voltage, resistance, torque_constant, gear_ratio): a rotor spins "
                                "at the motor shaft, behind the gearbox", file)
    if beta is not None:
        fields["current_limit"] = beta
    t.done(_MOTOR_KEYS)
    return _build(factory, fields, t, file)


def _read_motors(doc: _Table, groups: Sequence[str], file: str,
                 urdf_limits: Mapping[str, Any] | None = None) -> dict[str, Motor]:
    motors = doc.table("motors")
    if motors is None:
        return {}
    out = {}
    for name in list(motors.data):
        if name not in groups:
            raise ScenarioFileError(_join("motors", name), _MISSING,
                                    f"a motor of one of the robot's groups {list(groups)}", file)
        t = motors.table(name)
        out[name] = _motor(t, file, None if urdf_limits is None else urdf_limits[name])  # type: ignore[arg-type]
    motors.done()
    return out


def _read_robot(doc: _Table, base: Path, file: str) -> Any:
    """The robot of ``[robot]`` and ``[motors]``: :class:`HybridParams`, :class:`PlanarTwoBody`
    with its motor, or a :class:`RobotSpec` (two-axis tail, URDF)."""
    from reorient.models.hybrid import HybridParams
    from reorient.robot.tail2 import TwoAxisTailParams, two_axis_tail

    robot = doc.table("robot")
    if robot is None:
        if doc.has("motors"):
            raise ScenarioFileError("motors", _MISSING, "given with the [robot] they drive", file)
        return None
    builder = robot.value("builder", "str")
    if builder not in BUILDERS:
        raise ScenarioFileError("robot.builder", builder, f"one of {list(BUILDERS)}", file)
    if builder == "urdf":
        return _read_urdf(doc, robot, base, file)
    fields: dict[str, Any] = {}
    for part, keys in BUILDERS[builder].items():
        t = robot.table(part)
        if t is None:
            continue
        for key, (field, kind) in keys.items():
            if t.has(key):
                fields[field] = t.value(key, kind, field)
        t.done(tuple(keys))
    robot.done(("builder", *BUILDERS[builder]))
    motors = _read_motors(doc, tuple(BUILDER_MOTORS[builder]), file)
    fields.update({BUILDER_MOTORS[builder][g]: m for g, m in motors.items()})
    for g in motors:
        robot.origin[BUILDER_MOTORS[builder][g]] = (f"motors.{g}", doc.data["motors"][g])
    if builder == "hybrid":
        return _build(lambda **kw: dataclasses.replace(HybridParams.default(), **kw), fields, robot, file)
    if builder == "planar":
        from reorient.models.presets import machairas_quadruped

        motor = fields.pop("motor", None)
        return _build(lambda **kw: dataclasses.replace(machairas_quadruped(), **kw), fields, robot,
                      file), motor
    if builder == "two_axis_tail":
        return two_axis_tail(_build(TwoAxisTailParams, fields, robot, file))
    return "biped"  # its parameters are fixed: no parts, no motors (checked above)


def _read_urdf(doc: _Table, robot: _Table, base: Path, file: str) -> Any:
    from reorient.robot import RobotSpec
    from reorient.robot.parts import AppendageGroup

    rel = robot.value("urdf", "str")
    path = (base / rel).resolve()
    if not path.is_file():
        raise ScenarioFileError("robot.urdf", rel, f"a URDF file (none at {path})", file)
    raw_groups = robot.raw("appendages")
    if not (isinstance(raw_groups, list) and raw_groups):
        raise ScenarioFileError("robot.appendages", raw_groups, "a list of [[robot.appendages]] tables",
                                file)
    try:
        spec = RobotSpec.from_urdf(path)
    except InvalidParameterError as exc:
        raise ScenarioFileError("robot.urdf", rel, f"a readable URDF ({exc})", file) from None
    groups = []
    for i, g in enumerate(raw_groups):
        t = _Table(g, f"robot.appendages[{i}]", robot.origin)
        name = t.value("name", "str")
        joints = t.value("joints", "strs")
        for j in joints:
            if j not in spec.moving_joints:
                raise ScenarioFileError(f"{t.path}.joints", j, f"a moving joint of the URDF "
                                        f"{list(spec.moving_joints)}", file)
        ratios = t.value("ratios", "floats", default=())
        offsets = t.value("offsets_deg", "degs", default=())
        t.done(("name", "joints", "ratios", "offsets_deg"))
        where = f"appendage group {name!r}"
        keys = {"joints": "joints", "ratios": "ratios", "ratio": "ratios", "offsets": "offsets_deg",
                "offset": "offsets_deg"}  # AppendageGroup's error fields -> the file's keys
        groups.append((name, joints, ratios, offsets, {f"{where} {k}": (f"{t.path}.{v}", g.get(v))
                                                      for k, v in keys.items()}))
    robot.done(("builder", "urdf", "appendages"))
    parts = []
    for name, joints, ratios, offsets, origin in groups:
        robot.origin.update(origin)
        parts.append(_build(AppendageGroup, {"name": name, "joints": joints, "ratios": ratios,
                                             "offsets": offsets}, robot, file))
    grouped = RobotSpec.from_urdf(path, appendages=[tuple(g[1]) for g in groups])
    grouped = _build(lambda **kw: dataclasses.replace(grouped, **kw), {"appendages": tuple(parts)},
                     robot, file)
    by_name = {j.name: j for j in grouped.joints}
    limits = {g.name: functools.partial(g.urdf_limits, by_name) for g in grouped.appendages}
    motors = _read_motors(doc, [g[0] for g in groups], file, limits)
    return dataclasses.replace(grouped, appendages=tuple(
        dataclasses.replace(g, motor=motors.get(g.name)) for g in grouped.appendages))


@dataclass(frozen=True)
class ScenarioFile:
    """A scenario file read and validated: its :attr:`scenario` (runner + options dataclass),
    the :attr:`options` it fills, the text as given and where it came from."""

    name: str
    description: str
    text: str
    path: Path | None
    scenario: Scenario[Any]
    options: Any
    bound: float
    """MuJoCo agreement asked for by ``reorient validate`` (rad)."""
    mujoco: bool
    """Whether the run is replayed in MuJoCo (``validation.mujoco``)."""

    def run(self) -> Result:
        """Run the scenario with :attr:`options`."""
        return self.scenario.run(self.options)

    def validating(self) -> ScenarioFile:
        """The same scenario with the MuJoCo replay on."""
        if "validate" not in {f.name for f in dataclasses.fields(self.options)}:
            raise InvalidParameterError("scenario", self.scenario.name,
                                        f"a scenario with a MuJoCo twin ({', '.join(ROBOT_SCENARIOS)})")
        return dataclasses.replace(self, options=dataclasses.replace(self.options, validate=True),
                                   mujoco=True)


def _scenario(name: str) -> Scenario[Any]:
    if name == "planar":
        from reorient.scenarios.planar import planar_scenario

        return planar_scenario()
    return scenario(name)


#: per scenario with its own schema: section -> {key: (options field, kind)}
_SCHEMAS: dict[str, dict[str, dict[str, tuple[str, str]]]] = {
    "fall": {
        "task": {"height": ("height", "float"), "yaw_deg": ("yaw", "deg"), "pitch_deg": ("pitch", "deg"),
                 "roll_deg": ("roll", "deg"), "rate_deg_s": ("initial_rate", "degs"),
                 "configurations": ("configurations", "strs"),
                 "initial_shape": ("initial_shape", "floats"),
                 "initial_shape_deg": ("initial_shape", "degs"),
                 "tolerance_deg": ("tolerance", "deg")},
        "controller": {"gain": ("gain", "float"), "reference_fraction": ("reference_fraction", "float"),
                       "weights": ("weights", "floats"), "control_period": ("control_period", "float"),
                       "replan_period": ("replan_period", "float")},
        "simulation": {"dt": ("dt", "float"), "engine": ("engine", "str")},
    },
    "planar": {
        "task": {"rotation_deg": ("rotation", "deg"), "duration": ("duration", "float"),
                 "q0_deg": ("q0", "deg"), "tolerance_deg": ("tolerance", "deg")},
        "controller": {"kp": ("kp", "float"), "kv": ("kv", "float")},
        "simulation": {"dt": ("dt", "float"), "settle": ("settle", "float")},
    },
}
#: options of the registered scenarios that are angles (rad): ``NAME_deg`` gives them in degrees
ANGLE_OPTIONS = frozenset({"stroke", "center", "q0", "posture", "initial_attitude", "rotation"})
_CONTROLLER_KINDS = {"fall": ("qp", "plan"), "planar": ("quintic", "plan", "bang-bang")}


def _generic_schema(sc: Scenario[Any]) -> dict[str, dict[str, tuple[str, str]]]:
    """Keys of a registered scenario: its text-settable options (:meth:`Scenario.settable`),
    ``dt`` and ``steps`` under ``[simulation]``, the rest under ``[task]``; the angles of
    :data:`ANGLE_OPTIONS` (rad) are also accepted in degrees as ``NAME_deg``."""
    hints = typing.get_type_hints(sc.options)
    schema: dict[str, dict[str, tuple[str, str]]] = {"task": {}, "simulation": {}}
    for name, default in sc.settable().items():
        kind = {int: "int", float: "float", str: "str"}.get(hints[name])
        if kind is None:  # a tuple of one of them
            kind = "strs" if default and isinstance(default[0], str) else "floats"
        section = "simulation" if name in ("dt", "steps") else "task"
        schema[section][name] = (name, kind)
        if name in ANGLE_OPTIONS:
            schema[section][f"{name}_deg"] = (name, "deg" if kind == "float" else "degs")
    return schema


def _setting_value(text: str) -> Any:
    """A ``--set`` value as a TOML value (``20``, ``[1, 2]``, ``true``, ``"x"``), else the text
    itself as a string (``bang-bang``)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _path_steps(key: str) -> list[str | int]:
    """``robot.appendages[0].name`` as ``["robot", "appendages", 0, "name"]``."""
    steps: list[str | int] = []
    for part in key.split("."):
        name, _, rest = part.partition("[")
        if not name:
            raise ScenarioFileError(key, _MISSING, "a key path (table.key, e.g. task.rotation_deg)")
        steps.append(name)
        for index in rest.split("[") if rest else ():
            if not (index.endswith("]") and index[:-1].isdigit()):
                raise ScenarioFileError(key, _MISSING, "a key path with [N] indices")
            steps.append(int(index[:-1]))
    return steps


def apply_settings(data: dict[str, Any], settings: Mapping[str, str]) -> None:
    """Set ``key.path = value`` in the parsed file ``data`` (tables created as needed; the
    value read as TOML, :func:`_setting_value`); the keys are checked as the file's are."""
    for key, text in settings.items():
        node: Any = data
        steps = _path_steps(key)
        for i, step in enumerate(steps[:-1]):
            nxt = steps[i + 1]
            if isinstance(step, int):
                ok = isinstance(node, list) and step < len(node)
            else:
                ok = isinstance(node, dict)
                if ok and step not in node:
                    node[step] = {} if isinstance(nxt, str) else []
            if not ok:
                raise ScenarioFileError(key, _MISSING, "a key path into the file's tables (the table "
                                        "or array it names is not one)")
            node = node[step]
        last = steps[-1]
        if isinstance(last, int) or not isinstance(node, dict):
            raise ScenarioFileError(key, _MISSING, "a key path ending in a table's key")
        node[last] = _setting_value(text)


def loads(text: str, name: str = "scenario", base: Path | None = None, file: str = "",
          settings: Mapping[str, str] | None = None) -> ScenarioFile:
    """Validate scenario-file ``text`` (module docstring); ``base`` is the folder relative
    paths (a URDF) start from, ``file`` the name errors are prefixed with. ``settings``
    (``{"task.rotation_deg": "20"}``, ``reorient run FILE --set``) replace or add keys before
    the file is checked (:func:`apply_settings`); the text then records them as comments."""
    if not isinstance(text, str):
        raise InvalidTypeError("text", text, f"a scenario file's text (str), not {type(text).__name__}")
    if settings is not None:
        instance("settings", settings, Mapping)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioFileError("TOML", _MISSING, f"valid TOML ({exc})", file) from None
    if settings:
        try:
            apply_settings(data, settings)
        except ScenarioFileError as exc:
            raise ScenarioFileError(exc.field, exc.value, exc.bound, file) from None
        text = doc_text(text) + "\n# set on the command line (--set):\n" + "".join(
            f"# {k} = {written(_setting_value(v))}\n" for k, v in settings.items())
    origin: dict[str, tuple[str, Any]] = {}
    doc = _Table(data, "", origin)
    try:
        return _read(doc, name, Path.cwd() if base is None else base, file, text)
    except ScenarioFileError as exc:
        if exc.file or not file:
            raise
        raise ScenarioFileError(exc.field, exc.value, exc.bound, file) from None


def _read(doc: _Table, name: str, base: Path, file: str, text: str) -> ScenarioFile:
    name = doc.value("name", "str", default=name)
    try:
        file_stem(name)  # the report's files are named after it
    except InvalidParameterError as exc:
        raise ScenarioFileError("name", exc.value, exc.bound, file) from None
    description = doc.value("description", "str", default="")
    task = doc.table("task")
    if task is None:
        raise ScenarioFileError("task", _MISSING, "a [task] table with scenario = one of "
                                f"{['planar', *SCENARIOS]}", file)
    kind = task.value("scenario", "str")
    if kind != "planar" and kind not in SCENARIOS:
        raise ScenarioFileError("task.scenario", kind, f"one of {['planar', *SCENARIOS]}", file)
    sc = _scenario(kind)
    robot = _read_robot(doc, base, file)
    fields: dict[str, Any] = {}
    if robot is not None and robot != "biped":
        if kind not in ROBOT_SCENARIOS:
            raise ScenarioFileError("robot", _MISSING, f"absent for scenario {kind!r} (its robot is "
                                    f"fixed; scenarios with a robot: {list(ROBOT_SCENARIOS)})", file)
        if kind == "planar":
            if not isinstance(robot, tuple):
                raise ScenarioFileError("robot.builder", doc.data["robot"]["builder"],
                                        '"planar" for scenario "planar"', file)
            fields["model"], fields["motor"] = robot
            doc.origin["model"] = ("robot", doc.data["robot"])
        else:
            if isinstance(robot, tuple):
                raise ScenarioFileError("robot.builder", "planar", "a 3-D robot for scenario 'fall' "
                                        "(hybrid, two_axis_tail, urdf)", file)
            fields["robot"] = robot
            doc.origin["robot"] = ("robot", doc.data["robot"])
    elif robot == "biped" and not kind.startswith("biped"):
        raise ScenarioFileError("robot.builder", "biped", f"a robot scenario {kind!r} takes", file)
    schema = _SCHEMAS.get(kind) or _generic_schema(sc)
    tables = {"task": task}
    max_steps = DEFAULT_MAX_STEPS
    for section in ("controller", "simulation"):
        t = doc.table(section)
        if t is not None:
            tables[section] = t
    for section, t in tables.items():
        keys = schema.get(section, {})
        if section == "controller" and t.has("kind"):
            choice = t.value("kind", "str")
            kinds = _CONTROLLER_KINDS.get(kind, ())
            if choice not in kinds:
                raise ScenarioFileError("controller.kind", choice, f"one of {list(kinds)} for scenario "
                                        f"{kind!r}" if kinds else f"absent: {kind!r} has one controller",
                                        file)
            if kind in ("planar", "fall"):
                fields["controller"] = choice
        if section == "simulation" and t.has("max_steps"):
            max_steps = t.value("max_steps", "int")
            if max_steps < 1:
                raise ScenarioFileError("simulation.max_steps", max_steps, ">= 1", file)
        for key, (field, k) in keys.items():
            if t.has(key):
                if field in fields:
                    raise ScenarioFileError(_join(section, key), t.data[key],
                                            f"given once (also set as {doc.origin[field][0]})", file)
                fields[field] = t.value(key, k, field)
                if field in ANGLE_OPTIONS and k in ("float", "floats"):  # radians
                    plausible.check(_join(section, key), fields[field], degrees=False)
        extra = {"controller": ("kind",), "simulation": ("max_steps",)}.get(section, ("scenario",))
        t.done((*keys, *extra))
    if kind == "fall" and {"yaw", "pitch", "roll"} & set(fields):
        from reorient.scenarios.fall import FallOptions

        yaw, pitch, roll = FallOptions.initial_attitude
        fields["initial_attitude"] = (fields.pop("yaw", yaw), fields.pop("pitch", pitch),
                                      fields.pop("roll", roll))
        for axis in ("yaw", "pitch", "roll"):
            if axis in doc.origin:
                doc.origin.setdefault("initial_attitude", doc.origin[axis])
    validation = doc.table("validation")
    mujoco, bound_deg = False, DEFAULT_BOUND_DEG
    if validation is not None:
        mujoco = validation.value("mujoco", "bool", default=False)
        bound_deg = validation.value("bound_deg", "float", default=DEFAULT_BOUND_DEG)
        if bound_deg <= 0.0:
            raise ScenarioFileError("validation.bound_deg", validation.data["bound_deg"], "> 0", file)
        validation.done(("mujoco", "bound_deg"))
    has_twin = kind in ROBOT_SCENARIOS
    if mujoco and not has_twin:
        raise ScenarioFileError("validation.mujoco", True, f"false for scenario {kind!r} (no MuJoCo "
                                f"twin; scenarios with one: {list(ROBOT_SCENARIOS)})", file)
    if has_twin:
        fields["validate"] = mujoco
    doc.done(("name", "description", "robot", "motors", "task", "controller", "simulation", "validation"))
    options = _build(sc.options, fields, doc, file)
    try:
        check_size(kind, options, max_steps, file)
    except ScenarioFileError:
        raise
    except InvalidParameterError as exc:
        raise _located(exc, doc.origin, file) from None
    return ScenarioFile(name, description, doc_text(text), None, sc, options,
                        math.radians(bound_deg), mujoco)


def doc_text(text: str) -> str:
    """The file's text as given (trailing whitespace trimmed, one final newline)."""
    if not isinstance(text, str):
        raise InvalidTypeError("text", text, f"the file's text (a str), not {type(text).__name__}")
    return text.rstrip() + "\n"


def predicted_steps(kind: str, options: Any) -> int:
    """Integrator steps the run of ``options`` will take (every configuration of a fall, every
    strategy of a flight); 0 for the scenarios not counted. A count too large to be a number
    (``height = 1e308``) is an :class:`InvalidParameterError` naming the option that makes it."""
    if not isinstance(kind, str):
        raise InvalidTypeError("kind", kind, f"a scenario name, not {type(kind).__name__}")
    try:
        sc = _scenario(kind)
    except InvalidParameterError as exc:
        raise UnknownNameError("kind", kind, exc.bound) from None
    instance("options", options, sc.options)
    if kind == "fall":
        from reorient.scenarios.fall import configurations, fall_step

        runs = len(configurations(options.spec, options.configurations))
        return _steps("height", options.height, math.sqrt(2.0 * options.height / G_EARTH),
                      fall_step(options)) * runs
    if kind == "planar":
        longer = "settle" if options.settle > options.duration else "duration"
        return _steps(longer, getattr(options, longer), options.duration + options.settle, options.dt)
    if kind == "biped-flight":
        from reorient.scenarios.biped import STRATEGIES

        return _steps("flight_time", options.flight_time, options.flight_time,
                      options.dt) * len(STRATEGIES)
    return 0


def _steps(field: str, value: float, seconds: float, dt: float) -> int:
    """``ceil(seconds / dt)``, or a typed error naming ``field`` when it is not finite."""
    if not dt > 0.0:  # a zero or negative step is the options' own error to name; not a count
        raise InvalidParameterError("dt", dt, "> 0")
    ratio = seconds / dt
    if not math.isfinite(ratio):
        raise InvalidParameterError(field, value, f"small enough that the run takes a finite "
                                    f"number of steps of dt = {dt:g} s")
    return math.ceil(ratio)


def check_size(kind: str, options: Any, max_steps: int = DEFAULT_MAX_STEPS, file: str = "") -> None:
    """Refuse a run of scenario ``kind`` that would take more than ``max_steps`` integrator steps
    (:func:`predicted_steps`), before it starts: :class:`InfeasibleError` with the count."""
    if integer("max_steps", max_steps) < 1:
        raise InvalidParameterError("max_steps", max_steps, ">= 1")
    if not isinstance(file, str):
        raise InvalidTypeError("file", file, f"a file name (str), not {type(file).__name__}")
    n = predicted_steps(kind, options)
    if n > max_steps:
        prefix = f"{file}: " if file else ""
        count = f"{n:,}" if n < 10**12 else f"about 10^{len(str(n)) - 1}"
        raise InfeasibleError(f"{prefix}the run would take {count} integrator steps, over the limit of "
                              f"{max_steps:,}: shorten it, take a larger dt, or lift the limit with "
                              f"simulation.max_steps = {count.replace(',', '')} in a scenario file")


def builtin() -> dict[str, Path]:
    """The built-in scenario files by name (their file stem)."""
    return {p.stem: p for p in sorted(BUILTIN_DIR.glob("*.toml"))}


def source(name_or_path: str | Path) -> tuple[str, Path]:
    """The text and path of a scenario file: a path to a file, or a built-in name."""
    if not isinstance(name_or_path, str | Path) or not str(name_or_path):
        raise InvalidTypeError("name_or_path", name_or_path, "a scenario file's path or a built-in name")
    path = Path(name_or_path)
    files = builtin()
    if str(name_or_path) in files:
        path = files[str(name_or_path)]
    elif not path.is_file():
        what = "an existing file" if path.suffix == ".toml" or path.parent != Path() else \
            f"a scenario file or a built-in scenario {sorted(files)}"
        raise ScenarioFileError("scenario", str(name_or_path), what)
    try:
        return path.read_text(encoding="utf-8"), path
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioFileError("scenario", str(name_or_path), f"a readable UTF-8 file ({exc})") from None


def load(name_or_path: str | Path, settings: Mapping[str, str] | None = None) -> ScenarioFile:
    """Read and validate a scenario file (a path, or a built-in name, :func:`builtin`), with
    ``settings`` applied (:func:`loads`)."""
    if settings is not None:
        instance("settings", settings, Mapping)
    text, path = source(name_or_path)
    loaded = loads(text, name=path.stem, base=path.parent, file=path.name, settings=settings)
    return dataclasses.replace(loaded, path=path)


def describe(name: str) -> str:
    """The ``description`` of built-in file ``name`` (its first line)."""
    files = builtin()
    if not isinstance(name, str) or name not in files:
        raise UnknownNameError("name", name, f"one of the built-in files {tuple(files)}")
    data = tomllib.loads(files[name].read_text(encoding="utf-8"))
    return str(data.get("description", "")).splitlines()[0] if data.get("description") else ""


__all__ = ["BUILDERS", "BUILTIN_DIR", "ScenarioFile", "ScenarioFileError", "apply_settings", "builtin",
           "check_size", "describe", "load", "loads", "predicted_steps", "source", "written"]

"""Scenario files: a robot, its motors, a task and a controller in TOML, validated into the
library's dataclasses (:func:`load`, :func:`loads`), and the built-in files (:func:`builtin`).

A file names the scenario it runs in ``[task] scenario`` (``fall``, ``planar``, or any
registered scenario of :mod:`.registry`) and fills its options dataclass from these tables (each
scenario's keys, controller kinds, robot builders and step count are its registry entry's:
:class:`~reorient.scenarios.registry.Scenario`):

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
import difflib
import functools
import json
import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reorient import plausible
from reorient._validate import instance, integer, label, sequence_of
from reorient.errors import InfeasibleError, InvalidParameterError, InvalidTypeError, UnknownNameError
from reorient.files import file_stem
from reorient.motor import Motor
from reorient.results import Result
from reorient.scenarios.registry import OPTION_TABLES, SCENARIOS, Scenario, scenario

#: the folder of the built-in scenario files (package data)
BUILTIN_DIR = Path(__file__).with_name("files")
#: MuJoCo agreement ``reorient validate`` asks for when a file gives no ``bound_deg`` (deg)
DEFAULT_BOUND_DEG = 0.01
#: largest number of integrator steps a run may take unless ``simulation.max_steps`` says (a
#: step of the fall or the flight costs about 1-2 ms: some minutes)
DEFAULT_MAX_STEPS = 200_000
#: the top-level keys and tables of a scenario file
FILE_KEYS = ("name", "description", "robot", "motors", "task", "controller", "simulation",
             "validation")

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
        """Refuse the keys not read, naming the ``known`` keys of the table (and the nearest
        one to a misspelt key)."""
        extra = [k for k in self.data if k not in self.used]
        if extra:
            raise unknown_key(_join(self.path, extra[0]), sorted(set(known) | self.used))


def unknown_key(path: str, known: Sequence[str]) -> ScenarioFileError:
    """The error of an unknown key ``path`` (``task.heigth``) in a table that takes ``known``,
    naming the nearest known key when one is close (``did you mean height?``)."""
    path, known = label("path", path), sequence_of("known", known, str)
    names = ", ".join(known) or "no keys"
    near = difflib.get_close_matches(path.rsplit(".", 1)[-1], list(known), n=1)
    hint = f"; did you mean {near[0]}?" if near else ""
    return ScenarioFileError(path, _MISSING, f"one of the table's keys (unknown key; it takes "
                             f"{names}){hint}")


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


def _build(factory: Callable[..., Any], fields: Mapping[str, Any], t: _Table, file: str,
           sc: Scenario[Any] | None = None) -> Any:
    """``factory(**fields)``, its :class:`InvalidParameterError` reported at the key the field
    came from (:attr:`_Table.origin`), or at the key of scenario ``sc`` that sets it."""
    try:
        return factory(**fields)
    except ScenarioFileError:
        raise
    except InvalidParameterError as exc:
        raise _located(exc, t.origin, file, sc) from None


def _located(exc: InvalidParameterError, origin: Mapping[str, tuple[str, Any]],
             file: str, sc: Scenario[Any] | None = None) -> ScenarioFileError:
    """``exc`` at the key path its field came from (``origin``), or, for an option the file
    left at its default, at the key path that sets it (:meth:`Scenario.key_path`)."""
    name = exc.field
    for field, (key, raw) in origin.items():
        if name == field or name.startswith((f"{field}.", f"{field} ", f"{field}[")):
            return ScenarioFileError(key, raw, exc.bound, file)
    path = sc.key_path(name) if sc is not None and isinstance(name, str) else None
    return ScenarioFileError(path or name, exc.value, exc.bound, file)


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
    balance = robot.value("balance_inertia", "bool", default=False)
    try:
        spec = RobotSpec.from_urdf(path, balance_inertia=balance)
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
    robot.done(("builder", "urdf", "appendages", "balance_inertia"))
    parts = []
    for name, joints, ratios, offsets, origin in groups:
        robot.origin.update(origin)
        parts.append(_build(AppendageGroup, {"name": name, "joints": joints, "ratios": ratios,
                                             "offsets": offsets}, robot, file))
    grouped = RobotSpec.from_urdf(path, appendages=[tuple(g[1]) for g in groups],
                                  balance_inertia=balance)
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
        if not self.scenario.twin:
            raise InvalidParameterError("scenario", self.scenario.name,
                                        f"a scenario with a MuJoCo twin ({', '.join(twin_scenarios())})")
        return dataclasses.replace(self, options=dataclasses.replace(self.options, validate=True),
                                   mujoco=True)


def twin_scenarios() -> list[str]:
    """The scenarios that replay in MuJoCo (:attr:`Scenario.twin`)."""
    return [name for name, sc in SCENARIOS.items() if sc.twin]


def robot_scenarios() -> list[str]:
    """The scenarios that take a ``[robot]`` of a builder with parts (not a fixed robot)."""
    return [name for name, sc in SCENARIOS.items() if set(sc.robots) - {"biped"}]


def _robot_fields(builder: str, robot: Any) -> dict[str, Any]:
    """The options a ``[robot]`` of ``builder`` fills: a planar body and its motor, nothing
    for the fixed biped, else the 3-D robot."""
    if builder == "planar":
        model, motor = robot
        return {"model": model, "motor": motor}
    return {} if builder == "biped" else {"robot": robot}


def _assemble(fields: dict[str, Any], options: type, origin: dict[str, tuple[str, Any]]) -> None:
    """Fold the items ``NAME[i]`` of ``fields`` (``initial_attitude[1]`` from ``pitch_deg``)
    into the tuple option ``NAME``, its other items the options' defaults."""
    items: dict[str, dict[int, Any]] = {}
    for key in [k for k in fields if "[" in k]:
        name, _, index = key.partition("[")
        items.setdefault(name, {})[int(index.rstrip("]"))] = fields.pop(key)
        if key in origin:
            origin.setdefault(name, origin[key])
    for name, given in items.items():
        value = list(getattr(options, name))
        for i, v in given.items():
            value[i] = v
        fields[name] = tuple(value)


def option_path(sc: Scenario[Any], key: str) -> tuple[str, Callable[[Any], Any]]:
    """The options key path (:mod:`reorient.sweep.spec`) that the file key path ``key`` of
    scenario ``sc`` sets, and the conversion of its value: ``task.flight_time`` ->
    ``flight_time``; ``task.pitch_deg`` -> ``initial_attitude.1``, degrees to radians;
    ``controller.kind`` -> ``controller``. An unknown key is a :class:`ScenarioFileError`
    naming the table's keys (and the nearest one)."""
    instance("sc", sc, Scenario)
    section, _, name = label("key", key).partition(".")
    keys = sc.keys()
    if section not in OPTION_TABLES:
        raise unknown_key(section, list(OPTION_TABLES))
    table = dict(keys.get(section, {}))
    if section == "controller" and sc.controllers and "controller" in {
            f.name for f in dataclasses.fields(sc.options)}:
        table["kind"] = ("controller", "str")
    if name not in table:
        raise unknown_key(key, list(table))
    field, kind = table[name]
    convert: Callable[[Any], Any] = {
        "deg": math.radians, "degs": lambda v: tuple(math.radians(x) for x in v)}.get(kind, lambda v: v)
    return field.replace("[", ".").rstrip("]"), convert


def defaults_text(sc: Scenario[Any], omit: Sequence[str] = ()) -> str:
    """Scenario ``sc``'s defaults as a scenario file: its keys (:meth:`Scenario.keys`), one per
    option (the radian key where there are two), with the options dataclass's defaults;
    options without a default to write (a robot, ``None``) are left out, and so are the key
    paths ``omit`` and every other key of the options they set (``task.stroke_deg`` omits
    ``task.stroke``)."""
    instance("sc", sc, Scenario)
    omit = sequence_of("omit", omit, str)
    options = sc.options()
    keys = sc.keys()
    omitted = {keys[k.partition(".")[0]][k.partition(".")[2]][0] for k in omit
               if k.partition(".")[2] in keys.get(k.partition(".")[0], {})}
    lines = [f"# the defaults of the registered scenario {sc.name!r} (SI units)",
             f"description = {written(sc.description)}", ""]
    done: set[str] = set()
    for section, keys in sc.keys().items():
        rows = [f'scenario = "{sc.name}"'] if section == "task" else []
        if section == "controller" and sc.controllers:
            rows.append(f"kind = {written(getattr(options, 'controller', sc.controllers[0]))}")
        for key, (field, kind) in keys.items():
            name, _, index = field.partition("[")
            if field in done or field in omitted or (kind in ("deg", "degs") and name in done):
                continue
            value = getattr(options, name)
            if index:
                value = value[int(index.rstrip("]"))]
            if value is None or isinstance(value, np.ndarray) or (
                    isinstance(value, tuple) and not all(isinstance(v, int | float | str) for v in value)):
                continue
            if kind == "deg":
                value = math.degrees(value)
            elif kind == "degs":
                value = [math.degrees(v) for v in value]
            done.add(field)
            rows.append(f"{key} = {written(list(value) if isinstance(value, tuple) else value)}")
        if rows:
            lines += [f"[{section}]", *rows, ""]
    if "task" not in sc.keys():
        lines += ["[task]", f'scenario = "{sc.name}"', ""]
    return "\n".join(lines).rstrip() + "\n"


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
    if not isinstance(name, str) or not name:
        raise InvalidTypeError("name", name, "the scenario's name (a non-empty str)")
    if base is not None and not isinstance(base, Path):
        raise InvalidTypeError("base", base, f"a folder Path or None, not {type(base).__name__}")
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
    unknown = [k for k in doc.data if k not in FILE_KEYS]
    if unknown:  # a misspelt table ([taks]) is unknown, not a missing [task]
        exc = unknown_key(unknown[0], FILE_KEYS)
        raise ScenarioFileError(exc.field, _MISSING, exc.bound, file)
    name = doc.value("name", "str", default=name)
    try:
        file_stem(name)  # the report's files are named after it
    except InvalidParameterError as exc:
        raise ScenarioFileError("name", exc.value, exc.bound, file) from None
    description = doc.value("description", "str", default="")
    task = doc.table("task")
    if task is None:
        raise ScenarioFileError("task", _MISSING, "a [task] table with scenario = one of "
                                f"{list(SCENARIOS)}", file)
    kind = task.value("scenario", "str")
    if kind not in SCENARIOS:
        raise ScenarioFileError("task.scenario", kind, f"one of {list(SCENARIOS)}", file)
    sc = scenario(kind)
    robot = _read_robot(doc, base, file)
    fields: dict[str, Any] = {}
    if robot is not None:
        builder = doc.data["robot"]["builder"]
        if not sc.robots:
            raise ScenarioFileError("robot", _MISSING, f"absent for scenario {kind!r} (its robot is "
                                    f"fixed; scenarios with a robot: {robot_scenarios()})", file)
        if builder not in sc.robots:
            raise ScenarioFileError("robot.builder", builder, f"one of {list(sc.robots)} for "
                                    f"scenario {kind!r}", file)
        fields.update(_robot_fields(builder, robot))
        for field in fields:
            doc.origin[field] = ("robot", doc.data["robot"])
    schema = sc.keys()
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
            kinds = sc.controllers
            if choice not in kinds:
                raise ScenarioFileError("controller.kind", choice, f"one of {list(kinds)} for scenario "
                                        f"{kind!r}" if kinds else f"absent: {kind!r} has one controller",
                                        file)
            if "controller" in {f.name for f in dataclasses.fields(sc.options)}:
                fields["controller"] = choice
                doc.origin["controller"] = ("controller.kind", choice)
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
                if field.split("[")[0] in sc.angles and k in ("float", "floats"):  # radians
                    plausible.check(_join(section, key), fields[field], degrees=False)
        extra = {"controller": ("kind",), "simulation": ("max_steps",)}.get(section, ("scenario",))
        t.done((*keys, *extra))
    _assemble(fields, sc.options, doc.origin)
    validation = doc.table("validation")
    mujoco, bound_deg = False, DEFAULT_BOUND_DEG
    if validation is not None:
        mujoco = validation.value("mujoco", "bool", default=False)
        bound_deg = validation.value("bound_deg", "float", default=DEFAULT_BOUND_DEG)
        if bound_deg <= 0.0:
            raise ScenarioFileError("validation.bound_deg", validation.data["bound_deg"], "> 0", file)
        validation.done(("mujoco", "bound_deg"))
    if mujoco and not sc.twin:
        raise ScenarioFileError("validation.mujoco", True, f"false for scenario {kind!r} (no MuJoCo "
                                f"twin; scenarios with one: {twin_scenarios()})", file)
    if sc.twin:
        fields["validate"] = mujoco
    doc.done(FILE_KEYS)
    options = _build(sc.options, fields, doc, file, sc)
    try:
        check_size(kind, options, max_steps, file)
    except ScenarioFileError:
        raise
    except InvalidParameterError as exc:
        raise _located(exc, doc.origin, file, sc) from None
    return ScenarioFile(name, description, doc_text(text), None, sc, options,
                        math.radians(bound_deg), mujoco)


def doc_text(text: str) -> str:
    """The file's text as given (trailing whitespace trimmed, one final newline)."""
    if not isinstance(text, str):
        raise InvalidTypeError("text", text, f"the file's text (a str), not {type(text).__name__}")
    return text.rstrip() + "\n"


def predicted_steps(kind: str, options: Any) -> int:
    """Integrator steps the run of ``options`` will take (every configuration of a fall, every
    strategy of a flight): scenario ``kind``'s own count (:attr:`Scenario.steps`). A count too
    large to be a number (``height = 1e308``) is an :class:`InvalidParameterError` naming the
    option that makes it."""
    if not isinstance(kind, str):
        raise InvalidTypeError("kind", kind, f"a scenario name, not {type(kind).__name__}")
    try:
        sc = scenario(kind)
    except InvalidParameterError as exc:
        raise UnknownNameError("kind", kind, exc.bound) from None
    instance("options", options, sc.options)
    return int(sc.steps(options))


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


__all__ = ["BUILDERS", "BUILTIN_DIR", "FILE_KEYS", "ScenarioFile", "ScenarioFileError", "apply_settings",
           "builtin", "check_size", "describe", "load", "loads", "predicted_steps", "robot_scenarios",
           "source", "twin_scenarios", "unknown_key", "written"]

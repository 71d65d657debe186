"""The TOML key reference of scenario files, generated from the schemas the reader uses.

Every table and key comes from the reader's own tables (:data:`~reorient.scenarios.files.BUILDERS`,
:data:`~reorient.scenarios.files.BUILDER_MOTORS`, the motor keys) and the registry's entries
(:meth:`Scenario.keys <reorient.scenarios.registry.Scenario.keys>`, their controller kinds and
robot builders, over :data:`~reorient.scenarios.registry.SCENARIOS`), and every default from the
dataclass the key fills, so the reference cannot drift from what
:func:`~reorient.scenarios.files.loads` accepts.
:func:`key_reference` returns it as Markdown (the documentation's "TOML keys" page).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from reorient.scenarios import files
from reorient.scenarios.registry import SCENARIOS

#: what a value of each reader kind is, as a user writes it
KINDS = {
    "float": "number (SI)",
    "int": "integer",
    "str": "string",
    "bool": "true / false",
    "floats": "list of numbers (SI)",
    "strs": "list of strings",
    "deg": "number (deg)",
    "degs": "list of numbers (deg)",
    "inertia": "[Ixx, Iyy, Izz] or 3x3 (kg m^2)",
}
#: the motor keys and what each one is (the two ways of describing a motor,
#: :func:`reorient.scenarios.files._motor`)
MOTOR_KEYS = {
    "stall_torque": ("number (SI)", "N m at the output; with no_load_speed (Motor.from_output)"),
    "no_load_speed": ("number (SI)", "rad/s at the output"),
    "voltage": ("number (SI)", "V; with resistance and torque_constant (Motor.from_datasheet)"),
    "resistance": ("number (SI)", "ohm, armature"),
    "torque_constant": ("number (SI)", "N m/A (= back-EMF constant, V s/rad)"),
    "gear_ratio": ("number (SI)", "reduction, motor turns per output turn (datasheet form; default 1)"),
    "max_current": ("number (SI)", "A, the amplifier's current limit (datasheet form)"),
    "current_limit": ("number (SI)", "fraction of stall torque in (0, 1] (output form)"),
    "from_urdf": ("true / false", "the URDF joint's effort and velocity (URDF robots)"),
    # issue 22 adds rotor_inertia and gear_efficiency here (the reader's own motor keys)
}


def _shown(value: Any, kind: str) -> str:
    """A default as a TOML value, angles in degrees where the key is in degrees."""
    if value is None:
        return "none"
    if isinstance(value, np.ndarray):
        value = np.diag(value).tolist() if value.ndim == 2 and np.allclose(value, np.diag(np.diag(value))) \
            else value.tolist()
    if kind == "deg":
        value = math.degrees(value)
    elif kind == "degs":
        value = [math.degrees(v) for v in value]
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_shown(v, "") for v in value) + "]"
    return files.written(value)


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return [_row(head), _row(["---"] * len(head)), *(_row(r) for r in rows), ""]


def _defaults(factory: Callable[[], Any]) -> Callable[[str], Any]:
    obj = factory()
    return lambda name: getattr(obj, name, None)


def _builder_defaults() -> Mapping[str, Callable[[str], Any]]:
    from reorient.models.hybrid import HybridParams
    from reorient.models.presets import machairas_quadruped
    from reorient.robot.tail2 import TwoAxisTailParams

    return {"hybrid": _defaults(HybridParams.default), "planar": _defaults(machairas_quadruped),
            "two_axis_tail": _defaults(TwoAxisTailParams)}


def _robot_section() -> list[str]:
    out = ["## [robot]", "",
           "`builder` is one of " + ", ".join(f"`{b}`" for b in files.BUILDERS) + ". A builder's parts "
           "are sub-tables; a key left out keeps the builder's default (below). `builder = \"urdf\"` "
           "takes `urdf` (a path relative to the file) and `[[robot.appendages]]` groups: `name`, "
           "`joints` (list of joint names), optional `ratios` and `offsets_deg`, and optionally "
           "`balance_inertia = true` (a broken file: each link whose inertia is unphysical alone "
           "balanced as MuJoCo's balanceinertia does, with a warning per link). `biped` takes no "
           "parts.", ""]
    defaults = _builder_defaults()
    for builder, parts in files.BUILDERS.items():
        if not parts:
            continue
        rows = [[f"`robot.{part}.{key}`", KINDS[kind], f"`{field}`", _shown(defaults[builder](field), kind)]
                for part, keys in parts.items() for key, (field, kind) in keys.items()]
        out += [f"### builder = \"{builder}\"", "",
                *_table(["key", "value", "sets", "default"], rows)]
    return out


def _motor_section() -> list[str]:
    groups = [[f"`{b}`", ", ".join(f"`[motors.{g}]`" for g in m)]
              for b, m in files.BUILDER_MOTORS.items() if m]
    groups.append(["`urdf`", "`[motors.NAME]` for each `[[robot.appendages]]` group's `name`"])
    rows = [[f"`{k}`", kind, what] for k, (kind, what) in MOTOR_KEYS.items()]
    return ["## [motors.GROUP]", "",
            "One table per appendage group of the robot. A motor is either `stall_torque` + "
            "`no_load_speed` at the output, or `voltage`, `resistance`, `torque_constant` (+ "
            "`gear_ratio`, `max_current`), or `from_urdf = true`; never two of these.", "",
            *_table(["builder", "motor tables"], groups), *_table(["key", "value", "meaning"], rows)]


def _scenario_sections() -> list[str]:
    out = ["## [task], [controller], [simulation]", "",
           "`[task] scenario` names the scenario; its options fill these tables. Besides the keys "
           "below, `[controller] kind` picks the controller where a scenario has several, and "
           "`[simulation] max_steps` lifts the limit of "
           f"{files.DEFAULT_MAX_STEPS:,} integrator steps. `reorient run NAME -s KEY=VALUE`, "
           "`reorient validate -s` and sweep specs take the same key paths.", ""]
    for name, sc in SCENARIOS.items():
        default = _defaults(sc.options)
        rows = []
        for section, keys in sc.keys().items():
            for key, (field, kind) in keys.items():
                option, _, index = field.partition("[")
                value = default(option)
                if index:
                    value = value[int(index.rstrip("]"))]
                rows.append([f"`{section}.{key}`", KINDS[kind], f"`{field}`", _shown(value, kind)])
        if sc.controllers:
            rows.append(["`controller.kind`", "string", f"one of {', '.join(sc.controllers)}",
                         files.written(sc.controllers[0])])
        robot = (f"takes a `[robot]` of builder {', '.join(f'`{b}`' for b in sc.robots)}"
                 if sc.robots else "has a fixed robot")
        out += [f"### scenario = \"{name}\"", "", f"{sc.description} ({robot}; options "
                f"`{sc.options.__module__}.{sc.options.__name__}`).", "",
                *_table(["key", "value", "sets", "default"], rows)]
    return out


def _validation_section() -> list[str]:
    rows = [["`validation.mujoco`", "true / false", "replay the run in MuJoCo (robot scenarios: "
             + ", ".join(files.twin_scenarios()) + ")", "false"],
            ["`validation.bound_deg`", "number (deg)", "agreement `reorient validate` asks for",
             _shown(files.DEFAULT_BOUND_DEG, "")]]
    return ["## [validation]", "", *_table(["key", "value", "meaning", "default"], rows)]


def key_reference() -> str:
    """Every key a scenario file takes, as Markdown (module docstring)."""
    lines = ["# TOML keys of scenario files", "",
             "Generated from the scenario-file reader's schemas and the scenario registry "
             "(`reorient.scenarios.reference`). A file has the top-level keys `name` and "
             "`description` (strings) and the tables below; unknown keys are errors. Angles are "
             "radians except in keys ending in `_deg` (degrees) or `_deg_s` (deg/s). "
             "`reorient run FILE -s KEY=VALUE` sets any of them by its path.", "",
             *_robot_section(), *_motor_section(), *_scenario_sections(), *_validation_section()]
    return "\n".join(lines).rstrip() + "\n"


__all__ = ["KINDS", "MOTOR_KEYS", "key_reference"]

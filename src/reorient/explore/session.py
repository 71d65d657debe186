"""The state behind ``reorient explore``: a planar scenario file whose keys the page's controls
set, the template's live prediction, the simulated manoeuvre on request and the saved file.

No GUI code here (the page is :mod:`reorient.explore.app`), so all of it is tested without a
browser. A :class:`Session` holds the file's parsed TOML; a control sets one key path
(:data:`CONTROLS`) and the whole file is read again by the library's own reader
(:func:`reorient.scenarios.files.loads`), so a bad value is refused with the reader's typed
error naming the key and the bound, and the last valid design is kept. The prediction
(:func:`predict`) is the motor template report's, on the template anchored on the task's
tail stroke, through the library's functions only:

* the stroke ``q0 -> q_end`` that turns the body by the rotation
  (:func:`reorient.scenarios.planar.stroke_end`, the planar tail paper, eq. (7));
* its template ``I_d``, ``xi`` (:func:`reorient.analysis.anchors.stroke_anchor`);
* the time to the rotation with this motor and gearing, full effort then full braking
  (:func:`reorient.scenarios.planar.template_plan`: the motor template report, eqs. (12)-(16), (33));
* the least time this motor's power allows (:func:`~reorient.analysis.template.minimum_time`)
  and the gear ratio that achieves it (:func:`~reorient.analysis.template.optimal_no_load_speed`
  for a turn in that time, :meth:`reorient.motor.Motor.gear_ratio_for`).

:meth:`Session.save` writes the current file into the session's folder, and only there.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reorient._validate import finite, mapping, positive, typed_fields
from reorient.errors import InvalidParameterError, InvalidTypeError, NotApplicableError, ReorientError
from reorient.files import atomic_path

#: the README's robot ("Your own robot"; examples/tailed_robot.toml): what ``reorient explore``
#: opens without a file
DEFAULT_FILE = "tailed_robot.toml"


@dataclass(frozen=True)
class Control:
    """One control of the page: the scenario-file key path it sets, its label and unit."""

    key: str
    label: str
    unit: str
    group: str


#: every control the page can show, in order; a motor shows those of the form its file uses
CONTROLS = (
    Control("robot.body.mass", "body mass", "kg", "body"),
    Control("robot.body.inertia", "body inertia", "kg m^2", "body"),
    Control("robot.tail.mass", "tail mass", "kg", "tail"),
    Control("robot.tail.inertia", "tail inertia", "kg m^2", "tail"),
    Control("robot.tail.length", "tail length (hinge to CoM)", "m", "tail"),
    Control("robot.tail.hinge_offset", "hinge offset (body CoM to hinge)", "m", "tail"),
    Control("motors.tail.voltage", "voltage", "V", "motor"),
    Control("motors.tail.resistance", "resistance", "ohm", "motor"),
    Control("motors.tail.torque_constant", "torque constant", "N m/A", "motor"),
    Control("motors.tail.max_current", "current limit", "A", "motor"),
    Control("motors.tail.gear_ratio", "gear ratio", "", "motor"),
    Control("motors.tail.stall_torque", "stall torque (output)", "N m", "motor"),
    Control("motors.tail.no_load_speed", "no-load speed (output)", "rad/s", "motor"),
    Control("motors.tail.current_limit", "current limit (fraction)", "", "motor"),
    Control("motors.tail.rotor_inertia", "rotor inertia (at the motor shaft)", "kg m^2", "motor"),
    Control("motors.tail.gear_efficiency", "gearbox efficiency", "", "motor"),
    Control("task.rotation_deg", "body rotation", "deg", "task"),
    Control("task.duration", "duration", "s", "task"),
)
_DATASHEET = ("voltage", "resistance", "torque_constant", "max_current", "gear_ratio",
              "rotor_inertia", "gear_efficiency")
_OUTPUT = ("stall_torque", "no_load_speed", "current_limit")


@dataclass(frozen=True)
class Prediction:
    """The template's prediction for a design (module docstring); SI units, angles in rad."""

    rotation: float
    duration: float
    q_end: float
    """Tail angle at the end of the stroke that turns the body by ``rotation`` (rad)."""
    effective_inertia: float
    xi: float
    time_to_rotation: float
    """Halting time of the bang-bang manoeuvre with this motor and gearing (s)."""
    theta_switch: float
    """Body angle where the motor switches from effort to braking (rad)."""
    gear_ratio: float
    optimal_gear_ratio: float
    """Reduction giving the least time to the rotation (the motor's, for this task)."""
    optimal_time: float
    """That least time (s)."""
    current_limit: float
    torque_limit: float
    """Current-limited output torque ``beta G tau_s`` (N m)."""
    output_stall_torque: float
    output_no_load_speed: float

    def __post_init__(self) -> None:
        typed_fields(self)
        for name in ("rotation", "q_end", "theta_switch"):
            finite(name, getattr(self, name))
        for name in ("duration", "effective_inertia", "xi", "time_to_rotation", "gear_ratio",
                     "optimal_gear_ratio", "optimal_time", "current_limit", "torque_limit",
                     "output_stall_torque", "output_no_load_speed"):
            positive(name, getattr(self, name))

    @property
    def meets_duration(self) -> bool:
        return self.time_to_rotation <= self.duration

    def warnings(self) -> list[str]:
        """What binds: the current limit, the task's duration."""
        out = []
        if self.current_limit < 1.0:
            out.append(f"the current limit binds: torque capped at {self.torque_limit:.4g} N m "
                       f"({self.current_limit:.3g} of stall) from rest up to "
                       f"{(1.0 - self.current_limit) * self.output_no_load_speed:.4g} rad/s")
        if not self.meets_duration:
            out.append(f"the motor needs {self.time_to_rotation:.4g} s, over the task's "
                       f"{self.duration:g} s")
        return out

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


def predict(sf: Any) -> Prediction:
    """The template's prediction for a planar scenario file with a motor (module docstring)."""
    from reorient.analysis.anchors import stroke_anchor
    from reorient.design.gearing import optimal_ratio
    from reorient.scenarios.planar import stroke_end, template_plan

    if sf.scenario.name != "planar":
        raise NotApplicableError(f"reorient explore takes a planar scenario file (task.scenario = "
                                 f"\"planar\"), not {sf.scenario.name!r}")
    o = sf.options
    if o.motor is None:
        raise InvalidParameterError("motors.tail", None, "given: the template needs the tail's motor")
    m = o.motor
    model = o.model.with_rotor(m)  # the plant the run simulates: the motor's rotor on the body
    q_end = stroke_end(model, o.q0, o.rotation)
    a = stroke_anchor(model, o.q0, q_end)
    p = template_plan(model, m, o.q0, q_end, o.rotation)
    beta = m.current_limit
    # the reduction of this motor that turns the body fastest, and that least time
    # (reorient.design.gearing, the rotor's reflected inertia included)
    best_ratio, t_opt = optimal_ratio(o.model, m, o.rotation, o.q0)
    return Prediction(o.rotation, o.duration, q_end, a.effective_inertia, a.xi, p.t_halt,
                      p.theta_switch, m.gear_ratio, best_ratio, t_opt, beta, m.torque_limit,
                      m.output_stall_torque, m.output_no_load_speed)


def motor_band(motor: Any, points: int = 121) -> dict[str, np.ndarray]:
    """The motor's output torque band over joint speeds ``|w| <= (1 + beta) w0``
    (:meth:`reorient.motor.Motor.torque_bounds`): ``speed``, ``low``, ``high``."""
    w = np.linspace(-1.0, 1.0, points) * (1.0 + motor.current_limit) * motor.output_no_load_speed
    lo, hi = motor.torque_bounds(w)
    return {"speed": w, "low": lo, "high": hi}


def toml_text(data: Mapping[str, Any], header: str = "") -> str:
    """TOML text of parsed scenario-file ``data`` (keys, then tables, then arrays of tables;
    values as :func:`reorient.scenarios.files.written` writes them)."""
    from reorient.scenarios.files import written

    mapping("data", data)
    if not isinstance(header, str):
        raise InvalidTypeError("header", header, f"a string, not {type(header).__name__}")
    lines = [f"# {line}" for line in header.splitlines()]

    def table(node: Mapping[str, Any], path: str) -> None:
        plain = {k: v for k, v in node.items() if not _is_table(v) and not _is_tables(v)}
        if path and (plain or not node):
            lines.extend(["", f"[{path}]"])
        lines.extend(f"{_key(k)} = {written(v)}" for k, v in plain.items())
        for k, v in node.items():
            sub = f"{path}.{_key(k)}" if path else _key(k)
            if _is_table(v):
                table(v, sub)
            elif _is_tables(v):
                for item in v:
                    lines.extend(["", f"[[{sub}]]"])
                    lines.extend(f"{_key(a)} = {written(b)}" for a, b in item.items())

    table(data, "")
    return "\n".join(lines).strip("\n") + "\n"


def _is_table(v: Any) -> bool:
    return isinstance(v, dict)


def _is_tables(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(i, dict) for i in v)


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else f'"{k}"'


def _get(data: Mapping[str, Any], key: str) -> Any:
    node: Any = data
    for step in key.split("."):
        if not isinstance(node, Mapping) or step not in node:
            return None
        node = node[step]
    return node


def _set(data: dict[str, Any], key: str, value: float) -> None:
    *tables, last = key.split(".")
    node = data
    for step in tables:
        node = node.setdefault(step, {})
    node[last] = value


class Session:
    """One page's design: the file's parsed TOML, the last valid scenario and prediction.

    ``text`` is the scenario file as given (``base``: the folder its relative paths start
    from), ``folder`` the only folder :meth:`save` writes into.
    """

    def __init__(self, text: str, name: str = "design", base: Path | None = None,
                 folder: Path | None = None) -> None:
        from reorient.scenarios.files import loads

        self.name = name
        self.base = Path.cwd() if base is None else Path(base)
        self.folder = (Path.cwd() if folder is None else Path(folder)).resolve()
        self.data: dict[str, Any] = tomllib.loads(text)
        self.scenario = loads(toml_text(self.data), name=name, base=self.base)
        self.prediction = predict(self.scenario)
        self.controls = self._controls()

    @classmethod
    def open(cls, name_or_path: str | Path | None = None, folder: Path | None = None) -> Session:
        """A session on a scenario file (a path or a built-in name; None: :data:`DEFAULT_FILE`
        of the explore package, the README's robot)."""
        from reorient.scenarios.files import source

        if name_or_path is None:
            path = Path(__file__).with_name(DEFAULT_FILE)
            text = path.read_text(encoding="utf-8")
        else:
            text, path = source(name_or_path)
        return cls(text, str(tomllib.loads(text).get("name", path.stem)), path.parent, folder)

    def _controls(self) -> tuple[Control, ...]:
        motor = self.data.get("motors", {}).get("tail", {})
        form = _OUTPUT if any(k in motor for k in ("stall_torque", "no_load_speed")) else _DATASHEET
        return tuple(c for c in CONTROLS if c.group != "motor" or c.key.rsplit(".", 1)[1] in form)

    def value(self, key: str) -> float | None:
        """The current value of a control's key: as the file gives it, else the value the
        design has (the builder's default, the motor's gear ratio 1); None for an absent
        optional key (a datasheet motor without ``max_current``)."""
        given = _get(self.data, key)
        if given is not None:
            return float(given)
        o = self.scenario.options
        from reorient.scenarios.files import BUILDERS

        part, _, leaf = key.removeprefix("robot.").partition(".")
        if key.startswith("robot.") and leaf in BUILDERS["planar"].get(part, {}):
            return float(getattr(o.model, BUILDERS["planar"][part][leaf][0]))
        if key == "task.rotation_deg":
            return math.degrees(o.rotation)
        if key == "task.duration":
            return float(o.duration)
        if key == "motors.tail.gear_ratio":
            return 1.0
        if key in ("motors.tail.rotor_inertia", "motors.tail.gear_efficiency") and o.motor is not None:
            return float(getattr(o.motor, key.rsplit(".", 1)[1]))
        return None

    def set(self, key: str, value: float) -> Prediction:
        """Set ``key`` to ``value`` and read the file again: the new prediction, or the
        library's :class:`~reorient.errors.ReorientError` (the last valid design kept)."""
        from reorient.scenarios.files import loads

        if key not in {c.key for c in self.controls}:
            raise InvalidParameterError("control", key, f"one of {[c.key for c in self.controls]}")
        data = copy.deepcopy(self.data)
        _set(data, key, value)
        sf = loads(toml_text(data), name=self.name, base=self.base)
        prediction = predict(sf)
        self.data, self.scenario, self.prediction = data, sf, prediction
        return prediction

    def try_set(self, key: str, value: float) -> str | None:
        """:meth:`set`, its error as one line (None when the value was taken)."""
        try:
            self.set(key, value)
        except ReorientError as exc:
            return str(exc)
        return None

    def simulate(self, mujoco: bool = False) -> Any:
        """The scenario's simulated manoeuvre (:func:`reorient.scenarios.planar.run_planar`),
        with the MuJoCo check (the same controller in MuJoCo) only if ``mujoco``."""
        options = dataclasses.replace(self.scenario.options, validate=bool(mujoco))
        return self.scenario.scenario.run(options)

    def text(self) -> str:
        """The current design as a scenario file."""
        return toml_text(self.data, f"saved by reorient explore from {self.name}")

    def save(self, filename: str) -> Path:
        """Write :meth:`text` to ``filename`` in the session's folder (a plain ``*.toml``
        name: no folder, no ``..``), whole or not at all."""
        name = str(filename).strip()
        if not name.endswith(".toml") or Path(name).name != name or name.startswith(".") \
                or "/" in name or "\\" in name:
            raise InvalidParameterError("file name", filename, f"a NAME.toml in {self.folder} (no folder "
                                        "in the name)")
        target = self.folder / name
        with atomic_path(target) as tmp:
            tmp.write_text(self.text(), encoding="utf-8")
        return target


__all__ = ["CONTROLS", "DEFAULT_FILE", "Control", "Prediction", "Session", "motor_band", "predict",
           "toml_text"]

"""Every public callable of ``reorient``, found by walking the package, fuzzed (issue 26).

:func:`discover` imports every public module (no part of its dotted name starts with ``_``)
and takes each public class and function it defines (``obj.__module__`` is the module). Each
becomes a :class:`fuzz_api.Target` with a valid call built from its signature
(:func:`baseline`): a hand-written call of :data:`fuzz_api.TARGETS` when there is one, else
every parameter's default, and for a parameter without one a value of its annotation (a
number, a flag, an instance of a ``reorient`` class from :data:`FACTORIES`, the class's
``default()`` or its own baseline), or of its name (:data:`NAME_VALUES`, and by callable
:data:`TARGET_VALUES`); a folder argument (:data:`PATHS`) is always a fresh temporary folder,
so nothing is written in the working tree. Each argument's domain of bad values is the kind of
its annotation (:func:`kind_of`: a real, an optional real, an integer, a flag, a choice, an
object, a callable, a path, an array of the baseline's shape, a sequence of reals of any
length). A callable with no valid call found is
*unbuilt* (listed with why, not counted); one whose valid call is slow is fuzzed by
``tools/fuzz_counts.py --walk`` only.

:func:`judge` sorts one bad call into ``named`` (a typed error naming the argument: its
``field`` is the argument, a key under it, or the argument's name appears in the message),
``wrong`` (a typed error naming something else), ``untyped``, ``silent`` (a value that must be
refused accepted, or an invalid result) and ``ok`` (an edge value, e.g. a huge number, with a
valid result): the counts of the issue's closing note.
"""

from __future__ import annotations

import enum
import importlib
import inspect
import math
import os
import pkgutil
import re
import time
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import strategies as st

import fuzz_api
import fuzz_calls
from fuzz_api import REJECT, Arg, Target

#: modules not walked: the command line (its commands are click objects, fuzzed through their
#: own tests) and the figures (a figure of a valid result; no inputs of their own)
SKIP_MODULES = ("reorient.cli", "reorient.sweep.cli", "reorient.plot", "reorient.__main__")
#: seconds a baseline call may take for the target to be fuzzed in the suite
FAST = 0.25


def _is_public(name: str) -> bool:
    return not any(p.startswith("_") for p in name.split("."))


def modules() -> list[types.ModuleType]:
    import reorient

    found = [reorient]
    for m in pkgutil.walk_packages(reorient.__path__, "reorient."):
        if _is_public(m.name) and not m.name.startswith(SKIP_MODULES):
            found.append(importlib.import_module(m.name))
    return found


def _kind_of_class(obj: type) -> str | None:
    """Why a class is not a target (an exception, a protocol, an enum, an abstract base), or None."""
    if issubclass(obj, BaseException):
        return "an exception"
    if issubclass(obj, enum.Enum):
        return "an enum"
    if getattr(obj, "_is_protocol", False):
        return "a protocol"
    if inspect.isabstract(obj):
        return "abstract"
    return None


def discover() -> tuple[list[tuple[str, str, Callable[..., Any]]], list[tuple[str, str]]]:
    """``(package, qualified name, callable)`` of every public class and function, and
    ``(qualified name, why)`` of the public classes that are not callables to fuzz."""
    out, excluded = [], []
    for mod in modules():
        package = mod.__name__.split(".")[1] if "." in mod.__name__ else "reorient"
        for name, obj in sorted(vars(mod).items()):
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if inspect.isclass(obj):
                why = _kind_of_class(obj)
                if why:
                    excluded.append((f"{mod.__name__}.{name}", why))
                    continue
            elif not inspect.isfunction(obj):
                continue
            out.append((package, f"{mod.__name__}.{name}", obj))
    return out, excluded


# -- valid values ---------------------------------------------------------------------------------

def _factories() -> dict[str, Callable[[], object]]:
    from reorient.models.presets import machairas_quadruped
    from reorient.motor import Motor

    def spec():
        from reorient.models.hybrid import HybridParams
        from reorient.robot import builders
        return builders.hybrid(HybridParams.default())

    def hybrid():
        from reorient.models.hybrid import HybridParams, HybridTailWheel
        return HybridTailWheel(HybridParams.default())

    def trajectory():
        from reorient.sim.core import simulate
        return simulate(machairas_quadruped(), lambda t, x: 0.01, np.zeros(4), 0.02)

    def rolling():
        from reorient.models.biped import BipedParams, WheelParams
        from reorient.models.biped_ground import RollingStance
        return RollingStance(BipedParams.default(), WheelParams.default())

    def flight():
        from reorient.models.biped import BipedParams, FlightModel, WheelParams
        return FlightModel(BipedParams.default(), WheelParams.default())

    def linearization():
        from reorient.models.biped_ground import upright_posture
        model = rolling()
        return model.linearize(upright_posture(model.params, 1.0), 0.0)

    def balance():
        from reorient.control.balance import BalanceController
        from reorient.models.biped_ground import upright_posture
        from reorient.scenarios.biped import default_motors
        model = rolling()
        return BalanceController(model, upright_posture(model.params, 1.0), default_motors())

    return {"PlanarTwoBody": machairas_quadruped, "Motor": lambda: Motor(0.5, 30.0),
            "RobotSpec": spec, "ReducedModel": hybrid, "HybridTailWheel": hybrid,
            "Trajectory": trajectory, "RollingStance": rolling, "FlightModel": flight,
            "Linearization": linearization, "BalanceController": balance,
            "KneeStroke": lambda: _knee_stroke()}


#: instances of ``reorient`` classes by class name, for parameters annotated with them
FACTORIES: dict[str, Callable[[], object]] = {}
#: valid values of some parameters of a callable, by its qualified name, where its signature
#: alone gives no valid call (:mod:`fuzz_calls`)
CALLS: dict[str, Callable[[], dict[str, object]]] = fuzz_calls.CALLS


class Unbuilt(Exception):
    """No valid value was found for a parameter."""


def _instance(cls: type, depth: int) -> object:
    if not FACTORIES:
        FACTORIES.update(_factories())
        FACTORIES.update(fuzz_calls.FACTORIES)
    if cls.__name__ in FACTORIES:
        return FACTORIES[cls.__name__]()
    if callable(getattr(cls, "default", None)) and isinstance(inspect.getattr_static(cls, "default"),
                                                               classmethod):
        return cls.default()
    if depth > 2:
        raise Unbuilt(f"no instance of {cls.__name__}")
    args = baseline_args(cls, depth + 1)
    return cls(**{k: a.value for k, a in args.items()})


def _hints(fn: Callable[..., Any]) -> dict[str, Any]:
    target = fn.__init__ if inspect.isclass(fn) else fn
    try:
        return typing.get_type_hints(target)
    except NameError:  # a name imported for type checking only (pandas, most often)
        import pandas
        try:
            return typing.get_type_hints(target, localns={"pd": pandas, "pandas": pandas})
        except Exception:
            return {}
    except Exception:
        return {}


def _members(tp: Any) -> tuple[Any, ...]:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return typing.get_args(tp)
    return (tp,)


#: string parameters that are free labels (any non-empty text), not a choice among names
LABELS = frozenset({"name", "field", "what", "title", "text", "caption", "description", "reason",
                    "alt", "command", "unit", "element_id", "verification", "file"})
#: labels that may be empty (a file's text)
EMPTY_LABELS = frozenset({"text", "element_id", "command", "alt", "file"})
#: array arguments of any length (a sweep of gear ratios, a profile's samples)
ANY_LENGTH = frozenset({"ratios", "samples"})
#: folder or file arguments: each call gets a fresh temporary folder (nothing written in the
#: working tree), and the bad values are kinds, not names
PATHS = frozenset({"out", "out_dir", "directory", "root", "path_out"})


def kind_of(tp: Any, value: object, name: str = "") -> str:
    """The fuzz kind (:data:`fuzz_api.KINDS`) of an argument annotated ``tp`` whose valid
    value is ``value``."""
    members = _members(tp)
    optional = type(None) in members or value is None
    real = [m for m in members if m is not type(None) and m is not Any]  # Any: the value says
    base = real[0] if len(real) == 1 else None
    if name in PATHS:
        return "path"
    if base is np.ndarray and (value is None or name in ANY_LENGTH):
        return "reals"  # an optional array, or one of any length
    if base is None and any(typing.get_origin(m) is Sequence and typing.get_args(m) == (float,)
                            for m in real):
        return "reals"  # reals, or another form of them (a mapping by name)
    if isinstance(value, bool) or base is bool:
        return "flag"
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf" and value.size <= 16:
        key = f"arr{value.shape}"
        if key not in fuzz_api.KINDS:
            fuzz_api.KINDS[key] = fuzz_api.array_of(value.shape)
        return key
    if float in real and any(m is np.ndarray or "ArrayLike" in str(m) for m in real):
        return "broadcast"  # a number or an array of them
    if base is float or (isinstance(value, float) and not real):
        return "optional" if optional else "scalar"
    if base is int or (isinstance(value, int) and not real):
        return "index"
    if base is str or isinstance(value, str):
        return "name" if name in LABELS else "choice"
    if typing.get_origin(base) in (Sequence, list) or (
            typing.get_origin(base) is tuple and typing.get_args(base)[1:] == (Ellipsis,)):
        item = typing.get_args(base)[0] if typing.get_args(base) else None
        if item is float:
            return "reals"  # any length: a wrong length is the callable's to judge
        if item is str:
            return "names"
    if typing.get_origin(base) is tuple and all(a is float for a in typing.get_args(base)):
        n = len(typing.get_args(base))
        key = f"arr({n},)"
        if key not in fuzz_api.KINDS:
            fuzz_api.KINDS[key] = fuzz_api.array_of((n,))
        return key
    if inspect.isclass(base) and base.__module__.startswith("reorient"):
        return "object"
    if typing.get_origin(base) in (Callable, typing.get_origin(Callable[[], None])):
        return "callable"
    if value is not None and getattr(type(value), "__module__", "").startswith("reorient"):
        return "object"
    return "object"


#: valid values of required parameters by name, where the annotation alone gives none (an
#: array's shape, a string's meaning); a callable's own defaults and annotations come first
NAME_VALUES: dict[str, Callable[[], object]] = {
    "theta": lambda: np.array([0.1, -0.2, 0.3]), "theta0": lambda: np.array([0.1, -0.2, 0.3]),
    "R": lambda: np.eye(3), "v": lambda: np.array([0.1, 0.2, 0.3]),
    "q": lambda: np.array([0.3, -0.6, 0.3]), "phi": lambda: np.array([0.1, 0.2]),
    "phi_wheels": lambda: np.zeros(4), "posture": lambda: (0.3, -0.6, 0.3),
    "name": lambda: "body", "field": lambda: "x", "text": lambda: "abc",
    "A": lambda: np.array([[0.0, 1.0], [0.0, 0.0]]), "B": lambda: np.array([[0.0], [1.0]]),
    "Q": lambda: np.eye(2), "tau": lambda: np.array([0.1, 0.2]),
    "t": lambda: np.linspace(0.0, 1.0, 5),
    "controller": lambda: (lambda t, x: 0.0), "motors": lambda: (Motor_(), Motor_(), Motor_()),
    "scenario": lambda: "demo", "kind": lambda: "time", "what": lambda: "run",
    # analysis, control, design, scenarios: a task the quadruped can do, a real stroke
    "rotation": lambda: 0.1, "q_end": lambda: 0.6, "xi": lambda: 0.3, "eta": lambda: 0.5,
    "stroke": lambda: 1.0, "ratios": lambda: np.array([5.0, 10.0, 20.0]),
    "theta_target": lambda: np.zeros(3), "theta_d": lambda: np.array([0.1, 0.0, 0.0]),
    "theta_dot_d": lambda: np.zeros(3), "etas": lambda: (0.5,), "strokes": lambda: (1.0,),
    "samples": lambda: np.array([0.0, 1.0, 0.5, -0.2]), "study": lambda: 1,
    "reason": lambda: "a reason", "png": lambda: b"\x89PNG\r\n", "alt": lambda: "a figure",
    "rows": lambda: [[1.0, 2.0]], "headers": lambda: ("a", "b"),
    "absent": lambda: (1,), "corrupted": lambda: (),
}
#: valid values by callable and argument, where a name means another thing there
TARGET_VALUES: dict[str, dict[str, Callable[[], object]]] = {
    "reorient.control.balance.BalanceController": {"posture": lambda: _upright()},
    "reorient.control.balance.LandingImpedance": {},
    "reorient.control.computed_torque.saturate": {"tau": lambda: np.array([0.1, 0.2, 0.3]),
                                                  "q_dot": lambda: np.zeros(3),
                                                  "motors": lambda: _biped_motors()},
    "reorient.scenarios.biped_ground.reachable_apex": {"motors": lambda: _jump_motors()},
    "reorient.scenarios.files.describe": {"name": lambda: "hybrid-fall"},
    "reorient.scenarios.files.load": {"name_or_path": lambda: "hybrid-fall"},
    "reorient.scenarios.files.source": {"name_or_path": lambda: "hybrid-fall"},
    "reorient.scenarios.registry.scenario": {"name": lambda: "demo"},
    "reorient.sweep.spec.get_path": {"options": lambda: _fall_options(), "path": lambda: "height"},
    "reorient.sweep.spec.set_path": {"options": lambda: _fall_options(), "path": lambda: "height",
                                     "value": lambda: 0.5},
    "reorient.sweep.spec.Axis": {"path": lambda: "height", "low": lambda: 0.5, "high": lambda: 1.0},
    "reorient.scenarios.files.predicted_steps": {"kind": lambda: "fall",
                                                 "options": lambda: _fall_options()},
    "reorient.scenarios.files.check_size": {"kind": lambda: "fall", "options": lambda: _fall_options()},
    "reorient.scenarios.files.loads": {"text": lambda: _builtin_text(), "base": lambda: _builtin_dir()},
    "reorient.sweep.spec.SweepSpec": {"scenario": lambda: "demo", "method": lambda: "grid",
                                      "axes": lambda: _axes()},
    "reorient.scenarios.biped_ground.JumpController": {"landing": lambda: _upright()},
}


#: bad-value tags valid for an argument of a callable (a key path an axis cannot check alone:
#: its sweep does)
TARGET_ALLOW: dict[str, dict[str, frozenset[str]]] = {
    "reorient.sweep.spec.Axis": {"path": frozenset({"choice"})},
    # a metric of the results, known only once a point has run
    "reorient.sweep.spec.SweepSpec": {"metric": frozenset({"choice"})},
}


def _knee_stroke() -> object:
    from reorient.control.balance import KneeStroke
    return KneeStroke(2.0, 0.4, 0.3)


def _builtin_text() -> str:
    from reorient.scenarios.files import BUILTIN_DIR
    return (BUILTIN_DIR / "quadruped-tail.toml").read_text()


def _builtin_dir() -> object:
    from reorient.scenarios.files import BUILTIN_DIR
    return BUILTIN_DIR


def _axes() -> tuple[object, ...]:
    from reorient.sweep.spec import Axis
    return (Axis("duration", values=(0.3, 0.4)),)


def _upright() -> tuple[float, float, float]:
    from reorient.models.biped import BipedParams
    from reorient.models.biped_ground import upright_posture
    return upright_posture(BipedParams.default(), 1.0)


def _biped_motors() -> object:
    from reorient.scenarios.biped import default_motors
    return default_motors()


def _jump_motors() -> object:
    from reorient.scenarios.biped_ground import jump_motors
    return jump_motors()


def _fall_options() -> object:
    from reorient.scenarios.fall import FallOptions
    return FallOptions()


def Motor_() -> object:
    from reorient.motor import Motor
    return Motor(0.5, 30.0)
#: modules of array kernels documented to propagate NaN and infinities like numpy (they must
#: still refuse wrong kinds and shapes): ``tests/test_robustness.py`` holds the rotations to it
KERNEL_MODULES = ("reorient.rotations", "reorient.rotation_kernels", "reorient.models.floating_kernel",
                  "reorient.models.tree_kernel",
                  # laws and steps documented to propagate NaN (a plant's state may be NaN)
                  "reorient.models.stops.stop_law",
                  "reorient.sim.integrators.rk4_step", "reorient.sim.trajectory.relative_drift",
                  # a batch row that diverges turns non-finite, the others go on (documented)
                  "reorient.sim.batch.rollout_metrics", "reorient.sim.batch.rollout_batch",
                  # a controller's output passes as it is: the engine refuses a non-finite one
                  "reorient.sim.hold.as_input",
                  # a failed step's x is not a state (Step's docstring)
                  "reorient.sim.engine.Step",
                  *(f"reorient.models.biped.{f}" for f in (
                      "absolute_angles", "floating_terms", "floating_mass_matrix",
                      "centroidal_momentum_map", "pitch_jacobian", "center_of_mass", "link_points")))
#: quaternion arguments of the rotation kernels (w, x, y, z)
QUATERNION = ("reorient.rotations.quat_rate", "reorient.rotations.quat_to_matrix")


_SCRATCH: list[Any] = []


def _scratch() -> str:
    """A new empty folder inside this process's temporary folder (removed when it exits)."""
    import tempfile

    if not _SCRATCH:
        _SCRATCH.append(tempfile.TemporaryDirectory(prefix="fuzz_walk_"))
    return tempfile.mkdtemp(dir=_SCRATCH[0].name)


def _value_for(tp: Any, name: str, depth: int) -> object:
    if name in PATHS:
        return _scratch()
    if name in NAME_VALUES:
        return NAME_VALUES[name]()
    for m in _members(tp):
        if m is float:
            return 1e-3 if name in ("dt", "h") else 1.0
        if m is int:
            return 2
        if m is bool:
            return True
        if inspect.isclass(m) and m.__module__.startswith("reorient") and not issubclass(m, enum.Enum):
            return _instance(m, depth)
    raise Unbuilt(f"no value for {name}: {tp!r}")


def baseline_args(fn: Callable[..., Any], depth: int = 0, qualname: str = "",
                  given: dict[str, object] | None = None) -> dict[str, Arg]:
    """A valid call of ``fn`` as ``{name: Arg}`` (module docstring), or :class:`Unbuilt`;
    ``given`` values (an :class:`Arg`, or a value whose kind the annotation gives) win."""
    given = given or {}
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError) as exc:
        raise Unbuilt(f"no signature ({exc})") from None
    hints = _hints(fn)
    special = TARGET_VALUES.get(qualname, {})
    args = {}
    for p in sig.parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.POSITIONAL_ONLY) or p.name == "self":
            continue
        tp = hints.get(p.name, Any)
        if isinstance(given.get(p.name), Arg):
            args[p.name] = given[p.name]  # type: ignore[assignment]
            continue
        if p.name in given:
            value = given[p.name]
        elif p.name in special:
            value = special[p.name]()
        elif p.name in PATHS:  # never the working tree
            value = _value_for(tp, p.name, depth)
        elif p.default is not p.empty:
            value = p.default
        else:
            value = _value_for(tp, p.name, depth)
        kind = kind_of(tp, value, p.name)
        # None where it is the default is valid; a big integer is valid where any count is; an
        # empty sequence of names where it is the default; an empty free text
        optional = value is None or p.default is None or type(None) in _members(tp)
        allow = frozenset({"none"} if optional else ()) | frozenset(
            {"index"} if kind == "index" else ()) | frozenset(
            {"choice"} if (kind == "names" and value == ()) or (
                kind == "name" and p.name in EMPTY_LABELS) else ())
        args[p.name] = Arg(value, kind, allow | TARGET_ALLOW.get(qualname, {}).get(p.name, frozenset()))
    return args


def _hand_written() -> dict[int, Target]:
    """:data:`fuzz_api.TARGETS` by the id of their callable's function (the valid calls
    written by hand win over built ones)."""
    out = {}
    for t in fuzz_api.TARGETS:
        try:
            fn, _ = t.get()
        except Exception:
            continue
        out.setdefault(id(getattr(fn, "__func__", fn)), t)
    return out


@dataclass
class Walked:
    """One discovered callable: its target (None if unbuilt), why not built, and the
    seconds its valid call took."""

    package: str
    name: str
    target: Target | None
    why: str = ""
    seconds: float = 0.0
    #: what :func:`fuzz_api.invalid_result` says of the valid call's result (an infinity it
    #: documents), not held against a bad call
    accepted: str = ""


def walk(timeout: float | None = None) -> tuple[list[Walked], list[tuple[str, str]]]:
    """Every discovered callable with its valid call checked (module docstring); a valid call
    that outlives ``timeout`` seconds (default: the target's own alarm) is *slow*, not fuzzed."""
    found, excluded = discover()
    hand = _hand_written()
    out = []
    for package, name, fn in found:
        if id(fn) in hand:
            target = hand[id(fn)]
            target = Target(package, name, target.build, target.budget, target.kernel, target.inf_ok,
                            target.timeout)
        else:
            def build(fn=fn, name=name):
                args = baseline_args(fn, qualname=name, given=CALLS[name]() if name in CALLS else None)
                if name in QUATERNION:
                    args["q"] = Arg(np.array([0.9, 0.1, 0.3, 0.3]) / np.linalg.norm([0.9, 0.1, 0.3, 0.3]),
                                    "vec4")
                return fn, args
            target = Target(package, name, build, kernel=name.startswith(KERNEL_MODULES))
        try:
            with fuzz_api.guarded(target.timeout if timeout is None else min(timeout, target.timeout)):
                start = time.perf_counter()
                call, args = target.get()
                result = _entered(call(**{k: a.value for k, a in args.items()}))
                seconds = time.perf_counter() - start
        except BaseException as exc:  # Hang included
            if isinstance(exc, KeyboardInterrupt):
                raise
            slow = isinstance(exc, fuzz_api.Hang)
            out.append(Walked(package, name, None, "slow" if slow else f"{type(exc).__name__}: {exc}"[:160],
                              math.inf if slow else 0.0))
            continue
        why = fuzz_api.invalid_result(result)
        if why and ("nan" in why.lower() or why.startswith("a FAILED run")):
            out.append(Walked(package, name, None, f"valid call gave an invalid result: {why}"))
            continue
        # an infinity the valid call gives too is a documented value (no stop, no tolerance)
        out.append(Walked(package, name, target, "", seconds, why or ""))
    return out, excluded


def _entered(result: object) -> object:
    """A context manager's value, entered and left (a ``contextmanager`` function checks its
    arguments only when entered); any other result as it is."""
    if hasattr(result, "__enter__") and hasattr(result, "__exit__") and not isinstance(result, os.PathLike):
        with result as value:  # type: ignore[attr-defined]
            return value
    return result


# -- judging --------------------------------------------------------------------------------------

VERDICTS = ("named", "wrong", "untyped", "silent", "ok")


def _names(arg: str, field: str, message: str) -> bool:
    if field == arg or field.startswith((f"{arg}.", f"{arg}[", f"{arg} ", f"{arg}:")):
        return True
    words = set(re.split(r"[^A-Za-z0-9_]+", f"{field} {message}"))
    return arg in words


def judge(target: Target, arg: str, tag: str, value: object, accepted: str = "") -> fuzz_api.Outcome:
    """:func:`fuzz_api.classify`, with a typed error split into ``named`` and ``wrong``."""
    from reorient.errors import ReorientError

    fn, args = target.get()
    kwargs = {k: a.value for k, a in args.items()}
    kwargs[arg] = value
    must_reject = tag in REJECT and tag not in args[arg].allow and not (
        target.kernel and tag in fuzz_api.KERNEL_NAN)
    try:
        with fuzz_api.guarded(target.timeout):
            result = _entered(fn(**kwargs))
            why = fuzz_api.invalid_result(result)
    except ReorientError as e:
        field = str(getattr(e, "field", ""))
        verdict = "named" if _names(arg, field, str(e)) else "wrong"
        return fuzz_api.Outcome(verdict, f"{type(e).__name__}: {e}"[:200])
    except fuzz_api.Hang as e:
        return fuzz_api.Outcome("untyped", f"hang: {e}")
    except Exception as e:
        return fuzz_api.Outcome("untyped", f"{type(e).__name__}: {e}"[:200])
    if must_reject:
        return fuzz_api.Outcome("silent", f"accepted {tag} {value!r:.60}")
    if why and why != accepted and not (target.kernel and "non-finite" in why):
        return fuzz_api.Outcome("silent", why)
    return fuzz_api.Outcome("ok", "")


def inputs(target: Target) -> st.SearchStrategy:
    return fuzz_api.inputs(target)




def fuzz(walked: list[Walked], examples: int, max_seconds: float | None = FAST,
         failures: dict[str, list[str]] | None = None) -> dict[str, dict[str, int]]:
    """Fuzz every built target (those whose valid call took at most ``max_seconds``; None: all)
    with ``examples`` hypothesis examples (scaled by the target's budget), each distinct input
    judged once; returns per-target verdict counts and fills ``failures`` with the untyped and
    silent inputs of each target."""

    from hypothesis import HealthCheck, given, settings

    counts: dict[str, dict[str, int]] = {}
    for w in walked:
        if w.target is None or (max_seconds is not None and w.seconds > max_seconds):
            continue
        target, c = w.target, dict.fromkeys(VERDICTS, 0)
        if not target.get()[1]:  # nothing to give a bad value
            continue
        seen: set[tuple[str, str, str]] = set()

        probe = _prober(w, c, seen, failures)

        run = settings(max_examples=max(3, int(examples * target.budget)), deadline=None,
                       database=None, derandomize=True, suppress_health_check=list(HealthCheck))(
            given(inputs(target))(probe))
        run()
        counts[w.name] = c
    return counts


def _prober(w: Walked, c: dict[str, int], seen: set[tuple[str, str, str]],
            failures: dict[str, list[str]] | None) -> Callable[[tuple[str, str, object]], None]:
    import warnings

    assert w.target is not None

    def probe(case: tuple[str, str, object]) -> None:
        arg, tag, value = case
        key = (arg, tag, repr(value)[:80])
        if key in seen:
            return
        seen.add(key)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = judge(w.target, arg, tag, value, w.accepted)  # type: ignore[arg-type]
        c[out.verdict] += 1
        if failures is not None and out.verdict in ("untyped", "silent"):
            failures.setdefault(w.name, []).append(f"{out.verdict} {arg}={tag}: {out.detail[:110]}")

    return probe

"""Fuzz harness over the public API (issue 14, "Nothing silently wrong"), shared by
``tests/test_fuzz.py`` (small budget, part of the suite) and ``tools/fuzz_counts.py`` (bigger
budget, counts per package).

Every :class:`Target` is one public callable with a valid call (``args``); an input replaces one
argument by a bad value drawn for that argument's *kind* (:data:`KINDS`). Each bad value carries
a tag: a *reject* tag (a string, ``None``, a bool, a complex number, a list or an array where a
scalar belongs, NaN, an infinity, a wrong shape, ...) must raise a
:class:`~reorient.errors.ReorientError`; an *edge* tag (negative, zero, huge ``1e300``, tiny
``1e-300``, any other real) may also succeed, with a finite, valid result. A hot-path array
kernel (``Target.kernel``: mass matrices, Jacobians) may propagate NaN and infinities like
numpy, but must still refuse wrong types and shapes. :func:`classify`
sorts a call into

* ``typed``: raised a :class:`~reorient.errors.ReorientError`;
* ``ok``: an edge value accepted with a valid result;
* ``untyped``: any other exception, a hang past :data:`CALL_TIMEOUT` or a blown memory cap;
* ``silent``: a reject value accepted, or a result that is not finite / stores a raw value
  (a string kept as a mass), a run that reports success with non-finite numbers, or a
  result built on a FAILED run (a bare trajectory, what ``simulate`` returns, carries its
  failure in its status; an INACCURATE run is flagged where the reader looks first, and
  judged by its numbers).

The harness imports nothing from ``reorient`` at module import, so the counts script can
point ``PYTHONPATH`` at an older tree; a target whose callable is missing there is skipped.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import resource
import signal
import typing
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from hypothesis import strategies as st

#: seconds a single call may take before it counts as a hang
CALL_TIMEOUT = 5.0
#: address-space cap while fuzzing (bytes above the current size): an unbounded allocation
#: becomes a MemoryError, not a swapped-out machine
MEMORY_HEADROOM = 3 * 2**30

REJECT = frozenset({"str", "none", "bool", "complex", "list", "array", "nan", "inf", "-inf",
                    "shape", "ragged", "complex_array", "nan_entry", "inf_entry", "str_entry",
                    "bool_array", "object", "choice", "int_float", "index"})


#: tags a hot-path kernel (``Target.kernel``) may propagate like numpy instead of raising
KERNEL_NAN = frozenset({"nan", "inf", "-inf", "nan_entry", "inf_entry"})


class Hang(BaseException):
    """Raised by the alarm inside a call that outlived :data:`CALL_TIMEOUT` (a BaseException,
    so no ``except Exception`` in the code under test swallows it)."""


# -- bad values per kind -------------------------------------------------------------------------

def _tagged(tag: str, strategy: st.SearchStrategy) -> st.SearchStrategy:
    return st.tuples(st.just(tag), strategy)


def _fixed(pairs: list[tuple[str, object]]) -> st.SearchStrategy:
    return st.sampled_from(pairs)


_SCALAR_FIXED = [("str", "1.0"), ("str", "abc"), ("none", None), ("bool", True), ("bool", False),
                 ("complex", 1 + 0j), ("complex", 1j), ("list", [1.0]), ("array", np.array([1.0, 2.0])),
                 ("array", np.ones((2, 2))), ("nan", math.nan), ("nan", np.float64("nan")),
                 ("inf", math.inf), ("-inf", -math.inf), ("neg", -1.0), ("neg", -1e-9),
                 ("zero", 0.0), ("zero", -0.0), ("zero", 0), ("huge", 1e300), ("huge", -1e300),
                 ("huge", 1e10), ("tiny", 1e-300), ("tiny", -1e-300), ("tiny", 1e-12)]
_REALS = st.floats(allow_nan=False, allow_infinity=False, width=64)

SCALAR = st.one_of(_fixed(_SCALAR_FIXED), _tagged("real", _REALS), _tagged("str", st.text(max_size=3)))
#: an argument that broadcasts (numpy ArrayLike): real lists are valid
BROADCAST = st.one_of(
    _fixed([(t, v) for t, v in _SCALAR_FIXED if t not in ("list", "array")]
           + [("edge_list", [1.0, 2.0]), ("ragged", [[1.0], [1.0, 2.0]]), ("str_entry", ["a", 1.0]),
              ("complex_array", np.array([1.0, 1j])), ("nan_entry", [1.0, math.nan])]),
    _tagged("real", _REALS))
OPTIONAL = SCALAR.filter(lambda tv: tv[0] != "none")


def array_of(shape: tuple[int, ...]) -> st.SearchStrategy:
    """Bad values for a real array of ``shape``."""
    good = np.ones(shape)
    n = good.size
    wrong = [np.ones(n + 1), np.ones((n, 2)), np.ones(max(n - 1, 1) if n > 1 else 2)]
    if len(shape) == 2:
        wrong += [np.ones(n), np.ones((*shape[::-1], 1))]
    fixed = [("str", "abc"), ("none", None), ("complex", 1j), ("bool", True),
             ("shape", 1.0), *(("shape", w) for w in wrong),
             ("ragged", [[1.0], [1.0, 2.0]]), ("str_entry", ["a"] * n),
             ("complex_array", good + 1j), ("bool_array", good.astype(bool)),
             ("nan_entry", np.where(np.arange(n).reshape(shape) == 0, np.nan, good)),
             ("inf_entry", np.where(np.arange(n).reshape(shape) == 0, np.inf, good)),
             ("huge", good * 1e300), ("neg", -good), ("zero", 0.0 * good), ("tiny", good * 1e-300)]
    return st.one_of(_fixed(fixed), _tagged("real", st.lists(_REALS, min_size=n, max_size=n).map(
        lambda v: np.array(v).reshape(shape))))


OBJECT = _fixed([("str", "model"), ("none", None), ("object", 1.0), ("object", object()),
                 ("object", [1.0, 2.0])])
CALLABLE = _fixed([("str", "f"), ("none", None), ("object", 1.0)])
CHOICE = _fixed([("choice", "nope"), ("choice", ""), ("none", None), ("object", 1), ("bool", True)])
FLAG = _fixed([("str", "yes"), ("none", None), ("nan", math.nan), ("object", 2), ("complex", 1j)])
NAME = _fixed([("none", None), ("object", 1.0), ("choice", ""), ("object", ["a"])])
INDEX = _fixed([("int_float", 1.5), ("str", "1"), ("none", None), ("bool", True), ("neg", -1),
                ("index", 10**6), ("nan", math.nan), ("complex", 1j)])
NAMES = _fixed([("str", "ab"), ("none", None), ("choice", ()), ("object", (1.0,)), ("object", 3)])
#: a sequence of reals of any length (its length is the callable's to judge)
REALS = _fixed([("str", "abc"), ("none", None), ("complex", 1j), ("bool", True), ("object", object()),
                ("ragged", [[1.0], [1.0, 2.0]]), ("str_entry", ["a", "b"]),
                ("complex_array", [1j, 1.0]), ("bool_array", [True, False]),
                ("nan_entry", [math.nan, 1.0]), ("inf_entry", [math.inf, 1.0])])
#: a folder or file path (str or Path): only values that are no path
PATH = _fixed([("none", None), ("object", 1), ("bool", True), ("object", ["a"])])

KINDS: dict[str, st.SearchStrategy] = {
    "scalar": SCALAR, "broadcast": BROADCAST, "optional": OPTIONAL, "object": OBJECT,
    "callable": CALLABLE, "choice": CHOICE, "flag": FLAG, "name": NAME, "index": INDEX,
    "names": NAMES, "reals": REALS, "path": PATH, "vec2": array_of((2,)), "vec3": array_of((3,)),
    "vec4": array_of((4,)),
    "vec6": array_of((6,)), "mat3": array_of((3, 3)),
}


@dataclass(frozen=True)
class Arg:
    """One argument of a target: its valid value and kind, and the reject tags that are valid
    for it (e.g. ``inf`` for a joint limit)."""

    value: object
    kind: str = "scalar"
    allow: frozenset[str] = frozenset()


@dataclass
class Target:
    """A public callable, its package (for the counts) and a valid call. ``build`` returns
    ``(callable, {name: Arg})`` and may raise ImportError/AttributeError on an older tree.
    ``budget`` scales the examples (slow calls get fewer)."""

    package: str
    name: str
    build: Callable[[], tuple[Callable[..., Any], dict[str, Arg]]]
    budget: float = 1.0
    kernel: bool = False
    #: an infinite result is a documented value (e.g. ``symmetric_threshold(1) = inf``)
    inf_ok: bool = False
    #: seconds one call may take before it counts as a hang
    timeout: float = CALL_TIMEOUT
    _built: tuple[Callable[..., Any], dict[str, Arg]] | None = field(default=None, repr=False)

    def get(self) -> tuple[Callable[..., Any], dict[str, Arg]]:
        if self._built is None:
            self._built = self.build()
        return self._built


def _a(**kw: object) -> dict[str, Arg]:
    """Arguments from ``name=value`` (kind scalar) or ``name=Arg(...)``."""
    return {k: v if isinstance(v, Arg) else Arg(v) for k, v in kw.items()}


# -- the targets ----------------------------------------------------------------------------------

def _planar():
    from reorient.models.planar import PlanarTwoBody
    return PlanarTwoBody(10.0, 0.2, 1.0, 0.01, 0.1, 0.3)


def _motor():
    from reorient.motor import Motor
    return Motor(0.5, 30.0)


def _targets() -> list[Target]:
    T = Target
    t: list[T] = []

    def add(package: str, name: str, budget: float = 1.0, kernel: bool = False, inf_ok: bool = False,
            timeout: float = CALL_TIMEOUT):
        def deco(build):
            t.append(T(package, name, build, budget, kernel, inf_ok, timeout))
            return build
        return deco

    # -- top level constructors
    @add("reorient", "PlanarTwoBody")
    def _():
        from reorient import PlanarTwoBody
        return PlanarTwoBody, _a(body_mass=10.0, body_inertia=0.2, appendage_mass=1.0,
                                 appendage_inertia=0.01, hinge_offset=0.1, appendage_length=0.3)

    @add("reorient", "DimensionlessTail")
    def _():
        from reorient import DimensionlessTail
        return DimensionlessTail, _a(xi=0.3, eta=0.5)

    @add("reorient", "Motor")
    def _():
        from reorient import Motor
        return Motor, _a(stall_torque=0.5, no_load_speed=30.0, gear_ratio=2.0, current_limit=0.8)

    @add("reorient", "LimbAssemblage")
    def _():
        from reorient import LimbAssemblage
        return LimbAssemblage, _a(body_mass=10.0, body_inertia=0.2,
                                  pivot_positions=Arg(np.array([0.1, 0.1, 0.1, 0.1]), "vec4"),
                                  limb_lengths=Arg(np.array([0.2, 0.2, 0.2, 0.2]), "vec4"),
                                  phases=Arg(np.array([1.0, -1.0, 1.0, -1.0]), "vec4"),
                                  limb_masses=Arg(np.array([0.5, 0.5, 0.5, 0.5]), "vec4"),
                                  limb_inertias=Arg(np.array([0.01, 0.01, 0.01, 0.01]), "vec4"))

    @add("reorient", "HybridParams")
    def _():
        from reorient import HybridParams
        d = HybridParams.default()
        kw = {f.name: getattr(d, f.name) for f in dataclasses.fields(d)}
        args = {}
        for k, v in kw.items():
            if isinstance(v, np.ndarray) and v.shape == (3, 3):
                args[k] = Arg(v, "mat3")
            elif isinstance(v, float):
                args[k] = Arg(v)
            elif isinstance(v, tuple):
                args[k] = Arg(np.array(v), "vec2")
            else:
                args[k] = Arg(v, "object")
        return HybridParams, args

    @add("reorient", "BipedParams")
    def _():
        from reorient import BipedParams
        d = BipedParams.default()
        return BipedParams, {f.name: Arg(getattr(d, f.name)) for f in dataclasses.fields(d)}

    @add("reorient", "HybridTailWheel")
    def _():
        from reorient import HybridParams, HybridTailWheel
        return HybridTailWheel, _a(params=Arg(HybridParams.default(), "object"),
                                   independent_wheels=Arg(False, "flag"))

    @add("reorient", "WheeledBipedSagittal")
    def _():
        from reorient import BipedParams, WheeledBipedSagittal
        return WheeledBipedSagittal, _a(params=Arg(BipedParams.default(), "object"))

    @add("reorient", "joint_limit")
    def _():
        from reorient import joint_limit
        # the state size is known only to the run: a large index is the run's to refuse
        return joint_limit, _a(index=Arg(1, "index", frozenset({"index"})),
                               lower=Arg(-1.0, allow=frozenset({"-inf"})),
                               upper=Arg(1.0, allow=frozenset({"inf"})),
                               name=Arg("stop", "name", frozenset({"none", "choice"})),
                               terminal=Arg(True, "flag"))

    # -- models
    @add("models", "machairas_quadruped")
    def _():
        from reorient.models.presets import machairas_quadruped
        return machairas_quadruped, _a(appendage_mass=1.5, appendage_length=0.4, hinge_offset=0.4,
                                       body_inertia=2.0)

    @add("models", "PlanarTwoBody.point_mass_tail")
    def _():
        from reorient.models.planar import PlanarTwoBody
        return PlanarTwoBody.point_mass_tail, _a(m0=10.0, I0=0.2, m1=1.0, r=0.1, l=0.3)

    @add("models", "PlanarTwoBody.uncoupled_angles")
    def _():
        from reorient.models.presets import machairas_quadruped
        return machairas_quadruped().uncoupled_angles, _a(q0=-1.0, q1=1.0)

    @add("models", "LimbAssemblage.body_rotation")
    def _():
        from reorient.design.compare import quadruped_appendages
        limbs = next(v for v in quadruped_appendages().values() if hasattr(v, "limb_masses"))
        return limbs.body_rotation, _a(theta_r0=Arg(0.0, "broadcast"), theta_r1=Arg(1.0, "broadcast"))

    @add("models", "WheelParams")
    def _():
        from reorient.models.biped import WheelParams
        return WheelParams, _a(mass=0.5, inertia=0.002, radius=0.08)

    @add("models", "RollingBase")
    def _():
        from reorient.models.biped import RollingBase
        return RollingBase, _a(radius=0.08, speed=1.5, accel=2.0, decel=3.0, cruise=0.5, gravity=9.8)

    @add("models", "FlightModel")
    def _():
        from reorient.models.biped import BipedParams, FlightModel, WheelParams
        return FlightModel, _a(params=Arg(BipedParams.default(), "object"),
                               wheel=Arg(WheelParams.default(), "object"), gravity=9.8)

    @add("models", "hybrid.locked_inertia", kernel=True)
    def _():
        from reorient.models.hybrid import HybridParams, locked_inertia
        return locked_inertia, _a(p=Arg(HybridParams.default(), "object"),
                                  phi_wheels=Arg(np.zeros(4), "vec4"), phi_tail=0.1)

    @add("models", "biped.floating_mass_matrix", kernel=True)
    def _():
        from reorient.models.biped import BipedParams, floating_mass_matrix
        return floating_mass_matrix, _a(p=Arg(BipedParams.default(), "object"),
                                        q=Arg(np.array([0.3, -0.6, 0.3]), "vec3"), theta0=0.1)

    # -- analysis
    @add("analysis", "classify")
    def _():
        from reorient.analysis.holonomy import classify
        return classify, _a(model=Arg(_planar(), "object"), h0=0.1)

    @add("analysis", "body_rotation")
    def _():
        from reorient.analysis.holonomy import body_rotation
        return body_rotation, _a(model=Arg(_planar(), "object"), q0=Arg(-0.5, "broadcast"),
                                 q1=Arg(0.5, "broadcast"), h0=0.0, duration=Arg(None, "optional"))

    @add("analysis", "stroke_anchor")
    def _():
        from reorient.analysis.anchors import stroke_anchor
        return stroke_anchor, _a(model=Arg(_planar(), "object"), q0=-0.5, q1=0.5)

    @add("analysis", "anchor")
    def _():
        from reorient.analysis.anchors import anchor
        return anchor, _a(model=Arg(_planar(), "object"))

    @add("analysis", "optimal_gearing")
    def _():
        from reorient.analysis.template import optimal_gearing
        return optimal_gearing, _a(beta=0.7)

    @add("analysis", "symmetric_threshold", inf_ok=True)
    def _():
        from reorient.analysis.template import symmetric_threshold
        return symmetric_threshold, _a(beta=0.7)

    for fname, kw in [
        ("limit_time", dict(omega_m=2.0, beta=0.7)),
        ("acceleration_flow", dict(omega_m=2.0, t=0.3, beta=0.7)),
        ("halting_dimensionless", dict(omega_m=2.0, t_switch=0.3, beta=0.7)),
        ("critical_switch_time", dict(omega_m=2.0, beta=0.7, stroke=1.0)),
        ("switch_state", dict(omega_m=2.0, beta=0.7)),
        ("gain_ratio_dimensionless", dict(omega_m=2.0, beta=0.7)),
        ("rescaling_rate", dict(body_inertia=0.2, power=10.0, xi=0.3, angle=0.5)),
        ("halting", dict(body_inertia=0.2, power=10.0, no_load_speed=30.0, t_switch=0.1, xi=0.3,
                         beta=0.7)),
        ("halting_time", dict(body_inertia=0.2, power=10.0, no_load_speed=30.0, t_switch=0.1,
                              xi=0.3, beta=0.7)),
        ("halting_angle", dict(body_inertia=0.2, power=10.0, no_load_speed=30.0, t_switch=0.1,
                               xi=0.3, beta=0.7)),
        ("required_power", dict(body_inertia=0.2, angle=0.5, duration=0.3, xi=0.3, beta=0.7)),
        ("optimal_no_load_speed", dict(angle=0.5, duration=0.3, xi=0.3, beta=0.7)),
        ("minimum_time", dict(body_inertia=0.2, angle=0.5, power=10.0, xi=0.3, beta=0.7)),
    ]:
        def build(fname=fname, kw=kw):
            from reorient.analysis import template
            scalar_only = {"beta"} if fname in ("limit_time", "acceleration_flow", "halting_dimensionless",
                                                "critical_switch_time", "switch_state",
                                                "gain_ratio_dimensionless", "halting", "halting_time",
                                                "halting_angle") else set()
            return getattr(template, fname), {k: Arg(v, "scalar" if k in scalar_only else "broadcast")
                                              for k, v in kw.items()}
        t.append(T("analysis", fname, build))

    @add("analysis", "plan")
    def _():
        from reorient.analysis.template import plan
        return plan, _a(body_inertia=0.2, angle=0.5, power=10.0, no_load_speed=30.0, xi=0.3, beta=0.7)

    @add("analysis", "template_model")
    def _():
        from reorient.analysis.template_sim import template_model
        return template_model, _a(body_inertia=0.2, xi=0.3)

    @add("analysis", "bang_bang")
    def _():
        from reorient.analysis.template_sim import bang_bang
        return bang_bang, _a(motor=Arg(_motor(), "object"), t_switch=Arg(0.1, "optional"),
                             direction=1.0)

    @add("analysis", "run_to_halt", budget=0.3)
    def _():
        from reorient.analysis.template_sim import bang_bang, template_model
        from reorient.sim.template import run_to_halt
        return run_to_halt, _a(model=Arg(template_model(0.2, 0.3), "object"),
                               controller=Arg(bang_bang(_motor(), t_switch=0.05), "callable"),
                               x0=Arg(np.zeros(4), "vec4"), t_final=0.3, direction=1.0,
                               dt=Arg(1e-3, "optional"))

    # -- design
    @add("design", "tail_model")
    def _():
        from reorient.design import tail_model
        return tail_model, _a(mass=0.3, body_mass=3.0, body_inertia=0.02, length=0.2,
                              hinge_offset=0.05, radius_of_gyration=0.01)

    @add("design", "stroke_rotation")
    def _():
        from reorient.design import stroke_rotation
        return stroke_rotation, _a(model=Arg(_planar(), "object"), q_min=-1.5, q_max=1.5)

    @add("design", "min_tail_mass", budget=0.5)
    def _():
        from reorient.design import min_tail_mass
        return min_tail_mass, _a(rotation=Arg(0.5, "broadcast"), body_mass=Arg(3.0, "broadcast"),
                                 body_inertia=Arg(0.02, "broadcast"), length=Arg(0.2, "broadcast"),
                                 hinge_offset=Arg(0.05, "broadcast"), q_min=Arg(-1.5, "broadcast"),
                                 q_max=Arg(1.5, "broadcast"),
                                 radius_of_gyration=Arg(0.0, "broadcast"),
                                 mass_max=Arg(None, "optional"))

    @add("design", "max_rejectable_rate")
    def _():
        from reorient.design import max_rejectable_rate
        return max_rejectable_rate, _a(model=Arg(_planar(), "object"), window=0.2, q_min=-1.5,
                                       q_max=1.5)

    # ~1-4 s a call (batched RK4 rollouts with a Python control law): few examples, long alarm
    @add("design", "max_rejectable_rate_with_motor", budget=0.1, timeout=30.0)
    def _():
        from reorient.design import max_rejectable_rate_with_motor
        return max_rejectable_rate_with_motor, _a(model=Arg(_planar(), "object"),
                                                  motor=Arg(_motor(), "object"), window=0.2,
                                                  q_min=-1.5, q_max=1.5)

    @add("design", "design", budget=0.4)
    def _():
        from reorient.design import design
        return design, _a(rotation=0.5, duration=0.3, body_mass=3.0, body_inertia=0.02, length=0.2,
                          hinge_offset=0.0, q_min=-1.5, q_max=1.5, beta=1.0,
                          radius_of_gyration=0.0, mass_margin=1.1,
                          motor_no_load_speed=Arg(None, "optional"), verify=Arg(True, "flag"),
                          mass_max=Arg(None, "optional"))

    @add("design", "quadruped_appendages")
    def _():
        from reorient.design import quadruped_appendages
        return quadruped_appendages, _a(body_mass=30.0, body_inertia=2.0, appendage_mass=1.5, size=0.4,
                                        hinge_offset=0.4)

    @add("design", "compare_appendages", budget=0.5)
    def _():
        from reorient.design import compare_appendages
        return compare_appendages, _a(rotation=0.5, duration=0.3, beta=1.0,
                                      power_budget=Arg(None, "optional"))

    # -- motor
    @add("motor", "Motor.from_output")
    def _():
        from reorient.motor import Motor
        return Motor.from_output, _a(stall_torque=0.5, no_load_speed=30.0, current_limit=0.8)

    @add("motor", "Motor.from_power")
    def _():
        from reorient.motor import Motor
        return Motor.from_power, _a(rated_power=5.0, no_load_speed=30.0, current_limit=0.8)

    @add("motor", "Motor.from_datasheet")
    def _():
        from reorient.motor import Motor
        return Motor.from_datasheet, _a(voltage=12.0, resistance=1.0, torque_constant=0.02,
                                        gear_ratio=10.0, max_current=Arg(5.0, "optional"))

    @add("motor", "Motor.with_gear_ratio")
    def _():
        return _motor().with_gear_ratio, _a(gear_ratio=3.0)

    @add("motor", "Motor.gear_ratio_for")
    def _():
        return _motor().gear_ratio_for, _a(output_no_load_speed=3.0)

    # -- robot parts
    @add("robot", "Link")
    def _():
        from reorient.robot.parts import Link
        return Link, _a(name=Arg("body", "name"), mass=1.0, com=Arg(np.array([0.0, 0.1, 0.0]), "vec3"),
                        inertia=Arg(np.diag([0.01, 0.02, 0.025]), "mat3"))

    @add("robot", "Joint")
    def _():
        from reorient.robot.parts import Joint
        return Joint, _a(name=Arg("hip", "name"), type=Arg("revolute", "choice"),
                         parent=Arg("body", "name"), child=Arg("leg", "name"),
                         xyz=Arg(np.array([0.0, 0.1, 0.0]), "vec3"), rpy=Arg(np.zeros(3), "vec3"),
                         axis=Arg(np.array([0.0, 1.0, 0.0]), "vec3"), lower=-1.0, upper=1.0,
                         effort=5.0, velocity=10.0)

    @add("robot", "Mimic")
    def _():
        from reorient.robot.parts import Mimic
        return Mimic, _a(joint=Arg("hip", "name"), multiplier=-1.0, offset=0.1)

    @add("robot", "AppendageGroup")
    def _():
        from reorient.robot.parts import AppendageGroup
        return AppendageGroup, _a(name=Arg("tail", "name"), joints=Arg(("a", "b"), "names"),
                                  ratios=Arg(np.array([1.0, -1.0]), "vec2"),
                                  offsets=Arg(np.array([0.0, 0.1]), "vec2"),
                                  motor=Arg(_motor(), "object", allow=frozenset({"none"})))

    @add("robot", "rpy_matrix")
    def _():
        from reorient.robot.parts import rpy_matrix
        return rpy_matrix, _a(rpy=Arg(np.array([0.1, 0.2, 0.3]), "vec3"))

    @add("robot", "principal_moments")
    def _():
        from reorient.robot.parts import principal_moments
        return principal_moments, _a(inertia=Arg(np.diag([0.01, 0.02, 0.025]), "mat3"))

    # -- control constructors
    @add("control", "Quintic")
    def _():
        from reorient.control import Quintic
        return Quintic, _a(t_f=0.3, x0=Arg(np.zeros(3), "vec3"), xf=Arg(np.array([1.0, 0.0, 0.0]), "vec3"))

    @add("control", "BodyPD")
    def _():
        from reorient.control import BodyPD
        return BodyPD, _a(kp=100.0, kd=10.0, theta_final=0.5)

    @add("control", "TimeSwitchedBangBang")
    def _():
        from reorient.control import TimeSwitchedBangBang
        return TimeSwitchedBangBang, _a(motor=Arg(_motor(), "object"), t_switch=0.1, direction=1.0)

    @add("control", "EventSwitchedBangBang")
    def _():
        from reorient.control import EventSwitchedBangBang
        return EventSwitchedBangBang, _a(motor=Arg(_motor(), "object"), theta_switch=0.2,
                                         direction=1.0)

    @add("control", "MotorLimited")
    def _():
        from reorient.control import BodyPD, MotorLimited
        return MotorLimited, _a(controller=Arg(BodyPD(100.0, 10.0, 0.5), "callable"),
                                motor=Arg(_motor(), "object"), speed_index=Arg(3, "index"))

    @add("control", "saturated_pd")
    def _():
        from reorient.control import saturated_pd
        return saturated_pd, _a(motor=Arg(_motor(), "object"), kp=100.0, kd=10.0, theta_final=0.5)

    @add("control", "body_at_rest")
    def _():
        from reorient.control import body_at_rest
        return body_at_rest, _a(direction=1.0)

    for cname in ("TailAngleController", "BodyAngleController"):
        def build(cname=cname):
            from reorient import control
            from reorient.control import Quintic
            return getattr(control, cname), _a(model=Arg(_planar(), "object"),
                                               trajectory=Arg(Quintic(0.3, (0.0, 0.0, 0.0),
                                                                      (0.5, 0.0, 0.0)), "callable"),
                                               kp=100.0, kv=20.0, h0=0.0)
        t.append(T("control", cname, build))

    # -- simulate
    @add("sim", "simulate", budget=0.5)
    def _():
        from reorient.sim.core import simulate
        return simulate, _a(model=Arg(_planar(), "object"),
                            controller=Arg(lambda t, x: 0.01, "callable"),
                            x0=Arg(np.zeros(4), "vec4"), t_final=0.2, dt=Arg(1e-3, "optional"),
                            integrator=Arg("rk4", "choice"), control_period=Arg(None, "optional"),
                            rtol=1e-8, atol=1e-10, drift_tol=Arg(1e-9, allow=frozenset({"inf"})),
                            on_drift=Arg("flag", "choice"))

    @add("sim", "simulate(adaptive)", budget=0.3)
    def _():
        from reorient.sim.core import simulate
        return simulate, _a(model=Arg(_planar(), "object"),
                            controller=Arg(lambda t, x: 0.01, "callable"),
                            x0=Arg(np.zeros(4), "vec4"), t_final=0.2, dt=Arg(0.02, "optional"),
                            integrator=Arg("adaptive", "choice"), rtol=1e-8, atol=1e-10)

    return t


TARGETS: list[Target] = _targets()


# -- running and judging a call ------------------------------------------------------------------

def _alarm(signum: int, frame: object) -> None:
    raise Hang("the call outlived its alarm")


@contextmanager
def guarded(timeout: float = CALL_TIMEOUT) -> Iterator[None]:
    """Run the block under a wall-clock alarm (:class:`Hang`) and a memory cap. numpy's error
    state is restored after it: an alarm inside ``np.linalg`` leaves its ``errstate`` (invalid
    -> "Singular matrix") entered, and the next target's ``cos(inf)`` would raise it."""
    old_handler = signal.signal(signal.SIGALRM, _alarm)
    np_err, np_call = np.geterr(), np.geterrcall()
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as f:
        size = int(f.read().split()[0]) * resource.getpagesize()
    cap = size + MEMORY_HEADROOM
    resource.setrlimit(resource.RLIMIT_AS, (cap if hard == resource.RLIM_INFINITY else min(cap, hard), hard))
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old_handler)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        np.seterr(**np_err)
        np.seterrcall(np_call)


def _stored_raw(obj: object) -> str | None:
    """A dataclass field annotated ``float`` that holds something else (a raw string, a bool)."""
    try:
        hints = typing.get_type_hints(type(obj))
    except Exception:
        hints = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name, None)
        if hints.get(f.name) is float and (isinstance(v, bool) or not isinstance(v, int | float)):
            return f"field {f.name} holds {type(v).__name__} {v!r}"
    return None


def invalid_result(value: object, depth: int = 0) -> str | None:
    """Why ``value`` is not a valid result (non-finite number, raw stored value), or None."""
    if depth > 4 or value is None or isinstance(value, str | bool | enum.Enum | type):
        return None
    if isinstance(value, complex | np.complexfloating):
        return f"complex result {value!r}"
    if isinstance(value, int | float | np.number):
        return None if math.isfinite(float(value)) else f"non-finite result {value!r}"
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "c":
            return "complex array result"
        if value.dtype.kind in "iuf" and not np.all(np.isfinite(value)):
            return "non-finite array result"
        return None
    if isinstance(value, dict):
        for v in value.values():
            if (why := invalid_result(v, depth + 1)):
                return why
        return None
    if isinstance(value, list | tuple):
        for v in value[:50]:
            if (why := invalid_result(v, depth + 1)):
                return why
        return None
    status = getattr(value, "status", None)
    if isinstance(status, enum.Enum) and status.name == "FAILED":
        if depth == 0 and type(value).__name__ == "Trajectory":
            return None  # the run itself (simulate's contract): its status says it failed
        # a result built on a failed run: neither a result nor a typed error
        return f"a FAILED run ({str(getattr(value, 'message', ''))[:80]})"
    if getattr(value, "verified", True) is False:
        return None  # a design not simulated, as it says first (its simulated fields are NaN)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        if (why := _stored_raw(value)):
            return why
        for f in dataclasses.fields(value):
            if (why := invalid_result(getattr(value, f.name, None), depth + 1)):
                return f"{f.name}: {why}"
        return None
    for attr in ("t", "x"):  # trajectories
        arr = getattr(value, attr, None)
        if isinstance(arr, np.ndarray) and (why := invalid_result(arr, depth + 1)):
            return f"{attr}: {why}"
    return None


@dataclass(frozen=True)
class Outcome:
    verdict: str  # typed | ok | untyped | silent
    detail: str


def classify(target: Target, arg: str, tag: str, value: object,
             timeout: float | None = None) -> Outcome:
    """Call ``target`` with ``arg`` replaced by ``value`` (tagged ``tag``) and judge it, under an
    alarm of ``timeout`` seconds (default the target's)."""
    from reorient.errors import ReorientError

    fn, args = target.get()
    kwargs = {k: a.value for k, a in args.items()}
    kwargs[arg] = value
    must_reject = tag in REJECT and tag not in args[arg].allow and not (target.kernel and tag in KERNEL_NAN)
    try:
        with guarded(target.timeout if timeout is None else timeout):
            result = fn(**kwargs)
            why = invalid_result(result)
    except ReorientError as e:
        return Outcome("typed", f"{type(e).__name__}: {e}"[:200])
    except Hang as e:
        return Outcome("untyped", f"hang: {e}")
    except Exception as e:
        return Outcome("untyped", f"{type(e).__name__}: {e}"[:200])
    if must_reject:
        return Outcome("silent", f"accepted {tag} {value!r:.60}")
    if why and target.inf_ok and why.startswith("non-finite") and math.isinf(float(result)):
        why = None
    if why and not (target.kernel and "non-finite" in why):
        return Outcome("silent", why)
    return Outcome("ok", "")


def inputs(target: Target) -> st.SearchStrategy:
    """``(arg, tag, value)``: one argument of ``target`` replaced by a bad value of its kind."""
    _, args = target.get()
    return st.sampled_from(sorted(args)).flatmap(
        lambda name: KINDS[args[name].kind].map(lambda tv, name=name: (name, tv[0], tv[1])))

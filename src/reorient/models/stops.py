"""Joint stops: a one-sided compliant stop torque on every limited joint of a plant.

:class:`JointStops` decorates a plant (the :class:`~reorient.models.contracts.Plant` contract,
e.g. :class:`~reorient.models.multibody.FloatingBaseDynamics`) whose input ``tau_<joint>``
is the generalized force on joint ``<joint>``. On a joint with stops ``[L, U]``, angle ``q``
and rate ``q_dot``, stiffness ``k`` and damping ``c`` (:func:`stop_torque`):

    past the lower stop, pen = L - q > 0:   tau_s = +max(0, k pen - c q_dot)
    past the upper stop, pen = q - U > 0:   tau_s = -max(0, k pen + c q_dot)
    inside, L <= q <= U:                    tau_s = 0

that is ``|tau_s| = max(0, k pen + c pen_dot)``: a Kelvin-Voigt spring-damper that acts only
while the joint is past its stop and never pulls it back in (the ``max`` releases the damper
on the way out). ``tau_s`` is added to the motor torque and acts, like it, between the
joint's parent and child links: an internal torque, so the angular momentum of the free
system is conserved.

**Default stiffness.** ``k = m omega_n^2`` and ``c = 2 zeta omega_n m`` with the joint's
effective inertia (:func:`effective_inertia`)

    m_j = 1 / (M_red^-1)_jj,     M_red = C - B^T A^-1 B   (ReducedModel.joint_inertia at phi = 0)

the inertia a torque on joint ``j`` alone accelerates, with the body and every other joint
free. It is the number MuJoCo scales a joint limit by (``dof_invweight0 = (M^-1)_jj`` at
``qpos0``, every joint at 0), so a limit written by :mod:`reorient.robot.mjcf` with
``(timeconst, dampratio) = (1 / (zeta omega_n), zeta)`` has this ``k`` and ``c`` (see there).

**A stop that holds its motor.** A light link on a strong motor (a finger) would sink far into
a stop of that stiffness: a 15 N m motor on a 1e-6 kg m^2 finger deflects a 50 Hz stop by
~150 rad. So the stiffness is also at least what holds the joint's stall torque ``tau_s`` (its
motor's, through the group's ratios: :func:`joint_torques`) within :data:`STOP_DEFLECTION` (1
degree), ``k = max(m omega_n^2, tau_s / delta)``: the stop's own frequency is then
``sqrt(k / m)``, which the integration step must resolve (a fall refuses a step too long for
it, naming the joint).

``omega_n`` defaults to :data:`STOP_FREQUENCY`, ``2 pi 50 Hz``: at the package's RK4 step
``h = 1 ms`` (:data:`reorient.sim.schedule.DEFAULT_DT`) ``omega_n h = pi / 10``, twenty steps
per undamped period; RK4's relative error on the stop's critically damped mode
``exp(-omega_n h)`` is ``(omega_n h)^5 / 120 ~ 3e-5`` a step, far inside its stability
interval (``|lambda h| < 2.78``). A stiffer stop (above) needs ``omega_n h <=``
:data:`STOP_STEP_LIMIT` (:func:`check_step`; the fall and the MJCF writer refuse a longer
step). ``zeta`` defaults to :data:`STOP_DAMPING_RATIO`,
1: critical damping, the stop does not ring.

A fixed step follows a slam to about 1e-3 of its motion, not to round-off: the damper's
torque jumps from 0 to ``c |q_dot|`` as the joint reaches its stop (the law's kink, MuJoCo's
as well) and the contact lasts a few steps. Measured on the hybrid robot's tail hitting its
stop at 29 rad/s: at RK4 1 ms the step that meets the stop errs by ~3e-3 rad in the tail
angle and the momentum moves by ~3e-5 kg m^2/s (the drift guard flags the run INACCURATE);
the adaptive integrator conserves it to ~1e-14 and agrees with RK4 at 20 us to ~1e-4 rad.

**Steps cut at contact.** That kink is what a fixed step cannot follow: on A1's legs (every
leg joint a group, its URDF motors, calves starting on their stops) a fall's touchdown attitude
at 1, 1/2, ..., 1/64 ms wandered by 0.02-1 deg without converging, while the same fall without
stops converged to 5e-7 deg at 1 ms. So an engine integrates each stop on one branch of its law
at a time (:func:`~reorient._kernels.scalar.stop_mode`: pushing from below, from above, or
not at all; :func:`~reorient._kernels.scalar.stop_branch`: that branch's torque, continued
smoothly), and where a step's end is on another branch it bisects for the change (to
:data:`EVENT_TOL` of the step) and steps to it first, then on, up to :data:`MAX_EVENTS` changes a step
(:meth:`JointStops.contact_modes`, :meth:`reorient.sim.loop.PlantEngine.step`, the compiled
fall's ``_step``). Each piece is smooth, so RK4 keeps its order through a contact: A1's fall then
converges (1 ms 0.034 deg, 0.5 ms 0.0036 deg, 0.25 ms 9e-4 deg from 1/16 ms). MuJoCo's twin does
not cut its steps, so its difference to our engine on a fall that slams a stop is MuJoCo's own
step error there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from reorient._validate import finite_array, instance, label, nonnegative, positive, real_array, typed_fields
from reorient.errors import InvalidParameterError, InvalidTypeError
from reorient.models.contracts import Plant, ReducedModel, StateLayout

#: default natural frequency of a stop, ``omega_n`` (rad/s): 50 Hz (module docstring)
STOP_FREQUENCY = 2.0 * math.pi * 50.0
#: default damping ratio of a stop, ``zeta`` (critical)
STOP_DAMPING_RATIO = 1.0
#: largest deflection of a stop under its joint's stall torque (rad): 1 degree (module
#: docstring, "A stop that holds its motor")
STOP_DEFLECTION = math.radians(1.0)
#: longest step a stop takes, as ``omega_n dt``: its critically damped double pole ``-omega_n``
#: inside RK4's real stability interval (``|lambda dt| < 2.78``) with room. The stop's own fast
#: mode is then integrated stably, not accurately (RK4's error on it ``(omega_n dt)^5 / 120`` a
#: step); what that costs the fall the momentum drift guard judges
STOP_STEP_LIMIT = 2.0
#: the stop law's ``[lower, upper, stiffness, damping]`` of a joint without stops
NO_STOP = (-math.inf, math.inf, 0.0, 0.0)
#: the longest step a fall takes by default, as ``omega_n dt`` of its fastest stop
#: (:func:`resolving_step`): RK4's relative error on the stop's mode, ``(omega_n dt)^5 / 120``,
#: is then 1e-4 a step. Measured with the steps cut at contact: A1's fall at ``omega_n dt =
#: 0.47`` drifts 1.1e-5 of its motion (over the fall's 1e-5) and lands 0.0036 deg from 1/16
#: ms; at 0.24, 9e-7 and 9e-4 deg
STOP_ACCURACY = 0.4
#: a change of a stop's contact branch inside a step is located to this fraction of the
#: step's remaining length (bisection; module docstring, "Steps cut at contact")
EVENT_TOL = 1e-12
#: most contact changes located in one step; a step with more takes its rest unsplit
MAX_EVENTS = 16


def stop_torque(q: np.ndarray | float, q_dot: np.ndarray | float, lower: np.ndarray | float,
                upper: np.ndarray | float, stiffness: np.ndarray | float,
                damping: np.ndarray | float) -> np.ndarray:
    """The one-sided stop law of the module docstring, elementwise (broadcasting):
    ``+max(0, k (L - q) - c q_dot)`` below ``L``, ``-max(0, k (q - U) + c q_dot)`` above
    ``U``, 0 between (N m, or N for a slide); an infinite bound is never reached. One formula,
    :func:`~reorient._kernels.scalar.stop_torque_one`, for this and the compiled loops.

    Every argument is a real number or array (a string, a bool, a complex value or a ragged
    list raises naming it); ``q`` and ``q_dot`` finite, ``lower`` and ``upper`` not NaN
    (infinite: no stop), ``stiffness`` and ``damping`` finite and ``>= 0``; they must broadcast
    together. The plant's hot path reads the unchecked :func:`stop_law` (NaN propagates)."""
    named = {"q": q, "q_dot": q_dot, "lower": lower, "upper": upper, "stiffness": stiffness,
             "damping": damping}
    arrays = {}
    for name, value in named.items():
        a = real_array(name, value)
        bad = np.isnan(a) if name in ("lower", "upper") else ~np.isfinite(a)
        if name in ("stiffness", "damping"):
            bad |= a < 0.0
        if bad.any():
            want = "not NaN" if name in ("lower", "upper") else (
                "finite and >= 0" if name in ("stiffness", "damping") else "finite")
            raise InvalidParameterError(name, value, want)
        arrays[name] = a
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values()))
    except ValueError:
        raise InvalidParameterError("q", {k: a.shape for k, a in arrays.items()},
                                    "arrays that broadcast together") from None
    return stop_law(*(np.broadcast_to(a, shape) for a in arrays.values()))


def stop_law(q: np.ndarray, q_dot: np.ndarray, lower: np.ndarray, upper: np.ndarray,
             stiffness: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """:func:`stop_torque` of float arrays of one shape, unchecked (the plant's hot path; NaN
    propagates as in :func:`~reorient._kernels.scalar.stop_torque_one`)."""
    flat = [np.ascontiguousarray(a, dtype=float).ravel() for a in (q, q_dot, lower, upper,
                                                                    stiffness, damping)]
    out = np.empty(flat[0].shape)
    from reorient._kernels.scalar import stop_torques  # numba: loaded on first use

    stop_torques(*flat, out)
    return out.reshape(np.shape(q))


def effective_inertia(model: ReducedModel, phi: np.ndarray | None = None) -> np.ndarray:
    """``m_j = 1 / (M_red^-1)_jj`` (kg m^2, or kg for a slide) of each appendage coordinate at
    ``phi`` (default 0): the inertia a torque on coordinate ``j`` alone accelerates with the
    body and every other coordinate free (``M_red`` of
    :meth:`~reorient.models.contracts.ReducedModel.joint_inertia`)."""
    instance("model", model, ReducedModel)
    phi = np.zeros(model.n_appendages) if phi is None else finite_array(
        "phi", phi, (model.n_appendages,))
    return 1.0 / np.diag(np.linalg.inv(model.joint_inertia(phi)))


@dataclass(frozen=True)
class Stop:
    """The stops of one joint: ``lower < upper`` (rad or m; an infinite one is never reached),
    ``stiffness`` ``k > 0`` (N m/rad or N/m), ``damping`` ``c >= 0`` (N m s/rad or N s/m) and
    the joint's effective ``inertia`` ``m > 0`` (kg m^2 or kg, :func:`effective_inertia`)."""

    joint: str
    lower: float
    upper: float
    stiffness: float
    damping: float
    inertia: float

    def __post_init__(self) -> None:
        typed_fields(self)
        where = f"stop of joint {label('joint', self.joint)!r}"
        lo, hi = self.lower, self.upper  # one side may be infinite
        if not lo < hi:  # NaN fails too
            raise InvalidParameterError(f"{where} limits", (self.lower, self.upper), "lower < upper")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        object.__setattr__(self, "stiffness", positive(f"{where} stiffness", self.stiffness))
        object.__setattr__(self, "damping", nonnegative(f"{where} damping", self.damping))
        object.__setattr__(self, "inertia", positive(f"{where} inertia", self.inertia))

    @property
    def frequency(self) -> float:
        """Natural frequency ``omega_n = sqrt(k / m)`` (rad/s)."""
        return math.sqrt(self.stiffness / self.inertia)

    @property
    def damping_ratio(self) -> float:
        """``zeta = c / (2 sqrt(k m))``."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.inertia))


def check_step(stops: Sequence[Stop], dt: float, field: str = "dt") -> None:
    """Refuse a step ``dt`` (s) longer than :data:`STOP_STEP_LIMIT` ``/ omega_n`` of any of
    ``stops``, naming the joint, its frequency and the step it needs."""
    label("field", field)
    dt = positive(field, dt)
    if isinstance(stops, str) or not isinstance(stops, Sequence):
        raise InvalidTypeError("stops", stops, "a sequence of Stop")
    for i, s in enumerate(stops):
        instance(f"stops[{i}]", s, Stop)
    for s in stops:
        if s.frequency * dt > STOP_STEP_LIMIT:
            raise InvalidParameterError(
                field, dt, f"<= {STOP_STEP_LIMIT / s.frequency:.3g} s: the stop of joint {s.joint!r} "
                f"rings at omega_n = {s.frequency:.4g} rad/s (stiffness {s.stiffness:.4g} on an "
                f"effective inertia {s.inertia:.3g}, holding its motor within "
                f"{math.degrees(STOP_DEFLECTION):g} deg)")


def resolving_step(stops: Sequence[Stop], longest: float) -> float:
    """``longest`` (s) halved until every stop of ``stops`` has ``omega_n dt <=``
    :data:`STOP_ACCURACY`: the step a fall takes unless given one (a stop that holds a strong
    motor on a light link rings fast; halving keeps a control period that is a multiple of
    ``longest`` a multiple of the step)."""
    dt = positive("longest", longest)
    fastest = max((s.frequency for s in stops), default=0.0)
    while fastest * dt > STOP_ACCURACY:
        dt /= 2.0
    return dt


class JointStops:
    """A plant with one-sided compliant stops on its limited joints (module docstring).

    ``plant`` must expose ``layout`` (a :class:`StateLayout` naming each joint ``<joint>`` and
    its rate ``<joint>_dot``), inputs ``tau_<joint>`` and ``reduced``, a
    :class:`ReducedModel` over its joints (as
    :class:`~reorient.models.multibody.FloatingBaseDynamics` does). ``limits`` maps joint
    names to ``(lower, upper)``. ``stiffness`` (N m/rad, one number or one per joint) replaces
    the default ``max(m_j frequency^2, torques_j / deflection)`` of the joints it names
    (``torques``: each joint's largest drive torque, :func:`joint_torques`; module docstring);
    the damping is ``2 damping_ratio sqrt(k_j m_j)``. :attr:`stops` holds the result, in state
    order.

    The decorator meets the :class:`~reorient.models.contracts.Plant` contract (and has
    ``normalize_state`` when the inner plant has one); the inner plant is :attr:`plant`.
    """

    def __init__(self, plant: Plant, limits: Mapping[str, tuple[float, float]],
                 stiffness: float | Mapping[str, float] | None = None,
                 damping_ratio: float = STOP_DAMPING_RATIO,
                 frequency: float = STOP_FREQUENCY,
                 torques: Mapping[str, float] | None = None,
                 deflection: float = STOP_DEFLECTION) -> None:
        layout = getattr(plant, "layout", None)
        reduced = getattr(plant, "reduced", None)
        if not isinstance(layout, StateLayout) or not isinstance(reduced, ReducedModel):
            raise InvalidParameterError("plant", type(plant).__name__, "a plant with a StateLayout "
                                        "`layout` and a ReducedModel `reduced` over its joints")
        self.plant = plant
        self.layout = layout
        if not isinstance(limits, Mapping):
            raise InvalidTypeError("limits", limits, "a mapping of joint -> (lower, upper)")
        if torques is not None and not isinstance(torques, Mapping):
            raise InvalidTypeError("torques", torques, "a mapping of joint -> holding torque")
        zeta = nonnegative("damping_ratio", damping_ratio)
        omega = positive("frequency", frequency)
        inputs = tuple(plant.input_names)
        inertia = dict(zip(reduced.appendage_names, effective_inertia(reduced), strict=True))
        given = self._stiffness(stiffness, limits)
        delta = positive("deflection", deflection)
        torques = {n: nonnegative(f"torques[{n!r}]", t) for n, t in (torques or {}).items()}
        for name in limits:
            if (name not in layout.names or f"{name}_dot" not in layout.names
                    or f"tau_{name}" not in inputs or name not in inertia):
                raise InvalidParameterError("limits", name, "a joint of the plant (state "
                                            f"{name!r} and {name + '_dot'!r}, input "
                                            f"{'tau_' + name!r}): one of {reduced.appendage_names}")
        stops = []
        for name in sorted(limits, key=layout.index):
            if np.shape(limits[name]) != (2,):
                raise InvalidParameterError(f"limits of {name!r}", limits[name], "(lower, upper)")
            lower, upper = limits[name]
            m = float(inertia[name])
            k = given.get(name, max(m * omega**2, torques.get(name, 0.0) / delta))
            stops.append(Stop(name, lower, upper, k, 2.0 * zeta * math.sqrt(k * m), m))
        #: the stops, in state order
        self.stops: tuple[Stop, ...] = tuple(stops)
        self._q = np.array([layout.index(s.joint) for s in stops], dtype=int)
        self._v = np.array([layout.index(f"{s.joint}_dot") for s in stops], dtype=int)
        self._u = np.array([inputs.index(f"tau_{s.joint}") for s in stops], dtype=int)
        self._law = tuple(np.array([getattr(s, f) for s in stops], dtype=float)
                          for f in ("lower", "upper", "stiffness", "damping"))
        self._n_inputs = len(inputs)
        #: ``[lower, upper, stiffness, damping]`` per input, :data:`NO_STOP` where none (the
        #: compiled loops' form)
        self.input_law = np.tile(NO_STOP, (len(inputs), 1))
        if stops:
            self.input_law[self._u] = np.column_stack(self._law)
        if hasattr(plant, "normalize_state"):
            self.normalize_state = plant.normalize_state

    @staticmethod
    def _stiffness(stiffness: float | Mapping[str, float] | None,
                   limits: Mapping[str, tuple[float, float]]) -> dict[str, float]:
        """Stiffness given per limited joint (all of them for one number)."""
        if stiffness is None:
            return {}
        if not isinstance(stiffness, Mapping):
            return {name: positive("stiffness", stiffness) for name in limits}
        extra = sorted(set(stiffness) - set(limits))
        if extra:
            raise InvalidParameterError("stiffness", extra, f"joints with limits ({sorted(limits)})")
        return {name: positive(f"stiffness of {name!r}", k) for name, k in stiffness.items()}

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(self.plant.state_names)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(self.plant.input_names)

    def stop_torques(self, x: np.ndarray) -> np.ndarray:
        """The stop torque on every input of the plant at state ``x`` (zero off the limited
        joints and inside the limits), :func:`stop_torque`."""
        x = np.asarray(x, dtype=float)
        tau = np.zeros(self._n_inputs)
        tau[self._u] = stop_law(x[self._q], x[self._v], *self._law)
        return tau

    def contact_modes(self, x: np.ndarray) -> np.ndarray:
        """Each stop's contact branch at state ``x``
        (:func:`~reorient._kernels.scalar.stop_mode`: +1, -1 or 0), in :attr:`stops` order: an
        engine cuts its step where these change (module docstring,
        "Steps cut at contact"; :meth:`reorient.sim.loop.PlantEngine.step`)."""
        x = np.asarray(x, dtype=float)
        out = np.empty(len(self.stops), np.int64)
        from reorient._kernels.scalar import stop_modes  # numba: loaded on first use

        stop_modes(x[self._q], x[self._v], *self._law, out)
        return out

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray,
                         modes: np.ndarray | None = None) -> np.ndarray:
        """The inner plant's ``x_dot`` under ``u`` plus the stop torques; with no stop engaged
        the inner plant sees ``u`` itself (the same ``x_dot`` to the bit). With ``modes``
        (:meth:`contact_modes`) each stop stays on that branch of its law, continued smoothly
        (:func:`~reorient._kernels.scalar.stop_branch`): the vector field an engine integrates
        between contact changes."""
        if modes is None:
            tau = self.stop_torques(x)
        else:
            x = np.asarray(x, dtype=float)
            tau = np.zeros(self._n_inputs)
            if self.stops:
                branch = np.empty(len(self.stops))
                from reorient._kernels.scalar import branch_torques  # numba: on first use

                branch_torques(np.asarray(modes, dtype=np.int64), x[self._q], x[self._v],
                                *self._law, branch)
                tau[self._u] = branch
        if not tau.any():
            return self.plant.forward_dynamics(x, u)
        return self.plant.forward_dynamics(x, np.asarray(u, dtype=float) + tau)

    def momentum(self, x: np.ndarray) -> Any:
        """The inner plant's angular momentum (the stop torques are internal: it is conserved)."""
        return self.plant.momentum(x)


def __getattr__(name: str) -> object:
    """``stop_torque_one``, the compiled stop law of one joint, from
    :mod:`reorient._kernels.scalar` (loaded on first use: importing this module loads no numba)."""
    if name == "stop_torque_one":
        from reorient._kernels.scalar import stop_torque_one

        return stop_torque_one
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

"""Batch rollouts: many initial states (or parameter draws) stepped together.

Two paths, one answer. The model kernels broadcast over leading axes, so one RK4 step
advances ``N`` systems at the cost of a few numpy calls: the drive loop of
:func:`reorient.simulate` (:func:`reorient.sim.loop.run`) on a batch of states, with the same
schedule (a run ends at ``t_final``), the same :class:`~reorient.sim.integrators.RK4` step and
the same input rule. For the planar model under a library controller (:func:`compile_controller`
says which) the same rollout runs compiled (:mod:`reorient.sim.batch_kernels`): parallel over
systems, every system with its own parameters, and per-rollout metrics
(:func:`rollout_metrics`) without keeping the states.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import flag, integer, nonnegative, positive, real_array
from reorient.control.feedback import BodyAngleController, TailAngleController
from reorient.control.motor_limits import SATURATION_RTOL, MotorLimited
from reorient.control.quintic import Quintic
from reorient.control.switched import BodyPD, EventSwitchedBangBang, TimeSwitchedBangBang
from reorient.errors import InvalidParameterError, InvalidTypeError, SingularityError
from reorient.models.contracts import Plant
from reorient.models.planar import PlanarTwoBody
from reorient.motor import Motor
from reorient.sim import batch_kernels as K
from reorient.sim.hold import AppliedInput
from reorient.sim.loop import PlantEngine, run
from reorient.sim.schedule import DEFAULT_DT, Schedule, hold_period
from reorient.trajectory import DRIFT_FLOOR, momentum_scale, relative_drift

if TYPE_CHECKING:
    import pandas as pd

BatchController = Callable[[float, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BatchRollout:
    """``t`` (n_steps + 1,), ``x`` (n_steps + 1, N, nx), ``u`` (n_steps + 1, N, nu),
    ``momentum`` (n_steps + 1, N) or (n_steps + 1, N, 3); ``drift_scale`` (N,) the reference
    of each row's drift (:func:`~reorient.sim.trajectory.momentum_scale`)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    momentum: np.ndarray
    drift_scale: np.ndarray

    @property
    def final_states(self) -> np.ndarray:
        return self.x[-1]

    def relative_drift(self) -> np.ndarray:
        """Each row's :func:`~reorient.sim.trajectory.relative_drift` (N,): NaN for a row
        that diverged. Compare with :data:`~reorient.sim.trajectory.DRIFT_TOL`."""
        return np.array([relative_drift(self.momentum[:, i], self.drift_scale[i])
                         for i in range(self.x.shape[1])])


def rollout_batch(model: Plant, controller: BatchController, x0: np.ndarray, t_final: float,
                  dt: float = DEFAULT_DT, control_period: float | None = None) -> BatchRollout:
    """Fixed-step RK4 of ``N`` copies of ``model`` from the rows of ``x0`` (shape ``(N, nx)``).

    ``controller(t, X)`` receives the ``(N, nx)`` states and returns ``(N,)`` or ``(N, nu)``
    inputs (a scalar is broadcast); it is evaluated in every stage (a continuous control law),
    or sampled every ``control_period`` and held. A library controller of the planar model
    (:func:`compile_controller`) without ``control_period`` runs compiled, with the same
    trajectories (to round-off). The model's ``forward_dynamics`` and
    ``momentum`` must broadcast over the leading axis (the planar model's do); a
    ``normalize_state`` is applied to every row after every step, as in ``simulate``. A row
    that diverges turns non-finite and the others go on.
    """
    if not (isinstance(model, Plant) or callable(getattr(model, "forward_dynamics", None))):
        raise InvalidTypeError("model", model, "a plant with state_names, input_names, "
                               "forward_dynamics(x, u) and momentum(x)")
    t_final = positive("t_final", t_final)
    dt = positive("dt", dt)
    X = _states(x0, len(model.state_names))
    nu = len(model.input_names)
    compiled = compile_controller(controller, len(X)) if control_period is None else None
    if compiled is not None and type(model) is PlanarTwoBody:
        out = _run_compiled(_constants(model, len(X)), compiled, X, t_final, dt, None,
                            np.inf, record=True)
        return out.rollout  # type: ignore[return-value]
    inputs = AppliedInput(controller, (len(X), nu), hold_period(control_period, dt))
    r = run(PlantEngine(model, finite_inputs=False), inputs, X, Schedule.uniform(t_final, dt),
            stop_on_nonfinite=False)
    scale = [momentum_scale(model.momentum, r.x[:, i], tuple(model.state_names))
             for i in range(r.x.shape[1])]
    return BatchRollout(r.t, r.x, r.u, r.momentum, np.nan_to_num(scale, nan=DRIFT_FLOOR))


def _states(x0: Any, nx: int) -> np.ndarray:
    X = real_array("x0", x0)
    if X.ndim != 2 or X.shape[1] != nx or not np.all(np.isfinite(X)):
        raise InvalidParameterError("x0", X.shape, f"a finite (N, {nx}) array")
    return X


@dataclass(frozen=True)
class CompiledController:
    """A library controller as kernel data: ``kind`` (:data:`batch_kernels.KIND_* <reorient.sim.
    batch_kernels.KIND_PD>`), ``limited`` (clipped to the motor band), one parameter row per
    system ``P (N, P_WIDTH)`` and motor row ``M (N, 3) = [G tau_s, omega_0 / G, beta G tau_s]``."""

    kind: int
    limited: bool
    P: np.ndarray
    M: np.ndarray


def _motor_row(motor: Motor | None) -> list[float]:
    if motor is None:  # never read: the law is not limited and needs no band
        return [1.0, 1.0, 1.0]
    return [motor.output_stall_torque, motor.output_no_load_speed, motor.torque_limit]


def _quintic_row(law: TailAngleController | BodyAngleController) -> list[float] | None:
    ref, model = law.trajectory, law.model
    if type(ref) is not Quintic or type(model) is not PlanarTwoBody:
        return None
    a = ref.coefficients
    # the derivative coefficients exactly as Quintic.__call__ forms them
    vel, acc = a[1:] * np.arange(1, 6), a[2:] * np.array([2.0, 6.0, 12.0, 20.0])
    return [law.kp, law.kv, law.h0, *_model_row(model), ref.t_f, *ref.x0,
            *ref.xf, *a, *vel, *acc]


def _one(controller: Any) -> tuple[int, bool, list[float], list[float]] | None:
    """``(kind, limited, P row, M row)`` of one library controller, None if not compilable."""
    limited, motor = False, None
    if type(controller) is MotorLimited:
        if controller.speed_index != 3:
            return None
        limited, motor, controller = True, controller.motor, controller.controller
    kind: int
    if type(controller) is BodyPD:
        kind, row = K.KIND_PD, [controller.kp, controller.kd, controller.theta_final]
    elif type(controller) in (TimeSwitchedBangBang, EventSwitchedBangBang):
        if limited:  # a bang-bang already rides the band; clipping it again is not compiled
            return None
        kind = K.KIND_TIME_BANG if type(controller) is TimeSwitchedBangBang else K.KIND_EVENT_BANG
        switch = controller.t_switch if kind == K.KIND_TIME_BANG else controller.theta_switch
        row, motor = [switch, controller.direction], controller.motor
    elif type(controller) in (TailAngleController, BodyAngleController):
        kind = K.KIND_TAIL if type(controller) is TailAngleController else K.KIND_BODY
        quintic = _quintic_row(controller)
        if quintic is None:
            return None
        row = quintic
    else:
        return None
    return kind, limited, row, _motor_row(motor)


def compile_controller(controller: Any, n: int) -> CompiledController | None:
    """``controller`` (one for all ``n`` systems, or a sequence of ``n``, one per system, all of
    one kind) as kernel data, or None if it is not one the kernels implement: ``BodyPD``
    (:func:`~reorient.control.switched.saturated_pd` is ``MotorLimited(BodyPD)``),
    ``TimeSwitchedBangBang``, ``EventSwitchedBangBang``, ``TailAngleController`` and
    ``BodyAngleController`` tracking a :class:`~reorient.control.Quintic` of a planar model,
    each bare or in a ``MotorLimited`` (bang-bang: bare)."""
    if integer("n", n) < 1:
        raise InvalidParameterError("n", n, "an integer >= 1")
    for i, law in enumerate(controller if isinstance(controller, Sequence) else (controller,)):
        if not callable(law):
            field = f"controller[{i}]" if isinstance(controller, Sequence) else "controller"
            raise InvalidTypeError(field, law, f"a control law u(t, x), not {type(law).__name__}")
    if not isinstance(controller, Sequence):  # one law for all: its rows, repeated
        part = _one(controller)
        if part is None:
            return None
        P = np.zeros((n, K.P_WIDTH))
        P[:, :len(part[2])] = part[2]
        return CompiledController(part[0], part[1], P, np.tile(part[3], (n, 1)))
    laws = list(controller)
    if len(laws) != n:
        raise InvalidParameterError("controller", len(laws), f"one controller or {n}")
    parts = [_one(c) for c in laws]
    if any(p is None for p in parts) or len({(p[0], p[1]) for p in parts if p}) != 1:
        return None
    kind, limited = parts[0][0], parts[0][1]  # type: ignore[index]
    P = np.zeros((n, K.P_WIDTH))
    rows = [p[2] for p in parts if p]
    P[:, :len(rows[0])] = rows
    return CompiledController(kind, limited, P, np.array([p[3] for p in parts if p]))


def _model_row(model: PlanarTwoBody) -> list[float]:
    """``[S0 = d00 + d11, m01, m11, mu r l]``: the planar model's constants as the kernels read
    them (:data:`~reorient.sim.batch_kernels.C_WIDTH`; a motor's rotor included)."""
    return [model.d00 + model.d11, model.m01, model.m11, model.coupling]


def _constants(models: PlanarTwoBody | Sequence[PlanarTwoBody], n: int) -> np.ndarray:
    """Kernel model rows :func:`_model_row` (the planar tail paper, Appendix), one per
    system: ``models`` one model for all ``n`` or one per system."""
    one = isinstance(models, PlanarTwoBody)
    if not one and (isinstance(models, str) or not isinstance(models, Sequence)):
        raise InvalidTypeError("models", models, "a PlanarTwoBody or a sequence of them")
    plants = [models] if one else list(models)  # type: ignore[list-item,arg-type]
    if not one and len(plants) != n:
        raise InvalidParameterError("models", len(plants), f"one model or {n}")
    for m in plants:
        if type(m) is not PlanarTwoBody:
            raise InvalidParameterError("model", m, "a PlanarTwoBody (the compiled planar plant)")
        if m.limits is not None:
            raise InvalidParameterError("model", m, "a PlanarTwoBody without limits (the compiled "
                                        "planar plant has no stops: use reorient.simulate)")
    rows = np.array([_model_row(m) for m in plants], dtype=float)
    return np.tile(rows, (n, 1)) if one else rows


@dataclass(frozen=True)
class BatchMetrics:
    """Per-rollout metrics of :func:`rollout_metrics` (each ``(N,)``, SI units).

    ``final`` (N, 4) final states; ``peak_torque``, ``peak_speed``, ``peak_power`` over the
    samples (N m, rad/s, W; :func:`reorient.control.motor_peaks`); ``saturated_time`` (s) and
    ``saturation_fraction`` (:meth:`MotorLimited.saturation`); ``momentum_drift``
    (:func:`~reorient.trajectory.relative_drift`); ``rest_time`` (s), the first sample from
    which ``|theta_dot| <= rest_rate`` to the end (NaN: still moving); ``stop_time`` (s), the first
    sample with ``q`` beyond its stops (NaN: none); ``rollout`` the samples when recorded."""

    final: np.ndarray
    peak_torque: np.ndarray
    peak_speed: np.ndarray
    peak_power: np.ndarray
    saturated_time: np.ndarray
    saturation_fraction: np.ndarray
    momentum_drift: np.ndarray
    rest_time: np.ndarray
    stop_time: np.ndarray
    rollout: BatchRollout | None = None

    def to_pandas(self) -> pd.DataFrame:
        """One row per rollout: the final state and every metric."""
        import pandas as pd

        cols = {f"{n}_final": self.final[:, i] for i, n in enumerate(PlanarTwoBody.state_names)}
        cols.update({name: getattr(self, name) for name in (
            "peak_torque", "peak_speed", "peak_power", "saturated_time", "saturation_fraction",
            "momentum_drift", "rest_time", "stop_time")})
        return pd.DataFrame(cols)


def _run_compiled(C: np.ndarray, law: CompiledController, X: np.ndarray, t_final: float,
                  dt: float, stops: np.ndarray | None, rest_rate: float,
                  record: bool) -> BatchMetrics:
    times = Schedule.uniform(t_final, dt).times
    n, T = len(X), len(times)
    lim = np.tile([-np.inf, np.inf], (n, 1)) if stops is None else stops
    shape = (T, n) if record else (1, 1)
    Xs, U, H = np.empty((*shape, 4)), np.empty(shape), np.empty(shape)
    out = np.empty((n, len(K.METRICS)))
    K.rollout(C, law.kind, law.limited, law.P, law.M, np.ascontiguousarray(X, dtype=float),
              times, np.ascontiguousarray(lim, dtype=float), float(rest_rate), SATURATION_RTOL,
              0.0, record, Xs, U, H, out)
    if np.any(out[:, 11] > 0):
        bad = int(np.argmax(out[:, 11] > 0))
        raise SingularityError(f"D*(q) is singular in rollout {bad}: d11 + mu r l cos q = 0, "
                               "the appendage cannot accelerate the body there")
    span = float(times[-1] - times[0])
    rollout = BatchRollout(times, Xs, U[:, :, None], H, out[:, 12]) if record else None
    return BatchMetrics(out[:, :4], out[:, 4], out[:, 5], out[:, 6], out[:, 7], out[:, 7] / span,
                        out[:, 8], out[:, 9], out[:, 10], rollout)


def rollout_metrics(models: PlanarTwoBody | Sequence[PlanarTwoBody], controller: Any,
                    x0: np.ndarray, t_final: float, dt: float = DEFAULT_DT,
                    stops: tuple[float, float] | np.ndarray | None = None,
                    rest_rate: float = 1e-3, record: bool = False) -> BatchMetrics:
    """Compiled RK4 rollouts of planar systems (one model, or one per row of ``x0``) under a
    library controller (one, or one per row; :func:`compile_controller`), on the schedule of
    :func:`reorient.simulate`; returns the per-rollout :class:`BatchMetrics` (and the samples
    if ``record``). ``stops`` are joint stops ``(q_min, q_max)`` (rad), shared or ``(N, 2)``;
    ``rest_rate`` (rad/s) the body rate counted as rest. A controller the kernels do not
    implement raises :class:`~reorient.errors.InvalidParameterError` (use :func:`rollout_batch`).
    """
    t_final, dt = positive("t_final", t_final), positive("dt", dt)
    rest_rate = nonnegative("rest_rate", rest_rate)
    X = _states(x0, len(PlanarTwoBody.state_names))
    n = len(X)
    C = _constants(models, n)
    law = compile_controller(controller, n)
    if law is None:
        raise InvalidParameterError("controller", controller, "a library controller the compiled "
                                    "kernels implement (reorient.sim.batch.compile_controller)")
    lim = None
    record = flag("record", record)
    if stops is not None:
        given = real_array("stops", stops)
        if given.shape not in ((2,), (n, 2)) or np.isnan(given).any():
            raise InvalidParameterError("stops", stops, f"(q_min, q_max), shared or one per system ({n}, 2)")
        lim = np.broadcast_to(given, (n, 2))
        if not np.all(lim[:, 0] <= lim[:, 1]):
            raise InvalidParameterError("stops", stops, "(q_min, q_max) with q_min <= q_max")
    return _run_compiled(C, law, X, t_final, dt, lim, rest_rate, record)

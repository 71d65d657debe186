"""The result of a plan: the trajectory at the collocation points, its interpolants, the
solver's statistics and whether the plan is to be trusted (:attr:`Plan.feasible`)."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import flag, integer, label, nonnegative, real, typed_fields
from reorient.errors import InvalidParameterError
from reorient.models.contracts import StateLayout
from reorient.plan.collocation import interpolate
from reorient.results import Result

if TYPE_CHECKING:
    import pandas as pd


def shape_layout(n: int, momentum: bool = False) -> StateLayout:
    """The state of a spatial plan (:mod:`reorient.plan.spatial`) of ``n`` groups: blocks
    ``quat`` (``q_w, q_x, q_y, q_z``), ``shape`` (``phi_k``), ``rates`` (``phi_dot_k``) and,
    with ``momentum``, ``momentum`` (``h_x, h_y, h_z``): the offsets every planner stage and
    :class:`~reorient.plan.track.PlanReference` read it by. ``n`` an integer >= 0,
    ``momentum`` a bool."""
    n = integer("n", n)
    if n < 0:
        raise InvalidParameterError("n", n, ">= 0 groups")
    return _shape_layout(n, flag("momentum", momentum))


@functools.lru_cache(maxsize=64)
def _shape_layout(n: int, momentum: bool) -> StateLayout:
    """:func:`shape_layout` of checked arguments, built once."""
    blocks = (("quat", ("q_w", "q_x", "q_y", "q_z")),
              ("shape", tuple(f"phi_{k}" for k in range(n))),
              ("rates", tuple(f"phi_dot_{k}" for k in range(n))))
    return StateLayout(blocks + ((("momentum", ("h_x", "h_y", "h_z")),) if momentum else ()))


@dataclass(frozen=True)
class SolverStats:
    """IPOPT's account of one solve: ``iterations``, wall ``solve_time`` (s, the solve only),
    ``build_time`` (s, building the NLP; 0 when a cached one was reused), its ``status``
    string and the largest constraint ``violation`` at the returned point (``inf`` when the
    solve returned no finite point)."""

    iterations: int
    solve_time: float
    build_time: float
    status: str
    violation: float

    def __post_init__(self) -> None:
        typed_fields(self)
        label("status", self.status)
        if self.iterations < 0:
            raise InvalidParameterError("iterations", self.iterations, ">= 0")
        for name in ("solve_time", "build_time"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name)))
        violation = real("violation", self.violation)  # infinite: a solve that failed outright
        if not violation >= 0.0:
            raise InvalidParameterError("violation", self.violation, ">= 0 (inf allowed), not NaN")
        object.__setattr__(self, "violation", violation)


@dataclass(frozen=True)
class Plan(Result):
    """A planned manoeuvre.

    Attributes
    ----------
    kind
        ``"minimum_time"`` or ``"minimum_energy"``.
    t, x, u, x_dot
        The ``2N + 1`` collocation points (node, midpoint, node, ...): time (s), state (named
        :attr:`state_names`), input (:attr:`input_names`, N m) and state derivative.
    duration
        ``T`` (s).
    energy
        Copper losses of the motors over the plan, ``sum_j integral tau_j^2 omega_0j / tau_sj dt``
        (J) with each motor's output stall torque ``tau_s`` and no-load speed ``omega_0`` (module
        :mod:`reorient.plan.planar`), Simpson's rule on the points.
    target
        The goal the plan was asked for (rad, or a description for 3-D goals).
    feasible
        True only when IPOPT converged *and* every constraint holds at the points within
        :data:`reorient.plan.planar.FEASIBILITY_TOL`; otherwise :attr:`reason` says why.
    reason
        Empty for a feasible plan; else the solver status, the binding limit or the violation.
    stats
        :class:`SolverStats`.
    z, multipliers
        The NLP decision vector and IPOPT's ``(lam_x, lam_g)`` (a warm start for a re-plan).
    binding
        For an infeasible spatial plan, the limits active at its closest approach to the goal
        (:mod:`reorient.plan.spatial`); else empty.
    """

    kind: str
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    x_dot: np.ndarray
    duration: float
    energy: float
    target: Any
    feasible: bool
    reason: str
    stats: SolverStats
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    z: np.ndarray = field(repr=False)
    multipliers: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    binding: tuple[str, ...] = ()

    @property
    def nodes(self) -> int:
        """Number of collocation intervals ``N``."""
        return (len(self.t) - 1) // 2

    def sample(self, s: np.ndarray | float, control: str = "linear") -> tuple[np.ndarray, np.ndarray]:
        """State and input at times ``s`` (s): cubic Hermite state, ``"linear"`` (executed) or
        ``"quadratic"`` (Hermite-Simpson) input (:func:`reorient.plan.collocation.interpolate`);
        times past ``T`` hold the final point."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return interpolate(self.t, self.x, self.u, self.x_dot, s, control)

    def state(self, name: str) -> np.ndarray:
        """The state called ``name`` at the collocation points."""
        return self.x[:, self.state_names.index(name)]

    def to_pandas(self) -> pd.DataFrame:
        """Columns ``t`` and every state and input at the collocation points (for a planar
        plan: ``t, theta, q, theta_dot, q_dot, tau``)."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {"t": self.t}
        cols.update({n: self.x[:, i] for i, n in enumerate(self.state_names)})
        cols.update({n: self.u[:, i] for i, n in enumerate(self.input_names)})
        return pd.DataFrame(cols)

    def plot(self, ax: Any = None) -> Any:
        from reorient.plot.plan import plot_plan

        return plot_plan(self, ax)

    def summary(self) -> str:
        head = "feasible" if self.feasible else f"INFEASIBLE ({self.reason})"
        return (f"{self.kind.replace('_', ' ')} plan, {head}: duration {self.duration:.6g} s, "
                f"copper losses {self.energy:.4g} J, {self.nodes} intervals; IPOPT "
                f"{self.stats.status} in {self.stats.iterations} iterations, "
                f"{self.stats.solve_time * 1e3:.1f} ms (+{self.stats.build_time * 1e3:.0f} ms build)")

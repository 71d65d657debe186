"""The contracts every robot model meets: state layouts, plants and the reduced attitude model.

Three small contracts connect a robot description to every stage past it:

* :class:`StateLayout` names the blocks of a state vector (``quat``, ``joints``, ``omega``,
  ``rates`` for a free-floating tree; ``q``, ``v`` for a planar chain), so no module writes an
  offset such as ``4 + n`` by hand.
* :class:`Plant` is what an integrator needs: ``x_dot = forward_dynamics(x, u)`` with the
  conserved ``momentum(x)`` (and a ``layout`` where the state has named blocks).
* :class:`ReducedModel` is the attitude model of a floating body with ``n`` appendage
  coordinates ``phi``. A subclass supplies only the locked inertia ``M(phi)`` in
  ``xi = [omega^B, phi_dot]`` about the system CoM (``T = xi^T M xi / 2``); every derived term
  is written here once:

      H^B   = A omega^B + B phi_dot,        [[A, B], [B^T, C]] = M(phi)   (the hybrid robot appendix, eq. 11)
      J     = -(A Q(theta))^-1 B,           theta_dot = J phi_dot + (A Q)^-1 R^T h^O   (eq. 13)
      omega = A^-1 (R^T h^O - B phi_dot)                                  (eq. 12 with momentum)
      M_red = C - B^T A^-1 B                (joint-space inertia seen by the motors, body free)

  ``theta`` are ZYX Euler angles ``[yaw, pitch, roll]``, ``Q`` the Euler-rate map
  (``omega^B = Q theta_dot``), ``R`` the body-to-world rotation and ``h^O`` the angular
  momentum about the CoM in world axes.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol, runtime_checkable

import numpy as np

from reorient._validate import finite_array, integer, real_array, typed_fields
from reorient.errors import InvalidParameterError, SingularityError
from reorient.motor import Motor
from reorient.rotations import euler_rate_map, euler_to_matrix, skew

#: block names of a free-floating tree's state, in order (sizes 4, n, 3, n)
FLOATING_BLOCKS = ("quat", "joints", "omega", "rates")


@dataclass(frozen=True)
class StateLayout:
    """Named, contiguous blocks of a state vector.

    ``blocks`` is an ordered tuple of ``(block name, element names)``; :meth:`slice` and
    :meth:`index` turn names into positions, and :meth:`split` a state into its blocks.
    """

    blocks: tuple[tuple[str, tuple[str, ...]], ...]

    def __post_init__(self) -> None:
        typed_fields(self)
        names = self.names
        if len(set(names)) != len(names):
            raise InvalidParameterError("StateLayout.names", names, "unique element names")
        if len({b for b, _ in self.blocks}) != len(self.blocks):
            raise InvalidParameterError("StateLayout.blocks", [b for b, _ in self.blocks],
                                        "unique block names")

    @classmethod
    def floating(cls, joints: Sequence[str]) -> StateLayout:
        """``[q_w, q_x, q_y, q_z, joints..., omega_x, omega_y, omega_z, joint rates...]``."""
        joints = tuple(joints)
        return cls((("quat", ("q_w", "q_x", "q_y", "q_z")), ("joints", joints),
                    ("omega", ("omega_x", "omega_y", "omega_z")),
                    ("rates", tuple(f"{n}_dot" for n in joints))))

    @classmethod
    def coordinates(cls, coordinates: Sequence[str]) -> StateLayout:
        """``[coordinates..., their rates...]`` (blocks ``q`` and ``v``), e.g. a planar chain."""
        coordinates = tuple(coordinates)
        return cls((("q", coordinates), ("v", tuple(f"{n}_dot" for n in coordinates))))

    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(n for _, block in self.blocks for n in block)

    @property
    def size(self) -> int:
        return len(self.names)

    @cached_property
    def _slices(self) -> dict[str, slice]:
        out, start = {}, 0
        for name, block in self.blocks:
            out[name] = slice(start, start + len(block))
            start += len(block)
        return out

    def slice(self, block: str) -> slice:
        """Positions of ``block`` in the state."""
        try:
            return self._slices[block]
        except KeyError:
            raise InvalidParameterError("block", block, f"one of {tuple(self._slices)}") from None

    def index(self, name: str) -> int:
        """Position of the element ``name`` (e.g. ``"tail"`` or ``"tail_dot"``)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InvalidParameterError("state name", name, f"one of {self.names}") from None

    def split(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """The blocks of ``x`` (last axis), in order."""
        x = real_array("x", x)
        if x.ndim == 0 or x.shape[-1] != self.size:
            raise InvalidParameterError("x", x.shape, f"last axis of length {self.size} "
                                        f"({', '.join(self.names)})")
        return tuple(x[..., self._slices[name]] for name, _ in self.blocks)

    def block(self, x: np.ndarray, block: str) -> np.ndarray:
        """The block called ``block`` of ``x`` (last axis)."""
        return real_array("x", x)[..., self.slice(block)]

    def starts(self) -> np.ndarray:
        """Where each block starts, in order, then the state's size (``len(blocks) + 1`` int64):
        the offsets a compiled loop reads its state by (``x[s[1]:s[2]]`` the second block), so
        no kernel writes one by hand."""
        return np.array([self._slices[name].start for name, _ in self.blocks] + [self.size],
                        dtype=np.int64)


@dataclass(frozen=True)
class CompiledStep:
    """A compiled step (numba) that one loop factory composes (:func:`reorient.sim.compose.loop`):
    the function ``function`` of module ``module`` (named, not held, so the composed loop is a
    real source file numba can cache), called with ``data`` (a tuple of arrays and numbers its
    kernel unpacks) first.

    * a **controller step** (:meth:`compiled_step` of a controller) is
      ``step(data, t, x, starts, u) -> status``: it writes the input ``u`` applied from the
      sample ``(t, x)`` on and returns 0, or a nonzero status that ends the run at that sample;
    * a **plant step** is three functions of one module, ``advance(data, starts, x, u, h) ->
      finite`` (``x`` over ``h`` in place, the input ``u`` held: the plant's integrator step),
      ``momentum(data, starts, x, out)`` (the conserved momentum, 3) and
      ``normalize(starts, x)`` (the initial state on its manifold); ``function`` is their
      common prefix.

    ``starts`` are the state's block offsets (:meth:`StateLayout.starts`): no step writes an
    offset by hand.
    """

    module: str
    function: str
    data: tuple[Any, ...]


@runtime_checkable
class Plant(Protocol):
    """What an integrator needs of a native model (:class:`reorient.sim.loop.PlantEngine`).

    ``state_names`` / ``input_names`` fix ``len(x)`` and ``len(u)``; ``forward_dynamics(x, u)
    -> x_dot`` is a pure kernel; ``momentum(x)`` the angular momentum (a scalar in the plane,
    a 3-vector in space), recorded along a run so drift can be measured. A plant whose state
    has named blocks exposes them as ``layout`` (a :class:`StateLayout`), and one whose state
    lives on a manifold an optional ``normalize_state(x) -> x`` applied after every step (a
    quaternion back on the unit sphere).
    """

    @property
    def state_names(self) -> tuple[str, ...]: ...

    @property
    def input_names(self) -> tuple[str, ...]: ...

    def forward_dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def momentum(self, x: np.ndarray) -> Any: ...


@dataclass(frozen=True, eq=False)
class BodyKinematics:
    """Per-body data of a locked floating system at one configuration (body-frame axes).

    ``masses`` (k,); ``rho`` (k, 3): CoMs from the system CoM; ``drho`` (k, 3, n): their
    derivatives in the ``n`` joint angles; ``inertias`` (k, 3, 3): each body's inertia about
    its CoM; ``spin`` (k, 3, n): joint rates to body angular velocity relative to the base.
    """

    masses: np.ndarray
    rho: np.ndarray
    drho: np.ndarray
    inertias: np.ndarray
    spin: np.ndarray

    def __post_init__(self) -> None:
        typed_fields(self)  # real arrays
        k = len(self.masses) if self.masses.ndim == 1 else -1
        n = self.drho.shape[-1] if self.drho.ndim == 3 else -1
        for name, shape in (("masses", (k,)), ("rho", (k, 3)), ("drho", (k, 3, n)),
                            ("inertias", (k, 3, 3)), ("spin", (k, 3, n))):
            if getattr(self, name).shape != shape or k < 1:
                raise InvalidParameterError(name, getattr(self, name).shape,
                                            f"shape {shape} (k bodies, n joints)")

    def locked_inertia(self) -> np.ndarray:
        """``M = sum_k m_k Jv_k^T Jv_k + Jw_k^T I_k Jw_k`` in ``xi = [omega^B, phi_dot]`` with
        ``Jv_k = [-[rho_k x], d rho_k / d phi]`` and ``Jw_k = [I_3, spin_k]``: the kinetic energy
        ``xi^T M xi / 2`` about the system CoM, summed from raw per-body kinematics."""
        Jv = np.concatenate([-skew(self.rho), self.drho], axis=2)
        Jw = np.concatenate([np.broadcast_to(np.eye(3), (len(self.masses), 3, 3)), self.spin],
                            axis=2)
        return (np.einsum("k,kai,kaj->ij", self.masses, Jv, Jv)
                + np.einsum("kai,kab,kbj->ij", Jw, self.inertias, Jw))


def condense(M: np.ndarray, k: int, h: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray | None]:
    """Eliminate the first ``k`` (unactuated, free) coordinates of ``M a + h = [0, tau]``.

    From the free rows ``M_bb a_b + M_bq a_q + h_b = 0``:
    ``M_red = M_qq - M_qb M_bb^-1 M_bq`` and ``h_red = h_q - M_qb M_bb^-1 h_b`` with
    ``tau = M_red a_q + h_red`` (``h_red`` is None when ``h`` is).
    """
    M = real_array("M", M)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise InvalidParameterError("M", M.shape, "a square matrix")
    if not np.all(np.isfinite(M)):
        raise InvalidParameterError("M", M, "finite entries")
    k = integer("k", k)
    if not 1 <= k < M.shape[0]:
        raise InvalidParameterError("k", k, f"in [1, {M.shape[0] - 1}] (free coordinates of M)")
    if h is not None:
        h = finite_array("h", h, (M.shape[0],))
    with np.errstate(all="ignore"):
        M_red, h_red = condensed(M, k, h)
    if not (np.all(np.isfinite(M_red)) and (h_red is None or np.all(np.isfinite(h_red)))):
        raise InvalidParameterError("M", M, "entries whose condensed matrix M_qq - M_qb M_bb^-1 "
                                    "M_bq is finite (they overflow)")
    return M_red, h_red


def condensed(M: np.ndarray, k: int, h: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`condense` of a checked float ``M`` (square, ``1 <= k < n``) and ``h``: the
    models' kernel (NaN propagates)."""
    rhs = M[:k, k:] if h is None else np.column_stack([M[:k, k:], h[:k]])
    sol = _solve(M[:k, :k], rhs, f"M's free block (its first {k} rows and columns)")
    n = M.shape[0] - k
    return M[k:, k:] - M[k:, :k] @ sol[:, :n], None if h is None else h[k:] - M[k:, :k] @ sol[:, n]


def nearest_admissible(lower: Sequence[float] | np.ndarray, upper: Sequence[float] | np.ndarray,
                       value: Sequence[float] | np.ndarray | float = 0.0) -> np.ndarray:
    """The admissible value nearest ``value`` (default 0) of each coordinate within
    ``[lower, upper]``: the rest shape of a plan and of a fall, the held value of a joint."""
    lo, hi = real_array("lower", lower), real_array("upper", upper)
    v = finite_array("value", value)
    for name, a in (("lower", lo), ("upper", hi)):
        if np.isnan(a).any():
            raise InvalidParameterError(name, lower if name == "lower" else upper,
                                        "bounds that are not NaN (infinite: none)")
    try:
        shape = np.broadcast_shapes(lo.shape, hi.shape, v.shape)
    except ValueError:
        raise InvalidParameterError("upper", upper, f"the shape of lower {lo.shape}") from None
    if np.any(np.broadcast_to(lo, shape) > np.broadcast_to(hi, shape)):
        raise InvalidParameterError("upper", upper, f">= lower = {lower}")
    return np.clip(v, lo, hi)


def _solve(a: np.ndarray, b: np.ndarray, what: str) -> np.ndarray:
    """``np.linalg.solve(a, b)``, a singular ``a`` raised as :class:`SingularityError` saying
    which matrix (a model whose parameters differ by many orders of magnitude, or a map at its
    singularity)."""
    try:
        return np.linalg.solve(a, b)
    except np.linalg.LinAlgError:
        raise SingularityError(f"{what} is singular to working precision (condition number "
                               f"{np.linalg.cond(a):.3g})") from None


class ReducedModel(abc.ABC):
    """Attitude model of a floating body with ``n`` appendage coordinates (module docstring).

    Subclasses set :attr:`appendage_names` and implement :meth:`mass_matrix`; every other
    term derives from it here, once. A model may also know its actuation, per coordinate:
    :attr:`motors` (the motor acting on ``phi_k``, torque and speed at the joint side of its
    gearbox, or None), :attr:`coordinate_limits` (the stops ``(lower, upper)`` of ``phi_k``)
    and :attr:`rate_limits` (largest ``|phi_dot_k|``); the defaults are no motor and no limit.
    """

    appendage_names: tuple[str, ...]

    @property
    def motors(self) -> tuple[Motor | None, ...]:
        """The motor driving each coordinate, or None (default: none known)."""
        return (None,) * self.n_appendages

    @property
    def coordinate_limits(self) -> tuple[tuple[float, float], ...]:
        """``(lower, upper)`` stops of each coordinate (rad or m; default unlimited)."""
        return ((-np.inf, np.inf),) * self.n_appendages

    @property
    def rate_limits(self) -> tuple[float, ...]:
        """Largest ``|phi_dot_k|`` of each coordinate (rad/s or m/s; default unlimited)."""
        return (np.inf,) * self.n_appendages

    @property
    def rest_shape(self) -> np.ndarray:
        """Each coordinate's admissible value nearest 0 (:func:`nearest_admissible`): where a
        plan rests and a fall starts unless told otherwise."""
        lims = np.asarray(self.coordinate_limits, dtype=float).reshape(-1, 2)
        return nearest_admissible(lims[:, 0], lims[:, 1])

    @abc.abstractmethod
    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        """Locked inertia ``[[A, B], [B^T, C]]`` (3 + n square) in ``[omega^B, phi_dot]``,
        about the system CoM with zero linear momentum."""

    @property
    def n_appendages(self) -> int:
        return len(self.appendage_names)

    def _check_phi(self, phi: np.ndarray | Sequence[float], field: str = "phi") -> np.ndarray:
        arr = real_array(field, phi)
        if arr.shape != (self.n_appendages,):
            raise InvalidParameterError(field, phi, f"shape ({self.n_appendages},): "
                                        f"{', '.join(self.appendage_names)}")
        return arr

    def momentum_matrices(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of ``H^B = A omega^B + B phi_dot`` about the system CoM (the hybrid robot appendix,
        eq. 11)."""
        M = self.mass_matrix(self._check_phi(phi))
        return M[:3, :3], M[:3, 3:]

    def joint_inertia(self, phi: np.ndarray) -> np.ndarray:
        """``M_red = C - B^T A^-1 B``: joint-space inertia with the body free and momentum
        conserved (what the motors accelerate)."""
        return condensed(self.mass_matrix(self._check_phi(phi)), 3)[0]

    @staticmethod
    def euler_rate_map(theta: np.ndarray) -> np.ndarray:
        """``Q(theta)``, ``omega^B = Q theta_dot`` (the hybrid robot appendix, eq. 13); raises near pitch
        ±pi/2."""
        return euler_rate_map(theta)

    def jacobian(self, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """``J = -(A Q)^-1 B`` of ``theta_dot = J phi_dot`` at zero momentum (the hybrid robot appendix,
        eq. 13)."""
        A, B = self.momentum_matrices(phi)
        return -_solve(A @ euler_rate_map(real_array("theta", theta, (3,))), B,
                       "A Q (the locked inertia times the Euler rate map)")

    def drift(self, theta: np.ndarray, phi: np.ndarray, h_world: np.ndarray) -> np.ndarray:
        """Momentum drift of the Euler rates, ``(A Q)^-1 R^T h^O`` (the term added to
        ``J phi_dot`` when the momentum is not zero)."""
        A, _ = self.momentum_matrices(phi)
        theta = real_array("theta", theta, (3,))
        R = euler_to_matrix(theta)
        return _solve(A @ euler_rate_map(theta), R.T @ real_array("h_world", h_world, (3,)),
                      "A Q (the locked inertia times the Euler rate map)")

    def body_rate(self, R: np.ndarray, phi: np.ndarray, phi_dot: np.ndarray,
                  h_world: np.ndarray | None = None) -> np.ndarray:
        """``omega^B = A^-1 (R^T h^O - B phi_dot)`` (the hybrid robot appendix eq. 12 with momentum
        ``h^O``)."""
        A, B = self.momentum_matrices(phi)
        R = real_array("R", R, (3, 3))
        h_body = np.zeros(3) if h_world is None else R.T @ real_array("h_world", h_world, (3,))
        return _solve(A, h_body - B @ self._check_phi(phi_dot, "phi_dot"), "A (the locked inertia)")

    def euler_rates(self, theta: np.ndarray, phi: np.ndarray, phi_dot: np.ndarray,
                    h_world: np.ndarray | None = None) -> np.ndarray:
        """``theta_dot = Q^-1 omega^B = J phi_dot + (A Q)^-1 R^T h^O``."""
        theta = real_array("theta", theta, (3,))
        omega = self.body_rate(euler_to_matrix(theta), phi, phi_dot, h_world)
        return _solve(euler_rate_map(theta), omega, "Q (the Euler rate map)")

    def momentum_world(self, R: np.ndarray, phi: np.ndarray, omega: np.ndarray,
                       phi_dot: np.ndarray) -> np.ndarray:
        """``H^O = R (A omega^B + B phi_dot)`` (the hybrid robot appendix, eqs. 2 and 11)."""
        A, B = self.momentum_matrices(phi)
        return real_array("R", R, (3, 3)) @ (A @ real_array("omega", omega, (3,))
                                             + B @ self._check_phi(phi_dot, "phi_dot"))

"""What a run returns: :class:`Trajectory` (samples of time, state, input and momentum),
how it ended (:class:`Status`) and the event crossings it met (:class:`EventRecord`)."""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient.results import Result

if TYPE_CHECKING:
    import pandas as pd


class Status(enum.Enum):
    """How a run ended."""

    COMPLETED = "reached t_final"
    EVENT = "stopped by a terminal event"
    FAILED = "integrator failed"


@dataclass(frozen=True)
class EventRecord:
    """One located event crossing."""

    name: str
    t: float
    x: np.ndarray


@dataclass(frozen=True)
class Trajectory(Result):
    """What every engine's run returns (:func:`reorient.sim.loop.drive`): samples of time,
    state, input and momentum.

    ``t`` is the grid of :mod:`reorient.sim.schedule` (ending at ``t_final``, or at the
    crossing of the terminal event that stopped the run). ``u[k]`` is the input applied from
    ``t[k]`` on: the held sample, or the controller's output at ``(t[k], x[k])``, which is the
    very value the step's first stage used; the last row is the input due at the final state.
    ``momentum[k]`` is the engine's own angular momentum at ``x[k]``.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    momentum: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    status: Status = Status.COMPLETED
    events: tuple[EventRecord, ...] = field(default_factory=tuple)
    message: str = ""

    @property
    def final_state(self) -> np.ndarray:
        return self.x[-1]

    def state(self, name: str) -> np.ndarray:
        """The time series of the state called ``name``."""
        try:
            return self.x[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {self.state_names}") from None

    def momentum_drift(self) -> float:
        """Largest change of momentum from its initial value (norm for a vector)."""
        h = self.momentum.reshape(len(self.t), -1)
        return float(np.max(np.linalg.norm(h - h[0], axis=1)))

    def to_pandas(self) -> pd.DataFrame:
        import pandas as pd

        cols: dict[str, np.ndarray] = {"t": self.t}
        cols.update({n: self.x[:, i] for i, n in enumerate(self.state_names)})
        cols.update({n: self.u[:, i] for i, n in enumerate(self.input_names)})
        h = self.momentum.reshape(len(self.t), -1)
        if h.shape[1] == 1:
            cols["momentum"] = h[:, 0]
        else:
            cols.update({f"momentum_{k}": h[:, k] for k in range(h.shape[1])})
        return pd.DataFrame(cols)

    def plot(self, names: Sequence[str] | None = None, ax: Any = None) -> Any:
        from reorient.plot import plot_trajectory

        return plot_trajectory(self, names=names, ax=ax)

    def summary(self) -> str:
        return (f"{self.status.name.lower()}: {len(self.t)} samples to t = {self.t[-1]:.6g} s, "
                f"momentum drift {self.momentum_drift():.3g}; {self.message}")

"""The one step schedule every engine runs on.

A run of length ``t_final`` at step ``dt`` takes ``n = max(1, ceil(t_final / dt - 1e-9))``
steps. The samples are the grid ``t_k = k dt`` (``k < n``) and ``t_n = t_final`` exactly,
and step ``k`` goes from one sample to the next, ``h_k = t_{k+1} - t_k``: ``dt`` (to
round-off), the last one shortened to ``t_final - (n - 1) dt``. The difference of two
neighbouring samples is exact in floating point (Sterbenz: ``t_k <= t_{k+1} <= 2 t_k`` for
``k >= 1``), so ``t_k + h_k == t_{k+1}`` bit for bit: every engine (native RK4, adaptive,
MuJoCo, batch) steps from sample to sample, records the same times, and a run ends at
``t_final``, never past it. A schedule has at most :data:`MAX_STEPS` steps (a longer one is
refused with a typed error before any memory is taken).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reorient._validate import positive, real_array, whole_multiple
from reorient.errors import InvalidParameterError

#: default fixed step (s)
DEFAULT_DT = 1e-3
#: a duration within this fraction of a step of a whole number of steps counts as whole
STEP_MATCH = 1e-9
#: most steps a run may take. Its samples are kept in preallocated arrays: 7 float64 a step for a
#: 4-state, 1-input plant (t, x, u, momentum), so 10^7 steps hold 0.56 GB; 10^6 RK4 steps of
#: ``simulate`` peak at 119 MB resident (``benchmarks/bench_memory.py``)
MAX_STEPS = 10_000_000


def n_steps(t_final: float, dt: float) -> int:
    """Steps of ``dt`` covering ``t_final`` (the last one may be shorter); at least one, at
    most :data:`MAX_STEPS` (else :class:`~reorient.errors.InvalidParameterError` on
    ``t_final``)."""
    t_final, dt = positive("t_final", t_final), positive("dt", dt)
    ratio = t_final / dt
    n = max(1, math.ceil(ratio - STEP_MATCH)) if ratio <= MAX_STEPS + 1 else MAX_STEPS + 1
    if n > MAX_STEPS:  # an infinite ratio too
        raise InvalidParameterError("t_final", t_final,
                                    f"at most {MAX_STEPS} steps of dt = {dt:g} s")
    return n


def sample_times(t_final: float, dt: float) -> np.ndarray:
    """The sample grid ``t_k = k dt`` for ``k < n`` and ``t_n = t_final`` (exactly)."""
    n = n_steps(t_final, dt)
    return np.append(np.arange(n) * dt, t_final)


def step_lengths(t_final: float, dt: float) -> list[float]:
    """``h_k = t_{k+1} - t_k`` of :func:`sample_times`: ``dt`` each (to round-off), the last
    one shortened so that the run ends at ``t_final``."""
    return Schedule.uniform(t_final, dt).steps


@dataclass(frozen=True)
class Schedule:
    """Sample ``times`` (increasing, from 0); step ``k`` is ``times[k+1] - times[k]``."""

    times: np.ndarray

    def __post_init__(self) -> None:
        times = real_array("times", self.times).copy()
        if times.ndim != 1 or len(times) < 2 or times[0] != 0.0 or np.any(np.diff(times) <= 0):
            raise InvalidParameterError("times", self.times, "increasing samples from 0")
        times.setflags(write=False)
        object.__setattr__(self, "times", times)

    @classmethod
    def uniform(cls, t_final: float, dt: float) -> Schedule:
        """The schedule of a run (module docstring)."""
        return cls(sample_times(t_final, dt))

    @property
    def steps(self) -> list[float]:
        return np.diff(self.times).tolist()


def hold_period(control_period: float | None, dt: float) -> float | None:
    """A sample-and-hold period, validated as a whole number (>= 1) of steps ``dt``."""
    dt = positive("dt", dt)
    if control_period is None:
        return None
    return whole_multiple("control_period", control_period, dt, f"dt = {dt:g} s")

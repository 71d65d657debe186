"""Typed exceptions raised by ``reorient``.

Every error names the offending field and the bound it violated, so a message
can be shown to a user as one line.
"""

from __future__ import annotations


class ReorientError(Exception):
    """Base class of every error this package raises on purpose."""


#: longest quoted value in a message (characters); a longer repr is cut in the middle
MAX_QUOTE = 200


def quoted(value: object) -> str:
    """``repr(value)`` on one line (an array's rows joined by spaces) and at most
    :data:`MAX_QUOTE` characters, so every message prints as one line."""
    try:
        text = repr(value)
    except Exception:  # a value whose repr fails is still named
        text = f"<{type(value).__name__}>"
    if "\n" in text or "\r" in text:
        text = " ".join(text.split())
    if len(text) > MAX_QUOTE:
        text = f"{text[:MAX_QUOTE // 2]}...({len(text)} characters)...{text[-20:]}"
    return text


class InvalidParameterError(ReorientError, ValueError):
    """A parameter is NaN, of the wrong shape, or outside its physical bound."""

    def __init__(self, field: str, value: object, bound: str) -> None:
        self.field = field
        self.value = value
        self.bound = bound
        super().__init__(f"{field} = {quoted(value)} is invalid: must be {' '.join(str(bound).split())}")


class UnknownNameError(InvalidParameterError, KeyError):
    """A name looked up among the names an object has (a state, a strategy, a run) is not
    one of them; a ``KeyError`` too, for code that looks names up."""

    __str__ = InvalidParameterError.__str__  # not KeyError's quoted repr


class UnrealizableError(InvalidParameterError):
    """A dimensionless parameter set that no positive physical system has (the motor template report,
    eqs. 52-53)."""


class SingularityError(ReorientError, ArithmeticError):
    """A map is evaluated at a configuration where it is singular (e.g. ZYX Euler angles at pitch ±pi/2)."""


class InfeasibleError(ReorientError):
    """A task or a constrained problem has no solution within the stated limits."""


class SolverError(ReorientError, RuntimeError):
    """An external solver (IPOPT through CasADi) failed on the problem it was given rather than
    returning a status: the message names the problem and quotes the solver on one line."""


class NotApplicableError(ReorientError, ValueError):
    """A closed form is asked for outside the case it holds in (e.g. eq. (8) with r != 0)."""


class InvalidTypeError(InvalidParameterError, TypeError):
    """A parameter is not of the kind its field holds (a string, ``None``, a bool or a complex
    number where a real number belongs, an array where a scalar belongs)."""


class SimulationFailedError(ReorientError, ArithmeticError):
    """A run a result was to be built from failed (non-finite state or controller output, an
    integrator failure): the result would be wrong, so it is not built. :attr:`trajectory` is
    the failed run (:meth:`reorient.sim.trajectory.Trajectory.check`)."""

    def __init__(self, message: str, trajectory: object) -> None:
        self.trajectory = trajectory
        super().__init__(message)


class DriftError(ReorientError, ArithmeticError):
    """A run's angular momentum drifted past its tolerance and the caller asked to raise
    (``simulate(..., on_drift="raise")``); :attr:`trajectory` is the flagged run."""

    def __init__(self, message: str, trajectory: object) -> None:
        self.trajectory = trajectory
        super().__init__(message)

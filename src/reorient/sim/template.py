"""The template's run: a planar system driven until its body halts (the motor template report,
secs. I-II, IV), the simulation the closed forms of :mod:`reorient.analysis.template` are
checked against (their controllers: :mod:`reorient.analysis.template_sim`)."""

from __future__ import annotations

import numpy as np

from reorient._validate import real
from reorient.control.switched import body_at_rest
from reorient.errors import InvalidTypeError
from reorient.models.planar import PlanarTwoBody, check_planar
from reorient.sim.core import simulate
from reorient.trajectory import Controller, Trajectory


def run_to_halt(model: PlanarTwoBody, controller: Controller, x0: np.ndarray, t_final: float,
                direction: float = 1.0, dt: float = 1e-3) -> Trajectory:
    """Adaptive (DOP853) integration until the body halts or ``t_final`` passes; a run that
    fails (a state the adaptive step cannot follow) is a
    :class:`~reorient.errors.SimulationFailedError` (:meth:`Trajectory.check`), never a result."""
    check_planar("model", model)
    if not callable(controller):
        raise InvalidTypeError("controller", controller, "a callable u = controller(t, x)")
    direction = real("direction", direction)
    return simulate(model, controller, x0, t_final, dt=dt, integrator="adaptive",
                    events=(body_at_rest(direction),)).check("run_to_halt")


__all__ = ["run_to_halt"]

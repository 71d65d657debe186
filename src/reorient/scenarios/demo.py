"""The built-in default job of ``make demo`` / ``reorient demo`` (scenario ``demo``).

The planar tail paper quadruped (m0 = 30 kg, I0 = 2 kg m², m1 = 1.5 kg, I1 = 0, l = r = 0.4 m)
swings its tail through a smooth rest-to-rest stroke at zero angular momentum. The body
rotation is measured in a full simulation and compared with the closed form (the planar tail paper, eq. (7)).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from reorient._validate import bounded_fields, finite, sequence_items, typed_fields
from reorient.analysis.holonomy import body_rotation
from reorient.control import Quintic, TailAngleController
from reorient.errors import InvalidTypeError
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.results import PrimaryError, Result
from reorient.scenarios.registry import register, step_count
from reorient.sim.core import Trajectory, simulate
from reorient.verdict import Verdict

if TYPE_CHECKING:
    import pandas as pd

#: RK4 step of the demo (s): at 1 ms the stroke drifts 3.1e-9 relative, over the 1e-9 guard;
#: half of it meets the guard (2.0e-10)
DEMO_DT = 5e-4
#: the figure :func:`planar_demo` writes
FIGURE = "planar_demo.png"


@dataclass(frozen=True)
class DemoOptions:
    """The demo's tail stroke ``(q0, q1)`` (rad) in ``duration`` (s), simulated ``settle`` s
    longer with RK4 steps of ``dt`` (s); ``kp`` (1/s^2), ``kv`` (1/s) are the tail servo's
    error-dynamics gains (the planar tail paper, eqs. (9)-(10))."""

    stroke: Sequence[float] = (np.radians(-60.0), np.radians(60.0))
    duration: float = 0.3
    settle: float = 0.05
    dt: float = DEMO_DT
    kp: float = 400.0
    kv: float = 40.0

    def __post_init__(self) -> None:
        typed_fields(self)  # every field's kind (flags, numbers, objects)
        stroke = tuple(finite(f"stroke[{i}]", v)
                       for i, v in enumerate(sequence_items("stroke", self.stroke, 2)))
        object.__setattr__(self, "stroke", stroke)
        bounded_fields(self, positive=("duration", "dt", "kp", "kv"), nonnegative=("settle",))


@dataclass(frozen=True)
class PlanarDemo(Result):
    """What the demo measured."""

    model: PlanarTwoBody
    trajectory: Trajectory
    simulated_rotation: float
    closed_form_rotation: float
    momentum_drift: float
    options: DemoOptions

    def __post_init__(self) -> None:
        typed_fields(self)
        bounded_fields(self, nonnegative=("momentum_drift",),
                       finite=("simulated_rotation", "closed_form_rotation"))
    def primary_error(self) -> PrimaryError:
        """The simulated body rotation minus the closed form's (eq. 7)."""
        return PrimaryError("simulated minus closed-form body rotation",
                            (self.simulated_rotation - self.closed_form_rotation,), "rad", ("body",),
                            attitude=True)

    def closed_form(self) -> np.ndarray:
        """Body angle at every sample by eq. (7) from the simulated tail angle (rad)."""
        th, q = self.trajectory.state("theta"), self.trajectory.state("q")
        return th[0] + body_rotation(self.model, q[0], q)

    @property
    def verdict(self) -> Verdict:
        """No task to verify (:meth:`~reorient.verdict.Verdict.no_task`)."""
        return Verdict.no_task("a check of the simulated body rotation against its closed form (eq. 7)")

    def to_pandas(self) -> pd.DataFrame:
        """The trajectory's samples and the closed-form body angle ``theta_closed_form``."""
        df = self.trajectory.to_pandas()
        df["theta_closed_form"] = self.closed_form()
        return df

    def plot(self, ax: Any = None) -> Any:
        from reorient.plot.trajectory import plot_demo

        return plot_demo(self, ax)

    def summary(self) -> str:
        d = np.degrees
        q0, q1 = self.options.stroke
        return "\n".join([
            "the planar tail paper quadruped: m0 = 30 kg, I0 = 2 kg m², m1 = 1.5 kg, I1 = 0, l = r = 0.4 m",
            f"tail stroke {d(q0):+.1f} -> {d(q1):+.1f} deg in {self.options.duration:g} s, "
            "from rest, zero momentum",
            f"  body rotation, simulation (RK4, dt = {self.options.dt * 1e3:g} ms): "
            f"{d(self.simulated_rotation):+.9f} deg",
            f"  body rotation, closed form (eq. 7):         {d(self.closed_form_rotation):+.9f} deg",
            f"  difference: {abs(self.simulated_rotation - self.closed_form_rotation):.2e} rad; "
            f"momentum drift {self.momentum_drift:.2e} kg m²/s",
        ])


@register("demo", DemoOptions, "the planar tail paper quadruped's tail stroke at zero momentum: simulated "
          "body rotation against the closed form (eq. 7)", angles=("stroke",),
          steps=lambda o: step_count("duration", o.duration, o.duration + o.settle, o.dt))
def run_demo(options: DemoOptions) -> PlanarDemo:
    """Simulate the tail stroke of ``options`` and measure the body rotation."""
    model = machairas_quadruped()
    q0, q1 = options.stroke
    # exact inverse dynamics of the reduced model (the planar tail paper, eqs. (9)-(10)) tracking a quintic
    servo = TailAngleController(model, Quintic.rest_to_rest(options.duration, q0, q1),
                                kp=options.kp, kv=options.kv)
    traj = simulate(model, servo, [0.0, q0, 0.0, 0.0], options.duration + options.settle,
                    dt=options.dt).check("demo tail stroke")
    th, q = traj.state("theta"), traj.state("q")
    return PlanarDemo(model, traj, float(th[-1] - th[0]),
                      float(body_rotation(model, q[0], q[-1])), traj.momentum_drift(), options)


def planar_demo(out_dir: str | Path | None = "out") -> PlanarDemo:
    """Run the tail-stroke demo; write ``planar_demo.png`` into ``out_dir`` (None: no figure)."""
    if out_dir is not None and (not isinstance(out_dir, str | Path) or not str(out_dir)):
        raise InvalidTypeError("out_dir", out_dir, "a folder path (str or Path) or None")
    result = run_demo(DemoOptions())
    if out_dir is not None:
        from reorient.plot import save

        save(result.plot(), Path(out_dir) / FIGURE)
    return result

"""The built-in default job of ``make demo`` / ``reorient demo``.

The seed 001 quadruped (m0 = 30 kg, I0 = 2 kg m^2, m1 = 1.5 kg, I1 = 0, l = r = 0.4 m)
swings its tail through a smooth rest-to-rest stroke at zero angular momentum. The body
rotation is measured in a full simulation and compared with the closed form (seed 001 eq. (7)).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reorient.analysis.holonomy import body_rotation
from reorient.control import Quintic, TailAngleController
from reorient.models.planar import PlanarTwoBody
from reorient.models.presets import machairas_quadruped
from reorient.sim.core import DEFAULT_DT, Trajectory, simulate

#: default tail stroke (rad) and its duration (s)
STROKE = (np.radians(-60.0), np.radians(60.0))
DURATION = 0.3


@dataclass(frozen=True)
class PlanarDemo:
    """What the demo measured."""

    model: PlanarTwoBody
    trajectory: Trajectory
    simulated_rotation: float
    closed_form_rotation: float
    momentum_drift: float

    def summary(self) -> str:
        d = np.degrees
        return "\n".join([
            "seed 001 quadruped: m0 = 30 kg, I0 = 2 kg m^2, m1 = 1.5 kg, I1 = 0, l = r = 0.4 m",
            f"tail stroke {d(STROKE[0]):+.1f} -> {d(STROKE[1]):+.1f} deg in {DURATION:g} s, "
            "from rest, zero momentum",
            f"  body rotation, simulation (RK4, dt = {DEFAULT_DT * 1e3:g} ms): "
            f"{d(self.simulated_rotation):+.9f} deg",
            f"  body rotation, closed form (eq. 7):         {d(self.closed_form_rotation):+.9f} deg",
            f"  difference: {abs(self.simulated_rotation - self.closed_form_rotation):.2e} rad; "
            f"momentum drift {self.momentum_drift:.2e} kg m^2/s",
        ])


def planar_demo(out_dir: str | Path | None = "out") -> PlanarDemo:
    """Run the tail-stroke demo; write ``planar_demo.png`` into ``out_dir`` (None: no figure)."""
    model = machairas_quadruped()
    q0, q1 = STROKE

    # exact inverse dynamics of the reduced model (seed 001 eqs. (9)-(10)) tracking a quintic
    servo = TailAngleController(model, Quintic.rest_to_rest(DURATION, q0, q1), kp=400.0, kv=40.0)

    traj = simulate(model, servo, [0.0, q0, 0.0, 0.0], DURATION + 0.05)
    th, q = traj.state("theta"), traj.state("q")
    result = PlanarDemo(model, traj, float(th[-1] - th[0]),
                        float(body_rotation(model, q[0], q[-1])), traj.momentum_drift())
    if out_dir is not None:
        from reorient.plot.trajectory import plot_trajectory, save

        closed_form = th[0] + body_rotation(model, q[0], q)
        ax = plot_trajectory(traj, names=["theta", "q"],
                             overlays={"theta, closed form (eq. 7)": closed_form})
        ax.set_title("seed 001 quadruped: tail stroke at zero momentum")
        save(ax, Path(out_dir) / "planar_demo.png")
    return result

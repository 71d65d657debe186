"""The real actuator's cost: ``gearing`` over 200 ratios, and the rotor terms in the compiled
planar rollouts and in a fall, against the code before them in the same run.

Peers measured in the same run:

* ``gearing`` (closed forms, vectorised over the ratios) against a Python loop that builds the
  template plan ratio by ratio (:func:`reorient.scenarios.planar.template_plan`, the scalar
  route the planar scenario takes);
* compiled ``rollout_batch`` (10^4 systems, 200 RK4 steps, saturated PD) of a rotorless and a
  rotor model, and one default fall, in this tree and in the tree of :data:`BASELINE` (the
  commit before the rotor), each in its own process, interleaved and repeated (medians).
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._timing import median_time

#: the commit before the motor's rotor entered the planar plant
BASELINE = "30aee3f"
#: alternations of the two trees in the rollout and fall timing
ROUNDS = 3

_SNIPPET = """
import json, math, statistics, sys, time
import numpy as np
from reorient.models.presets import machairas_quadruped
from reorient.control.switched import saturated_pd
from reorient.motor import Motor
from reorient.sim.batch import rollout_batch
from reorient.scenarios import falling
motor = Motor.from_output(6.0, 25.0, current_limit=0.8)
law = saturated_pd(motor, 300.0, 20.0, 0.4)
X0 = np.random.default_rng(1).uniform(-0.3, 0.3, (10_000, 4))
models = {"rotorless": machairas_quadruped()}
if hasattr(machairas_quadruped(), "with_rotor"):
    models["rotor"] = machairas_quadruped().with_rotor(Motor(0.05, 600.0, 40.0, rotor_inertia=2e-4))
out = {}
for name, model in models.items():
    rollout_batch(model, law, X0[:64], 0.2, dt=1e-3)  # compile / load
    samples = []
    for _ in range(7):
        t0 = time.perf_counter(); rollout_batch(model, law, X0, 0.2, dt=1e-3)
        samples.append(time.perf_counter() - t0)
    out[name] = statistics.median(samples)
falling(height=1.0, configurations=("hybrid",))
samples = []
for _ in range(7):
    t0 = time.perf_counter(); falling(height=1.0, configurations=("hybrid",))
    samples.append(time.perf_counter() - t0)
out["fall"] = statistics.median(samples)
print(json.dumps(out))
"""


def _tree(commit: str) -> Path | None:
    """A worktree of ``commit`` in a temporary folder (None without git or the commit)."""
    root = Path(__file__).resolve().parents[1]
    where = Path(tempfile.mkdtemp(prefix="reorient-baseline-"))
    ok = subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", "-q", str(where), commit],
                        capture_output=True).returncode == 0
    return where if ok else None


def _measure(src: Path) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(src), "MPLBACKEND": "Agg"}
    text = subprocess.run([sys.executable, "-c", _SNIPPET], env=env, capture_output=True, text=True,
                          check=True).stdout.strip().splitlines()[-1]
    return json.loads(text)


def _gearing() -> None:
    import numpy as np

    from reorient.design.gearing import RATIOS, gearing
    from reorient.models.planar import PlanarTwoBody
    from reorient.motor import Motor
    from reorient.scenarios.planar import stroke_end, template_plan

    lizard = PlanarTwoBody(1.5, 0.004, 0.12, 2e-5, 0.06, 0.2)
    rotation = math.radians(60)
    for rotor in (0.0, 1e-6):
        motor = Motor.from_datasheet(7.4, 1.1, 0.008, 36.0, max_current=6.0, rotor_inertia=rotor)
        t_vec = median_time(lambda m=motor: gearing(lizard, m, rotation, 0.3, check=False), repeats=7)
        ratios = gearing(lizard, motor, rotation, 0.3, check=False).ratios

        def loop(m: Motor = motor, g: np.ndarray = ratios) -> list[float]:
            out = []
            for r in g:
                mr = m.with_gear_ratio(float(r))
                model = lizard.with_rotor(mr)
                out.append(template_plan(model, mr, 0.0, stroke_end(model, 0.0, rotation), rotation).t_halt)
            return out

        t_loop = median_time(loop, repeats=3)
        print(f"gearing, {RATIOS} ratios, rotor {rotor:g} kg m^2: {t_vec * 1e3:.1f} ms "
              f"(target <= 500 ms) | scalar template_plan loop {t_loop * 1e3:.1f} ms = "
              f"{t_loop / t_vec:.2f}x")


def main() -> None:
    _gearing()
    here = Path(__file__).resolve().parents[1] / "src"
    base = _tree(BASELINE)
    if base is None:
        print(f"baseline {BASELINE} not available (no git history): rollout comparison skipped")
        return
    try:
        runs: dict[str, list[dict[str, float]]] = {"now": [], "baseline": []}
        start = time.perf_counter()
        for _ in range(ROUNDS):
            runs["baseline"].append(_measure(base / "src"))
            runs["now"].append(_measure(here))
        med = {k: {q: statistics.median(r[q] for r in v) for q in v[0]} for k, v in runs.items()}
        n = 10_000 * 200
        for what in ("rotorless", "fall"):
            b, c = med["baseline"][what], med["now"][what]
            unit = f"{n / c / 1e6:.1f} M system-steps/s" if what != "fall" else f"{c * 1e3:.1f} ms"
            print(f"{what}: now {c * 1e3:.1f} ms ({unit}), {BASELINE} {b * 1e3:.1f} ms: "
                  f"cost {100 * (c / b - 1):+.1f} % (target <= +15 %)")
        r = med["now"]["rotor"]
        print(f"rotor model: {r * 1e3:.1f} ms, {100 * (r / med['now']['rotorless'] - 1):+.1f} % vs "
              f"rotorless in the same kernel ({time.perf_counter() - start:.0f} s of measuring)")
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(base)], capture_output=True,
                       cwd=Path(__file__).resolve().parents[1])

"""Benchmark the unsteady body terms (apparent mass, crossflow lag) against another code tree.

Times ``UnsteadyLoads(model).simulate`` of 0.1 s histories (dt 1e-4 s) on the 960-panel
default mesh (baseline vehicle, first bending mode, Mach 3 at 70 kft), in one run, for:

  * ``--before``: another code tree (e.g. a checkout of the main branch), its defaults;
  * this tree, its defaults (apparent mass and convective crossflow lag on);
  * this tree with ``apparent_mass=False, crossflow_lag=None`` (what the two terms cost).

Histories: the Sec. 8.2 coupled step (10 deg, 1 % tip, 1 MPa at t = 1 ms) and a k = 1
pitching oscillation about the c.g. with bending, both with their rates (``q``,
``eta_dot_0``), i.e. the Sec. 5.4 motion (every sample a new state). Wall and CPU time
(best of ``--repeat``) and the ratios this tree / before (target: at most 1.5).

Run:  python benchmarks/bench_body_memory.py --before /path/to/main/checkout [--repeat 3]
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import time
from pathlib import Path

from _harness import run_worker  # benchmarks/ is the script's directory

ROOT = Path(__file__).resolve().parents[1]


def _histories(unit_eta):
    import numpy as np

    dt, dur = 1e-4, 0.1
    t = np.arange(int(round(dur / dt)) + 1) * dt
    on = (t >= 1e-3).astype(float)
    base = {"time": t, "altitude": 21336.0, "mach": 3.0}
    step = {
        **base,
        "alpha": math.radians(10.0) * on,
        "eta_0": 0.01 * unit_eta * on,
        "attitude": 1e6 * on,
    }
    om = 2.0 * 3.0 * 296.5 / 3.0  # k = omega L / (2 U) = 1
    a, tip = math.radians(5.0), 0.005 * unit_eta
    sine = {
        **base,
        "alpha": a * np.sin(om * t),
        "q": a * om * np.cos(om * t),
        "eta_0": tip * np.sin(om * t),
        "eta_dot_0": tip * om * np.cos(om * t),
    }
    return {"Sec. 8.2 coupled step": step, "k = 1 pitch + bending (rates)": sine}


def worker(repeat, options):
    from fsji_cases.vehicle import BeamStructure, Vehicle
    from fsji_cases.vehicle.aero3d import AeroModel3D
    from fsji_cases.vehicle.unsteady import UnsteadyLoads

    veh = Vehicle.baseline()
    modes = BeamStructure(veh).modes(1)
    model = AeroModel3D(veh, modes)
    accepted = inspect.signature(UnsteadyLoads).parameters
    sim = UnsteadyLoads(model, **{k: v for k, v in options.items() if k in accepted})
    unit = float(modes.eta_for_tip_deflection(1.0, veh.length)[0])
    out = {}
    for name, u in _histories(unit).items():
        sim.simulate(u)  # warm the kernel tables
        wall = cpu = math.inf
        for _ in range(repeat):
            w0, c0 = time.perf_counter(), time.process_time()
            sim.simulate(u)
            wall = min(wall, time.perf_counter() - w0)
            cpu = min(cpu, time.process_time() - c0)
        out[name] = (wall, cpu)
    return out


def _run(root, repeat, options):
    cfg = {"repeat": repeat, "options": options}
    return run_worker(__file__, root, cfg, OPENBLAS_NUM_THREADS="1")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", type=Path, help="root of the code tree to compare against")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        cfg = json.loads(a.worker)
        print(json.dumps(worker(cfg["repeat"], cfg["options"])))
        return
    print(f"load average: {os.getloadavg()}")
    runs = {}
    if a.before is not None:
        runs["before"] = _run(a.before.resolve(), a.repeat, {})
    runs["this tree"] = _run(ROOT, a.repeat, {})
    runs["this tree, terms off"] = _run(
        ROOT, a.repeat, {"apparent_mass": False, "crossflow_lag": None}
    )
    print(f"load average: {os.getloadavg()}")
    for k in next(iter(runs.values())):
        cells = [f"{n}: {r[k][0]:.3f} s wall / {r[k][1]:.3f} s CPU" for n, r in runs.items()]
        line = f"{k:30s} " + " | ".join(cells)
        if "before" in runs:
            (w1, c1), (w0, c0) = runs["this tree"][k], runs["before"][k]
            line += f" | this / before: wall {w1 / w0:.2f}, CPU {c1 / c0:.2f}"
        print(line)


if __name__ == "__main__":
    main()

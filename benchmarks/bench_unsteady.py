"""Benchmark UnsteadyLoads.simulate(): a 0.1 s history on 960 panels vs the instantaneous model.

Measured side by side in one run (default 60 x 16 = 960 body panels, baseline vehicle,
first bending mode, Mach 3 at 70 kft):

  * "memory"        -- ``UnsteadyLoads(model).simulate`` (indicial aero + transient JI),
    the default ``indicial_state="blend"``;
  * "effective"     -- the same with ``indicial_state="effective"`` (the default before);
  * "instantaneous" -- the same vectorized code without memory (``memory=False``,
    ``jet_transient=None``), i.e. today's model at every sample;
  * "loads loop"    -- ``AeroModel3D.loads`` called once per sample (how the
    instantaneous model is used one state at a time, e.g. by a time-marching solver).

Two histories: the Sec. 8.2 coupled step (10 deg, 1 % tip, 1 MPa at t = 1 ms) and a
k = 1 sinusoidal pitch + bending motion (every sample a new state). The time step is
1e-4 s by default (50 samples over the ~5 ms tail transient); ``--dt`` changes it.

Run:  python benchmarks/bench_unsteady.py [--repeat 3] [--dt 1e-4]
Prints the machine load average: the numbers are only comparable within one run.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import pandas as pd

from fsji_cases.vehicle import BeamStructure, Vehicle
from fsji_cases.vehicle.aero3d import AeroModel3D
from fsji_cases.vehicle.unsteady import UnsteadyLoads


def _best(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def histories(dt, duration=0.1):
    t = np.arange(int(round(duration / dt)) + 1) * dt
    on = (t >= 1e-3).astype(float)
    step = pd.DataFrame(
        {
            "time": t,
            "altitude": 21336.0,
            "mach": 3.0,
            "alpha": math.radians(10.0) * on,
            "tip_long": 0.01 * on,
            "attitude": 1e6 * on,
        }
    )
    u = 3.0 * 296.5
    omega = 2.0 * u / 3.0  # k = omega L / (2 U) = 1
    sine = pd.DataFrame(
        {
            "time": t,
            "altitude": 21336.0,
            "mach": 3.0,
            "alpha": math.radians(5.0) * np.sin(omega * t),
            "tip_long": 0.005 * np.sin(omega * t),
        }
    )
    return {"Sec. 8.2 coupled step": step, "k = 1 pitch + bending": sine}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dt", type=float, default=1e-4)
    args = ap.parse_args()
    veh = Vehicle.baseline()
    model = AeroModel3D(veh, BeamStructure(veh).modes(1))
    mem = UnsteadyLoads(model)
    eff = UnsteadyLoads(model, indicial_state="effective")
    inst = UnsteadyLoads(model, memory=False, jet_transient=None)
    unit = model.modes.eta_for_tip_deflection(1.0, veh.length)
    print(f"load average: {os.getloadavg()}")
    print(f"panels: {model.mesh.n_panels}, dt = {args.dt:g} s")
    for name, u in histories(args.dt).items():
        mem.simulate(u)  # warm the kernel tables
        t_mem = _best(lambda u=u: mem.simulate(u), args.repeat)
        t_eff = _best(lambda u=u: eff.simulate(u), args.repeat)
        t_inst = _best(lambda u=u: inst.simulate(u), args.repeat)

        def loop(u=u):
            for rec in u.to_dict("records"):
                eta = unit * rec["tip_long"] if rec["tip_long"] else None
                jets = {"attitude": rec["attitude"]} if rec.get("attitude") else None
                model.loads_altitude(rec["altitude"], rec["mach"], rec["alpha"], eta=eta, jets=jets)

        t_loop = _best(loop, 1)
        print(
            f"{name:24s} {len(u):5d} samples: memory {t_mem:7.3f} s | effective state "
            f"{t_eff:7.3f} s (blend / effective {t_mem / t_eff:5.2f}) | instantaneous "
            f"{t_inst:7.3f} s (ratio {t_mem / t_inst:5.1f}) | loads loop {t_loop:7.3f} s "
            f"(ratio {t_mem / t_loop:5.2f})"
        )


if __name__ == "__main__":
    main()
